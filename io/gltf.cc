#include "io/gltf.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <unordered_map>

#include "fit/kinematics.h"
#include "io/atomic_file.h"
#include "io/detail/gltf_document.h"
#include "io/detail/meshopt.h"
#include "io/error.h"
#include "io/sampled.h"
#include "runtime/hermite.h"

namespace keyfit {
namespace {

using detail::GltfDocument;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr char kEndSiteSuffix[] = "/End Site";
constexpr char kUpNode[] = "keyfit_up";
// -90 degrees about X (x y z w): Z-up to Y-up.
const std::array<double, 4> kZUpToYUp{-0.70710678118654752, 0, 0, 0.70710678118654752};
constexpr int kExtrasVersion = 1;

const char* PathName(GltfPath p) {
  return p == GltfPath::kTranslation ? "translation"
         : p == GltfPath::kRotation  ? "rotation"
         : p == GltfPath::kScale     ? "scale"
                                     : "weights";
}
const char* InterpolationName(GltfInterpolation i) {
  return i == GltfInterpolation::kStep     ? "STEP"
         : i == GltfInterpolation::kLinear ? "LINEAR"
                                           : "CUBICSPLINE";
}

// --- evaluation (Appendix C) -------------------------------------------------------------------

void Normalize4(double* q) noexcept {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n > 0)
    for (int i = 0; i < 4; ++i) q[i] /= n;
}

// The spec's slerp: the shorter way (s = sign of the dot product), linear when nearly equal.
void Slerp(const double* a, const double* b, double u, double* out) noexcept {
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  const double s = d < 0 ? -1.0 : 1.0;
  d = std::fabs(d);
  if (d > 1 - 1e-12) {
    for (int i = 0; i < 4; ++i) out[i] = (1 - u) * a[i] + u * s * b[i];
    Normalize4(out);
    return;
  }
  const double angle = std::acos(std::min(d, 1.0));
  const double wa = std::sin(angle * (1 - u)) / std::sin(angle);
  const double wb = s * std::sin(angle * u) / std::sin(angle);
  for (int i = 0; i < 4; ++i) out[i] = wa * a[i] + wb * b[i];
}

}  // namespace

void GltfTrack::Evaluate(double t, double* out) const noexcept {
  std::size_t cursor = std::numeric_limits<std::size_t>::max();
  Evaluate(t, out, &cursor);
}

void GltfTrack::Evaluate(double t, double* out, std::size_t* cursor) const noexcept {
  const std::size_t n = components(), e = elements(), K = keys();
  const bool rotation = path == GltfPath::kRotation;
  const std::size_t value_at = e == 3 ? 1 : 0;  // the value's element within a key
  auto value = [&](std::size_t k) { return &values[(k * e + value_at) * n]; };
  if (K == 0) {
    for (std::size_t i = 0; i < n; ++i) out[i] = rotation && i == 3 ? 1 : path == GltfPath::kScale;
    return;
  }
  if (K == 1 || t <= times.front() || t >= times.back()) {
    const double* v = value(K == 1 || t <= times.front() ? 0 : K - 1);
    std::copy(v, v + n, out);
    if (rotation) Normalize4(out);
    return;
  }
  // The last key at or before t (times[0] < t < times[K - 1] here): forward from the cursor
  // while it is at or before t, else a binary search.
  std::size_t k = *cursor;
  if (k < K - 1 && times[k] <= t) {
    for (int step = 0; step < 8 && times[k + 1] <= t; ++step) ++k;
    if (times[k + 1] <= t)
      k = static_cast<std::size_t>(
              std::upper_bound(times.begin() + static_cast<long>(k), times.end(), t) -
              times.begin()) -
          1;
  } else {
    k = static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) -
        1;
  }
  *cursor = k;
  const double td = times[k + 1] - times[k], u = (t - times[k]) / td;
  const double* v0 = value(k);
  const double* v1 = value(k + 1);
  switch (interpolation) {
    case GltfInterpolation::kStep:
      std::copy(v0, v0 + n, out);
      if (rotation) Normalize4(out);
      return;
    case GltfInterpolation::kLinear:
      if (rotation) {
        Slerp(v0, v1, u, out);
      } else {
        for (std::size_t i = 0; i < n; ++i) out[i] = (1 - u) * v0[i] + u * v1[i];
      }
      return;
    case GltfInterpolation::kCubicSpline: {
      const double* b0 = &values[(k * 3 + 2) * n];        // out-tangent of key k
      const double* a1 = &values[((k + 1) * 3 + 0) * n];  // in-tangent of key k + 1
      // The Hermite basis (runtime/hermite.h), tangents per second times the key interval.
      const HermiteWeights h = HermiteBasis(u);
      for (std::size_t i = 0; i < n; ++i)
        out[i] = h.h00 * v0[i] + h.h10 * td * b0[i] + h.h01 * v1[i] + h.h11 * td * a1[i];
      if (rotation) Normalize4(out);
      return;
    }
  }
}

namespace {
// The normalized int16 nearest x in [-1, 1].
std::int16_t QuantizeShort(double x) {
  return static_cast<std::int16_t>(std::lround(std::clamp(x, -1.0, 1.0) * 32767.0));
}
// The normalized int8 nearest x in [-1, 1].
std::int8_t QuantizeByte(double x) {
  return static_cast<std::int8_t>(std::lround(std::clamp(x, -1.0, 1.0) * 127.0));
}
// The bytes of one value component as the file holds it: 4 (float), 2 (int16) or 1 (int8).
std::size_t ComponentBytes(const GltfTrack& t) { return !t.quantized ? 4 : t.int8 ? 1 : 2; }
double F32(double x) { return static_cast<double>(static_cast<float>(x)); }

// x rounded to float32, as the double nearest the float's shortest decimal: what the JSON then
// holds (9 digits at most rather than a double's 17), read back as this double, and the same float
// to a reader that reads floats.
double ShortFloat(double x) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, static_cast<float>(x));
  if (ec != std::errc()) return F32(x);
  double out = 0;
  std::from_chars(text, end, out);
  return out;
}

template <typename T>
std::string BytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// The filter's words for a meshopt track's values (filter_bits > 0), and the values they decode to.
std::string FilterWords(const GltfTrack& t, std::vector<double>* decoded) {
  const std::size_t n = t.components();
  if (t.quantized) {
    if (t.filter_bits < 4 || t.filter_bits > 16)
      throw InvalidArgument("QUATERNION filter bits " + std::to_string(t.filter_bits) +
                            " (4 to 16)");
    const std::vector<std::int16_t> words = detail::QuaternionFilter(t.values, t.filter_bits);
    if (decoded) {
      const std::vector<std::int16_t> q = detail::UnfilterQuaternion(words);
      decoded->resize(q.size());
      for (std::size_t i = 0; i < q.size(); ++i) (*decoded)[i] = std::max(q[i] / 32767.0, -1.0);
    }
    return BytesOf(words);
  }
  // meshoptimizer 0.18 wraps a 24-bit mantissa that rounds up to 2^23: 23 bits at most.
  if (t.filter_bits < 1 || t.filter_bits > 23)
    throw InvalidArgument("EXPONENTIAL filter bits " + std::to_string(t.filter_bits) +
                          " (1 to 23)");
  const std::vector<std::uint32_t> words = detail::ExponentialFilter(t.values, n, t.filter_bits);
  if (decoded) {
    const std::vector<float> f = detail::UnfilterExponential(words, n);
    decoded->assign(f.begin(), f.end());
  }
  return BytesOf(words);
}

// A values accessor as the writer writes it: its elements (a one-key track: its value alone),
// their bytes, the element size, and the meshopt filter.
struct ValueStream {
  std::string bytes;
  std::size_t count = 0;  // elements of `stride` bytes
  std::size_t stride = 0;
  const char* filter = "NONE";
};
ValueStream StreamOf(const GltfTrack& t) {
  const std::size_t n = t.components();
  const std::size_t width = ComponentBytes(t) * n;
  // A one-key CUBICSPLINE track is written as its value (the middle element of three).
  const bool middle = t.keys() == 1 && t.interpolation == GltfInterpolation::kCubicSpline;
  ValueStream out;
  out.stride = width;
  out.count = t.keys() * (t.keys() == 1 ? 1 : t.elements());
  if (t.meshopt && t.filter_bits > 0 && t.path != GltfPath::kWeights) {
    out.filter = t.quantized ? "QUATERNION" : "EXPONENTIAL";
    const std::string words = t.filtered.size() == t.values.size() * (t.quantized ? 2 : 4)
                                  ? t.filtered
                                  : FilterWords(t, nullptr);
    out.bytes = middle ? words.substr(width, width) : words;
  } else {
    std::vector<double> v = t.values;
    if (middle)
      v.assign(t.values.begin() + static_cast<long>(n),
               t.values.begin() + 2 * static_cast<long>(n));
    if (t.quantized && t.int8) {
      std::vector<std::int8_t> q(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) q[i] = QuantizeByte(v[i]);
      out.bytes = BytesOf(q);
    } else if (t.quantized) {
      std::vector<std::int16_t> q(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) q[i] = QuantizeShort(v[i]);
      out.bytes = BytesOf(q);
    } else {
      out.bytes = BytesOf(std::vector<float>(v.begin(), v.end()));
    }
  }
  // Morph weights are one SCALAR per target: elements of one float (never filtered).
  if (t.path == GltfPath::kWeights) {
    out.count *= n;
    out.stride /= n;
  }
  return out;
}

std::size_t Padded(std::size_t bytes) { return (bytes + 3) / 4 * 4; }

// The bytes of a track's values accessor, padded as the writer pads every buffer view.
std::size_t ValueBytes(const GltfTrack& t) {
  if (!t.meshopt) {
    const std::size_t elements = t.keys() == 1 ? 1 : t.elements();
    return Padded(t.keys() * elements * t.components() * ComponentBytes(t));
  }
  const ValueStream v = StreamOf(t);
  return Padded(detail::MeshoptEncodeAttributes(v.bytes, v.count, v.stride).size());
}

std::size_t TimeBytes(const GltfTrack& t) {
  if (!t.meshopt) return t.keys() * 4;
  return Padded(detail::MeshoptEncodeAttributes(
                    BytesOf(std::vector<float>(t.times.begin(), t.times.end())), t.keys(), 4)
                    .size());
}
}  // namespace

std::size_t TrackBytes(const GltfTrack& t) { return TimeBytes(t) + ValueBytes(t); }

