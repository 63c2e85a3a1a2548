#include "io/keyfile.h"

#include <fmt/format.h>
#include <simdjson.h>

#include <array>
#include <cmath>
#include <nlohmann/json.hpp>

#include "fit/units.h"
#include "io/atomic_file.h"
#include "io/bvh.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/text.h"

namespace keyfit {
namespace {

using nlohmann::json;

constexpr std::array<double, 4> kIdentity{1, 0, 0, 0};

json SkeletonToJson(const Skeleton& skeleton) {
  json joints = json::array();
  for (const Joint& j : skeleton.joints) {
    json o;
    o["name"] = j.name;
    o["parent"] = j.parent;
    o["offset"] = {j.offset[0], j.offset[1], j.offset[2]};
    if (j.has_axis()) o["axis"] = {j.axis[0], j.axis[1], j.axis[2], j.axis[3]};
    if (j.pre_rotation != kIdentity) o["pre_rotation"] = j.pre_rotation;
    if (j.post_rotation != kIdentity) o["post_rotation"] = j.post_rotation;
    if (j.has_rest_rotation()) o["rotation"] = j.rotation;
    if (j.has_scale()) o["scale"] = j.scale;
    if (j.end_site) {
      o["end_site"] = true;
    } else {
      json ch = json::array();
      for (Dof d : j.channels) ch.push_back(std::string(BvhChannelName(d)));
      o["channels"] = std::move(ch);
    }
    joints.push_back(std::move(o));
  }
  return json{{"joints", std::move(joints)}};
}

// A number in the shortest form that reads back as the same double (fmt's), with ".0" on a whole
// number, as nlohmann writes one.
void AppendNumber(std::string* out, double v) {
  char buf[32];
  char* end = fmt::format_to_n(buf, sizeof buf, "{}", v).out;
  const std::string_view text(buf, static_cast<std::size_t>(end - buf));
  out->append(text);
  if (text.find_first_of(".e") == std::string_view::npos) out->append(".0");
}

// One key as a JSON object, members in nlohmann's (sorted) order; the rules' names need no
// escaping.
void AppendKey(std::string* out, const Keyframe& k) {
  *out += "{\"in\":";
  AppendNumber(out, k.in_slope_per_s);
  *out += ",\"in_rule\":\"";
  *out += ToString(k.in_rule);
  *out += "\",\"out\":";
  AppendNumber(out, k.out_slope_per_s);
  *out += ",\"out_rule\":\"";
  *out += ToString(k.out_rule);
  *out += "\",\"t\":";
  AppendNumber(out, k.time_s);
  *out += ",\"v\":";
  AppendNumber(out, k.value);
  if (k.has_jump) {
    *out += ",\"v_in\":";
    AppendNumber(out, k.in_value);
  }
  *out += '}';
}

// The parsed document: simdjson's DOM (it reads a keyframe file ten times faster than a DOM of
// nlohmann's, which writes them).
using Element = simdjson::dom::element;
using simdjson::dom::element_type;

// Validates members with a JSON path for the message.
class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& message) const {
    throw ParseError(path_, 0, 0, (where.empty() ? "" : where + ": ") + message);
  }

  static bool Has(Element obj, const char* name) {
    return obj.is_object() && obj.at_key(name).error() == simdjson::SUCCESS;
  }

  Element Member(Element obj, const char* name, const std::string& where) const {
    if (!obj.is_object()) Fail(where, "expected an object");
    Element v;
    if (obj.at_key(name).get(v) != simdjson::SUCCESS)
      Fail(where, std::string("missing member '") + name + "'");
    return v;
  }

  double Number(Element obj, const char* name, const std::string& where) const {
    const Element v = Member(obj, name, where);
    double d;
    if (!v.is_number() || v.get_double().get(d) != simdjson::SUCCESS)
      Fail(Join(where, name), "expected a number");
    if (!std::isfinite(d)) Fail(Join(where, name), "expected a finite number");
    return d;
  }

  std::string String(Element obj, const char* name, const std::string& where) const {
    const Element v = Member(obj, name, where);
    std::string_view text;
    if (v.get_string().get(text) != simdjson::SUCCESS) Fail(Join(where, name), "expected a string");
    return std::string(text);
  }

  // An array's elements; Fail(where, message) when v is not an array.
  simdjson::dom::array Array(Element v, const std::string& where, const char* message) const {
    simdjson::dom::array a;
    if (v.get_array().get(a) != simdjson::SUCCESS) Fail(where, message);
    return a;
  }

