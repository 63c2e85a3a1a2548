#include "io/fbx.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <unordered_map>

#include "fit/error.h"
#include "io/bvh.h"
#include "io/detail/fbx_document.h"
#include "io/error.h"
#include "io/text.h"

namespace keyfit {

namespace {

using detail::FbxDocument;
using detail::FbxNode;
using detail::FbxProperty;

constexpr double kTicksPerSecond = 46186158000.0;  // FBX's KTime
constexpr double kPi = 3.14159265358979323846;

// FBX's curve key flags (FbxAnimCurveDef).
constexpr std::uint32_t kInterpolationConstant = 0x2, kInterpolationLinear = 0x4,
                        kInterpolationCubic = 0x8, kConstantNext = 0x100, kTangentAuto = 0x100,
                        kTangentTcb = 0x200, kTangentUser = 0x400,
                        kTangentClamps = 0x1000 | 0x4000,  // GenericClamp, ClampProgressive
    kWeightedRight = 0x01000000, kWeightedNextLeft = 0x02000000;

struct Object {
  const FbxNode* node = nullptr;
  std::int64_t id = 0;
  std::string name;     // "Hips"
  std::string subtype;  // "LimbNode", "Mesh", ...
};

// The object's name: binary "name\0\1Class", ASCII "Class::name".
std::string ObjectName(const std::string& s, bool binary) {
  if (binary) {
    const std::size_t sep = s.find(std::string_view("\0\1", 2));
    return sep == std::string::npos ? s : s.substr(0, sep);
  }
  const std::size_t sep = s.find("::");
  return sep == std::string::npos ? s : s.substr(sep + 2);
}

// A Properties70 block (P: name, type, label, flags, values...) by name.
class Properties {
 public:
  Properties() = default;
  explicit Properties(const FbxNode* owner) {
    if (!owner) return;
    const FbxNode* p70 = owner->Child("Properties70");
    if (!p70) return;
    for (const FbxNode& p : p70->children)
      if (p.name == "P" && !p.properties.empty() &&
          p.properties[0].kind == FbxProperty::Kind::kString)
        by_name_.emplace(p.properties[0].s, &p);
  }
  const FbxNode* Find(const std::string& name) const {
    const auto it = by_name_.find(name);
    return it == by_name_.end() ? nullptr : it->second;
  }

 private:
  std::map<std::string, const FbxNode*> by_name_;
};

// A model's property with the template's as fallback.
struct PropertyLookup {
  Properties own, fallback;
  const FbxNode* Find(const std::string& name) const {
    const FbxNode* p = own.Find(name);
    return p ? p : fallback.Find(name);
  }
  double Number(const std::string& name, double otherwise) const {
    const FbxNode* p = Find(name);
    if (!p || p->properties.size() < 5 || p->properties[4].kind != FbxProperty::Kind::kNumber)
      return otherwise;
    return p->properties[4].d;
  }
  std::array<double, 3> Vector(const std::string& name, std::array<double, 3> otherwise) const {
    const FbxNode* p = Find(name);
    if (!p || p->properties.size() < 7) return otherwise;
    std::array<double, 3> v;
    for (std::size_t k = 0; k < 3; ++k) {
      if (p->properties[4 + k].kind != FbxProperty::Kind::kNumber) return otherwise;
      v[k] = p->properties[4 + k].d;
    }
    return v;
  }
};

// ---- curves ----

struct Extrapolation {
  // 'C' constant, 'R' repetition, 'A' repetition with offset (each cycle starts where the last
  // ended), 'M' mirror repetition, 'K' keep slope.
  char type = 'C';
  int repetitions = -1;  // -1: for ever
};

struct Curve {
  std::vector<double> t, v;                   // seconds, values
  std::vector<std::int64_t> ticks;            // the key times as the file has them (KTime)
  std::vector<std::uint32_t> flags;           // per key
  std::vector<std::array<float, 2>> slope;    // right, next-left (units per second)
  std::vector<std::array<double, 2>> weight;  // right, next-left (share of the span)
  Extrapolation pre, post;
  double default_value = 0;
  std::string where;

  double Span(std::size_t k, double time) const {
    const double t0 = t[k], t1 = t[k + 1], v0 = v[k], v1 = v[k + 1];
    const std::uint32_t f = flags[k];
    if (f & kInterpolationConstant) return (f & kConstantNext) ? v1 : v0;
    const double dt = t1 - t0;
    if (!(dt > 0)) return v1;
    const double x = (time - t0) / dt;
    if (f & kInterpolationLinear || !(f & kInterpolationCubic)) return v0 + (v1 - v0) * x;
    // Cubic Bezier through (0, v0), (wr, v0 + sr wr dt), (1 - wl, v1 - sl wl dt), (1, v1).
    const double wr = weight[k][0], wl = weight[k][1];
    const double y1 = v0 + slope[k][0] * wr * dt, y2 = v1 - slope[k][1] * wl * dt;
    const double x1 = wr, x2 = 1 - wl;
    double u = x;
    if (!(std::abs(wr - 1.0 / 3) < 1e-12 && std::abs(wl - 1.0 / 3) < 1e-12)) {
      // Time is not linear in u: solve x(u) = x by bisection (x(u) rises where weights are in
      // [0, 1]), then a Newton step or two.
      double lo = 0, hi = 1;
      for (int i = 0; i < 60; ++i) {
        u = 0.5 * (lo + hi);
        const double s = 1 - u;
        const double xu = 3 * s * s * u * x1 + 3 * s * u * u * x2 + u * u * u;
        (xu < x ? lo : hi) = u;
      }
    }
    const double s = 1 - u;
    return s * s * s * v0 + 3 * s * s * u * y1 + 3 * s * u * u * y2 + u * u * u * v1;
  }

  // The slope at the first key (going right) and at the last (coming from the left).
  double EndSlope(bool last) const {
    if (t.size() < 2) return 0;
    const std::size_t k = last ? t.size() - 2 : 0;
    const std::uint32_t f = flags[k];
    if (f & kInterpolationConstant) return 0;
    if (f & kInterpolationCubic && !(f & kInterpolationLinear)) return slope[k][last ? 1 : 0];
    return (v[k + 1] - v[k]) / (t[k + 1] - t[k]);
  }

  // As the SDK evaluates: at the time in whole ticks, a key's own value on its tick (a
  // "constant next" key too), the span's after it.
  double Inside(double time) const {
    const std::int64_t tick = std::llround(time * kTicksPerSecond);
    if (tick <= ticks.front()) return v.front();
    if (tick >= ticks.back()) return v.back();
    const std::size_t k = static_cast<std::size_t>(
                              std::upper_bound(ticks.begin(), ticks.end(), tick) - ticks.begin()) -
                          1;
    if (ticks[k] == tick) return v[k];
    return Span(k, static_cast<double>(tick) / kTicksPerSecond);
  }