std::size_t AnimationBytes(const std::vector<GltfTrack>& tracks) {
  std::set<std::vector<float>> inputs;
  std::size_t bytes = 0;
  // Compressed streams as the writer groups them: by element size and filter, in order.
  std::map<std::pair<std::size_t, std::string>, std::pair<std::string, std::size_t>> groups;
  for (const GltfTrack& t : tracks) {
    if (t.keys() == 0) continue;
    const std::vector<float> times(t.times.begin(), t.times.end());
    const bool fresh = inputs.insert(times).second;
    if (!t.meshopt) {
      if (fresh) bytes += TimeBytes(t);
      bytes += ValueBytes(t);
      continue;
    }
    if (fresh) {
      auto& g = groups[{4, "NONE"}];
      g.first += BytesOf(times);
      g.second += times.size();
    }
    const ValueStream v = StreamOf(t);
    auto& g = groups[{v.stride, v.filter}];
    g.first += v.bytes;
    g.second += v.count;
  }
  for (const auto& [key, g] : groups)
    bytes += Padded(detail::MeshoptEncodeAttributes(g.first, g.second, key.first).size());
  return bytes;
}

std::size_t GltfAnimation::KeyCount() const noexcept {
  std::size_t n = 0;
  for (const GltfTrack& t : tracks) n += t.keys();
  return n;
}
double GltfAnimation::StartTime() const noexcept {
  double s = std::numeric_limits<double>::infinity();
  for (const GltfTrack& t : tracks)
    if (!t.times.empty()) s = std::min(s, t.times.front());
  return std::isfinite(s) ? s : 0;
}
double GltfAnimation::EndTime() const noexcept {
  double e = -std::numeric_limits<double>::infinity();
  for (const GltfTrack& t : tracks)
    if (!t.times.empty()) e = std::max(e, t.times.back());
  return std::isfinite(e) ? e : 0;
}

std::size_t GltfScene::KeyCount() const noexcept {
  std::size_t n = 0;
  for (const GltfAnimation& a : animations) n += a.KeyCount();
  return n;
}
std::size_t GltfScene::FindAnimation(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < animations.size(); ++i)
    if (animations[i].name == name) return i;
  return animations.size();
}

// --- from channels -----------------------------------------------------------------------------

namespace {

// The slope of `c` arriving at t from the left (the span that ends at t).
double LeftDerivative(const Channel& c, double t, ChannelCursor& cursor) {
  const std::vector<double>& times = c.times();
  if (times.size() < 2 || t <= times.front() || t > times.back())
    return c.EvaluateDerivative(t, cursor);
  std::size_t k = c.FindSpan(t, cursor);
  if (k > 0 && times[k] == t) --k;
  const Channel::Span& s = c.span(k);
  return EvaluateCubicDerivative(s.q, (t - s.t0) * s.inv_dt) * s.inv_dt;
}

// Whether `c` jumps at t (at its key k): only at a key of its own, one that says so (the curve is
// continuous elsewhere), by more than rounding would make a span's end differ from the next key's
// value.
bool JumpsAtKey(const Channel& c, std::size_t k) {
  const Keyframe& key = c.keys()[k];
  return k > 0 && key.has_jump &&
         std::abs(key.in_value - key.value) > 1e-9 * (1 + std::abs(key.value));
}
bool JumpsAt(const Channel& c, double t) {
  const std::vector<double>& times = c.times();
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  if (it == times.end() || *it != t) return false;
  return JumpsAtKey(c, static_cast<std::size_t>(it - times.begin()));
}

// One track's keys from its channels (nullptr: a constant component `fixed`), exact at every
// sample time. `slot[i]`: where channel i goes among the track's components.
void FillTrack(const std::vector<const Channel*>& channels, const std::vector<double>& fixed,
               const std::vector<std::size_t>& slot, const std::vector<double>& sample_times,
               double scale, GltfTrack* track) {
  // The union of the channels' key times (each rising; most often all the same).
  std::vector<double> times, merged;
  for (const Channel* c : channels) {
    if (!c || c->times() == times) continue;
    merged.clear();
    std::set_union(times.begin(), times.end(), c->times().begin(), c->times().end(),
                   std::back_inserter(merged));
    times.swap(merged);
  }
  if (times.empty()) times.push_back(sample_times.empty() ? 0.0 : sample_times.front());
  // Jumps: a key at the last sample before the jump ends the arriving curve there; the span from
  // it to the jump, where no sample lies, is a straight line for the channels that jump.
  std::vector<double> with_bridges;
  std::vector<bool> bridge_end;  // the key ends a bridge
  // Per channel, its first key not before the time at hand (the times rise).
  std::vector<std::size_t> next(channels.size(), 0);
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    bool jumps = false;
    for (std::size_t i = 0; i < channels.size(); ++i) {
      const Channel* c = channels[i];
      if (!c) continue;
      const std::vector<double>& own = c->times();
      while (next[i] < own.size() && own[next[i]] < t) ++next[i];
      jumps = jumps || (next[i] < own.size() && own[next[i]] == t && JumpsAtKey(*c, next[i]));
    }
    if (jumps && k > 0) {
      const auto it = std::lower_bound(sample_times.begin(), sample_times.end(), t);
      if (it != sample_times.begin() && *(it - 1) > times[k - 1]) {
        with_bridges.push_back(*(it - 1));
        bridge_end.push_back(false);
      }
    }
    with_bridges.push_back(t);
    bridge_end.push_back(jumps && k > 0);
  }
  const std::size_t K = with_bridges.size(), n = track->components(), e = track->elements();
  track->times = with_bridges;
  track->values.assign(K * e * n, 0.0);
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const Channel* c = channels[i];
    const std::size_t o = slot[i];
    ChannelCursor cursor;  // the keys' times rise: each span found from the last one
    for (std::size_t k = 0; k < K; ++k) {
      const double t = with_bridges[k];
      double* key = &track->values[k * e * n];
      if (!c) {
        key[(e == 3 ? n : 0) + o] = fixed[i] * scale;
        continue;
      }
      const double v = c->Evaluate(t, cursor);
      if (e == 1) {
        key[o] = v * scale;
        continue;
      }
      const bool into_bridge = k + 1 < K && bridge_end[k + 1] && JumpsAt(*c, with_bridges[k + 1]);
      const bool out_of_bridge = bridge_end[k] && JumpsAt(*c, t);
      double in = LeftDerivative(*c, t, cursor), out = c->EvaluateDerivative(t, cursor);
      if (into_bridge) out = (c->Evaluate(with_bridges[k + 1]) - v) / (with_bridges[k + 1] - t);
      if (out_of_bridge && k > 0)
        in = (v - c->Evaluate(with_bridges[k - 1])) / (t - with_bridges[k - 1]);
      if (k == 0) in = 0;
      if (k + 1 == K) out = 0;
      key[o] = in * scale;
      key[n + o] = v * scale;
      key[2 * n + o] = out * scale;
    }
  }
}

std::string WeightsJoint(const std::string& joint) { return joint + ".weights"; }
std::string WeightName(const std::string& joint, std::size_t k) {
  return WeightsJoint(joint) + "[" + std::to_string(k) + "]";
}

std::string ScaleSuffix(Dof d) {
  return d == Dof::kXScale ? "Xscale" : d == Dof::kYScale ? "Yscale" : "Zscale";
}

}  // namespace

std::vector<GltfTrack> TracksOf(const Skeleton& skeleton, const Clip& clip,
                                const std::vector<double>& sample_times,
                                GltfInterpolation interpolation, double metres_per_unit,
                                const std::vector<std::size_t>& node_of) {
  // The channels of each joint by its name, and the morph weights (Dof::kOther) by theirs: a fit's
  // rounds call this once a round, so no more than a hash of names (the clip's own strings).
  std::unordered_map<std::string_view, std::vector<std::size_t>> of_joint;
  std::unordered_map<std::string_view, std::size_t> by_name;
  for (std::size_t c = 0; c < clip.size(); ++c) {
    std::vector<std::size_t>& own = of_joint[clip.infos[c].joint];
    // The first channel of a joint and DOF, as a map of (joint, DOF) would keep.
    if (std::none_of(own.begin(), own.end(),
                     [&](std::size_t o) { return clip.infos[o].dof == clip.infos[c].dof; }))
      own.push_back(c);
    if (clip.infos[c].dof == Dof::kOther) by_name.emplace(clip.infos[c].name, c);
  }
  std::vector<GltfTrack> tracks;
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    const auto found = of_joint.find(joint.name);
    auto channel = [&](Dof d) -> const Channel* {
      if (found == of_joint.end()) return nullptr;
      for (std::size_t c : found->second)
        if (clip.infos[c].dof == d) return &clip.channels[c];
      return nullptr;
    };
    bool positions = false, quaternion = false, scale = false;
    for (Dof d : joint.channels) {
      if (d == Dof::kXPosition || d == Dof::kYPosition || d == Dof::kZPosition)
        positions = true;
      else if (QuaternionComponent(d) >= 0)
        quaternion = true;
      else if (ScaleAxis(d) >= 0)
        scale = true;
      else
        throw InvalidArgument("joint '" + joint.name + "': glTF takes quaternion rotations");
      if (!channel(d))
        throw InvalidArgument("joint '" + joint.name + "' has a DOF that no channel drives");
    }
    auto add = [&](GltfPath path, const std::vector<const Channel*>& channels,
                   const std::vector<double>& fixed, const std::vector<std::size_t>& slot,
                   double unit) {
      GltfTrack t;
      t.node = node_of.empty() ? j : node_of[j];
      t.path = path;
      t.interpolation = interpolation;
      t.width = channels.size();
      FillTrack(channels, fixed, slot, sample_times, unit, &t);
      tracks.push_back(std::move(t));
    };
    if (positions)
      add(GltfPath::kTranslation,
          {channel(Dof::kXPosition), channel(Dof::kYPosition), channel(Dof::kZPosition)},
          {joint.offset[0], joint.offset[1], joint.offset[2]}, {0, 1, 2}, metres_per_unit);
    // glTF's component order: rotations x y z w, from channels w x y z. Each key's value a unit
    // quaternion, as glTF requires (fitted components need not be): the value and its tangents
    // divided by its length, so that between keys of nearly equal lengths the normalized curve
    // barely moves (the fit measures what this writes).
    if (quaternion) {
      add(GltfPath::kRotation,
          {channel(Dof::kQuatW), channel(Dof::kQuatX), channel(Dof::kQuatY), channel(Dof::kQuatZ)},
          {1, 0, 0, 0}, {3, 0, 1, 2}, 1.0);
      GltfTrack& t = tracks.back();
      const std::size_t e = t.elements(), value_at = e == 3 ? 1 : 0;
      for (std::size_t k = 0; k < t.keys(); ++k) {
        double* key = &t.values[k * e * 4];
        const double* v = key + value_at * 4;
        const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
        if (norm > 0)
          for (std::size_t i = 0; i < e * 4; ++i) key[i] /= norm;
      }
    }
    if (scale)
      add(GltfPath::kScale, {channel(Dof::kXScale), channel(Dof::kYScale), channel(Dof::kZScale)},
          {joint.scale[0], joint.scale[1], joint.scale[2]}, {0, 1, 2}, 1.0);
    // Morph weights: channels "JOINT.weights[k]", k from 0 while they exist.
    std::vector<const Channel*> weights;
    std::vector<std::size_t> slots;
    for (std::size_t k = 0; !by_name.empty(); ++k) {
      const auto it = by_name.find(WeightName(joint.name, k));
      if (it == by_name.end()) break;
      weights.push_back(&clip.channels[it->second]);
      slots.push_back(k);
    }
    if (!weights.empty())
      add(GltfPath::kWeights, weights, std::vector<double>(weights.size(), 0.0), slots, 1.0);
  }
  return tracks;
}