  static std::string Join(const std::string& where, const std::string& name) {
    return where.empty() ? name : where + "." + name;
  }
  static std::string Index(const std::string& where, std::size_t i) {
    return where + "[" + std::to_string(i) + "]";
  }
  static std::string Dump(Element v) { return simdjson::to_string(v); }

 private:
  const std::string& path_;
};

// The elements of an array as a vector, for indexing.
std::vector<Element> Elements(simdjson::dom::array a) {
  std::vector<Element> out;
  for (Element e : a) out.push_back(e);
  return out;
}

// A number of an array (false when it is not one).
bool NumberOf(Element v, double* d) {
  return v.is_number() && v.get_double().get(*d) == simdjson::SUCCESS;
}

Skeleton SkeletonFromJson(const Reader& r, Element s, const std::string& where) {
  Skeleton skel;
  const std::string jw = Reader::Join(where, "joints");
  const std::vector<Element> joints =
      Elements(r.Array(r.Member(s, "joints", where), jw, "expected an array"));
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string w = Reader::Index(jw, i);
    const Element o = joints[i];
    Joint j;
    j.name = r.String(o, "name", w);
    const double parent = r.Number(o, "parent", w);
    if (parent != std::floor(parent) || parent < -1 || parent >= static_cast<double>(i))
      r.Fail(Reader::Join(w, "parent"), "must be -1 or the index of an earlier joint");
    j.parent = static_cast<int>(parent);
    const std::vector<Element> off = Elements(
        r.Array(r.Member(o, "offset", w), Reader::Join(w, "offset"), "expected 3 numbers"));
    if (off.size() != 3) r.Fail(Reader::Join(w, "offset"), "expected 3 numbers");
    for (int k = 0; k < 3; ++k)
      if (!NumberOf(off[k], &j.offset[k])) r.Fail(Reader::Join(w, "offset"), "expected 3 numbers");
    // Optional unit quaternions (w, x, y, z) and the rest scale.
    const auto numbers = [&](const char* key, auto* out, const char* what) {
      if (!Reader::Has(o, key)) return;
      const std::vector<Element> a =
          Elements(r.Array(r.Member(o, key, w), Reader::Join(w, key), what));
      if (a.size() != out->size()) r.Fail(Reader::Join(w, key), what);
      for (std::size_t k = 0; k < out->size(); ++k)
        if (!NumberOf(a[k], &(*out)[k])) r.Fail(Reader::Join(w, key), what);
    };
    const char* quaternion = "expected 4 numbers (a unit quaternion w, x, y, z)";
    numbers("axis", &j.axis, quaternion);
    numbers("pre_rotation", &j.pre_rotation, quaternion);
    numbers("post_rotation", &j.post_rotation, quaternion);
    numbers("rotation", &j.rotation, quaternion);
    numbers("scale", &j.scale, "expected 3 numbers");
    if (Reader::Has(o, "end_site") &&
        r.Member(o, "end_site", w).get_bool().get(j.end_site) != simdjson::SUCCESS)
      r.Fail(Reader::Join(w, "end_site"), "expected true or false");
    if (!j.end_site) {
      const std::string cw = Reader::Join(w, "channels");
      for (Element c : r.Array(r.Member(o, "channels", w), cw, "expected an array")) {
        Dof d;
        std::string_view name;
        if (c.get_string().get(name) != simdjson::SUCCESS || !ParseBvhDof(std::string(name), &d))
          r.Fail(cw, "unknown channel " + Reader::Dump(c));
        j.channels.push_back(d);
      }
    }
    skel.joints.push_back(std::move(j));
  }
  return skel;
}

}  // namespace

SourceInfo DescribeSource(const SampledFile& file) {
  const Samples& samples = file.samples;
  SourceInfo s;
  const std::size_t slash = file.path.find_last_of('/');
  s.file = slash == std::string::npos ? file.path : file.path.substr(slash + 1);
  s.format = file.format;
  s.frame_time_s = samples.frame_time_s;
  s.frame_count = samples.frames();
  s.start_time_s = samples.times_s.empty() ? 0 : samples.times_s.front();
  if (samples.frame_time_s == 0) s.times_s = samples.times_s;
  s.skeleton = file.skeleton;
  return s;
}