  double Evaluate(double time) const {
    if (t.empty()) return default_value;
    if (t.size() == 1) return v[0];
    const double first = t.front(), last = t.back(), length = last - first;
    const bool before = time<first, after = time> last;
    if (!before && !after) return Inside(time);
    const Extrapolation& e = before ? pre : post;
    if (e.type == 'K')
      return before ? v.front() - EndSlope(false) * (first - time)
                    : v.back() + EndSlope(true) * (time - last);
    if (e.type != 'R' && e.type != 'M' && e.type != 'A') return before ? v.front() : v.back();
    if (!(length > 0)) return before ? v.front() : v.back();
    const double cycles =
        before ? std::floor((first - time) / length) : std::floor((time - last) / length);
    if (e.repetitions >= 0 && cycles >= e.repetitions) {
      // After its repetitions the curve holds the value the last one ended on.
      const bool mirrored = e.type == 'M' && (e.repetitions % 2 == 1);
      const double offset = e.type == 'A' ? (v.back() - v.front()) * e.repetitions : 0;
      return before ? (mirrored ? v.back() : v.front()) - offset
                    : (mirrored ? v.front() : v.back()) + offset;
    }
    double u = std::fmod(time - first, length);
    if (u < 0) u += length;
    const long long n = static_cast<long long>(std::floor((time - first) / length));
    if (e.type == 'M' && (n % 2 != 0)) u = length - u;
    const double offset = e.type == 'A' ? (v.back() - v.front()) * static_cast<double>(n) : 0;
    return Inside(first + u) + offset;
  }
};

float FloatBits(std::uint32_t bits) {
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

const FbxProperty* ArrayOf(const FbxNode& node, const char* name) {
  const FbxNode* c = node.Child(name);
  if (!c || c->properties.empty() || c->properties[0].kind != FbxProperty::Kind::kArray)
    return nullptr;
  return &c->properties[0];
}

Curve ReadCurve(const FbxNode& node, const std::string& path) {
  Curve c;
  c.where = node.where;
  auto fail = [&](const std::string& what) -> void {
    throw ParseError(path, 0, 0, node.where + ": AnimationCurve: " + what);
  };
  if (const FbxNode* d = node.Child("Default"))
    if (!d->properties.empty()) c.default_value = d->properties[0].d;
  const FbxProperty* times = ArrayOf(node, "KeyTime");
  const FbxProperty* values = ArrayOf(node, "KeyValueFloat");
  if (!values) values = ArrayOf(node, "KeyValueDouble");
  if (!times && !values) return c;
  if (!times || !values) fail("KeyTime and KeyValueFloat must both be there");
  if (!times->integer) fail("KeyTime is not an array of integers");
  if (times->integers.size() != values->numbers.size())
    fail(std::to_string(times->integers.size()) + " key times and " +
         std::to_string(values->numbers.size()) + " key values");
  const std::size_t n = times->integers.size();
  c.t.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    c.t[k] = static_cast<double>(times->integers[k]) / kTicksPerSecond;
    if (k > 0 && !(times->integers[k] > times->integers[k - 1]))
      fail("key " + std::to_string(k) + " is not after key " + std::to_string(k - 1));
    if (!std::isfinite(values->numbers[k])) fail("key " + std::to_string(k) + " is not a number");
  }
  c.v = values->numbers;
  c.ticks = times->integers;
  // Attributes: groups of keys (KeyAttrRefCount) sharing flags and four floats.
  c.flags.assign(n, kInterpolationCubic);
  c.slope.assign(n, {0.f, 0.f});
  c.weight.assign(n, {1.0 / 3, 1.0 / 3});
  const FbxProperty* flags = ArrayOf(node, "KeyAttrFlags");
  const FbxProperty* data = ArrayOf(node, "KeyAttrDataFloat");
  const FbxProperty* counts = ArrayOf(node, "KeyAttrRefCount");
  if (n > 0 && flags && data && counts) {
    const std::size_t groups = flags->numbers.size();
    if (data->numbers.size() != 4 * groups || counts->numbers.size() != groups)
      fail(std::to_string(groups) + " key attributes with " + std::to_string(data->numbers.size()) +
           " floats and " + std::to_string(counts->numbers.size()) +
           " counts (4 floats and a count each)");
    std::size_t key = 0;
    for (std::size_t g = 0; g < groups; ++g) {
      std::uint32_t bits[4];
      for (std::size_t k = 0; k < 4; ++k) {
        const double x = data->numbers[4 * g + k];
        if (data->integer) {  // ASCII writes the floats' bits as integers
          bits[k] =
              static_cast<std::uint32_t>(static_cast<std::int32_t>(data->integers[4 * g + k]));
        } else {
          const float f = static_cast<float>(x);
          std::memcpy(&bits[k], &f, 4);
        }
      }
      const std::uint32_t f = static_cast<std::uint32_t>(
          flags->integer ? flags->integers[g] : static_cast<std::int64_t>(flags->numbers[g]));
      const double count = counts->numbers[g];
      if (!(count >= 0) || count > static_cast<double>(n - key))
        fail("key attribute " + std::to_string(g) + " covers more keys than the curve holds");
      const double right_weight = static_cast<std::int16_t>(bits[2] & 0xffff) / 9999.0;
      const double left_weight = static_cast<std::int16_t>(bits[2] >> 16) / 9999.0;
      for (std::size_t k = 0; k < static_cast<std::size_t>(count); ++k, ++key) {
        c.flags[key] = f;
        c.slope[key] = {FloatBits(bits[0]), FloatBits(bits[1])};
        if (f & kWeightedRight) c.weight[key][0] = right_weight;
        if (f & kWeightedNextLeft) c.weight[key][1] = left_weight;
        for (double& w : c.weight[key])
          if (!(w >= 0 && w <= 1))
            fail("key " + std::to_string(key) + ": a tangent weight outside 0 to 1");
      }
    }
    if (key != n)
      fail("key attributes cover " + std::to_string(key) + " of " + std::to_string(n) + " keys");
  }
  // Auto tangents ("spline cardinal") the SDK works out from the keys, whatever slopes the file
  // stores (Mixamo stores 0): at a key between two, the slope of the line through those two; at
  // the first and last, of the line to the next or previous key. Clamped ones (Maya's default)
  // are as stored.
  auto is_auto = [&](std::size_t k) {
    const std::uint32_t f = c.flags[k];
    return (f & kInterpolationCubic) && !(f & (kInterpolationConstant | kInterpolationLinear)) &&
           (f & kTangentAuto) && !(f & (kTangentTcb | kTangentUser | kTangentClamps));
  };
  auto cardinal = [&](std::size_t k) {
    const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < n ? k + 1 : k;
    return static_cast<float>((c.v[b] - c.v[a]) / (c.t[b] - c.t[a]));
  };
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (!is_auto(k)) continue;  // a span's curve is its first key's
    c.slope[k][0] = cardinal(k);
    c.slope[k][1] = cardinal(k + 1);
  }
  for (const char* side : {"Pre-Extrapolation", "Post-Extrapolation"}) {
    const FbxNode* e = node.Child(side);
    if (!e) continue;
    Extrapolation& x = side[1] == 'r' ? c.pre : c.post;
    if (const FbxNode* type = e->Child("Type"); type && !type->properties.empty()) {
      const FbxProperty& p = type->properties[0];
      x.type =
          p.kind == FbxProperty::Kind::kString && !p.s.empty() ? p.s[0] : static_cast<char>(p.i);
      if (x.type != 'C' && x.type != 'R' && x.type != 'A' && x.type != 'M' && x.type != 'K')
        throw UnsupportedError(path + ": " + e->where + ": unsupported: " + side + " type '" +
                               std::string(1, x.type) + "' (keyfit reads C, R, A, M and K)");
    }
    if (const FbxNode* r = e->Child("Repetition"); r && !r->properties.empty())
      x.repetitions = static_cast<int>(r->properties[0].i);
  }
  return c;
}

// ---- the scene ----

double FrameRate(int mode, double custom, std::string* source) {
  static const std::map<int, std::pair<double, const char*>> kModes = {
      {1, {120, "120"}},
      {2, {100, "100"}},
      {3, {60, "60"}},
      {4, {50, "50"}},
      {5, {48, "48"}},
      {6, {30, "30"}},
      {7, {30, "30 drop"}},
      {8, {30000.0 / 1001, "29.97 drop"}},
      {9, {30000.0 / 1001, "29.97"}},
      {10, {25, "25 (PAL)"}},
      {11, {24, "24"}},
      {12, {1000, "1000"}},
      {13, {24000.0 / 1001, "23.976"}},
      {15, {96, "96"}},
      {16, {72, "72"}},
      {17, {60000.0 / 1001, "59.94"}},
      {18, {120000.0 / 1001, "119.88"}}};
  if (mode == 14 && custom > 0) {
    *source = "CustomFrameRate " + detail::FormatShortest(custom) + " fps";
    return custom;
  }
  const auto it = kModes.find(mode);
  if (it == kModes.end()) {
    *source = "TimeMode " + std::to_string(mode) + ": 30 fps (the FBX default)";
    return 30;
  }
  *source = "TimeMode " + std::to_string(mode) + " (" + it->second.second + " fps)";
  return it->second.first;
}

struct Scene {
  FbxDocument doc;
  std::unordered_map<std::int64_t, Object> objects;
  std::vector<std::int64_t> models;  // in file order
  struct Link {
    std::int64_t child, parent;
    std::string property;  // "" for OO
  };
  std::vector<Link> links;
  std::unordered_map<std::int64_t, std::vector<const Link*>> to_parent, to_child;
  Properties model_template;
  Properties globals;
  std::vector<std::int64_t> stacks;
  double fps = 30;
  std::string fps_source;
};

// ---- FBX 6 as FBX 7 ----

FbxProperty Number(std::int64_t i) {
  FbxProperty p;
  p.integer = true;
  p.i = i;
  p.d = static_cast<double>(i);
  return p;
}
FbxProperty Number(double d) {
  FbxProperty p;
  p.d = d;
  return p;
}
FbxProperty String(std::string s) {
  FbxProperty p;
  p.kind = FbxProperty::Kind::kString;
  p.s = std::move(s);
  return p;
}
FbxProperty Array(std::vector<double> v) {
  FbxProperty p;
  p.kind = FbxProperty::Kind::kArray;
  p.numbers = std::move(v);
  return p;
}
FbxProperty Array(std::vector<std::int64_t> v) {
  FbxProperty p = Array(std::vector<double>(v.begin(), v.end()));
  p.integer = true;
  p.integers = std::move(v);
  return p;
}
FbxNode Made(std::string name, std::vector<FbxProperty> properties, const std::string& where) {
  FbxNode n;
  n.name = std::move(name);
  n.properties = std::move(properties);
  n.where = where;
  return n;
}

// "Model::Hips" (ASCII) or "Hips\0\1Model" (binary) as the name alone.
std::string Fbx6Name(const std::string& s) {
  std::string name = s.substr(0, s.find(std::string_view("\0\1", 2)));
  const std::size_t sep = name.find("::");
  return sep == std::string::npos ? name : name.substr(sep + 2);
}

// A Properties60 block (Property: name, type, flags, values...) as Properties70 (P: name, type,
// label, flags, values...).
FbxNode Properties70Of(const FbxNode* owner, const std::string& where) {
  FbxNode p70 = Made("Properties70", {}, where);
  if (const FbxNode* p60 = owner ? owner->Child("Properties60") : nullptr)
    for (const FbxNode& p : p60->children) {
      if (p.name != "Property" || p.properties.size() < 3) continue;
      FbxNode q =
          Made("P", {p.properties[0], p.properties[1], String(""), p.properties[2]}, p.where);
      q.properties.insert(q.properties.end(), p.properties.begin() + 3, p.properties.end());
      p70.children.push_back(std::move(q));
    }
  return p70;
}

// An FBX 6 file's tree rewritten as FBX 7's, which the rest of this reader reads: models (named,
// Properties60) become objects with ids and Properties70, Connect by name becomes C by id, and
// each take (Takes > Take > Model > Channel "Transform" > "T" "R" "S" > "X" "Y" "Z", keys as
// time,value,L | time,value,C,n|s) an animation stack of one layer with its curve nodes and
// curves. Cubic keys ("U", with tangent modes and weights) are unsupported.
FbxDocument UpgradeFbx6(const FbxDocument& in, const std::string& path) {
  FbxDocument out;
  out.version = in.version;
  out.binary = in.binary;
  FbxNode objects = Made("Objects", {}, "");
  FbxNode connections = Made("Connections", {}, "");
  FbxNode globals = Made("GlobalSettings", {}, "");
  std::map<std::string, std::int64_t> model_id;
  std::int64_t next = 1;
  auto name_of = [&](const std::string& n, const char* kind) {
    return in.binary ? n + std::string("\0\1", 2) + kind : std::string(kind) + "::" + n;
  };
  if (const FbxNode* o6 = in.Child("Objects"))
    for (const FbxNode& o : o6->children) {
      if (o.name == "GlobalSettings") globals.children.push_back(Properties70Of(&o, o.where));
      if (o.name != "Model" || o.properties.empty() ||
          o.properties[0].kind != FbxProperty::Kind::kString)
        continue;
      const std::string name = Fbx6Name(o.properties[0].s);
      if (model_id.count(name)) continue;  // a name is the model's id in FBX 6
      model_id[name] = next;
      // FBX 6's "Limb" is FBX 7's "LimbNode".
      std::string type = o.properties.size() > 1 ? o.properties[1].s : "";
      if (type == "Limb") type = "LimbNode";
      FbxNode m =
          Made("Model", {Number(next), String(name_of(name, "Model")), String(type)}, o.where);
      m.children.push_back(Properties70Of(&o, o.where));
      objects.children.push_back(std::move(m));
      ++next;
    }
  // The frame rate: Version5 > Settings > FrameRate, as a custom rate (TimeMode 14).
  if (const FbxNode* v5 = in.Child("Version5"))
    if (const FbxNode* settings = v5->Child("Settings"))
      if (const FbxNode* rate = settings->Child("FrameRate"); rate && !rate->properties.empty()) {
        const FbxProperty& r = rate->properties[0];
        const double fps = r.kind == FbxProperty::Kind::kString ? std::atof(r.s.c_str()) : r.d;
        if (fps > 0) {
          if (globals.children.empty()) globals.children.push_back(Made("Properties70", {}, ""));
          FbxNode& p70 = globals.children.front();
          bool has_mode = false;
          for (const FbxNode& p : p70.children)
            has_mode = has_mode || (!p.properties.empty() && p.properties[0].s == "TimeMode");
          if (!has_mode) {
            p70.children.push_back(Made("P",
                                        {String("TimeMode"), String("enum"), String(""), String(""),
                                         Number(std::int64_t{14})},
                                        rate->where));
            p70.children.push_back(Made(
                "P",
                {String("CustomFrameRate"), String("double"), String(""), String(""), Number(fps)},
                rate->where));
          }
        }
      }
  auto connect = [&](const char* kind, std::int64_t child, std::int64_t parent,
                     const std::string& property) {
    FbxNode c = Made("C", {String(kind), Number(child), Number(parent)}, "");
    if (!property.empty()) c.properties.push_back(String(property));
    connections.children.push_back(std::move(c));
  };
  if (const FbxNode* c6 = in.Child("Connections"))
    for (const FbxNode& c : c6->children) {
      if (c.name != "Connect" || c.properties.size() < 3 || c.properties[0].s != "OO") continue;
      const auto child = model_id.find(Fbx6Name(c.properties[1].s));
      if (child == model_id.end()) continue;
      const auto parent = model_id.find(Fbx6Name(c.properties[2].s));
      connect("OO", child->second, parent == model_id.end() ? 0 : parent->second, "");
    }
  if (const FbxNode* takes = in.Child("Takes"))
    for (const FbxNode& take : takes->children) {
      if (take.name != "Take" || take.properties.empty()) continue;
      const std::int64_t stack = next++, layer = next++;
      FbxNode st =
          Made("AnimationStack",
               {Number(stack), String(name_of(take.properties[0].s, "AnimStack")), String("")},
               take.where);
      FbxNode p70 = Made("Properties70", {}, take.where);
      for (const auto& [node, start, stop] :
           {std::tuple{"LocalTime", "LocalStart", "LocalStop"},
            std::tuple{"ReferenceTime", "ReferenceStart", "ReferenceStop"}})
        if (const FbxNode* t = take.Child(node); t && t->properties.size() >= 2) {
          p70.children.push_back(Made(
              "P", {String(start), String("KTime"), String("Time"), String(""), t->properties[0]},
              t->where));
          p70.children.push_back(Made(
              "P", {String(stop), String("KTime"), String("Time"), String(""), t->properties[1]},
              t->where));
        }
      st.children.push_back(std::move(p70));
      objects.children.push_back(std::move(st));
      objects.children.push_back(
          Made("AnimationLayer",
               {Number(layer), String(name_of("BaseLayer", "AnimLayer")), String("")}, take.where));
      connect("OO", layer, stack, "");
      for (const FbxNode& m : take.children) {
        if (m.name != "Model" || m.properties.empty()) continue;
        const auto model = model_id.find(Fbx6Name(m.properties[0].s));
        if (model == model_id.end()) continue;
        const FbxNode* transform = nullptr;
        for (const FbxNode& c : m.children)
          if (c.name == "Channel" && !c.properties.empty() && c.properties[0].s == "Transform")
            transform = &c;
        if (!transform) continue;
        for (const FbxNode& trs : transform->children) {
          if (trs.name != "Channel" || trs.properties.empty()) continue;
          const std::string& which = trs.properties[0].s;
          const char* property = which == "T"   ? "Lcl Translation"
                                 : which == "R" ? "Lcl Rotation"
                                 : which == "S" ? "Lcl Scaling"
                                                : nullptr;
          if (!property) continue;
          const std::int64_t node = next++;
          FbxNode cn =
              Made("AnimationCurveNode",
                   {Number(node), String(name_of(which, "AnimCurveNode")), String("")}, trs.where);
          FbxNode cn70 = Made("Properties70", {}, trs.where);
          for (const FbxNode& axis : trs.children) {
            if (axis.name != "Channel" || axis.properties.empty()) continue;
            const std::string& a = axis.properties[0].s;
            if (a != "X" && a != "Y" && a != "Z") continue;
            const FbxNode* d = axis.Child("Default");
            if (d && !d->properties.empty())
              cn70.children.push_back(Made(
                  "P",
                  {String("d|" + a), String("Number"), String(""), String("A"), d->properties[0]},
                  d->where));
            const FbxNode* key = axis.Child("Key");
            if (!key) continue;
            // time,value,L | time,value,C,n | time,value,C,s ...
            std::vector<std::int64_t> times, flags;
            std::vector<double> values;
            const std::vector<FbxProperty>& k = key->properties;
            for (std::size_t i = 0; i < k.size();) {
              if (i + 2 >= k.size() || !k[i].integer ||
                  k[i + 1].kind != FbxProperty::Kind::kNumber || k[i + 2].s.empty())
                throw ParseError(path, 0, 0,
                                 key->where + ": Key: key " + std::to_string(times.size()) +
                                     " is not time, value, interpolation");
              times.push_back(k[i].i);
              values.push_back(k[i + 1].d);
              const std::string& how = k[i + 2].s;
              i += 3;
              if (how == "L") {
                flags.push_back(kInterpolationLinear);
              } else if (how == "C" && i < k.size() && (k[i].s == "n" || k[i].s == "s")) {
                flags.push_back(kInterpolationConstant | (k[i].s == "n" ? kConstantNext : 0));
                ++i;
              } else {
                throw UnsupportedError(path + ": " + key->where + ": unsupported: FBX " +
                                       std::to_string(in.version / 1000) + "." +
                                       std::to_string(in.version / 100 % 10) + " key " +
                                       std::to_string(times.size() - 1) + " interpolation '" + how +
                                       "' (keyfit reads FBX 6 takes of linear and constant keys, "
                                       "L and C; re-export as FBX 7.4 or later)");
              }
            }
            const std::int64_t curve = next++;
            FbxNode cv =
                Made("AnimationCurve",
                     {Number(curve), String(name_of("", "AnimCurve")), String("")}, axis.where);
            if (d && !d->properties.empty())
              cv.children.push_back(Made("Default", {d->properties[0]}, d->where));
            const std::size_t n = times.size();
            cv.children.push_back(Made("KeyTime", {Array(times)}, key->where));
            cv.children.push_back(Made("KeyValueFloat", {Array(values)}, key->where));
            cv.children.push_back(Made("KeyAttrFlags", {Array(flags)}, key->where));
            cv.children.push_back(
                Made("KeyAttrDataFloat", {Array(std::vector<double>(4 * n, 0.0))}, key->where));
            cv.children.push_back(
                Made("KeyAttrRefCount", {Array(std::vector<std::int64_t>(n, 1))}, key->where));
            objects.children.push_back(std::move(cv));
            connect("OP", curve, node, "d|" + a);
          }
          cn.children.push_back(std::move(cn70));
          objects.children.push_back(std::move(cn));
          connect("OO", node, layer, "");
          connect("OP", node, model->second, property);
        }
      }
    }
  out.nodes.push_back(std::move(globals));
  out.nodes.push_back(std::move(objects));
  out.nodes.push_back(std::move(connections));
  return out;
}

Scene Load(std::string_view bytes, const std::string& path) {
  Scene s;
  s.doc = detail::ParseFbxDocument(bytes, path);
  if (s.doc.version > 0 && s.doc.version < 7000) s.doc = UpgradeFbx6(s.doc, path);
  const bool binary = s.doc.binary;
  if (const FbxNode* objects = s.doc.Child("Objects")) {
    for (const FbxNode& o : objects->children) {
      if (o.properties.size() < 2 || !o.properties[0].integer) continue;
      Object obj;
      obj.node = &o;
      obj.id = o.properties[0].i;
      obj.name = ObjectName(o.properties[1].s, binary);
      if (o.properties.size() > 2) obj.subtype = o.properties[2].s;
      if (o.name == "Model") s.models.push_back(obj.id);
      if (o.name == "AnimationStack") s.stacks.push_back(obj.id);
      s.objects.emplace(obj.id, std::move(obj));
    }
  }
  if (const FbxNode* connections = s.doc.Child("Connections")) {
    for (const FbxNode& c : connections->children) {
      if (c.name != "C" || c.properties.size() < 3 || !c.properties[1].integer ||
          !c.properties[2].integer)
        continue;
      Scene::Link l{c.properties[1].i, c.properties[2].i,
                    c.properties.size() > 3 ? c.properties[3].s : std::string()};
      if (c.properties[0].s != "OP") l.property.clear();
      s.links.push_back(std::move(l));
    }
  }
  for (const Scene::Link& l : s.links) {
    s.to_parent[l.child].push_back(&l);
    s.to_child[l.parent].push_back(&l);
  }
  if (const FbxNode* defs = s.doc.Child("Definitions"))
    for (const FbxNode& t : defs->children)
      if (t.name == "ObjectType" && !t.properties.empty() && t.properties[0].s == "Model")
        if (const FbxNode* pt = t.Child("PropertyTemplate")) s.model_template = Properties(pt);
  s.globals = Properties(s.doc.Child("GlobalSettings"));
  PropertyLookup g{s.globals, {}};
  s.fps = FrameRate(static_cast<int>(g.Number("TimeMode", 0)), g.Number("CustomFrameRate", -1),
                    &s.fps_source);
  return s;
}

const Object* Get(const Scene& s, std::int64_t id, const char* kind) {
  const auto it = s.objects.find(id);
  if (it == s.objects.end() || it->second.node->name != kind) return nullptr;
  return &it->second;
}

double KTime(const PropertyLookup& p, const char* name) {
  const FbxNode* n = p.Find(name);
  if (!n || n->properties.size() < 5) return 0;
  const FbxProperty& v = n->properties[4];
  return (v.integer ? static_cast<double>(v.i) : v.d) / kTicksPerSecond;
}

// The curve nodes of a stack's layers, and how many layers hold any.
std::vector<std::int64_t> LayersOf(const Scene& s, std::int64_t stack) {
  std::vector<std::int64_t> layers;
  const auto it = s.to_child.find(stack);
  if (it == s.to_child.end()) return layers;
  for (const Scene::Link* l : it->second)
    if (Get(s, l->child, "AnimationLayer")) layers.push_back(l->child);
  return layers;
}

std::vector<const Object*> CurveNodesOf(const Scene& s, std::int64_t layer) {
  std::vector<const Object*> nodes;
  const auto it = s.to_child.find(layer);
  if (it == s.to_child.end()) return nodes;
  for (const Scene::Link* l : it->second)
    if (const Object* o = Get(s, l->child, "AnimationCurveNode")) nodes.push_back(o);
  return nodes;
}

std::string Axes(const PropertyLookup& g) {
  const char* names = "XYZ";
  const int up = static_cast<int>(g.Number("UpAxis", 1)),
            front = static_cast<int>(g.Number("FrontAxis", 2)),
            coord = static_cast<int>(g.Number("CoordAxis", 0));
  auto axis = [&](int a, double sign) {
    if (a < 0 || a > 2) return std::string("?");
    return std::string(sign < 0 ? "-" : "+") + names[a];
  };
  return axis(up, g.Number("UpAxisSign", 1)) + " up, " + axis(front, g.Number("FrontAxisSign", 1)) +
         " front, " + axis(coord, g.Number("CoordAxisSign", 1)) + " right";
}

struct TakeRange {
  double start = 0, stop = 0;
};

// The stack's frame range: LocalStart/LocalStop, else ReferenceStart/ReferenceStop, else its keys.
TakeRange RangeOf(const Scene& s, const Object& stack, const std::vector<Curve>* curves) {
  PropertyLookup p{Properties(stack.node), {}};
  TakeRange r{KTime(p, "LocalStart"), KTime(p, "LocalStop")};
  if (!(r.stop > r.start)) r = {KTime(p, "ReferenceStart"), KTime(p, "ReferenceStop")};
  if (!(r.stop > r.start) && curves) {
    bool any = false;
    for (const Curve& c : *curves) {
      if (c.t.empty()) continue;
      r.start = any ? std::min(r.start, c.t.front()) : c.t.front();
      r.stop = any ? std::max(r.stop, c.t.back()) : c.t.back();
      any = true;
    }
  }
  (void)s;
  return r;
}

// The samples from start to stop every frame_time (at least 1), as a double: a hostile range
// need not fit a size_t.
double FramesIn(const TakeRange& r, double frame_time) {
  if (!(r.stop > r.start)) return 1;
  return std::floor((r.stop - r.start) / frame_time + 1e-6) + 1;
}

// The most values (frames x channels) a take may be sampled into: 1 GiB of doubles, an hour of
// 300 channels at 120 fps.
constexpr double kMaxValues = 134217728;

Eigen::Quaterniond EulerXyz(const std::array<double, 3>& deg, int order) {
  // FBX's order "ABC" applies A first: R = R_C R_B R_A.
  static const int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0},
                                    {1, 0, 2}, {2, 0, 1}, {2, 1, 0}};
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int k = 0; k < 3; ++k) {
    const int a = kOrders[order][k];
    q = Eigen::Quaterniond(Eigen::AngleAxisd(deg[static_cast<std::size_t>(a)] * kPi / 180,
                                             Eigen::Vector3d::Unit(a))) *
        q;
  }
  return q;
}