std::vector<GltfNode> GltfNodesOf(const Skeleton& skeleton, double metres_per_unit) {
  std::vector<GltfNode> nodes;
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    GltfNode node;
    node.parent = joint.parent;
    node.end_site = joint.end_site;
    node.name = joint.end_site && joint.parent >= 0
                    ? skeleton.joints[static_cast<std::size_t>(joint.parent)].name + kEndSiteSuffix
                    : joint.name;
    for (int a = 0; a < 3; ++a)
      node.translation[static_cast<std::size_t>(a)] =
          joint.offset[static_cast<std::size_t>(a)] * metres_per_unit;
    node.rotation = {joint.rotation[1], joint.rotation[2], joint.rotation[3], joint.rotation[0]};
    node.scale = joint.scale;
    nodes.push_back(node);
  }
  return nodes;
}

GltfScene ToGltf(const Skeleton& skeleton, const Clip& clip,
                 const std::vector<double>& sample_times, GltfInterpolation interpolation,
                 double metres_per_unit) {
  GltfScene out;
  out.nodes = GltfNodesOf(skeleton, metres_per_unit);
  GltfAnimation a;
  a.source.metres_per_unit = metres_per_unit;
  a.tracks = TracksOf(skeleton, clip, sample_times, interpolation, metres_per_unit);
  out.animations.push_back(std::move(a));
  return out;
}

bool Int16Tangents(const GltfTrack& t) {
  if (t.interpolation != GltfInterpolation::kCubicSpline) return true;
  const std::size_t n = t.components();
  for (std::size_t k = 0; k < t.keys(); ++k)
    for (std::size_t e : {std::size_t{0}, std::size_t{2}})
      for (std::size_t c = 0; c < n; ++c)
        if (!(std::abs(t.values[(k * 3 + e) * n + c]) <= 1)) return false;
  return true;
}

bool NormalizedHolds(const GltfTrack& t) {
  if (t.path == GltfPath::kRotation) return Int16Tangents(t);
  if (t.path != GltfPath::kWeights) return false;
  for (double x : t.values)
    if (!(std::abs(x) <= 1)) return false;
  return true;
}

void RoundToFloat(std::vector<GltfTrack>* tracks, const std::vector<GltfNode>& nodes) {
  for (GltfTrack& t : *tracks) {
    const std::string node = t.node < nodes.size() ? nodes[t.node].name : std::to_string(t.node);
    const bool weights = t.path == GltfPath::kWeights;
    if (t.quantized && t.path != GltfPath::kRotation && !weights)
      throw InvalidArgument("node '" + node +
                            "': only rotations and morph weights are written normalized");
    if (t.quantized && weights && (t.meshopt || !NormalizedHolds(t)))
      throw InvalidArgument("node '" + node +
                            "': normalized morph weights are within -1 to 1 (tangents too, per "
                            "second) and uncompressed");
    const bool cubic = t.interpolation == GltfInterpolation::kCubicSpline;
    if (t.quantized && cubic && t.meshopt && t.filter_bits > 0)
      throw InvalidArgument("node '" + node +
                            "': a CUBICSPLINE rotation does not go through the QUATERNION filter");
    if (t.quantized && cubic && !Int16Tangents(t))
      throw InvalidArgument("node '" + node +
                            "': a CUBICSPLINE rotation with a tangent beyond -1 to 1 per second "
                            "cannot be int16");
    if (t.int8 && (!t.quantized || t.meshopt))
      throw InvalidArgument("node '" + node + "': int8 is for quantized tracks, uncompressed");
    if (t.meshopt && t.filter_bits > 0 && t.path != GltfPath::kWeights) {
      // Through the filter, once: its words kept as the writer writes them.
      if (t.filtered.size() != t.values.size() * (t.quantized ? 2 : 4)) {
        for (double& x : t.values) x = F32(x);
        std::vector<double> decoded;
        try {
          t.filtered = FilterWords(t, &decoded);
        } catch (const InvalidArgument& e) {
          throw InvalidArgument("node '" + node + "': " + e.what());
        }
        t.values = std::move(decoded);
      }
    } else if (t.quantized && weights) {
      const double steps = t.int8 ? 127 : 32767;
      for (double& x : t.values) x = std::round(std::clamp(x, -1.0, 1.0) * steps) / steps;
    } else if (t.quantized) {
      // Each quaternion's int16 (int8) components rounded up or down, whichever of the 16
      // choices is nearest unit length: clients that do not normalize after slerp (three.js) then
      // see the rotation the spec's evaluation sees, to about 1e-9 instead of 1e-4 (int8: to about
      // 3e-3, which the fit measures as three.js poses it). A CUBICSPLINE key's tangents (its first
      // and third elements) are rounded to the nearest.
      const double steps = t.int8 ? 127 : 32767;
      for (std::size_t at = 0; at + 4 <= t.values.size(); at += 4) {
        if (cubic && (at / 4) % 3 != 1) {
          for (std::size_t c = 0; c < 4; ++c)
            t.values[at + c] = std::round(std::clamp(t.values[at + c], -1.0, 1.0) * steps) / steps;
          continue;
        }
        double best[4], best_error = std::numeric_limits<double>::infinity();
        for (int choice = 0; choice < 16; ++choice) {
          double q[4], norm = 0;
          for (int c = 0; c < 4; ++c) {
            const double x =
                std::clamp(t.values[at + static_cast<std::size_t>(c)], -1.0, 1.0) * steps;
            q[c] = ((choice >> c) & 1 ? std::ceil(x) : std::floor(x)) / steps;
            norm += q[c] * q[c];
          }
          if (std::abs(norm - 1) < best_error)
            best_error = std::abs(norm - 1), std::copy(q, q + 4, best);
        }
        std::copy(best, best + 4, t.values.begin() + static_cast<long>(at));
      }
    } else {
      for (double& x : t.values) x = F32(x);
    }
    for (std::size_t k = 0; k < t.times.size(); ++k) {
      t.times[k] = F32(t.times[k]);
      if (k > 0 && !(t.times[k] > t.times[k - 1]))
        throw InvalidArgument("node '" + node + "': two key times equal in float32 (" +
                              std::to_string(t.times[k]) + " s)");
    }
  }
}

void RoundToFloat(GltfScene* scene) {
  if (!scene->original)
    for (GltfNode& n : scene->nodes) {
      for (double& x : n.translation) x = ShortFloat(x);
      for (double& x : n.rotation) x = ShortFloat(x);
      for (double& x : n.scale) x = ShortFloat(x);
    }
  for (GltfAnimation& a : scene->animations)
    if (!a.pass_through) RoundToFloat(&a.tracks, scene->nodes);
}

// --- the scene as keyfit's model ---------------------------------------------------------------

std::vector<std::string> JointNames(const GltfScene& scene) {
  std::vector<std::string> names(scene.nodes.size());
  std::set<std::string> seen;
  for (std::size_t j = 0; j < scene.nodes.size(); ++j) {
    const GltfNode& n = scene.nodes[j];
    const int index = n.gltf_index >= 0 ? n.gltf_index : static_cast<int>(j);
    if (n.end_site) {
      names[j] = "End Site";
      continue;
    }
    std::string name = n.name.empty() ? "node" + std::to_string(index) : n.name;
    if (!seen.insert(name).second) name += "#" + std::to_string(index);
    seen.insert(name);
    names[j] = name;
  }
  return names;
}

Skeleton SkeletonOf(const GltfScene& scene, const GltfAnimation& animation,
                    std::vector<ChannelInfo>* infos, bool corners, bool every_path) {
  Skeleton s;
  infos->clear();
  const double scale = animation.source.metres_per_unit;
  const std::size_t N = scene.nodes.size();
  // With every_path, every node but an End Site (a leaf keyfit names "End Site": it has no DOF
  // unless a track drives it).
  std::vector<std::array<bool, 4>> animated(N, {false, false, false, false});
  std::vector<std::size_t> morphs(N, 0);
  for (std::size_t j = 0; j < N && every_path; ++j) {
    morphs[j] = scene.nodes[j].morph_targets;
    if (!scene.nodes[j].end_site) animated[j] = {true, true, true, false};
  }
  for (const GltfTrack& t : animation.tracks) {
    animated[t.node][static_cast<std::size_t>(t.path)] = true;
    if (t.path == GltfPath::kWeights) morphs[t.node] = t.components();
  }
  const std::vector<std::string> names = JointNames(scene);
  for (std::size_t j = 0; j < N; ++j) {
    const GltfNode& n = scene.nodes[j];
    Joint joint;
    joint.name = names[j];
    joint.end_site = n.end_site;
    joint.parent = n.parent;
    for (std::size_t a = 0; a < 3; ++a) joint.offset[a] = n.translation[a] / scale;
    joint.rotation = {n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]};
    joint.scale = n.scale;
    const auto& on = animated[j];
    if (on[static_cast<std::size_t>(GltfPath::kTranslation)])
      joint.channels = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
    if (on[static_cast<std::size_t>(GltfPath::kRotation)])
      joint.channels.insert(joint.channels.end(),
                            {Dof::kQuatW, Dof::kQuatX, Dof::kQuatY, Dof::kQuatZ});
    if (on[static_cast<std::size_t>(GltfPath::kScale)])
      joint.channels.insert(joint.channels.end(), {Dof::kXScale, Dof::kYScale, Dof::kZScale});
    for (Dof d : joint.channels)
      infos->push_back(
          {joint.name + "." + (ScaleAxis(d) >= 0 ? ScaleSuffix(d) : QuaternionChannelSuffix(d)),
           joint.name, d, QuaternionComponent(d) >= 0 || ScaleAxis(d) >= 0 ? "" : "units"});
    for (std::size_t k = 0; k < morphs[j]; ++k)
      infos->push_back({WeightName(joint.name, k), WeightsJoint(joint.name), Dof::kOther, ""});
    s.joints.push_back(std::move(joint));
  }
  if (corners)
    for (std::size_t j = 0; j < N; ++j) {
      const std::vector<double>& b = scene.nodes[j].mesh_bounds;
      if (b.size() != 6) continue;
      for (int k = 0; k < 8; ++k) {
        Joint c;
        c.name = "corner " + std::to_string(k);
        c.end_site = true;
        c.parent = static_cast<int>(j);
        for (int a = 0; a < 3; ++a)
          c.offset[static_cast<std::size_t>(a)] =
              b[static_cast<std::size_t>(((k >> a) & 1) ? 3 + a : a)] / scale;
        s.joints.push_back(std::move(c));
      }
    }
  return s;
}