std::string FormatKeyFile(const KeyFile& file) {
  const SourceInfo& src = file.source;
  json source;
  source["file"] = src.file;
  source["format"] = std::string(InfoOf(src.format).key);
  source["frame_time_s"] = src.frame_time_s;
  source["frame_count"] = src.frame_count;
  source["start_time_s"] = src.start_time_s;
  if (!src.times_s.empty()) source["times_s"] = src.times_s;
  if (!src.skeleton.empty()) source["skeleton"] = SkeletonToJson(src.skeleton);
  if (!src.length_unit.empty()) source["length_unit"] = src.length_unit;
  if (src.euler_filter) {
    source["euler_filter"] = true;
    source["euler_filtered_joints"] = src.euler_filtered_joints;
  }

  // Written by hand around nlohmann's dump so that each key sits on one line; the keys' numbers
  // are fmt's shortest round-trip form (nlohmann's elsewhere: both read back as the same double).
  std::string out =
      "{\n  \"format\": \"keyfit\",\n  \"version\": " + std::to_string(kKeyFileVersion) +
      ",\n  \"source\": " + source.dump() + ",\n  \"channels\": [";
  std::size_t keys = 0;
  for (const Channel& ch : file.clip.channels) keys += ch.size();
  out.reserve(out.size() + 200 * file.clip.size() + 140 * keys);
  for (std::size_t c = 0; c < file.clip.size(); ++c) {
    const ChannelInfo& info = file.clip.infos[c];
    const Channel& ch = file.clip.channels[c];
    json head;
    head["name"] = info.name;
    head["joint"] = info.joint;
    head["dof"] = std::string(BvhChannelName(info.dof));
    head["unit"] = info.unit;
    head["pre"] = std::string(ToString(ch.pre()));
    head["post"] = std::string(ToString(ch.post()));
    if (!info.gaps.empty()) {
      json gaps = json::array();
      for (const Gap& g : info.gaps) gaps.push_back({g.from_s, g.to_s});
      head["gaps"] = gaps;
    }
    std::string h = head.dump();
    h.pop_back();  // reopen the object to append the keys
    out += c ? ",\n    " : "\n    ";
    out += h + ",\"keys\": [";
    for (std::size_t k = 0; k < ch.size(); ++k) {
      out += k ? ",\n      " : "\n      ";
      AppendKey(&out, ch.keys()[k]);
    }
    out += ch.size() ? "\n    ]}" : "]}";
  }
  out += file.clip.size() ? "\n  ]\n}\n" : "]\n}\n";
  return out;
}

void WriteKeyFile(const std::string& path, const KeyFile& file,
                  const std::vector<std::string>& inputs,
                  const std::function<void(const std::string& temporary)>& check) {
  WriteFileAtomically(path, FormatKeyFile(file), inputs, check);
}

namespace {
KeyFile ParseKeyFileText(std::string_view text, bool padded, const std::string& path);
}  // namespace

KeyFile ReadKeyFile(const std::string& path) {
  // Read with simdjson's padding after the text, so that it parses the text where it is.
  std::string text = detail::ReadFile(path, simdjson::SIMDJSON_PADDING);
  const std::size_t size = text.size();
  text.resize(size + simdjson::SIMDJSON_PADDING);
  return ParseKeyFileText(std::string_view(text).substr(0, size), true, path);
}

KeyFile ParseKeyFile(std::string_view text, const std::string& path) {
  return ParseKeyFileText(text, false, path);
}

namespace {

// nlohmann's message without its "[json.exception.NAME.ID] " prefix.
std::string JsonMessage(const json::exception& e) {
  const std::string what = e.what();
  const std::size_t end = what.find("] ");
  return end == std::string::npos ? what : what.substr(end + 2);
}

// Throws the ParseError of a text simdjson refused, naming the place: nlohmann's parser, which
// reports the byte, reads it again (for a number beyond double range, where that number is).
[[noreturn]] void FailJson(std::string_view text, const std::string& path,
                           simdjson::error_code error) {
  std::size_t line = 0, column = 0;
  try {
    [[maybe_unused]] const json doc = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    detail::LineColumn(text, e.byte == 0 ? 0 : e.byte - 1, &line, &column);
    std::string what = e.what();
    const std::size_t at = what.find("parse error");
    const std::size_t colon = what.find(": ", at == std::string::npos ? 0 : at);
    throw ParseError(
        path, line, column,
        "invalid JSON: " + (colon == std::string::npos ? what : what.substr(colon + 2)));
  } catch (const json::out_of_range& e) {
    // "number overflow parsing '1e999'": find the number to name its line and column.
    const std::string what = JsonMessage(e);
    const std::size_t q0 = what.find('\''), q1 = what.rfind('\'');
    if (q0 != std::string::npos && q1 > q0) {
      const std::size_t pos = text.find(what.substr(q0 + 1, q1 - q0 - 1));
      if (pos != std::string_view::npos) detail::LineColumn(text, pos, &line, &column);
    }
    throw ParseError(path, line, column,
                     what.rfind("number overflow", 0) == 0
                         ? what + " (beyond the range of a double)"
                         : "invalid JSON: " + what);
  } catch (const json::exception& e) {
    throw ParseError(path, 0, 0, "invalid JSON: " + JsonMessage(e));
  }
  // JSON that only simdjson refuses: an integer beyond 64 bits, nesting deeper than 1024.
  throw ParseError(path, 0, 0, std::string("unsupported JSON: ") + simdjson::error_message(error));
}

KeyFile KeyFileFromJson(Element doc, const std::string& path);

}  // namespace