std::array<double, 4> Wxyz(const Eigen::Quaterniond& q) {
  Eigen::Quaterniond n = q.normalized();
  if (n.w() < 0) n.coeffs() = -n.coeffs();
  std::array<double, 4> a{n.w(), n.x(), n.y(), n.z()};
  for (double& x : a)
    if (std::abs(x) < 1e-15) x = 0;  // exact identity where the file's angles are 0
  if (std::abs(a[0] - 1) < 1e-15) a = {1, 0, 0, 0};
  return a;
}

}  // namespace

FbxInfo ParseFbxInfo(std::string_view bytes, const std::string& path) {
  const Scene s = Load(bytes, path);
  FbxInfo info;
  info.version = s.doc.version;
  info.binary = s.doc.binary;
  info.fps = s.fps;
  info.fps_source = s.fps_source;
  PropertyLookup g{s.globals, {}};
  info.unit_cm = g.Number("UnitScaleFactor", 1);
  info.axes = Axes(g);
  info.nodes = s.models.size();
  for (std::int64_t id : s.stacks) {
    const Object& stack = s.objects.at(id);
    std::vector<Curve> curves;
    for (std::int64_t layer : LayersOf(s, id))
      for (const Object* cn : CurveNodesOf(s, layer)) {
        const auto it = s.to_child.find(cn->id);
        if (it == s.to_child.end()) continue;
        for (const Scene::Link* l : it->second)
          if (const Object* c = Get(s, l->child, "AnimationCurve"))
            curves.push_back(ReadCurve(*c->node, path));
      }
    const TakeRange r = RangeOf(s, stack, &curves);
    const double frames = FramesIn(r, 1 / s.fps);
    info.takes.push_back(
        {stack.name, r.start, r.stop, frames <= kMaxValues ? static_cast<std::size_t>(frames) : 0});
  }
  return info;
}