namespace {

// Whether two tracks are the same curve: what Evaluate reads of them is equal.
bool SameCurve(const GltfTrack& a, const GltfTrack& b) {
  return a.node == b.node && a.path == b.path && a.interpolation == b.interpolation &&
         a.width == b.width && a.times == b.times && a.values == b.values;
}

// One track at each time, times x components() values as SampleGltf gives them: translations in
// the source's units, rotations w x y z with each sign nearest the previous time's.
void SampleTrack(const GltfTrack& t, const std::vector<double>& times, double metres_per_unit,
                 std::vector<double>* out) {
  const std::size_t n = t.components();
  out->resize(times.size() * n);
  std::array<double, 4> previous{0, 0, 0, 0};
  std::vector<double> buf(n);
  std::size_t cursor = 0;
  for (std::size_t f = 0; f < times.size(); ++f) {
    double* v = out->data() + f * n;
    t.Evaluate(times[f], buf.data(), &cursor);
    switch (t.path) {
      case GltfPath::kTranslation:
        for (std::size_t a = 0; a < 3; ++a) v[a] = buf[a] / metres_per_unit;
        break;
      case GltfPath::kRotation: {
        // x y z w as w x y z, the sign nearest the previous time's.
        std::array<double, 4> q{buf[3], buf[0], buf[1], buf[2]};
        double dot = 0;
        for (std::size_t i = 0; i < 4; ++i) dot += q[i] * previous[i];
        if (dot < 0)
          for (double& x : q) x = -x;
        previous = q;
        std::copy(q.begin(), q.end(), v);
        break;
      }
      case GltfPath::kScale:
      case GltfPath::kWeights:
        std::copy(buf.begin(), buf.end(), v);
        break;
    }
  }
}

}  // namespace

std::vector<double> SampleGltf(const GltfScene& scene, const GltfAnimation& animation,
                               const std::vector<double>& times, bool every_path,
                               GltfSampleCache* cache) {
  std::vector<double> out;
  SampleGltf(scene, animation, times, every_path, cache, &out);
  return out;
}

void SampleGltf(const GltfScene& scene, const GltfAnimation& animation,
                const std::vector<double>& times, bool every_path, GltfSampleCache* cache,
                std::vector<double>* values) {
  std::vector<ChannelInfo> infos;
  SkeletonOf(scene, animation, &infos, false, every_path);
  const std::size_t N = infos.size(), J = scene.nodes.size();
  std::vector<std::array<const GltfTrack*, 4>> track(J, {nullptr, nullptr, nullptr, nullptr});
  for (const GltfTrack& t : animation.tracks) track[t.node][static_cast<std::size_t>(t.path)] = &t;
  // With every_path, what no track drives holds the node's rest value: a one-key track of it
  // (not on an End Site, which has no DOF of its own: SkeletonOf's channels).
  std::vector<GltfTrack> rest;
  if (every_path) {
    rest.reserve(J * 4);
    for (std::size_t j = 0; j < J; ++j) {
      const GltfNode& n = scene.nodes[j];
      if (n.end_site) continue;
      auto hold = [&](GltfPath p, const double* v, std::size_t width) {
        if (track[j][static_cast<std::size_t>(p)] || width == 0) return;
        GltfTrack t;
        t.node = j;
        t.path = p;
        t.interpolation = GltfInterpolation::kStep;
        t.width = width;
        t.times = {0};
        t.values.assign(v, v + width);
        rest.push_back(std::move(t));
        track[j][static_cast<std::size_t>(p)] = &rest.back();
      };
      hold(GltfPath::kTranslation, n.translation.data(), 3);
      hold(GltfPath::kRotation, n.rotation.data(), 4);
      hold(GltfPath::kScale, n.scale.data(), 3);
      hold(GltfPath::kWeights, n.weights.data(), n.morph_targets);
    }
  }
  const double scale = animation.source.metres_per_unit;
  std::vector<double>& out = *values;
  // Every column is written below where the tracks' components are all of SkeletonOf's channels:
  // a buffer kept from an earlier call is then not cleared first.
  std::size_t written = 0;
  for (std::size_t j = 0; j < J; ++j)
    for (std::size_t p = 0; p < 4; ++p)
      if (track[j][p]) written += track[j][p]->components();
  // Without the columns, the entries hold for `out` only as the last call left it.
  const bool in_out = cache && !cache->columns;
  const bool out_as_left = written == N && out.size() == times.size() * N;
  if (written == N)
    out.resize(times.size() * N);
  else
    out.assign(times.size() * N, 0.0);
  if (cache &&
      (cache->times != times || cache->metres_per_unit != scale || (in_out && !out_as_left))) {
    cache->entries.clear();
    cache->times = times;
    cache->metres_per_unit = scale;
  }
  // Track by track, in SkeletonOf's channel order (a node's translation, rotation, scale, then its
  // morph weights), each into its columns of `out`.
  std::vector<double> own;
  std::size_t c = 0;
  for (std::size_t j = 0; j < J; ++j)
    for (std::size_t p = 0; p < 4; ++p) {
      const GltfTrack* t = track[j][p];
      if (!t) continue;
      const std::size_t n = t->components();
      GltfSampleCache::Entry* entry = cache ? &cache->entries[{t->node, t->path}] : nullptr;
      if (in_out) {
        if (entry->column != c || !SameCurve(entry->track, *t)) {
          SampleTrack(*t, times, scale, &own);
          for (std::size_t f = 0; f < times.size(); ++f)
            std::copy_n(own.data() + f * n, n, out.data() + f * N + c);
          entry->track = *t;
          entry->column = c;
        }
        c += n;
        continue;
      }
      std::vector<double>* columns = entry ? &entry->columns : &own;
      if (!entry || !SameCurve(entry->track, *t) || columns->size() != times.size() * n) {
        SampleTrack(*t, times, scale, columns);
        if (entry) entry->track = *t;
      }
      for (std::size_t f = 0; f < times.size(); ++f)
        std::copy_n(columns->data() + f * n, n, out.data() + f * N + c);
      c += n;
    }
}

std::vector<double> MeasureTimes(const GltfAnimation& animation) {
  std::vector<double> keys, points;
  // The points every 1/120 s are the ones the keys do not bound (the others are 4 a key, as many
  // as the file holds): refused before they are made where they would be too many.
  double first = std::numeric_limits<double>::infinity(), last = -first;
  for (const GltfTrack& t : animation.tracks)
    if (!t.times.empty())
      first = std::min(first, t.times.front()), last = std::max(last, t.times.back());
  if (first <= last && !((last - first) * 120 <= static_cast<double>(kMaxMeasureTimes)))
    throw UnsupportedError(fmt::format(
        "animation '{}': unsupported: its keys span {:g} s ({:g} to {:g} s): measured every "
        "1/120 s, that is more than {} times (keys spanning about 9.7 hours), more than keyfit "
        "measures",
        animation.name, last - first, first, last, kMaxMeasureTimes));
  for (const GltfTrack& t : animation.tracks)
    for (std::size_t k = 0; k < t.times.size(); ++k) {
      keys.push_back(t.times[k]);
      if (k + 1 < t.times.size())
        for (int q = 1; q < 4; ++q)
          points.push_back(t.times[k] + (t.times[k + 1] - t.times[k]) * q / 4.0);
    }
  if (keys.empty()) return {};
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (double f = std::ceil(keys.front() * 120 - 1e-9); f / 120 <= keys.back() + 1e-12; f += 1)
    points.push_back(f / 120);
  std::sort(points.begin(), points.end());
  // A point within kSameTimeS of a key, or of the point kept before it, is left out.
  std::vector<double> out;
  out.reserve(keys.size() + points.size());
  std::size_t k = 0;
  double last_point = -std::numeric_limits<double>::infinity();
  for (double p : points) {
    while (k < keys.size() && keys[k] < p - kSameTimeS) out.push_back(keys[k++]);
    const bool near_key = (k < keys.size() && std::fabs(keys[k] - p) < kSameTimeS) ||
                          (k > 0 && p - keys[k - 1] < kSameTimeS);
    if (near_key || p - last_point < kSameTimeS) continue;
    out.push_back(p);
    last_point = p;
  }
  while (k < keys.size()) out.push_back(keys[k++]);
  std::sort(out.begin(), out.end());
  return out;
}

// --- reading -----------------------------------------------------------------------------------

