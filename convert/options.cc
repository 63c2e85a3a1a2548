#include "convert/options.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "io/text.h"

namespace keyfit {

const Choices<KeyMode>& KeyModeChoices() {
  static const Choices<KeyMode> c{{"per-channel", KeyMode::kPerChannel},
                                  {"per-joint", KeyMode::kPerJoint}};
  return c;
}
const Choices<TangentMode>& TangentModeChoices() {
  static const Choices<TangentMode> c{{"broken", TangentMode::kBroken},
                                      {"smooth", TangentMode::kSmooth}};
  return c;
}
const Choices<bool>& InterpolationChoices() {
  static const Choices<bool> c{{"cubic", false}, {"linear", true}};
  return c;
}
const Choices<RotationError>& RotationErrorChoices() {
  static const Choices<RotationError> c{{"channel", RotationError::kChannel},
                                        {"joint", RotationError::kJoint}};
  return c;
}
const Choices<bool>& OnOffChoices() {
  static const Choices<bool> c{{"on", true}, {"off", false}};
  return c;
}
const Choices<bool>& CompressChoices() {
  static const Choices<bool> c{{"none", false}, {"meshopt", true}};
  return c;
}
const Choices<bool>& UpChoices() {
  static const Choices<bool> c{{"y", false}, {"z", true}};
  return c;
}

namespace {

template <typename T>
T Choose(const std::string& name, const std::string& value, const Choices<T>& choices) {
  std::string words;
  for (const auto& [word, v] : choices) {
    if (word == value) return v;
    words += (words.empty() ? "" : ", ") + word;
  }
  throw UsageError(name + ": '" + value + "' is not one of " + words);
}

double Number(const std::string& name, const std::string& value) {
  double v = 0;
  if (!detail::ParseDouble(value, &v) || !std::isfinite(v))
    throw UsageError(name + ": '" + value + "' is not a number");
  return v;
}

double Positive(const std::string& name, const std::string& value) {
  const double v = Number(name, value);
  if (!(v > 0)) throw UsageError(name + ": " + value + " is not greater than 0");
  return v;
}

bool Flag(const std::string& name, const std::string& value) {
  if (value == "true" || value == "1") return true;
  if (value == "false" || value == "0") return false;
  throw UsageError(name + ": '" + value + "' is not true or false");
}

// The options fit and verify share: the sampling and the tolerances. False for another name.
bool SetShared(const std::string& key, const std::string& name, const std::string& value,
               double* frame_time_s, ToleranceArgs* t) {
  if (key == "frame-time") {
    *frame_time_s = Positive(name, value);
  } else if (key == "fps") {
    *frame_time_s = 1.0 / Positive(name, value);
  } else if (key == "rotation-tolerance") {
    t->options.rotation_deg = Positive(name, value);
    t->rotation_given = true;
  } else if (key == "position-tolerance") {
    t->position = value;
  } else if (key == "rotation-error") {
    t->rotation_error = Choose(name, value, RotationErrorChoices());
  } else if (key == "world-tolerance") {
    t->world = value;
  } else if (key == "units") {
    LengthUnit unit;
    if (!ParseLengthUnit(value, &unit))
      throw UsageError(name + ": '" + value + "' is not one of m, cm, mm, in");
    t->units = value;
  } else if (key == "skeleton") {
    t->skeleton = value;
  } else if (key == "take") {
    t->take = value;
  } else if (key == "scale") {
    t->scale = Positive(name, value);
  } else if (key == "weight-tolerance") {
    t->weight_tolerance = Positive(name, value);
  } else if (key == "tolerance") {
    t->overrides.push_back(value);
  } else {
    return false;
  }
  return true;
}

std::string Canonical(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

std::string Unknown(const std::string& name, const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return "unknown option '" + name + "' (the options: " + list + ")";
}

const std::vector<std::string> kSharedNames{"frame-time",
                                            "fps",
                                            "rotation-tolerance",
                                            "position-tolerance",
                                            "rotation-error",
                                            "world-tolerance",
                                            "units",
                                            "skeleton",
                                            "take",
                                            "scale",
                                            "weight-tolerance",
                                            "tolerance"};

}  // namespace

const std::vector<std::string>& FitOptionNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = kSharedNames;
    for (const char* s :
         {"keys", "tangents", "interpolation", "threads", "euler-filter", "up", "animation", "html",
          "bound", "float32", "quantize", "compress", "embed", "polish"})
      n.push_back(s);
    return n;
  }();
  return names;
}