FbxInfo ReadFbxInfo(const std::string& path) { return ParseFbxInfo(detail::ReadFile(path), path); }

SampledFile ParseFbx(std::string_view bytes, const std::string& path, const std::string& take,
                     double frame_time_s) {
  const Scene s = Load(bytes, path);
  auto no_animation = [&](const std::string& why) -> void { throw NoAnimationError(path, why); };
  if (s.doc.version > 0 && s.doc.version < 7000) {
    // An FBX 6 take whose channels hold one key each (as Blender 2.79 writes a still scene)
    // animates nothing.
    bool keys = false;
    if (const FbxNode* objects = s.doc.Child("Objects"))
      for (const FbxNode& o : objects->children)
        if (o.name == "AnimationCurve")
          if (const FbxProperty* t = ArrayOf(o, "KeyTime"); t && t->integers.size() > 1)
            keys = true;
    if (!keys)
      no_animation("an FBX " + std::to_string(s.doc.version / 1000) + "." +
                   std::to_string(s.doc.version / 100 % 10) +
                   " file whose takes animate nothing (" + std::to_string(s.models.size()) +
                   " nodes)");
  }
  if (s.stacks.empty())
    no_animation("no animation stack (take) in the file (" + std::to_string(s.models.size()) +
                 " nodes)");
  // The take.
  const Object* stack = nullptr;
  std::string names;
  for (std::int64_t id : s.stacks) {
    const Object& o = s.objects.at(id);
    names += (names.empty() ? "'" : ", '") + o.name + "'";
    if (!take.empty() ? o.name == take : stack == nullptr) stack = &o;
  }
  if (take.empty() && s.stacks.size() > 1) {
    // The active one, as the file names it.
    if (const FbxNode* docs = s.doc.Child("Documents"))
      for (const FbxNode& d : docs->children) {
        const FbxNode* active = PropertyLookup{Properties(&d), {}}.Find("ActiveAnimStackName");
        if (active && active->properties.size() > 4)
          for (std::int64_t id : s.stacks)
            if (s.objects.at(id).name == active->properties[4].s) stack = &s.objects.at(id);
      }
  }
  if (!stack)
    throw InvalidArgument("no take '" + take + "' in " + path + " (its takes: " + names + ")");
  // Its curves, by model and property.
  const std::vector<std::int64_t> layers = LayersOf(s, stack->id);
  struct Animated {
    std::array<const Curve*, 3> axis{nullptr, nullptr, nullptr};
    std::array<double, 3> value{0, 0, 0};  // the curve node's d|X, d|Y, d|Z
    bool has_value = false;
  };
  std::map<std::pair<std::int64_t, std::string>, Animated> animated;
  std::vector<Curve> curves;
  curves.reserve(1024);
  std::vector<std::pair<std::pair<std::int64_t, std::string>, std::pair<int, std::size_t>>> wiring;
  int layers_with_curves = 0;
  for (std::int64_t layer : layers) {
    bool any = false;
    for (const Object* cn : CurveNodesOf(s, layer)) {
      // The model property it drives.
      std::int64_t model = 0;
      std::string property;
      if (const auto up = s.to_parent.find(cn->id); up != s.to_parent.end())
        for (const Scene::Link* l : up->second)
          if (!l->property.empty() && Get(s, l->parent, "Model"))
            model = l->parent, property = l->property;
      if (!model) continue;
      if (property != "Lcl Translation" && property != "Lcl Rotation" && property != "Lcl Scaling")
        continue;
      Animated& a = animated[{model, property}];
      PropertyLookup cp{Properties(cn->node), {}};
      for (int k = 0; k < 3; ++k) {
        const char* d[] = {"d|X", "d|Y", "d|Z"};
        if (cp.Find(d[k]))
          a.value[static_cast<std::size_t>(k)] = cp.Number(d[k], 0), a.has_value = true;
      }
      const auto down = s.to_child.find(cn->id);
      if (down == s.to_child.end()) continue;
      for (const Scene::Link* l : down->second) {
        const Object* c = Get(s, l->child, "AnimationCurve");
        if (!c) continue;
        const int axis = l->property == "d|X"   ? 0
                         : l->property == "d|Y" ? 1
                         : l->property == "d|Z" ? 2
                                                : -1;
        if (axis < 0) continue;
        curves.push_back(ReadCurve(*c->node, path));
        wiring.push_back({{model, property}, {axis, curves.size() - 1}});
        any = true;
      }
    }
    layers_with_curves += any ? 1 : 0;
  }
  if (layers_with_curves > 1)
    throw UnsupportedError(
        path + ": take '" + stack->name + "': unsupported: " + std::to_string(layers_with_curves) +
        " animation layers with curves (keyfit reads one; bake the layers into one)");
  for (const auto& [key, at] : wiring)
    animated[key].axis[static_cast<std::size_t>(at.first)] = &curves[at.second];
  std::set<std::int64_t> moving;
  for (const auto& [key, a] : animated)
    if (a.axis[0] || a.axis[1] || a.axis[2]) moving.insert(key.first);
  if (moving.empty())
    no_animation("take '" + stack->name + "' animates none of the file's " +
                 std::to_string(s.models.size()) + " nodes");

  // The skeleton: limb nodes, animated nodes, and the nodes above them; parents first.
  std::unordered_map<std::int64_t, std::int64_t> parent_of;
  for (std::int64_t m : s.models) {
    parent_of[m] = 0;
    if (const auto up = s.to_parent.find(m); up != s.to_parent.end())
      for (const Scene::Link* l : up->second)
        if (l->property.empty() && Get(s, l->parent, "Model")) parent_of[m] = l->parent;
  }
  std::set<std::int64_t> keep;
  for (std::int64_t m : s.models) {
    const Object& o = s.objects.at(m);
    if (o.subtype != "LimbNode" && !moving.count(m)) continue;
    for (std::int64_t up = m; up != 0 && keep.insert(up).second;) {
      const auto it = parent_of.find(up);
      up = it == parent_of.end() ? 0 : it->second;
    }
  }
  std::unordered_map<std::int64_t, std::vector<std::int64_t>> children;
  std::vector<std::int64_t> roots;
  for (std::int64_t m : s.models) {
    if (!keep.count(m)) continue;
    const std::int64_t p = parent_of[m];
    (p != 0 && keep.count(p) ? children[p] : roots).push_back(m);
  }
  std::vector<std::pair<std::int64_t, int>> order;  // model, parent joint
  std::function<void(std::int64_t, int, int)> visit = [&](std::int64_t m, int parent, int depth) {
    if (depth > 1000) throw ParseError(path, 0, 0, "nodes nested more than 1000 deep (a cycle?)");
    const int index = static_cast<int>(order.size());
    order.push_back({m, parent});
    for (std::int64_t c : children[m]) visit(c, index, depth + 1);
  };
  for (std::int64_t r : roots) visit(r, -1, 0);
  if (order.size() != keep.size()) throw ParseError(path, 0, 0, "the node hierarchy has a cycle");

  const double frame_time = frame_time_s > 0 ? frame_time_s : 1 / s.fps;
  const TakeRange range = RangeOf(s, *stack, &curves);
  auto is_animated = [&](std::int64_t m, const char* property) {
    const auto it = animated.find({m, property});
    return it != animated.end() && (it->second.axis[0] || it->second.axis[1] || it->second.axis[2]);
  };
  auto has_pivots = [&](std::int64_t m) {
    PropertyLookup p{Properties(s.objects.at(m).node), s.model_template};
    for (const char* pivot : {"RotationOffset", "RotationPivot", "ScalingOffset", "ScalingPivot"})
      if (p.Vector(pivot, {0, 0, 0}) != std::array<double, 3>{0, 0, 0}) return true;
    return false;
  };
  std::size_t channels = 0;
  for (const auto& entry : order) {
    const bool t = is_animated(entry.first, "Lcl Translation");
    const bool r = is_animated(entry.first, "Lcl Rotation");
    channels += (t || (r && has_pivots(entry.first)) ? 3 : 0) + (r ? 3 : 0);
  }
  const double count = FramesIn(range, frame_time);
  if (!(count * static_cast<double>(std::max<std::size_t>(channels, 1)) <= kMaxValues))
    throw ParseError(
        path, 0, 0,
        "take '" + stack->name + "' from " + detail::FormatShortest(range.start) + " s to " +
            detail::FormatShortest(range.stop) + " s at " + detail::FormatShortest(1 / frame_time) +
            " fps: " + detail::FormatShortest(count) + " frames of " + std::to_string(channels) +
            " channels, more than keyfit samples a take into (" +
            detail::FormatShortest(kMaxValues) + " values); give a lower --fps");
  const std::size_t frames = static_cast<std::size_t>(count);
  std::vector<double> times(frames);
  for (std::size_t f = 0; f < frames; ++f)
    times[f] = range.start + static_cast<double>(f) * frame_time;

  SampledFile file;
  file.path = path;
  file.format = FileFormat::kFbx;
  file.take = stack->name;
  Skeleton& skeleton = file.skeleton;
  std::set<std::string> used;
  // Each kept model's channels and their curves, in channel order.
  struct Source {
    const Curve* curve;
    double value;
  };
  std::vector<Source> sources;
  // A node's pivots and offsets, folded into its translation: FBX's local transform
  //   T Roff Rp Rpre R Rpost^-1 Rp^-1 Soff Sp S Sp^-1
  // is, with Q = Rpre R Rpost^-1 and S constant, a translation T + c + Q d then Q S, where
  // c = Roff + Rp and d = Soff + Sp - Rp - S Sp. Where Q is animated and d is not 0, the
  // translation moves with the rotation: it is the joint's translation channels (added when the
  // file has none), c + Q d added at every frame once the rotation channels are sampled.
  struct Pivoted {
    std::size_t translation;              // the column of its X translation (then Y, Z)
    std::array<std::size_t, 3> rotation;  // the columns of its X, Y, Z rotations
    int order;
    Eigen::Quaterniond pre, post;
    Eigen::Vector3d c, d;
  };
  std::vector<Pivoted> pivoted;
  std::size_t pivot_nodes = 0, pivot_channels = 0;
  for (const auto& entry : order) {
    const std::int64_t m = entry.first;  // not a structured binding: lambdas below use it
    const int parent = entry.second;
    const Object& o = s.objects.at(m);
    PropertyLookup p{Properties(o.node), s.model_template};
    Joint j;
    j.name = o.name.empty() ? "node" : o.name;
    for (int k = 2; !used.insert(j.name).second; ++k) j.name = o.name + "#" + std::to_string(k);
    j.parent = parent;
    auto unsupported = [&](const std::string& what) -> void {
      throw UnsupportedError(path + ": " + o.node->where + ": node '" + o.name +
                             "': unsupported: " + what);
    };
    auto vec = [&](const char* name) {
      const std::array<double, 3> v = p.Vector(name, {0, 0, 0});
      return Eigen::Vector3d(v[0], v[1], v[2]);
    };
    const Eigen::Vector3d rotation_offset = vec("RotationOffset"),
                          rotation_pivot = vec("RotationPivot"),
                          scaling_offset = vec("ScalingOffset"),
                          scaling_pivot = vec("ScalingPivot");
    for (const char* name :
         {"RotationOffset", "RotationPivot", "ScalingOffset", "ScalingPivot", "Lcl Translation",
          "Lcl Rotation", "Lcl Scaling", "PreRotation", "PostRotation"})
      if (!vec(name).allFinite())
        throw ParseError(path, 0, 0,
                         o.node->where + ": node '" + o.name + "': " + name + " is not a number");
    const bool active = p.Number("RotationActive", 0) != 0;
    const int rotation_order = active ? static_cast<int>(p.Number("RotationOrder", 0)) : 0;
    if (rotation_order < 0 || rotation_order > 5)
      unsupported("rotation order " + std::to_string(rotation_order) +
                  (rotation_order == 6 ? " (spheric XYZ)" : ""));
    const Eigen::Quaterniond pre =
        active ? EulerXyz(p.Vector("PreRotation", {0, 0, 0}), 0) : Eigen::Quaterniond::Identity();
    const Eigen::Quaterniond post =
        active ? EulerXyz(p.Vector("PostRotation", {0, 0, 0}), 0) : Eigen::Quaterniond::Identity();
    const std::array<double, 3> t = p.Vector("Lcl Translation", {0, 0, 0});
    const std::array<double, 3> r = p.Vector("Lcl Rotation", {0, 0, 0});
    std::array<double, 3> scale = p.Vector("Lcl Scaling", {1, 1, 1});
    j.offset = t;
    auto track = [&](const char* property) -> const Animated* {
      const auto it = animated.find({m, property});
      if (it == animated.end() || !(it->second.axis[0] || it->second.axis[1] || it->second.axis[2]))
        return nullptr;
      return &it->second;
    };
    auto add = [&](const Animated& a, const std::array<double, 3>& still, std::array<int, 3> axes,
                   Dof base) {
      for (int axis : axes) {
        j.channels.push_back(static_cast<Dof>(static_cast<int>(base) + axis));
        const std::size_t k = static_cast<std::size_t>(axis);
        sources.push_back({a.axis[k], a.has_value ? a.value[k] : still[k]});
      }
    };
    if (const Animated* a = track("Lcl Scaling")) {
      // Scale held over the take is the node's scale; scale that changes is not carried.
      for (std::size_t k = 0; k < 3; ++k) {
        const double v0 =
            a->axis[k] ? a->axis[k]->Evaluate(times[0]) : (a->has_value ? a->value[k] : scale[k]);
        for (double time : times)
          if (a->axis[k] &&
              std::abs(a->axis[k]->Evaluate(time) - v0) > 1e-9 * std::max(1.0, std::abs(v0)))
            unsupported("scale animated over the take (keyfit fits translations and rotations)");
        scale[k] = v0;
      }
    }
    const Eigen::Vector3d c = rotation_offset + rotation_pivot;
    const Eigen::Vector3d d =
        scaling_offset + scaling_pivot - rotation_pivot -
        Eigen::Vector3d(scale[0], scale[1], scale[2]).cwiseProduct(scaling_pivot);
    const bool pivots = !rotation_offset.isZero(0) || !rotation_pivot.isZero(0) ||
                        !scaling_offset.isZero(0) || !scaling_pivot.isZero(0);
    const Animated* moves = track("Lcl Translation");
    const Animated* turns = track("Lcl Rotation");
    Pivoted pv{sources.size(), {0, 0, 0}, rotation_order, pre, post, c, d};
    if (moves) {
      add(*moves, t, {0, 1, 2}, Dof::kXPosition);
    } else if (pivots && turns && !d.isZero(0)) {
      for (int axis = 0; axis < 3; ++axis) {
        j.channels.push_back(static_cast<Dof>(static_cast<int>(Dof::kXPosition) + axis));
        sources.push_back({nullptr, t[static_cast<std::size_t>(axis)]});
      }
      pivot_channels += 3;
    }
    if (turns) {
      static const int kListed[6][3] = {{2, 1, 0}, {1, 2, 0}, {0, 2, 1},
                                        {2, 0, 1}, {1, 0, 2}, {0, 1, 2}};
      const int* l = kListed[rotation_order];
      for (std::size_t k = 0; k < 3; ++k)
        pv.rotation[static_cast<std::size_t>(l[k])] = sources.size() + k;
      add(*turns, r, {l[0], l[1], l[2]}, Dof::kXRotation);
      j.pre_rotation = Wxyz(pre);
      j.post_rotation = Wxyz(post.conjugate());
    } else {
      j.rotation = Wxyz(pre * EulerXyz(r, rotation_order) * post.conjugate());
    }
    if (pivots) {
      ++pivot_nodes;
      const bool channelled = moves || (turns && !d.isZero(0));
      if (channelled) {
        if (!turns) {  // Q held: the node's rotation (pv.order -1: no rotation columns)
          pv.order = -1;
          pv.pre = pre * EulerXyz(r, rotation_order) * post.conjugate();
        }
        pivoted.push_back(pv);
      } else {
        const Eigen::Quaterniond q = pre * EulerXyz(r, rotation_order) * post.conjugate();
        const Eigen::Vector3d o = Eigen::Vector3d(t[0], t[1], t[2]) + c + q * d;
        j.offset = {o[0], o[1], o[2]};
      }
    }
    j.scale = scale;
    for (double x : scale)
      if (!(x > 0)) unsupported("a scale of 0 or below");
    const int inherit = static_cast<int>(p.Number("InheritType", 1));
    if (inherit != 1 && parent >= 0) {
      for (int up = parent; up >= 0; up = skeleton.joints[static_cast<std::size_t>(up)].parent) {
        const std::array<double, 3>& ps = skeleton.joints[static_cast<std::size_t>(up)].scale;
        const bool uniform = ps[0] == ps[1] && ps[1] == ps[2];
        if ((inherit == 2 && ps != std::array<double, 3>{1, 1, 1}) || (inherit == 0 && !uniform))
          unsupported("inherit type " + std::to_string(inherit) +
                      " under a scaled parent (keyfit reads RSrs, type 1)");
      }
    }
    skeleton.joints.push_back(std::move(j));
  }

  Samples& samples = file.samples;
  samples.infos = BvhChannelInfos(skeleton);
  samples.times_s = times;
  samples.frame_time_s = frames > 1 ? frame_time : 0;
  const std::size_t n = sources.size();
  samples.values.resize(frames * n);
  file.curve_keys.assign(n, 0);
  for (std::size_t c = 0; c < n; ++c) {
    const Source& src = sources[c];
    if (src.curve) file.curve_keys[c] = src.curve->t.size();
    for (std::size_t f = 0; f < frames; ++f)
      samples.values[f * n + c] = src.curve ? src.curve->Evaluate(times[f]) : src.value;
  }
  for (const Pivoted& pv : pivoted)
    for (std::size_t f = 0; f < frames; ++f) {
      double* v = &samples.values[f * n];
      const Eigen::Quaterniond q =
          pv.order < 0
              ? pv.pre  // the node's rotation, held
              : pv.pre *
                    EulerXyz({v[pv.rotation[0]], v[pv.rotation[1]], v[pv.rotation[2]]}, pv.order) *
                    pv.post.conjugate();
      const Eigen::Vector3d add = pv.c + q * pv.d;
      for (std::size_t k = 0; k < 3; ++k) v[pv.translation + k] += add[static_cast<long>(k)];
    }
  PropertyLookup g{s.globals, {}};
  // The axis system, when it is one (three different axes, signs +1 or -1).
  AxisSystem axes;
  axes.up_axis = static_cast<int>(g.Number("UpAxis", 1));
  axes.up_sign = static_cast<int>(g.Number("UpAxisSign", 1));
  axes.front_axis = static_cast<int>(g.Number("FrontAxis", 2));
  axes.front_sign = static_cast<int>(g.Number("FrontAxisSign", 1));
  axes.coord_axis = static_cast<int>(g.Number("CoordAxis", 0));
  axes.coord_sign = static_cast<int>(g.Number("CoordAxisSign", 1));
  const auto axis_ok = [](int a, int sign) {
    return a >= 0 && a <= 2 && (sign == 1 || sign == -1);
  };
  if (axis_ok(axes.up_axis, axes.up_sign) && axis_ok(axes.front_axis, axes.front_sign) &&
      axis_ok(axes.coord_axis, axes.coord_sign) && axes.up_axis != axes.front_axis &&
      axes.up_axis != axes.coord_axis && axes.front_axis != axes.coord_axis)
    file.axes = axes;
  const double unit = g.Number("UnitScaleFactor", 1);
  static const std::pair<double, const char*> kUnits[] = {
      {1, "cm"}, {100, "m"}, {0.1, "mm"}, {2.54, "in"}};
  for (const auto& [cm, name] : kUnits)
    if (std::abs(unit - cm) <= 1e-9 * cm) file.length_unit = name;
  const std::string version =
      std::to_string(s.doc.version / 1000) + "." + std::to_string(s.doc.version / 100 % 10);
  file.notes.push_back(
      "FBX " + version + (s.doc.binary ? " binary" : " ASCII") + ", take '" + stack->name + "'" +
      (s.stacks.size() > 1 ? " of " + std::to_string(s.stacks.size()) + " (" + names + ")" : "") +
      ", " + std::to_string(frames) + " frames at " +
      (frame_time_s > 0 ? detail::FormatShortest(1 / frame_time_s) + " fps (given)"
                        : s.fps_source) +
      ", " + Axes(g));
  if (file.length_unit.empty())
    file.notes.push_back(
        "UnitScaleFactor " + detail::FormatShortest(unit) +
        " cm per unit is not a unit keyfit names: lengths are in the file's units");
  if (pivot_nodes)
    file.notes.push_back(
        (pivot_nodes == 1 ? std::string("1 node's") : std::to_string(pivot_nodes) + " nodes'") +
        " rotation and scaling pivots and offsets folded into " +
        (pivot_nodes == 1 ? "its translation" : "their translations") +
        (pivot_channels ? " (" + std::to_string(pivot_channels / 3) +
                              " rotating about a pivot: translation channels, sampled at every "
                              "frame)"
                        : ""));
  if (keep.size() < s.models.size())
    file.notes.push_back(
        "the scene's " + std::to_string(s.models.size() - keep.size()) +
        " other nodes (meshes, cameras, lights; and skins, materials) are not carried");
  return file;
}

SampledFile ReadFbx(const std::string& path, const std::string& take, double frame_time_s) {
  return ParseFbx(detail::ReadFile(path), path, take, frame_time_s);
}

}  // namespace keyfit