namespace {

// Extensions whose objects refer to no accessor, buffer view or buffer by index (or do only where
// the writer renumbers them: KHR_draco_mesh_compression's bufferView, EXT_mesh_gpu_instancing's
// attributes), so that unused accessors and buffer views can be dropped safely.
bool KnownExtension(const std::string& name) {
  static const std::set<std::string> kKnown = {
      "KHR_draco_mesh_compression", "KHR_mesh_quantization", "KHR_texture_basisu",
      "EXT_texture_webp",           "KHR_texture_transform", "KHR_lights_punctual",
      "EXT_mesh_gpu_instancing",    "KHR_xmp_json_ld",       "MSFT_texture_dds",
      "KHR_animation_pointer",      "EXT_lights_image_based"};
  return kKnown.count(name) || name.rfind("KHR_materials_", 0) == 0;
}

// The rest transform of node i: its TRS, or its matrix decomposed (glTF requires a matrix to be
// decomposable into them).
void RestTransform(const GltfDocument& d, const json& node, const std::string& where, GltfNode* n) {
  auto vec = [&](const char* key, std::size_t size, double* out) {
    if (!node.contains(key)) return;
    const json& v = node[key];
    if (!v.is_array() || v.size() != size)
      Fail(d, where, std::string(key) + " needs " + std::to_string(size) + " numbers");
    for (std::size_t i = 0; i < size; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        Fail(d, where, std::string(key) + " must hold finite numbers");
      out[i] = v[i].get<double>();
    }
  };
  if (node.contains("matrix")) {
    double m[16];
    vec("matrix", 16, m);
    Eigen::Matrix3d l;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) l(r, c) = m[c * 4 + r];
    if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[15] != 1)
      Unsupported(d, where, "a matrix with a projective row (glTF's are affine)");
    Eigen::Vector3d s(l.col(0).norm(), l.col(1).norm(), l.col(2).norm());
    if (!(s.minCoeff() > 0))
      Unsupported(d, where, "a matrix with a zero scale (its rotation is not defined)");
    if (l.determinant() < 0) s[0] = -s[0];
    const Eigen::Matrix3d r = l * s.cwiseInverse().asDiagonal();
    if (!(r.transpose() * r - Eigen::Matrix3d::Identity()).isZero(1e-5))
      Unsupported(d, where,
                  "a matrix with shear (not decomposable into translation, rotation "
                  "and scale, as glTF requires)");
    const Eigen::Quaterniond q(r);
    n->translation = {m[12], m[13], m[14]};
    n->rotation = {q.x(), q.y(), q.z(), q.w()};
    n->scale = {s[0], s[1], s[2]};
  }
  vec("translation", 3, n->translation.data());
  vec("rotation", 4, n->rotation.data());
  vec("scale", 3, n->scale.data());
  Normalize4(n->rotation.data());
}

// The morph target count, default weights and POSITION bounds of node `node`'s mesh.
void MeshOf(const GltfDocument& d, const json& node, const std::string& where, GltfNode* n) {
  const json& meshes = detail::Array(d, "meshes");
  const long long m = detail::Integer(d, node, "mesh", -1, where, -1);
  if (m < 0) return;
  if (static_cast<std::size_t>(m) >= meshes.size())
    Fail(d, where, "mesh " + std::to_string(m) + " does not exist");
  const std::string mwhere = "meshes[" + std::to_string(m) + "]";
  const json& mesh = meshes[static_cast<std::size_t>(m)];
  if (!mesh.contains("primitives") || !mesh["primitives"].is_array())
    Fail(d, mwhere, "primitives must be an array");
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -lo[0]);
  bool bounded = false;
  for (const json& p : mesh["primitives"]) {
    if (!p.is_object()) Fail(d, mwhere, "a primitive must be an object");
    if (p.contains("targets") && p["targets"].is_array())
      n->morph_targets = std::max(n->morph_targets, p["targets"].size());
    if (!p.contains("attributes") || !p["attributes"].is_object() ||
        !p["attributes"].contains("POSITION"))
      continue;
    const json& accessors = detail::Array(d, "accessors");
    const json& index = p["attributes"]["POSITION"];
    if (!index.is_number_integer() || index.get<long long>() < 0 ||
        index.get<std::size_t>() >= accessors.size())
      continue;
    const json& a = accessors[index.get<std::size_t>()];
    if (!a.contains("min") || !a.contains("max") || !a["min"].is_array() || !a["max"].is_array() ||
        a["min"].size() != 3 || a["max"].size() != 3)
      continue;
    for (std::size_t k = 0; k < 3; ++k) {
      if (!a["min"][k].is_number() || !a["max"][k].is_number()) continue;
      lo[k] = std::min(lo[k], a["min"][k].get<double>());
      hi[k] = std::max(hi[k], a["max"][k].get<double>());
      bounded = true;
    }
  }
  if (bounded && std::isfinite(lo[0] + lo[1] + lo[2] + hi[0] + hi[1] + hi[2]))
    n->mesh_bounds = {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]};
  n->weights.assign(n->morph_targets, 0.0);
  for (const json* w : {mesh.contains("weights") ? &mesh["weights"] : nullptr,
                        node.contains("weights") ? &node["weights"] : nullptr})
    if (w && w->is_array() && w->size() == n->morph_targets)
      for (std::size_t k = 0; k < n->morph_targets; ++k)
        if ((*w)[k].is_number()) n->weights[k] = (*w)[k].get<double>();
}

// Every node, parents first: depth first from the default scene's roots, then other scenes',
// then any other root. keyfit's Z-up wrapper (animations with extras "up": "z") is left out.
void ReadNodes(const GltfDocument& d, GltfScene* out, std::vector<int>* order_of) {
  const json& nodes = detail::Array(d, "nodes");
  const std::size_t N = nodes.size();
  std::vector<int> parent(N, -1);
  for (std::size_t i = 0; i < N; ++i) {
    const std::string where = "nodes[" + std::to_string(i) + "]";
    if (!nodes[i].contains("children")) continue;
    const json& children = nodes[i]["children"];
    if (!children.is_array()) Fail(d, where, "children must be an array");
    for (const json& c : children) {
      if (!c.is_number_integer() || c.get<long long>() < 0 || c.get<std::size_t>() >= N)
        Fail(d, where, "child " + c.dump() + " does not exist");
      const std::size_t k = c.get<std::size_t>();
      if (parent[k] >= 0 || k == i)
        Fail(d, "nodes[" + std::to_string(k) + "]", "has two parents, or is its own");
      parent[k] = static_cast<int>(i);
    }
  }
  bool z_up = false;
  for (const json& a : detail::Array(d, "animations"))
    if (a.contains("extras") && a["extras"].is_object() && a["extras"].contains("keyfit") &&
        a["extras"]["keyfit"].is_object() && a["extras"]["keyfit"].value("up", "") == "z")
      z_up = true;
  std::vector<int> roots;
  const json& scenes = detail::Array(d, "scenes");
  const long long chosen = detail::Integer(d, d.json, "scene", 0, "scene", 0);
  std::vector<std::size_t> scene_order;
  if (static_cast<std::size_t>(chosen) < scenes.size())
    scene_order.push_back(static_cast<std::size_t>(chosen));
  for (std::size_t s = 0; s < scenes.size(); ++s)
    if (s != static_cast<std::size_t>(chosen)) scene_order.push_back(s);
  std::vector<bool> listed(N, false);
  for (std::size_t s : scene_order) {
    const std::string where = "scenes[" + std::to_string(s) + "]";
    if (!scenes[s].contains("nodes")) continue;
    const json& list = scenes[s]["nodes"];
    if (!list.is_array()) Fail(d, where, "nodes must be an array");
    for (const json& r : list) {
      if (!r.is_number_integer() || r.get<long long>() < 0 || r.get<std::size_t>() >= N ||
          parent[r.get<std::size_t>()] >= 0)
        Fail(d, where, "node " + r.dump() + " is not a root");
      if (!listed[r.get<std::size_t>()]) roots.push_back(r.get<int>());
      listed[r.get<std::size_t>()] = true;
    }
  }
  for (std::size_t i = 0; i < N; ++i)
    if (parent[i] < 0 && !listed[i]) roots.push_back(static_cast<int>(i));
  // keyfit's Z-up wrapper: its children are the skeleton's roots.
  if (z_up && !roots.empty() &&
      nodes[static_cast<std::size_t>(roots[0])].value("name", "") == kUpNode) {
    const int wrapper = roots[0];
    roots.erase(roots.begin());
    std::vector<int> inner;
    for (const json& c : nodes[static_cast<std::size_t>(wrapper)].value("children", json::array()))
      inner.push_back(c.get<int>());
    roots.insert(roots.begin(), inner.begin(), inner.end());
    for (int r : inner) parent[static_cast<std::size_t>(r)] = -1;
    (*order_of)[static_cast<std::size_t>(wrapper)] = -2;  // left out
  }
  out->z_up = z_up;
  std::vector<std::pair<int, int>> stack;  // node, parent's position in out->nodes
  for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.push_back({*r, -1});
  const std::string suffix = kEndSiteSuffix;
  while (!stack.empty()) {
    const auto [i, up] = stack.back();
    stack.pop_back();
    const json& node = nodes[static_cast<std::size_t>(i)];
    const std::string where = "nodes[" + std::to_string(i) + "]";
    if ((*order_of)[static_cast<std::size_t>(i)] >= 0) Fail(d, where, "is reached twice (a cycle)");
    GltfNode n;
    n.name = detail::String(d, node, "name", where);
    n.parent = up;
    n.gltf_index = i;
    RestTransform(d, node, where, &n);
    MeshOf(d, node, where, &n);
    const bool leaf = !node.contains("children") || node["children"].empty();
    n.end_site = leaf && n.name.size() > suffix.size() &&
                 n.name.compare(n.name.size() - suffix.size(), suffix.size(), suffix) == 0;
    (*order_of)[static_cast<std::size_t>(i)] = static_cast<int>(out->nodes.size());
    out->nodes.push_back(n);
    if (node.contains("children"))
      for (auto c = node["children"].rbegin(); c != node["children"].rend(); ++c)
        stack.push_back({c->get<int>(), (*order_of)[static_cast<std::size_t>(i)]});
  }
  for (std::size_t i = 0; i < N; ++i)
    if ((*order_of)[i] == -1) Fail(d, "nodes[" + std::to_string(i) + "]", "is in a cycle");
}