namespace {

// padded: SIMDJSON_PADDING readable bytes follow the text (else simdjson copies it).
KeyFile ParseKeyFileText(std::string_view text, bool padded, const std::string& path) {
  // An empty text is refused before simdjson, whose copy of it would pass memcpy a null pointer.
  if (text.empty()) FailJson(text, path, simdjson::EMPTY);
  simdjson::dom::parser parser;
  Element doc;
  const simdjson::error_code error = parser.parse(text.data(), text.size(), !padded).get(doc);
  if (error != simdjson::SUCCESS) FailJson(text, path, error);
  return KeyFileFromJson(doc, path);
}

KeyFile KeyFileFromJson(Element doc, const std::string& path) {
  Reader r(path);
  if (!doc.is_object()) r.Fail("", "expected a JSON object");
  if (r.String(doc, "format", "") != "keyfit") r.Fail("format", "expected \"keyfit\"");
  const Element version = r.Member(doc, "version", "");
  if (!version.is_int64() && !version.is_uint64()) r.Fail("version", "expected a whole number");
  std::int64_t v = 0;
  if (version.get_int64().get(v) != simdjson::SUCCESS || v > kKeyFileVersion || v < 1)
    r.Fail("version", "version " + Reader::Dump(version) + " is not supported (this keyfit reads " +
                          std::to_string(kKeyFileVersion) + ")");
  KeyFile file;
  const Element src = r.Member(doc, "source", "");
  SourceInfo& s = file.source;
  s.file = r.String(src, "file", "source");
  const std::string format = r.String(src, "format", "source");
  if (format != "bvh" && format != "csv" && format != "amc" && format != "c3d" && format != "fbx")
    r.Fail("source.format", "expected \"bvh\", \"csv\", \"amc\", \"c3d\" or \"fbx\"");
  s.format = FormatOfKey(format);
  s.frame_time_s = r.Number(src, "frame_time_s", "source");
  if (s.frame_time_s < 0) r.Fail("source.frame_time_s", "must not be negative");
  const double count = r.Number(src, "frame_count", "source");
  if (count < 0 || count != std::floor(count) || count > 1e12)
    r.Fail("source.frame_count", "expected a non-negative whole number");
  s.frame_count = static_cast<std::size_t>(count);
  s.start_time_s = Reader::Has(src, "start_time_s") ? r.Number(src, "start_time_s", "source") : 0.0;
  if (Reader::Has(src, "times_s")) {
    const char* numbers = "expected an array of numbers";
    for (Element t : r.Array(r.Member(src, "times_s", "source"), "source.times_s", numbers)) {
      double d;
      if (!NumberOf(t, &d)) r.Fail("source.times_s", numbers);
      s.times_s.push_back(d);
    }
  }
  if (Reader::Has(src, "skeleton"))
    s.skeleton = SkeletonFromJson(r, r.Member(src, "skeleton", "source"), "source.skeleton");
  if (Reader::Has(src, "length_unit")) {
    s.length_unit = r.String(src, "length_unit", "source");
    LengthUnit unit;
    if (!ParseLengthUnit(s.length_unit, &unit))
      r.Fail("source.length_unit", "expected \"m\", \"cm\", \"mm\" or \"in\"");
  }
  if (Reader::Has(src, "euler_filter") &&
      r.Member(src, "euler_filter", "source").get_bool().get(s.euler_filter) != simdjson::SUCCESS)
    r.Fail("source.euler_filter", "expected true or false");
  if (Reader::Has(src, "euler_filtered_joints")) {
    const char* names = "expected an array of names";
    for (Element n : r.Array(r.Member(src, "euler_filtered_joints", "source"),
                             "source.euler_filtered_joints", names)) {
      std::string_view name;
      if (n.get_string().get(name) != simdjson::SUCCESS)
        r.Fail("source.euler_filtered_joints", names);
      s.euler_filtered_joints.emplace_back(name);
    }
  }

  const std::vector<Element> channels =
      Elements(r.Array(r.Member(doc, "channels", ""), "channels", "expected an array"));
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::string w = Reader::Index("channels", c);
    const Element o = channels[c];
    ChannelInfo info = CsvChannelInfo(r.String(o, "name", w));
    if (Reader::Has(o, "joint")) info.joint = r.String(o, "joint", w);
    if (Reader::Has(o, "dof")) {
      const std::string dof = r.String(o, "dof", w);
      if (!ParseBvhDof(dof, &info.dof) && dof != "other")
        r.Fail(w + ".dof", "unknown DOF '" + dof + "'");
    }
    if (Reader::Has(o, "unit")) info.unit = r.String(o, "unit", w);
    Extrapolation pre = Extrapolation::kConstant, post = Extrapolation::kConstant;
    if (Reader::Has(o, "pre") && !ParseExtrapolation(r.String(o, "pre", w), &pre))
      r.Fail(w + ".pre", "unknown extrapolation " + Reader::Dump(r.Member(o, "pre", w)));
    if (Reader::Has(o, "post") && !ParseExtrapolation(r.String(o, "post", w), &post))
      r.Fail(w + ".post", "unknown extrapolation " + Reader::Dump(r.Member(o, "post", w)));
    if (Reader::Has(o, "gaps")) {
      const std::string gw0 = w + ".gaps";
      const std::vector<Element> gaps =
          Elements(r.Array(r.Member(o, "gaps", w), gw0, "expected an array of [from, to] times"));
      for (std::size_t g = 0; g < gaps.size(); ++g) {
        const std::string gw = Reader::Index(gw0, g);
        simdjson::dom::array pair;
        Gap gap{};
        if (gaps[g].get_array().get(pair) != simdjson::SUCCESS || pair.size() != 2 ||
            !NumberOf(pair.at(0).value_unsafe(), &gap.from_s) ||
            !NumberOf(pair.at(1).value_unsafe(), &gap.to_s))
          r.Fail(gw, "expected [from, to]: two times in seconds");
        if (!std::isfinite(gap.from_s) || !std::isfinite(gap.to_s) || gap.to_s < gap.from_s ||
            (!info.gaps.empty() && !(gap.from_s > info.gaps.back().to_s)))
          r.Fail(gw, "gaps must be finite, from <= to, in time order and apart");
        info.gaps.push_back(gap);
      }
    }
    const std::string kw0 = w + ".keys";
    const simdjson::dom::array keys = r.Array(r.Member(o, "keys", w), kw0, "expected an array");
    std::vector<Keyframe> out(keys.size());
    std::size_t k = 0;
    for (Element ko : keys) {
      const std::string kw = Reader::Index(kw0, k);
      Keyframe& key = out[k++];
      key.time_s = r.Number(ko, "t", kw);
      key.value = r.Number(ko, "v", kw);
      key.in_slope_per_s = r.Number(ko, "in", kw);
      key.out_slope_per_s = r.Number(ko, "out", kw);
      if (Reader::Has(ko, "v_in")) {
        key.has_jump = true;
        key.in_value = r.Number(ko, "v_in", kw);
      }
      if (!ParseTangentRule(r.String(ko, "in_rule", kw), &key.in_rule))
        r.Fail(kw + ".in_rule",
               "unknown tangent rule " + Reader::Dump(r.Member(ko, "in_rule", kw)));
      if (!ParseTangentRule(r.String(ko, "out_rule", kw), &key.out_rule))
        r.Fail(kw + ".out_rule",
               "unknown tangent rule " + Reader::Dump(r.Member(ko, "out_rule", kw)));
    }
    Channel channel;
    const std::string error = Channel::Make(std::move(out), pre, post, &channel);
    if (!error.empty()) r.Fail(w + " '" + info.name + "'", error);
    file.clip.infos.push_back(std::move(info));
    file.clip.channels.push_back(std::move(channel));
  }
  return file;
}

}  // namespace

}  // namespace keyfit