const std::vector<std::string>& VerifyOptionNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = kSharedNames;
    for (const char* s : {"animation", "html", "bound"}) n.push_back(s);
    return n;
  }();
  return names;
}

namespace {

template <typename T>
std::string Word(const Choices<T>& choices, T value) {
  for (const auto& [word, v] : choices)
    if (v == value) return word;
  return "";
}

}  // namespace

std::string DescribeFitOptions(const FitRequest& r) {
  const ToleranceArgs& t = r.tolerance;
  const nlohmann::json j = {{"frame-time", r.frame_time_s},
                            {"rotation-tolerance", t.rotation_given ? t.options.rotation_deg : 0.0},
                            {"position-tolerance", t.position},
                            {"rotation-error", Word(RotationErrorChoices(), t.rotation_error)},
                            {"world-tolerance", t.world},
                            {"units", t.units},
                            {"skeleton", t.skeleton},
                            {"take", t.take},
                            {"scale", t.scale},
                            {"weight-tolerance", t.weight_tolerance},
                            {"tolerance", t.overrides},
                            {"keys", Word(KeyModeChoices(), r.keys)},
                            {"tangents", Word(TangentModeChoices(), r.tangents)},
                            {"interpolation", Word(InterpolationChoices(), r.linear)},
                            {"euler-filter", Word(OnOffChoices(), r.euler_filter)},
                            {"up", Word(UpChoices(), r.z_up)},
                            {"animation", r.animation},
                            {"bound", r.bound},
                            {"float32", r.float32},
                            {"quantize", r.quantize},
                            {"compress", Word(CompressChoices(), r.meshopt)},
                            {"embed", r.embed},
                            {"polish", r.polish}};
  return j.dump();
}

void SetFitOption(FitRequest* r, std::string name, const std::string& value) {
  const std::string key = Canonical(name);
  if (SetShared(key, name, value, &r->frame_time_s, &r->tolerance)) return;
  if (key == "keys") {
    r->keys = Choose(name, value, KeyModeChoices());
  } else if (key == "tangents") {
    r->tangents = Choose(name, value, TangentModeChoices());
  } else if (key == "interpolation") {
    r->linear = Choose(name, value, InterpolationChoices());
  } else if (key == "threads") {
    const double v = Number(name, value);
    if (!(v >= 0 && v <= 1024) || v != std::floor(v))
      throw UsageError(name + ": " + value + " is not a whole number from 0 to 1024");
    r->threads = static_cast<int>(v);
  } else if (key == "euler-filter") {
    r->euler_filter = Choose(name, value, OnOffChoices());
  } else if (key == "up") {
    r->z_up = Choose(name, value, UpChoices());
  } else if (key == "animation") {
    r->animation = value;
  } else if (key == "html") {
    r->html = value;
  } else if (key == "bound") {
    r->bound = Flag(name, value);
  } else if (key == "float32") {
    r->float32 = Flag(name, value);
  } else if (key == "quantize") {
    r->quantize = Flag(name, value);
  } else if (key == "compress") {
    r->meshopt = Choose(name, value, CompressChoices());
  } else if (key == "embed") {
    r->embed = Flag(name, value);
  } else if (key == "polish") {
    r->polish = Flag(name, value);
  } else {
    throw UsageError(Unknown(name, FitOptionNames()));
  }
}

void SetVerifyOption(VerifyRequest* r, std::string name, const std::string& value) {
  const std::string key = Canonical(name);
  if (SetShared(key, name, value, &r->frame_time_s, &r->tolerance)) return;
  if (key == "animation") {
    r->animation = value;
  } else if (key == "html") {
    r->html = value;
  } else if (key == "bound") {
    r->bound = Flag(name, value);
  } else {
    throw UsageError(Unknown(name, VerifyOptionNames()));
  }
}

}  // namespace keyfit