GltfAnimation ReadAnimation(const GltfDocument& d, std::size_t ai, const GltfScene& scene,
                            const std::vector<int>& order_of, std::vector<std::string>* notes) {
  const json& anim = detail::Array(d, "animations")[ai];
  const std::string awhere = "animations[" + std::to_string(ai) + "]";
  GltfAnimation out;
  out.name = detail::String(d, anim, "name", awhere);
  if (anim.contains("extras") && anim["extras"].is_object() && anim["extras"].contains("keyfit")) {
    const json& k = anim["extras"]["keyfit"];
    const std::string kwhere = awhere + ".extras.keyfit";
    if (!k.is_object()) Fail(d, kwhere, "must be an object");
    out.keyfit_extras = true;
    out.source.file = detail::String(d, k, "source", kwhere);
    out.source.frame_time_s = detail::Number(d, k, "frame_time_s", 0, kwhere);
    out.source.frame_count =
        static_cast<std::size_t>(std::max(0.0, detail::Number(d, k, "frame_count", 0, kwhere)));
    out.source.start_time_s = detail::Number(d, k, "start_time_s", 0, kwhere);
    out.source.length_unit = detail::String(d, k, "length_unit", kwhere);
    out.source.metres_per_unit = detail::Number(d, k, "metres_per_unit", 1, kwhere);
    if (!(out.source.metres_per_unit > 0))
      Fail(d, kwhere, "metres_per_unit must be a positive number");
    if (detail::Number(d, k, "version", 1, kwhere) > kExtrasVersion)
      Unsupported(d, kwhere, "written by a newer keyfit");
  }
  if (!anim.contains("channels") || !anim["channels"].is_array())
    Fail(d, awhere, "channels must be an array");
  if (!anim.contains("samplers") || !anim["samplers"].is_array())
    Fail(d, awhere, "samplers must be an array");
  const json& channels = anim["channels"];
  const json& samplers = anim["samplers"];
  std::set<std::pair<int, int>> seen;
  std::set<long long> counted;
  const std::size_t N = detail::Array(d, "nodes").size();
  for (std::size_t ci = 0; ci < channels.size(); ++ci) {
    const std::string where = awhere + ".channels[" + std::to_string(ci) + "]";
    const json& c = channels[ci];
    if (!c.is_object() || !c.contains("target") || !c["target"].is_object())
      Fail(d, where, "needs a target");
    const json& target = c["target"];
    const std::string path = detail::String(d, target, "path", where + ".target");
    const long long sampler = detail::Integer(d, c, "sampler", -1, where);
    if (sampler < 0 || static_cast<std::size_t>(sampler) >= samplers.size())
      Fail(d, where, "sampler " + std::to_string(sampler) + " does not exist");
    GltfTrack t;
    if (path == "translation")
      t.path = GltfPath::kTranslation;
    else if (path == "rotation")
      t.path = GltfPath::kRotation;
    else if (path == "scale")
      t.path = GltfPath::kScale;
    else if (path == "weights")
      t.path = GltfPath::kWeights;
    else {
      ++out.passed_channels;  // KHR_animation_pointer's "pointer", or an extension's
      continue;
    }
    const long long node = detail::Integer(d, target, "node", -1, where + ".target");
    if (node < 0 || static_cast<std::size_t>(node) >= N) {
      if (!target.contains("node")) {
        ++out.passed_channels;  // an extension's target
        continue;
      }
      Fail(d, where, "target node " + std::to_string(node) + " does not exist");
    }
    if (order_of[static_cast<std::size_t>(node)] < 0)
      Unsupported(d, where, "animates keyfit's own Z-up node");
    t.node = static_cast<std::size_t>(order_of[static_cast<std::size_t>(node)]);
    if (!seen.insert({static_cast<int>(t.node), static_cast<int>(t.path)}).second)
      Fail(d, where, "a second channel for the same node and path");
    const json& s = samplers[static_cast<std::size_t>(sampler)];
    const std::string swhere = awhere + ".samplers[" + std::to_string(sampler) + "]";
    if (!s.is_object()) Fail(d, swhere, "must be an object");
    const std::string interpolation =
        s.contains("interpolation") ? detail::String(d, s, "interpolation", swhere) : "LINEAR";
    if (interpolation == "LINEAR")
      t.interpolation = GltfInterpolation::kLinear;
    else if (interpolation == "STEP")
      t.interpolation = GltfInterpolation::kStep;
    else if (interpolation == "CUBICSPLINE")
      t.interpolation = GltfInterpolation::kCubicSpline;
    else
      Fail(d, swhere, "unknown interpolation '" + interpolation + "'");
    if (t.path == GltfPath::kWeights) {
      t.width = scene.nodes[t.node].morph_targets;
      if (t.width == 0) Fail(d, where, "weights of a node whose mesh has no morph targets");
    } else {
      t.width = t.path == GltfPath::kRotation ? 4 : 3;
    }
    const long long input = detail::Integer(d, s, "input", -1, swhere);
    const long long output = detail::Integer(d, s, "output", -1, swhere);
    std::size_t keys = 0, outputs = 0;
    t.times = detail::ReadAccessor(d, input, detail::AccessorType::kScalar, false,
                                   swhere + ".input", &keys);
    for (std::size_t k = 1; k < keys; ++k)
      if (!(t.times[k] > t.times[k - 1]))
        Fail(d, swhere + ".input",
             "times not increasing at key " + std::to_string(k) + " (" +
                 std::to_string(t.times[k]) + " s after " + std::to_string(t.times[k - 1]) + " s)");
    const detail::AccessorType type = t.path == GltfPath::kWeights ? detail::AccessorType::kScalar
                                      : t.path == GltfPath::kRotation ? detail::AccessorType::kVec4
                                                                      : detail::AccessorType::kVec3;
    const bool normalized = t.path == GltfPath::kRotation || t.path == GltfPath::kWeights;
    t.values = detail::ReadAccessor(d, output, type, normalized, swhere + ".output", &outputs);
    const std::size_t per_key = t.elements() * (t.path == GltfPath::kWeights ? t.width : 1);
    if (outputs != keys * per_key)
      Fail(d, swhere + ".output",
           std::to_string(outputs) + " elements for " + std::to_string(keys) + " keys (" +
               std::to_string(keys * per_key) + " expected)");
    for (long long a : {input, output})
      if (counted.insert(a).second) out.animation_bytes += detail::AccessorBytes(d, a);
    out.tracks.push_back(std::move(t));
  }
  if (out.passed_channels)
    notes->push_back(awhere + " '" + out.name + "': " + std::to_string(out.passed_channels) +
                     " channels of other targets (KHR_animation_pointer or extensions) pass "
                     "through as they are");
  return out;
}

GltfScene FromDocumentChecked(std::shared_ptr<const GltfDocument> d);

GltfScene FromDocument(std::shared_ptr<const GltfDocument> d) {
  try {
    return FromDocumentChecked(d);
  } catch (const json::exception& e) {
    // A member of a type the reader did not check first: the file is malformed there.
    throw ParseError(d->path, 0, 0, std::string("a member of the wrong JSON type: ") + e.what());
  }
}

GltfScene FromDocumentChecked(std::shared_ptr<const GltfDocument> d) {
  GltfScene out;
  std::vector<int> order_of(detail::Array(*d, "nodes").size(), -1);
  ReadNodes(*d, &out, &order_of);
  const json& animations = detail::Array(*d, "animations");
  for (std::size_t a = 0; a < animations.size(); ++a)
    out.animations.push_back(ReadAnimation(*d, a, out, order_of, &out.notes));
  const std::size_t compressed = static_cast<std::size_t>(
      std::count_if(d->compressed_view_bytes.begin(), d->compressed_view_bytes.end(),
                    [](std::size_t b) { return b > 0; }));
  if (compressed > 0)
    out.notes.push_back("EXT_meshopt_compression: " + std::to_string(compressed) +
                        " buffer views decoded (written back uncompressed, but for what a fit "
                        "with --compress meshopt compresses)");
  out.original = std::move(d);
  return out;
}

}  // namespace

GltfScene ParseGltf(const std::string& bytes, const std::string& path) {
  return FromDocument(std::make_shared<const GltfDocument>(
      detail::ParseGltfDocument(bytes, path, [](const std::string& uri) -> std::string {
        throw IoError("no external file '" + uri + "' (the bytes are in memory)");
      })));
}

GltfScene ReadGltf(const std::string& path) {
  return FromDocument(std::make_shared<const GltfDocument>(detail::ReadGltfDocument(path)));
}

// --- writing -----------------------------------------------------------------------------------

namespace {

// Appends accessors over new data to a document's first buffer (one buffer view each, no stride).
class AccessorWriter {
 public:
  AccessorWriter(json* doc, std::string* bin) : doc_(*doc), bin_(*bin) {
    if (!doc_.contains("accessors")) doc_["accessors"] = json::array();
    if (!doc_.contains("bufferViews")) doc_["bufferViews"] = json::array();
  }

  // Floats, with min and max when asked (input accessors need them).
  int Floats(const std::vector<double>& data, const char* type, std::size_t count, bool min_max) {
    std::vector<float> f(data.begin(), data.end());
    const int view = View(reinterpret_cast<const char*>(f.data()), f.size() * sizeof(float));
    json a = {{"bufferView", view}, {"componentType", 5126}, {"count", count}, {"type", type}};
    if (min_max && !f.empty()) {
      const std::size_t n = f.size() / count;
      std::vector<double> lo(n, std::numeric_limits<double>::infinity()), hi(n, -lo[0]);
      for (std::size_t i = 0; i < f.size(); ++i) {
        lo[i % n] = std::min<double>(lo[i % n], f[i]);
        hi[i % n] = std::max<double>(hi[i % n], f[i]);
      }
      for (double& x : lo) x = ShortFloat(x);
      for (double& x : hi) x = ShortFloat(x);
      a["min"] = lo;
      a["max"] = hi;
    }
    doc_["accessors"].push_back(a);
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }

  // Normalized int16, or int8 (values already in [-1, 1]).
  int Normalized(const std::vector<double>& data, const char* type, std::size_t count, bool int8) {
    int view = -1;
    if (int8) {
      std::vector<std::int8_t> q(data.size());
      for (std::size_t i = 0; i < data.size(); ++i) q[i] = QuantizeByte(data[i]);
      view = View(reinterpret_cast<const char*>(q.data()), q.size());
    } else {
      std::vector<std::int16_t> q(data.size());
      for (std::size_t i = 0; i < data.size(); ++i) q[i] = QuantizeShort(data[i]);
      view = View(reinterpret_cast<const char*>(q.data()), q.size() * 2);
    }
    doc_["accessors"].push_back({{"bufferView", view},
                                 {"componentType", int8 ? 5120 : 5122},
                                 {"normalized", true},
                                 {"count", count},
                                 {"type", type}});
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }

  // An accessor over a stream compressed with EXT_meshopt_compression: queued, and written by
  // Flush with every other stream of its element size and filter, one buffer view per group (the
  // view's bytes in the fallback buffer, 1, which holds none; the compressed ones in buffer 0).
  // `accessor` has the accessor's members but its bufferView and byteOffset.
  int Compressed(const std::string& raw, std::size_t count, std::size_t stride, const char* filter,
                 json accessor) {
    doc_["accessors"].push_back(std::move(accessor));
    const int index = static_cast<int>(doc_["accessors"].size()) - 1;
    MeshoptGroup& g = detail_groups_[{stride, filter}];
    if (g.count == 0) group_order_.push_back({stride, filter});
    g.parts.push_back({index, g.raw.size()});
    g.raw += raw;
    g.count += count;
    return index;
  }

  void Flush() {
    for (const auto& key : group_order_) {
      const MeshoptGroup& g = detail_groups_[key];
      const std::string packed = detail::MeshoptEncodeAttributes(g.raw, g.count, key.first);
      json e = {{"buffer", 0},
                {"byteOffset", bin_.size()},
                {"byteLength", packed.size()},
                {"byteStride", key.first},
                {"count", g.count},
                {"mode", "ATTRIBUTES"}};
      if (key.second != "NONE") e["filter"] = key.second;
      bin_ += packed;
      while (bin_.size() % 4)
        bin_.push_back('\0');  // counted with the view, as AnimationBytes does
      doc_["bufferViews"].push_back({{"buffer", 1},
                                     {"byteOffset", fallback_},
                                     {"byteLength", g.raw.size()},
                                     {"extensions", {{"EXT_meshopt_compression", e}}}});
      fallback_ += Padded(g.raw.size());
      for (const auto& [accessor, offset] : g.parts) {
        json& a = doc_["accessors"][static_cast<std::size_t>(accessor)];
        a["bufferView"] = doc_["bufferViews"].size() - 1;
        if (offset > 0) a["byteOffset"] = offset;
      }
    }
    detail_groups_.clear();
    group_order_.clear();
  }

  std::size_t bytes() const noexcept { return bin_.size(); }

 private:
  int View(const char* data, std::size_t size) {
    while (bin_.size() % 4) bin_.push_back('\0');
    doc_["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", size}});
    bin_.append(data, size);
    return static_cast<int>(doc_["bufferViews"].size()) - 1;
  }

  struct MeshoptGroup {
    std::string raw;
    std::size_t count = 0;
    std::vector<std::pair<int, std::size_t>> parts;  // accessor, byte offset in the view
  };
  json& doc_;
  std::string& bin_;
  std::size_t fallback_ = 0;  // bytes of the fallback buffer so far
  std::map<std::pair<std::size_t, std::string>, MeshoptGroup> detail_groups_;
  std::vector<std::pair<std::size_t, std::string>> group_order_;
};

json Extras(const GltfSourceInfo& s, bool z_up) {
  json o = {{"version", kExtrasVersion},           {"source", s.file},
            {"frame_time_s", s.frame_time_s},      {"frame_count", s.frame_count},
            {"start_time_s", s.start_time_s},      {"length_unit", s.length_unit},
            {"metres_per_unit", s.metres_per_unit}};
  if (z_up) o["up"] = "z";
  return o;
}

// Adds a sampler and a channel per track to `anim` (the target node: gltf_index when set, else
// the track's node), key times shared by tracks that have the same. Returns the bytes added.
std::size_t AddTracks(const GltfAnimation& a, const std::vector<GltfNode>& nodes, AccessorWriter& w,
                      json* anim) {
  const std::size_t before = w.bytes();
  std::map<std::vector<double>, int> inputs;  // shared by tracks with the same key times
  for (const GltfTrack& t : a.tracks) {
    if (t.keys() == 0) continue;
    auto [it, fresh] = inputs.emplace(t.times, -1);
    if (fresh && t.meshopt) {
      const std::vector<float> f(t.times.begin(), t.times.end());
      it->second = w.Compressed(BytesOf(f), f.size(), 4, "NONE",
                                {{"componentType", 5126},
                                 {"count", f.size()},
                                 {"type", "SCALAR"},
                                 {"min", {ShortFloat(f.front())}},
                                 {"max", {ShortFloat(f.back())}}});
    } else if (fresh) {
      it->second = w.Floats(t.times, "SCALAR", t.keys(), true);
    }
    // One key holds its value whatever the interpolation; CUBICSPLINE needs two.
    const GltfInterpolation interpolation =
        t.keys() == 1 ? GltfInterpolation::kLinear : t.interpolation;
    std::vector<double> values = t.values;
    if (interpolation != t.interpolation && t.interpolation == GltfInterpolation::kCubicSpline)
      values.assign(t.values.begin() + static_cast<long>(t.components()),
                    t.values.begin() + static_cast<long>(2 * t.components()));
    const bool weights = t.path == GltfPath::kWeights;
    const char* type = weights ? "SCALAR" : t.components() == 4 ? "VEC4" : "VEC3";
    const std::size_t count = weights ? values.size() : values.size() / t.components();
    int output = -1;
    if (t.meshopt) {
      const ValueStream v = StreamOf(t);
      json accessor = {
          {"componentType", t.quantized ? 5122 : 5126}, {"count", count}, {"type", type}};
      if (t.quantized) accessor["normalized"] = true;
      output = w.Compressed(v.bytes, v.count, v.stride, v.filter, accessor);
    } else {
      output = t.quantized ? w.Normalized(values, type, count, t.int8)
                           : w.Floats(values, type, count, false);
    }
    json sampler = {{"input", it->second}, {"output", output}};
    if (interpolation != GltfInterpolation::kLinear)  // LINEAR is the default
      sampler["interpolation"] = InterpolationName(interpolation);
    (*anim)["samplers"].push_back(std::move(sampler));
    const int node =
        nodes[t.node].gltf_index >= 0 ? nodes[t.node].gltf_index : static_cast<int>(t.node);
    (*anim)["channels"].push_back({{"sampler", (*anim)["samplers"].size() - 1},
                                   {"target", {{"node", node}, {"path", PathName(t.path)}}}});
  }
  w.Flush();
  return w.bytes() - before;
}

json BuildDocument(GltfScene* scene, std::string* bin) {
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "keyfit"}}}};
  doc["nodes"] = json::array();
  std::vector<int> roots;
  for (std::size_t j = 0; j < scene->nodes.size(); ++j) {
    const GltfNode& n = scene->nodes[j];
    json node = {{"name", n.name}};
    if (n.translation != std::array<double, 3>{0, 0, 0}) node["translation"] = n.translation;
    if (n.rotation != std::array<double, 4>{0, 0, 0, 1}) node["rotation"] = n.rotation;
    if (n.scale != std::array<double, 3>{1, 1, 1}) node["scale"] = n.scale;
    doc["nodes"].push_back(node);
    if (n.parent < 0)
      roots.push_back(static_cast<int>(j));
    else
      doc["nodes"][static_cast<std::size_t>(n.parent)]["children"].push_back(j);
  }
  AccessorWriter w(&doc, bin);
  // The rest pose's world transforms, inverted: the skin's inverse bind matrices.
  std::vector<Eigen::Affine3d> world(scene->nodes.size());
  std::vector<double> ibm;
  const Eigen::Affine3d up(scene->z_up ? Eigen::Quaterniond(kZUpToYUp[3], kZUpToYUp[0], 0, 0)
                                       : Eigen::Quaterniond::Identity());
  for (std::size_t j = 0; j < scene->nodes.size(); ++j) {
    const GltfNode& n = scene->nodes[j];
    Eigen::Affine3d local =
        Eigen::Translation3d(n.translation[0], n.translation[1], n.translation[2]) *
        Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]) *
        Eigen::Scaling(n.scale[0], n.scale[1], n.scale[2]);
    world[j] = n.parent < 0 ? up * local : world[static_cast<std::size_t>(n.parent)] * local;
    const Eigen::Matrix4d inv = world[j].inverse().matrix();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) ibm.push_back(inv(r, c));  // column-major
  }
  if (!scene->nodes.empty()) {
    json skin = {{"name", "skeleton"}, {"joints", json::array()}};
    for (std::size_t j = 0; j < scene->nodes.size(); ++j) skin["joints"].push_back(j);
    if (!roots.empty()) skin["skeleton"] = roots.front();
    bool meshopt = false;
    for (const GltfAnimation& a : scene->animations)
      for (const GltfTrack& t : a.tracks) meshopt = meshopt || t.meshopt;
    if (meshopt) {  // the inverse bind matrices compressed too
      const std::vector<float> f(ibm.begin(), ibm.end());
      skin["inverseBindMatrices"] =
          w.Compressed(BytesOf(f), scene->nodes.size(), 64, "NONE",
                       {{"componentType", 5126}, {"count", scene->nodes.size()}, {"type", "MAT4"}});
      w.Flush();
    } else {
      skin["inverseBindMatrices"] = w.Floats(ibm, "MAT4", scene->nodes.size(), false);
    }
    doc["skins"] = json::array({skin});
  }
  for (GltfAnimation& a : scene->animations) {
    json anim = {
        {"name", a.name.empty() ? (a.source.file.empty() ? std::string("keyfit")
                                                         : fs::path(a.source.file).stem().string())
                                : a.name},
        {"channels", json::array()},
        {"samplers", json::array()}};
    a.animation_bytes = AddTracks(a, scene->nodes, w, &anim);
    anim["extras"] = {{"keyfit", Extras(a.source, scene->z_up)}};
    if (!anim["channels"].empty()) doc["animations"].push_back(anim);
  }
  json scene_json = {{"name", "keyfit"}, {"nodes", roots}};
  if (scene->z_up) {
    json node = {{"name", kUpNode}, {"rotation", kZUpToYUp}, {"children", roots}};
    doc["nodes"].push_back(node);
    scene_json["nodes"] = json::array({doc["nodes"].size() - 1});
    if (doc.contains("skins")) doc["skins"][0]["skeleton"] = doc["nodes"].size() - 1;
  }
  doc["scenes"] = json::array({scene_json});
  doc["scene"] = 0;
  return doc;
}

// Visits every accessor index the document refers to (meshes, skins, animation samplers,
// EXT_mesh_gpu_instancing), as a reference that can be renumbered.
template <typename F>
void ForEachAccessorRef(json& doc, F f) {
  for (const char* key : {"meshes"}) {
    if (!doc.contains(key)) continue;
    for (json& mesh : doc[key]) {
      if (!mesh.contains("primitives")) continue;
      for (json& p : mesh["primitives"]) {
        if (p.contains("attributes"))
          for (auto& [name, index] : p["attributes"].items()) f(index);
        if (p.contains("indices")) f(p["indices"]);
        if (p.contains("targets"))
          for (json& target : p["targets"])
            for (auto& [name, index] : target.items()) f(index);
      }
    }
  }
  if (doc.contains("skins"))
    for (json& skin : doc["skins"])
      if (skin.contains("inverseBindMatrices")) f(skin["inverseBindMatrices"]);
  if (doc.contains("animations"))
    for (json& anim : doc["animations"])
      if (anim.contains("samplers"))
        for (json& s : anim["samplers"]) {
          if (s.contains("input")) f(s["input"]);
          if (s.contains("output")) f(s["output"]);
        }
  if (doc.contains("nodes"))
    for (json& node : doc["nodes"])
      if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing") &&
          node["extensions"]["EXT_mesh_gpu_instancing"].contains("attributes"))
        for (auto& [name, index] :
             node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"].items())
          f(index);
}

template <typename F>
void ForEachViewRef(json& doc, F f) {
  if (doc.contains("accessors"))
    for (json& a : doc["accessors"]) {
      if (a.contains("bufferView")) f(a["bufferView"]);
      if (a.contains("sparse")) {
        json& s = a["sparse"];
        if (s.contains("indices") && s["indices"].contains("bufferView"))
          f(s["indices"]["bufferView"]);
        if (s.contains("values") && s["values"].contains("bufferView"))
          f(s["values"]["bufferView"]);
      }
    }
  if (doc.contains("images"))
    for (json& image : doc["images"])
      if (image.contains("bufferView")) f(image["bufferView"]);
  if (doc.contains("meshes"))
    for (json& mesh : doc["meshes"])
      if (mesh.contains("primitives"))
        for (json& p : mesh["primitives"])
          if (p.contains("extensions") && p["extensions"].contains("KHR_draco_mesh_compression") &&
              p["extensions"]["KHR_draco_mesh_compression"].contains("bufferView"))
            f(p["extensions"]["KHR_draco_mesh_compression"]["bufferView"]);
}

// Keeps the elements of doc[key] that `used` marks, renumbering references by `refs`.
template <typename Refs>
std::size_t Compact(json& doc, const char* key, const std::vector<bool>& used, Refs refs) {
  if (!doc.contains(key)) return 0;
  std::vector<long long> to(used.size(), -1);
  json kept = json::array();
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) {
      to[i] = static_cast<long long>(kept.size());
      kept.push_back(doc[key][i]);
    }
  const std::size_t dropped = used.size() - kept.size();
  doc[key] = std::move(kept);
  refs(doc, [&](json& r) {
    if (r.is_number_integer() && r.get<long long>() >= 0 &&
        static_cast<std::size_t>(r.get<long long>()) < to.size())
      r = to[static_cast<std::size_t>(r.get<long long>())];
  });
  return dropped;
}

// The original document with each of the scene's animations' node channels replaced by its
// tracks, what only the replaced channels used dropped (when every extension is known), and
// every buffer view repacked into one buffer.
json BuildFromOriginal(GltfScene* scene, std::string* bin, std::vector<std::string>* notes) {
  const GltfDocument& original = *scene->original;
  json doc = original.json;
  const std::size_t A = doc.contains("animations") ? doc["animations"].size() : 0;
  if (scene->animations.size() != A)
    throw InvalidArgument("the scene has " + std::to_string(scene->animations.size()) +
                          " animations, its file " + std::to_string(A));
  auto node_path = [](const json& c) {
    const json& t = c["target"];
    const std::string path = t.value("path", "");
    return t.contains("node") &&
           (path == "translation" || path == "rotation" || path == "scale" || path == "weights");
  };
  for (std::size_t i = 0; i < A; ++i) {
    if (scene->animations[i].pass_through) continue;
    json& anim = doc["animations"][i];
    json channels = json::array();
    std::vector<bool> sampler_kept(anim["samplers"].size(), false);
    for (const json& c : anim["channels"])
      if (!node_path(c)) {
        channels.push_back(c);
        sampler_kept[c["sampler"].get<std::size_t>()] = true;
      }
    std::vector<long long> to(sampler_kept.size(), -1);
    json samplers = json::array();
    for (std::size_t s = 0; s < sampler_kept.size(); ++s)
      if (sampler_kept[s]) {
        to[s] = static_cast<long long>(samplers.size());
        samplers.push_back(anim["samplers"][s]);
      }
    for (json& c : channels) c["sampler"] = to[c["sampler"].get<std::size_t>()];
    anim["channels"] = std::move(channels);
    anim["samplers"] = std::move(samplers);
  }
  // Unused accessors and buffer views dropped, when no unknown extension may refer to them.
  std::string unknown;
  if (doc.contains("extensionsUsed"))
    for (const json& e : doc["extensionsUsed"])
      if (e.is_string() && !KnownExtension(e.get<std::string>())) unknown = e.get<std::string>();
  const std::size_t accessors = doc.contains("accessors") ? doc["accessors"].size() : 0;
  const std::size_t views = doc.contains("bufferViews") ? doc["bufferViews"].size() : 0;
  if (unknown.empty()) {
    std::vector<bool> used(accessors, false);
    ForEachAccessorRef(doc, [&](json& r) {
      if (r.is_number_integer() && r.get<long long>() >= 0 && r.get<std::size_t>() < accessors)
        used[r.get<std::size_t>()] = true;
    });
    Compact(doc, "accessors", used, [](json& d, auto f) { ForEachAccessorRef(d, f); });
    std::vector<bool> view_used(views, false);
    ForEachViewRef(doc, [&](json& r) {
      if (r.is_number_integer() && r.get<long long>() >= 0 && r.get<std::size_t>() < views)
        view_used[r.get<std::size_t>()] = true;
    });
    Compact(doc, "bufferViews", view_used, [](json& d, auto f) { ForEachViewRef(d, f); });
  } else if (notes) {
    notes->push_back("the extension " + unknown +
                     " may refer to accessors by index: every accessor and buffer view is kept");
  }
  // Every buffer view's bytes into one buffer.
  bin->clear();
  if (doc.contains("bufferViews"))
    for (json& v : doc["bufferViews"]) {
      const std::size_t b = v.value("buffer", 0);
      const std::size_t offset = v.value("byteOffset", 0);
      const std::size_t length = v.value("byteLength", 0);
      while (bin->size() % 16) bin->push_back('\0');
      const std::string& from = original.buffers.at(b);
      v["buffer"] = 0;
      v["byteOffset"] = bin->size();
      bin->append(from, offset, length);
    }
  AccessorWriter w(&doc, bin);
  for (std::size_t i = 0; i < A; ++i) {
    GltfAnimation& a = scene->animations[i];
    if (a.pass_through) continue;
    json& anim = doc["animations"][i];
    a.animation_bytes = AddTracks(a, scene->nodes, w, &anim);
    if (!anim.contains("extras") || !anim["extras"].is_object()) anim["extras"] = json::object();
    anim["extras"]["keyfit"] = Extras(a.source, scene->z_up);
  }
  // An animation left with no channel is not valid glTF: it goes.
  if (doc.contains("animations")) {
    json kept = json::array();
    for (json& anim : doc["animations"])
      if (!anim["channels"].empty()) kept.push_back(std::move(anim));
    doc["animations"] = std::move(kept);
    if (doc["animations"].empty()) doc.erase("animations");
  }
  return doc;
}

std::string FinishDocument(json* doc, const std::string& bin, const std::string& uri) {
  if (bin.empty()) {
    doc->erase("buffers");
    return bin;
  }
  json buffer = {{"byteLength", bin.size()}};
  if (!uri.empty()) buffer["uri"] = uri;
  (*doc)["buffers"] = json::array({buffer});
  // Views compressed with EXT_meshopt_compression: their fallback buffer (no bytes: the extension
  // is required), buffer 1.
  std::size_t fallback = 0;
  if (doc->contains("bufferViews"))
    for (const json& v : (*doc)["bufferViews"])
      if (v.contains("extensions") && v["extensions"].contains("EXT_meshopt_compression"))
        fallback = std::max<std::size_t>(fallback, Padded(v["byteOffset"].get<std::size_t>() +
                                                          v["byteLength"].get<std::size_t>()));
  if (fallback > 0) {
    (*doc)["buffers"].push_back(
        {{"byteLength", fallback},
         {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
      if (!doc->contains(key)) (*doc)[key] = json::array();
      (*doc)[key].push_back("EXT_meshopt_compression");
    }
  }
  return bin;
}

}  // namespace

void WriteGltf(const std::string& path, GltfScene* scene, const GltfWriteOptions& options,
               const std::vector<std::string>& inputs,
               const std::function<void(const GltfScene&)>& check,
               std::vector<std::string>* notes) {
  RoundToFloat(scene);
  std::string bin;
  json doc = scene->original ? BuildFromOriginal(scene, &bin, notes) : BuildDocument(scene, &bin);
  if (scene->original && notes && doc.contains("images"))
    for (const json& image : doc["images"])
      if (image.contains("uri") && image["uri"].is_string() &&
          image["uri"].get<std::string>().rfind("data:", 0) != 0 &&
          fs::absolute(path).parent_path() != fs::absolute(scene->original->path).parent_path()) {
        notes->push_back("images refer to files beside the input by relative URI ('" +
                         image["uri"].get<std::string>() + "'): copy them beside the output");
        break;
      }
  CheckNotAnInput(path, inputs);
  if (options.binary) {
    FinishDocument(&doc, bin, "");
    const std::string bytes = detail::SerializeGlb(doc, bin);
    WriteFileAtomically(path, bytes, inputs, [&](const std::string&) {
      if (check) check(ParseGltf(bytes, path));
    });
    return;
  }
  if (options.embedded) {
    FinishDocument(&doc, bin, bin.empty() ? "" : detail::DataUri(bin));
    const std::string text = detail::SerializeGltf(doc);
    WriteFileAtomically(path, text, inputs, [&](const std::string&) {
      if (check) check(ParseGltf(text, path));
    });
    return;
  }
  // .gltf with its buffer beside it; both checked in memory before either file is written.
  const std::string bin_name = fs::path(path).stem().string() + ".bin";
  const std::string bin_path = (fs::path(path).parent_path() / bin_name).string();
  CheckNotAnInput(bin_path, inputs);
  FinishDocument(&doc, bin, bin_name);
  const std::string text = detail::SerializeGltf(doc);
  if (check)
    check(FromDocument(std::make_shared<const GltfDocument>(
        detail::ParseGltfDocument(text, path, [&](const std::string& uri) -> std::string {
          if (uri != bin_name) throw IoError("no file '" + uri + "'");
          return bin;
        }))));
  if (bin.empty())
    WriteFileAtomically(path, text, inputs);
  else
    WriteFilesAtomically({{bin_path, bin}, {path, text}}, inputs);
}

}  // namespace keyfit
