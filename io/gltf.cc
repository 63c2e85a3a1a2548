#include "io/gltf.h"

#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "fit/kinematics.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/sampled.h"

namespace keyfit {
namespace {

namespace fs = std::filesystem;

constexpr char kEndSiteSuffix[] = "/End Site";
constexpr char kUpNode[] = "keyfit_up";
// -90 degrees about X (x y z w): Z-up to Y-up.
const std::array<double, 4> kZUpToYUp{-0.70710678118654752, 0, 0, 0.70710678118654752};
constexpr int kExtrasVersion = 1;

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
  const std::size_t n = components(), e = elements(), K = keys();
  const std::size_t value_at = e == 3 ? 1 : 0;  // the value's element within a key
  auto value = [&](std::size_t k) { return &values[(k * e + value_at) * n]; };
  if (K == 0) {
    for (std::size_t i = 0; i < n; ++i) out[i] = i == 3 ? 1 : 0;
    return;
  }
  if (K == 1 || t <= times.front() || t >= times.back()) {
    const double* v = value(K == 1 || t <= times.front() ? 0 : K - 1);
    std::copy(v, v + n, out);
    if (path == GltfPath::kRotation) Normalize4(out);
    return;
  }
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  const double td = times[k + 1] - times[k], u = (t - times[k]) / td;
  const double* v0 = value(k);
  const double* v1 = value(k + 1);
  switch (interpolation) {
    case GltfInterpolation::kStep:
      std::copy(v0, v0 + n, out);
      if (path == GltfPath::kRotation) Normalize4(out);
      return;
    case GltfInterpolation::kLinear:
      if (path == GltfPath::kRotation) {
        Slerp(v0, v1, u, out);
      } else {
        for (std::size_t i = 0; i < n; ++i) out[i] = (1 - u) * v0[i] + u * v1[i];
      }
      return;
    case GltfInterpolation::kCubicSpline: {
      const double* b0 = &values[(k * 3 + 2) * n];        // out-tangent of key k
      const double* a1 = &values[((k + 1) * 3 + 0) * n];  // in-tangent of key k + 1
      const double u2 = u * u, u3 = u2 * u;
      for (std::size_t i = 0; i < n; ++i)
        out[i] = (2 * u3 - 3 * u2 + 1) * v0[i] + td * (u3 - 2 * u2 + u) * b0[i] +
                 (-2 * u3 + 3 * u2) * v1[i] + td * (u3 - u2) * a1[i];
      if (path == GltfPath::kRotation) Normalize4(out);
      return;
    }
  }
}

std::size_t GltfAnimation::KeyCount() const noexcept {
  std::size_t n = 0;
  for (const GltfTrack& t : tracks) n += t.keys();
  return n;
}

bool IsGltfPath(const std::string& path) {
  return HasExtension(path, ".gltf") || HasExtension(path, ".glb");
}

// --- from channels -----------------------------------------------------------------------------

namespace {

// The slope of `c` arriving at t from the left (the span that ends at t).
double LeftDerivative(const Channel& c, double t) {
  const std::vector<double>& times = c.times();
  if (times.size() < 2 || t <= times.front() || t > times.back()) return c.EvaluateDerivative(t);
  std::size_t k = c.FindSpanBinary(t);
  if (k > 0 && times[k] == t) --k;
  const Channel::Span& s = c.span(k);
  return EvaluateCubicDerivative(s.q, (t - s.t0) * s.inv_dt) * s.inv_dt;
}

// The value of `c` arriving at t from the left.
double LeftValue(const Channel& c, double t) {
  const std::vector<double>& times = c.times();
  if (times.size() < 2 || t <= times.front() || t > times.back()) return c.Evaluate(t);
  std::size_t k = c.FindSpanBinary(t);
  if (k > 0 && times[k] == t) --k;
  const Channel::Span& s = c.span(k);
  return EvaluateCubic(s.q, (t - s.t0) * s.inv_dt);
}

bool JumpsAt(const Channel& c, double t) {
  // Rounding makes a span's end differ from the next key's value by a few ulps: that is no jump.
  const double v = c.Evaluate(t);
  return std::abs(LeftValue(c, t) - v) > 1e-9 * (1 + std::abs(v)) && t > c.start_time_s();
}

// One track's keys from its channels (nullptr: a constant component `fixed`), exact at every
// sample time.
void FillTrack(const std::vector<const Channel*>& channels, const std::vector<double>& fixed,
               const std::vector<double>& sample_times, double scale, GltfTrack* track) {
  std::vector<double> times;
  for (const Channel* c : channels)
    if (c) times.insert(times.end(), c->times().begin(), c->times().end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  if (times.empty()) times.push_back(sample_times.empty() ? 0.0 : sample_times.front());
  // Jumps: a key at the last sample before the jump ends the arriving curve there; the span from
  // it to the jump, where no sample lies, is a straight line for the channels that jump.
  std::vector<double> with_bridges;
  std::vector<bool> bridge_end;  // the key ends a bridge
  for (std::size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    bool jumps = false;
    for (const Channel* c : channels) jumps = jumps || (c && JumpsAt(*c, t));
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
  // glTF's component order: rotations x y z w, from channels w x y z.
  auto slot = [&](std::size_t i) { return track->path == GltfPath::kRotation ? (i + 3) % 4 : i; };
  for (std::size_t i = 0; i < n; ++i) {
    const Channel* c = channels[i];
    for (std::size_t k = 0; k < K; ++k) {
      const double t = with_bridges[k];
      double* key = &track->values[k * e * n];
      const std::size_t o = slot(i);
      if (!c) {
        key[(e == 3 ? n : 0) + o] = fixed[i] * scale;
        continue;
      }
      const double v = c->Evaluate(t);
      if (e == 1) {
        key[o] = v * scale;
        continue;
      }
      const bool into_bridge = k + 1 < K && bridge_end[k + 1] && JumpsAt(*c, with_bridges[k + 1]);
      const bool out_of_bridge = bridge_end[k] && JumpsAt(*c, t);
      double in = LeftDerivative(*c, t), out = c->EvaluateDerivative(t);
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

}  // namespace

GltfAnimation ToGltf(const Skeleton& skeleton, const Clip& clip,
                     const std::vector<double>& sample_times, GltfInterpolation interpolation,
                     double metres_per_unit) {
  std::map<std::pair<std::string, Dof>, std::size_t> index;
  for (std::size_t c = 0; c < clip.size(); ++c)
    index.emplace(std::make_pair(clip.infos[c].joint, clip.infos[c].dof), c);
  GltfAnimation out;
  out.source.metres_per_unit = metres_per_unit;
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
    out.nodes.push_back(node);
    auto channel = [&](Dof d) -> const Channel* {
      const auto it = index.find({joint.name, d});
      return it == index.end() ? nullptr : &clip.channels[it->second];
    };
    bool positions = false, quaternion = false;
    for (Dof d : joint.channels) {
      if (d == Dof::kXPosition || d == Dof::kYPosition || d == Dof::kZPosition)
        positions = true;
      else if (QuaternionComponent(d) >= 0)
        quaternion = true;
      else
        throw InvalidArgument("joint '" + joint.name + "': glTF takes quaternion rotations");
      if (!channel(d))
        throw InvalidArgument("joint '" + joint.name + "' has a DOF that no channel drives");
    }
    if (positions) {
      GltfTrack track;
      track.node = j;
      track.path = GltfPath::kTranslation;
      track.interpolation = interpolation;
      FillTrack({channel(Dof::kXPosition), channel(Dof::kYPosition), channel(Dof::kZPosition)},
                {joint.offset[0], joint.offset[1], joint.offset[2]}, sample_times, metres_per_unit,
                &track);
      out.tracks.push_back(std::move(track));
    }
    if (quaternion) {
      GltfTrack track;
      track.node = j;
      track.path = GltfPath::kRotation;
      track.interpolation = interpolation;
      FillTrack(
          {channel(Dof::kQuatW), channel(Dof::kQuatX), channel(Dof::kQuatY), channel(Dof::kQuatZ)},
          {1, 0, 0, 0}, sample_times, 1.0, &track);
      out.tracks.push_back(std::move(track));
    }
  }
  return out;
}

namespace {
// The normalized int16 nearest x in [-1, 1].
std::int16_t QuantizeShort(double x) {
  return static_cast<std::int16_t>(std::lround(std::clamp(x, -1.0, 1.0) * 32767.0));
}
}  // namespace

void RoundToFloat(GltfAnimation* animation) {
  auto f = [](double x) { return static_cast<double>(static_cast<float>(x)); };
  for (GltfNode& n : animation->nodes) {
    for (double& x : n.translation) x = f(x);
    for (double& x : n.rotation) x = f(x);
  }
  for (GltfTrack& t : animation->tracks) {
    if (t.quantized) {
      if (t.path != GltfPath::kRotation || t.interpolation == GltfInterpolation::kCubicSpline)
        throw InvalidArgument("node '" + animation->nodes[t.node].name +
                              "': only LINEAR and STEP rotations are written as int16");
      // Each quaternion's int16 components rounded up or down, whichever of the 16 choices is
      // nearest unit length: clients that do not normalize after slerp (three.js) then see the
      // rotation the spec's evaluation sees, to about 1e-9 instead of 1e-4.
      for (std::size_t at = 0; at + 4 <= t.values.size(); at += 4) {
        double best[4], best_error = std::numeric_limits<double>::infinity();
        for (int choice = 0; choice < 16; ++choice) {
          double q[4], norm = 0;
          for (int c = 0; c < 4; ++c) {
            const double x =
                std::clamp(t.values[at + static_cast<std::size_t>(c)], -1.0, 1.0) * 32767;
            q[c] = ((choice >> c) & 1 ? std::ceil(x) : std::floor(x)) / 32767.0;
            norm += q[c] * q[c];
          }
          if (std::abs(norm - 1) < best_error)
            best_error = std::abs(norm - 1), std::copy(q, q + 4, best);
        }
        std::copy(best, best + 4, t.values.begin() + static_cast<long>(at));
      }
    } else {
      for (double& x : t.values) x = f(x);
    }
    for (std::size_t k = 0; k < t.times.size(); ++k) {
      t.times[k] = f(t.times[k]);
      if (k > 0 && !(t.times[k] > t.times[k - 1]))
        throw InvalidArgument("node '" + animation->nodes[t.node].name +
                              "': two key times equal in float32 (" + std::to_string(t.times[k]) +
                              " s)");
    }
  }
}

Skeleton SkeletonOf(const GltfAnimation& animation, std::vector<ChannelInfo>* infos) {
  Skeleton s;
  infos->clear();
  const double scale = animation.source.metres_per_unit;
  std::vector<bool> translated(animation.nodes.size()), rotated(animation.nodes.size());
  for (const GltfTrack& t : animation.tracks)
    (t.path == GltfPath::kRotation ? rotated : translated)[t.node] = true;
  for (std::size_t j = 0; j < animation.nodes.size(); ++j) {
    const GltfNode& n = animation.nodes[j];
    Joint joint;
    joint.name = n.end_site ? "End Site" : n.name;
    joint.end_site = n.end_site;
    joint.parent = n.parent;
    for (int a = 0; a < 3; ++a)
      joint.offset[static_cast<std::size_t>(a)] =
          n.translation[static_cast<std::size_t>(a)] / scale;
    const bool rest_rotation = n.rotation != std::array<double, 4>{0, 0, 0, 1};
    if (translated[j]) joint.channels = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
    if (rotated[j] || rest_rotation)
      joint.channels.insert(joint.channels.end(),
                            {Dof::kQuatW, Dof::kQuatX, Dof::kQuatY, Dof::kQuatZ});
    for (Dof d : joint.channels)
      infos->push_back({joint.name + "." + QuaternionChannelSuffix(d), joint.name, d,
                        QuaternionComponent(d) >= 0 ? "" : "units"});
    s.joints.push_back(std::move(joint));
  }
  return s;
}

std::vector<double> SampleGltf(const GltfAnimation& animation, const std::vector<double>& times) {
  std::vector<ChannelInfo> infos;
  const Skeleton s = SkeletonOf(animation, &infos);
  const std::size_t N = infos.size(), J = animation.nodes.size();
  std::vector<const GltfTrack*> translation(J, nullptr), rotation(J, nullptr);
  for (const GltfTrack& t : animation.tracks)
    (t.path == GltfPath::kRotation ? rotation : translation)[t.node] = &t;
  const double scale = animation.source.metres_per_unit;
  std::vector<double> out(times.size() * N);
  for (std::size_t f = 0; f < times.size(); ++f) {
    double* v = out.data() + f * N;
    std::size_t c = 0;
    for (std::size_t j = 0; j < J; ++j) {
      const GltfNode& n = animation.nodes[j];
      double buf[4];
      for (Dof d : s.joints[j].channels) {
        if (d == Dof::kXPosition) {
          translation[j]->Evaluate(times[f], buf);
          for (int a = 0; a < 3; ++a) v[c++] = buf[a] / scale;
        } else if (d == Dof::kQuatW) {
          if (rotation[j])
            rotation[j]->Evaluate(times[f], buf);
          else
            std::copy(n.rotation.begin(), n.rotation.end(), buf);
          v[c++] = buf[3];
          for (int a = 0; a < 3; ++a) v[c++] = buf[a];
        }
      }
    }
  }
  return out;
}

// --- writing -----------------------------------------------------------------------------------

namespace {

class ModelBuilder {
 public:
  explicit ModelBuilder(tinygltf::Model* m, bool new_buffer = true) : m_(*m) {
    if (new_buffer) m_.buffers.emplace_back();
  }

  // An accessor over new data (one buffer view each, no stride).
  int Add(const std::vector<float>& data, int type, std::size_t count, bool min_max) {
    std::vector<unsigned char>& buf = m_.buffers[0].data;
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = data.size() * sizeof(float);
    const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
    buf.insert(buf.end(), bytes, bytes + view.byteLength);
    m_.bufferViews.push_back(view);
    tinygltf::Accessor a;
    a.bufferView = static_cast<int>(m_.bufferViews.size()) - 1;
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = type;
    a.count = count;
    if (min_max && !data.empty()) {
      const std::size_t n = data.size() / count;
      a.minValues.assign(n, std::numeric_limits<double>::infinity());
      a.maxValues.assign(n, -std::numeric_limits<double>::infinity());
      for (std::size_t i = 0; i < data.size(); ++i) {
        a.minValues[i % n] = std::min<double>(a.minValues[i % n], data[i]);
        a.maxValues[i % n] = std::max<double>(a.maxValues[i % n], data[i]);
      }
    }
    m_.accessors.push_back(a);
    return static_cast<int>(m_.accessors.size()) - 1;
  }

  // An accessor of normalized int16 (values already in [-1, 1]).
  int AddShorts(const std::vector<double>& data, int type, std::size_t count) {
    std::vector<unsigned char>& buf = m_.buffers[0].data;
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = data.size() * 2;
    for (double x : data) {
      const std::int16_t q = QuantizeShort(x);
      const auto* b = reinterpret_cast<const unsigned char*>(&q);
      buf.insert(buf.end(), b, b + 2);
    }
    while (buf.size() % 4) buf.push_back(0);
    m_.bufferViews.push_back(view);
    tinygltf::Accessor a;
    a.bufferView = static_cast<int>(m_.bufferViews.size()) - 1;
    a.componentType = TINYGLTF_COMPONENT_TYPE_SHORT;
    a.normalized = true;
    a.type = type;
    a.count = count;
    m_.accessors.push_back(a);
    return static_cast<int>(m_.accessors.size()) - 1;
  }

 private:
  tinygltf::Model& m_;
};

std::vector<float> Floats(const std::vector<double>& v) {
  return std::vector<float>(v.begin(), v.end());
}

const char* InterpolationName(GltfInterpolation i) {
  return i == GltfInterpolation::kStep     ? "STEP"
         : i == GltfInterpolation::kLinear ? "LINEAR"
                                           : "CUBICSPLINE";
}

tinygltf::Value Extras(const GltfSourceInfo& s, bool z_up) {
  tinygltf::Value::Object o;
  o["version"] = tinygltf::Value(kExtrasVersion);
  o["source"] = tinygltf::Value(s.file);
  o["frame_time_s"] = tinygltf::Value(s.frame_time_s);
  o["frame_count"] = tinygltf::Value(static_cast<int>(s.frame_count));
  o["start_time_s"] = tinygltf::Value(s.start_time_s);
  o["length_unit"] = tinygltf::Value(s.length_unit);
  o["metres_per_unit"] = tinygltf::Value(s.metres_per_unit);
  if (z_up) o["up"] = tinygltf::Value(std::string("z"));
  tinygltf::Value::Object root;
  root["keyfit"] = tinygltf::Value(std::move(o));
  return tinygltf::Value(std::move(root));
}

// Adds a sampler and a channel per track to `anim` (the target node: gltf_index when set, else
// the track's node), key times shared by tracks that have the same.
void AddTracks(const GltfAnimation& a, ModelBuilder& b, tinygltf::Animation* out,
               const std::vector<GltfNode>& nodes) {
  tinygltf::Animation& anim = *out;
  std::map<std::vector<double>, int> inputs;  // shared by tracks with the same key times
  for (const GltfTrack& t : a.tracks) {
    if (t.keys() == 0) continue;
    auto [it, fresh] = inputs.emplace(t.times, -1);
    if (fresh) it->second = b.Add(Floats(t.times), TINYGLTF_TYPE_SCALAR, t.keys(), true);
    tinygltf::AnimationSampler s;
    s.input = it->second;
    // One key holds its value whatever the interpolation; CUBICSPLINE needs two.
    const GltfInterpolation interpolation =
        t.keys() == 1 ? GltfInterpolation::kLinear : t.interpolation;
    std::vector<double> values = t.values;
    if (interpolation != t.interpolation)
      values.assign(t.values.begin() + static_cast<long>(t.components()),
                    t.values.begin() + static_cast<long>(2 * t.components()));
    const int type = t.components() == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
    s.output = t.quantized ? b.AddShorts(values, type, values.size() / t.components())
                           : b.Add(Floats(values), type, values.size() / t.components(), false);
    s.interpolation = InterpolationName(interpolation);
    anim.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(anim.samplers.size()) - 1;
    c.target_node =
        nodes[t.node].gltf_index >= 0 ? nodes[t.node].gltf_index : static_cast<int>(t.node);
    c.target_path = t.path == GltfPath::kRotation ? "rotation" : "translation";
    anim.channels.push_back(c);
  }
}

tinygltf::Model BuildModel(const GltfAnimation& a, std::size_t* animation_bytes) {
  tinygltf::Model m;
  m.asset.version = "2.0";
  m.asset.generator = "keyfit";
  ModelBuilder b(&m);
  std::vector<int> roots;
  for (std::size_t j = 0; j < a.nodes.size(); ++j) {
    const GltfNode& n = a.nodes[j];
    tinygltf::Node node;
    node.name = n.name;
    if (n.translation != std::array<double, 3>{0, 0, 0})
      node.translation.assign(n.translation.begin(), n.translation.end());
    if (n.rotation != std::array<double, 4>{0, 0, 0, 1})
      node.rotation.assign(n.rotation.begin(), n.rotation.end());
    m.nodes.push_back(node);
    if (n.parent < 0)
      roots.push_back(static_cast<int>(j));
    else
      m.nodes[static_cast<std::size_t>(n.parent)].children.push_back(static_cast<int>(j));
  }
  // The rest pose's world transforms, inverted: the skin's inverse bind matrices.
  std::vector<Eigen::Affine3d> world(a.nodes.size());
  std::vector<float> ibm;
  const Eigen::Affine3d up(a.z_up ? Eigen::Quaterniond(kZUpToYUp[3], kZUpToYUp[0], 0, 0)
                                  : Eigen::Quaterniond::Identity());
  for (std::size_t j = 0; j < a.nodes.size(); ++j) {
    const GltfNode& n = a.nodes[j];
    Eigen::Affine3d local =
        Eigen::Translation3d(n.translation[0], n.translation[1], n.translation[2]) *
        Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    world[j] = n.parent < 0 ? up * local : world[static_cast<std::size_t>(n.parent)] * local;
    const Eigen::Matrix4d inv = world[j].inverse().matrix();
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) ibm.push_back(static_cast<float>(inv(r, c)));  // column-major
  }
  tinygltf::Skin skin;
  skin.name = "skeleton";
  for (std::size_t j = 0; j < a.nodes.size(); ++j) skin.joints.push_back(static_cast<int>(j));
  if (!roots.empty()) skin.skeleton = roots.front();
  if (!a.nodes.empty()) {
    skin.inverseBindMatrices = b.Add(ibm, TINYGLTF_TYPE_MAT4, a.nodes.size(), false);
    m.skins.push_back(skin);
  }
  const std::size_t before = m.buffers[0].data.size();
  tinygltf::Animation anim;
  anim.name = a.source.file.empty() ? "keyfit" : fs::path(a.source.file).stem().string();
  AddTracks(a, b, &anim, a.nodes);
  anim.extras = Extras(a.source, a.z_up);
  *animation_bytes = m.buffers[0].data.size() - before;
  if (!anim.channels.empty()) m.animations.push_back(anim);
  tinygltf::Scene scene;
  scene.name = "keyfit";
  scene.nodes = roots;
  if (a.z_up) {
    tinygltf::Node node;
    node.name = kUpNode;
    node.rotation.assign(kZUpToYUp.begin(), kZUpToYUp.end());
    node.children = roots;
    m.nodes.push_back(node);
    scene.nodes = {static_cast<int>(m.nodes.size()) - 1};
    if (!m.skins.empty()) m.skins[0].skeleton = scene.nodes[0];
  }
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  return m;
}

// The original file with the first animation's rotation and translation channels that `a`
// replaces taken out (and the samplers, accessors and buffer views only they used), every buffer
// repacked into one, and `a`'s tracks added as new channels.
tinygltf::Model BuildFromOriginal(const GltfAnimation& a, std::size_t* animation_bytes) {
  tinygltf::Model m = *a.original;
  std::map<std::pair<int, std::string>, bool> replaced;  // (node, path) that `a` writes
  for (const GltfTrack& t : a.tracks)
    replaced[{a.nodes[t.node].gltf_index,
              t.path == GltfPath::kRotation ? "rotation" : "translation"}] = true;
  if (m.animations.empty()) m.animations.emplace_back();
  tinygltf::Animation& anim = m.animations.front();
  // Channels and samplers that stay.
  std::vector<tinygltf::AnimationChannel> channels;
  std::vector<bool> sampler_kept(anim.samplers.size(), false);
  for (const tinygltf::AnimationChannel& c : anim.channels)
    if (!replaced.count({c.target_node, c.target_path})) {
      channels.push_back(c);
      if (c.sampler >= 0 && static_cast<std::size_t>(c.sampler) < sampler_kept.size())
        sampler_kept[static_cast<std::size_t>(c.sampler)] = true;
    }
  std::vector<int> sampler_to(anim.samplers.size(), -1);
  std::vector<tinygltf::AnimationSampler> samplers;
  for (std::size_t i = 0; i < anim.samplers.size(); ++i)
    if (sampler_kept[i]) {
      sampler_to[i] = static_cast<int>(samplers.size());
      samplers.push_back(anim.samplers[i]);
    }
  for (tinygltf::AnimationChannel& c : channels)
    c.sampler = sampler_to[static_cast<std::size_t>(c.sampler)];
  std::vector<bool> dropped_by_sampler(m.accessors.size(), false);
  for (std::size_t i = 0; i < anim.samplers.size(); ++i)
    if (!sampler_kept[i])
      for (int acc : {anim.samplers[i].input, anim.samplers[i].output})
        if (acc >= 0 && static_cast<std::size_t>(acc) < m.accessors.size())
          dropped_by_sampler[static_cast<std::size_t>(acc)] = true;
  anim.channels = channels;
  anim.samplers = samplers;

  // Every accessor reference that stays, to keep those accessors and renumber them.
  std::vector<int*> accessor_refs;
  for (tinygltf::Mesh& mesh : m.meshes)
    for (tinygltf::Primitive& p : mesh.primitives) {
      for (auto& [name, index] : p.attributes) accessor_refs.push_back(&index);
      if (p.indices >= 0) accessor_refs.push_back(&p.indices);
      for (auto& target : p.targets)
        for (auto& [name, index] : target) accessor_refs.push_back(&index);
    }
  for (tinygltf::Skin& skin : m.skins)
    if (skin.inverseBindMatrices >= 0) accessor_refs.push_back(&skin.inverseBindMatrices);
  for (tinygltf::Animation& an : m.animations)
    for (tinygltf::AnimationSampler& sm : an.samplers) {
      accessor_refs.push_back(&sm.input);
      accessor_refs.push_back(&sm.output);
    }
  std::vector<bool> used(m.accessors.size(), false);
  for (int* r : accessor_refs)
    if (*r >= 0 && static_cast<std::size_t>(*r) < used.size())
      used[static_cast<std::size_t>(*r)] = true;
  // An extension may refer to accessors or buffer views by index: then nothing is renumbered.
  const bool extensions = !m.extensionsUsed.empty();
  std::vector<int> accessor_to(m.accessors.size(), -1);
  std::vector<tinygltf::Accessor> accessors;
  for (std::size_t i = 0; i < m.accessors.size(); ++i)
    if (used[i] || !dropped_by_sampler[i] || extensions) {
      accessor_to[i] = static_cast<int>(accessors.size());
      accessors.push_back(m.accessors[i]);
    }
  for (int* r : accessor_refs)
    if (*r >= 0 && static_cast<std::size_t>(*r) < accessor_to.size())
      *r = accessor_to[static_cast<std::size_t>(*r)];
  m.accessors = accessors;

  // Buffer views still referred to, repacked with their bytes into one buffer.
  std::vector<int*> view_refs;
  for (tinygltf::Accessor& acc : m.accessors) {
    if (acc.bufferView >= 0) view_refs.push_back(&acc.bufferView);
    if (acc.sparse.isSparse) {
      view_refs.push_back(&acc.sparse.indices.bufferView);
      view_refs.push_back(&acc.sparse.values.bufferView);
    }
  }
  for (tinygltf::Image& image : m.images)
    if (image.bufferView >= 0) view_refs.push_back(&image.bufferView);
  std::vector<bool> view_used(m.bufferViews.size(), extensions);
  for (int* r : view_refs)
    if (*r >= 0 && static_cast<std::size_t>(*r) < view_used.size())
      view_used[static_cast<std::size_t>(*r)] = true;
  std::vector<unsigned char> data;
  std::vector<int> view_to(m.bufferViews.size(), -1);
  std::vector<tinygltf::BufferView> views;
  for (std::size_t i = 0; i < m.bufferViews.size(); ++i) {
    if (!view_used[i]) continue;
    tinygltf::BufferView v = m.bufferViews[i];
    const std::vector<unsigned char>& from = m.buffers[static_cast<std::size_t>(v.buffer)].data;
    while (data.size() % 16) data.push_back(0);
    const std::size_t at = data.size();
    data.insert(data.end(), from.begin() + static_cast<long>(v.byteOffset),
                from.begin() + static_cast<long>(v.byteOffset + v.byteLength));
    v.buffer = 0;
    v.byteOffset = at;
    view_to[i] = static_cast<int>(views.size());
    views.push_back(v);
  }
  for (int* r : view_refs)
    if (*r >= 0 && static_cast<std::size_t>(*r) < view_to.size())
      *r = view_to[static_cast<std::size_t>(*r)];
  m.bufferViews = views;
  m.buffers.assign(1, tinygltf::Buffer());
  m.buffers[0].data = std::move(data);

  // The new channels.
  ModelBuilder b(&m, false);
  const std::size_t before = m.buffers[0].data.size();
  tinygltf::Animation& out = m.animations.front();
  AddTracks(a, b, &out, a.nodes);
  out.extras = Extras(a.source, a.z_up);
  *animation_bytes = m.buffers[0].data.size() - before;
  return m;
}

std::string Serialize(tinygltf::Model& m, bool binary) {
  tinygltf::TinyGLTF gltf;
  std::ostringstream os;
  if (!gltf.WriteGltfSceneToStream(&m, os, !binary, binary))
    throw IoError("cannot serialize the glTF model");
  return os.str();
}

GltfAnimation Parse(const std::string& bytes, const std::string& path,
                    const std::map<std::string, std::string>* files);

}  // namespace

void WriteGltf(const std::string& path, GltfAnimation* animation, const GltfWriteOptions& options,
               const std::vector<std::string>& inputs,
               const std::function<void(const GltfAnimation&)>& check) {
  RoundToFloat(animation);
  tinygltf::Model m = animation->original
                          ? BuildFromOriginal(*animation, &animation->animation_bytes)
                          : BuildModel(*animation, &animation->animation_bytes);
  CheckNotAnInput(path, inputs);
  if (options.binary || options.embedded) {
    const std::string bytes = Serialize(m, options.binary);
    WriteFileAtomically(path, bytes, inputs, [&](const std::string&) {
      if (check) check(Parse(bytes, path, nullptr));
    });
    return;
  }
  // .gltf with its buffer beside it: serialized with the buffer embedded, then the data: URI
  // replaced by the .bin's name. Both are checked in memory before either file is written.
  const std::string bin_name = fs::path(path).stem().string() + ".bin";
  const std::string bin_path = (fs::path(path).parent_path() / bin_name).string();
  CheckNotAnInput(bin_path, inputs);
  const std::string bin(m.buffers[0].data.begin(), m.buffers[0].data.end());
  std::string json = Serialize(m, false);
  {
    const std::string key = "\"uri\": \"data:application/octet-stream;base64,";
    const std::size_t at = json.find(key);
    if (at == std::string::npos) throw IoError(path + ": cannot place the buffer's URI");
    const std::size_t end = json.find('"', at + key.size());
    json.replace(at, end + 1 - at, "\"uri\": \"" + bin_name + "\"");
  }
  const std::map<std::string, std::string> files{{bin_name, bin}};
  if (check) check(Parse(json, path, &files));
  WriteFileAtomically(bin_path, bin, inputs);
  WriteFileAtomically(path, json, inputs);
}

// --- reading -----------------------------------------------------------------------------------

namespace {

struct Files {
  const std::map<std::string, std::string>* memory = nullptr;  // by URI, instead of the disk
  std::string base;
};

bool FileExists(const std::string& name, void* user) {
  const Files& f = *static_cast<Files*>(user);
  if (f.memory) return f.memory->count(fs::path(name).filename().string()) > 0;
  std::error_code ec;
  return fs::is_regular_file(name, ec);
}
std::string ExpandFilePath(const std::string& name, void*) { return name; }
bool ReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& name,
                   void* user) {
  const Files& f = *static_cast<Files*>(user);
  if (f.memory) {
    const auto it = f.memory->find(fs::path(name).filename().string());
    if (it == f.memory->end()) return *err += "no file " + name, false;
    out->assign(it->second.begin(), it->second.end());
    return true;
  }
  std::ifstream in(name, std::ios::binary);
  if (!in) return *err += "cannot open " + name, false;
  out->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}
bool WriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&,
                    void*) {
  return *err += "keyfit writes no files through tinygltf", false;
}
bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;  // images are not decoded: keyfit reads animations
}

class ModelReader {
 public:
  ModelReader(const tinygltf::Model& m, const std::string& path) : m_(m), path_(path) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw ParseError(path_, 0, 0, where + ": " + what);
  }

  // Accessor `index` as doubles (normalized integers mapped per the spec), `components` each.
  std::vector<double> Read(int index, int type, bool allow_normalized, const std::string& where,
                           std::size_t* count) const {
    const std::string at = where + ": accessor " + std::to_string(index);
    if (index < 0 || static_cast<std::size_t>(index) >= m_.accessors.size())
      Fail(where, "accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(index)];
    if (a.type != type) Fail(at, "wrong type (" + std::to_string(a.type) + ")");
    const int ct = a.componentType;
    const bool is_float = ct == TINYGLTF_COMPONENT_TYPE_FLOAT;
    const bool is_int =
        ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
        ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    if (!is_float && !(allow_normalized && is_int && a.normalized))
      Fail(at, "wrong component type " + std::to_string(ct) +
                   (allow_normalized ? " (float or normalized integer expected)"
                                     : " (float expected)"));
    if (a.sparse.isSparse) Fail(at, "sparse accessors are not supported");
    const std::size_t n = type == TINYGLTF_TYPE_SCALAR ? 1
                          : type == TINYGLTF_TYPE_VEC3 ? 3
                          : type == TINYGLTF_TYPE_VEC4 ? 4
                                                       : 16;
    const std::size_t size =
        is_float                                                                              ? 4
        : ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                                                                                              : 1;
    *count = a.count;
    std::vector<double> out;
    if (a.count == 0) return out;
    if (a.bufferView < 0 || static_cast<std::size_t>(a.bufferView) >= m_.bufferViews.size())
      Fail(at, "buffer view " + std::to_string(a.bufferView) + " does not exist");
    const tinygltf::BufferView& v = m_.bufferViews[static_cast<std::size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= m_.buffers.size())
      Fail(at, "buffer " + std::to_string(v.buffer) + " does not exist");
    const std::vector<unsigned char>& buf = m_.buffers[static_cast<std::size_t>(v.buffer)].data;
    const std::size_t element = n * size;
    const std::size_t stride = v.byteStride ? v.byteStride : element;
    if (stride < element) Fail(at, "byteStride smaller than an element");
    // Every byte read must lie in the view, and the view in the buffer.
    const std::size_t need = a.byteOffset + (a.count - 1) * stride + element;
    if (a.count > buf.size() || need < a.byteOffset || need > v.byteLength ||
        v.byteOffset > buf.size() || v.byteLength > buf.size() - v.byteOffset)
      Fail(at,
           "out of range of its buffer view or buffer (" + std::to_string(buf.size()) + " bytes)");
    out.resize(a.count * n);
    const unsigned char* base = buf.data() + v.byteOffset + a.byteOffset;
    for (std::size_t i = 0; i < a.count; ++i)
      for (std::size_t c = 0; c < n; ++c) {
        const unsigned char* p = base + i * stride + c * size;
        double x = 0;
        switch (ct) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            x = f;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_BYTE: {
            std::int8_t s;
            std::memcpy(&s, p, 1);
            x = std::max(s / 127.0, -1.0);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            x = *p / 255.0;
            break;
          case TINYGLTF_COMPONENT_TYPE_SHORT: {
            std::int16_t s;
            std::memcpy(&s, p, 2);
            x = std::max(s / 32767.0, -1.0);
            break;
          }
          default: {
            std::uint16_t s;
            std::memcpy(&s, p, 2);
            x = s / 65535.0;
          }
        }
        if (!std::isfinite(x)) Fail(at, "element " + std::to_string(i) + " is not finite");
        out[i * n + c] = x;
      }
    return out;
  }

 private:
  const tinygltf::Model& m_;
  std::string path_;
};

double Number(const tinygltf::Value& o, const char* key, double fallback) {
  if (!o.IsObject() || !o.Has(key)) return fallback;
  const tinygltf::Value& v = o.Get(key);
  return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
}
std::string String(const tinygltf::Value& o, const char* key) {
  if (!o.IsObject() || !o.Has(key)) return "";
  const tinygltf::Value& v = o.Get(key);
  return v.IsString() ? v.Get<std::string>() : "";
}

GltfAnimation FromModel(const tinygltf::Model& m, const std::string& path) {
  const ModelReader reader(m, path);
  GltfAnimation out;
  // The default scene's hierarchy, parents first (depth first from each root).
  const std::size_t N = m.nodes.size();
  std::vector<int> parent(N, -1);
  for (std::size_t i = 0; i < N; ++i)
    for (int c : m.nodes[i].children) {
      if (c < 0 || static_cast<std::size_t>(c) >= N)
        reader.Fail("nodes[" + std::to_string(i) + "]",
                    "child " + std::to_string(c) + " does not exist");
      if (parent[static_cast<std::size_t>(c)] >= 0 || static_cast<std::size_t>(c) == i)
        reader.Fail("nodes[" + std::to_string(c) + "]", "has two parents, or is its own");
      parent[static_cast<std::size_t>(c)] = static_cast<int>(i);
    }
  std::vector<int> roots;
  const bool z_up = !m.animations.empty() && m.animations[0].extras.IsObject() &&
                    m.animations[0].extras.Has("keyfit") &&
                    String(m.animations[0].extras.Get("keyfit"), "up") == "z";
  if (!m.scenes.empty()) {
    const std::size_t s =
        m.defaultScene >= 0 && static_cast<std::size_t>(m.defaultScene) < m.scenes.size()
            ? static_cast<std::size_t>(m.defaultScene)
            : 0;
    for (int r : m.scenes[s].nodes) {
      if (r < 0 || static_cast<std::size_t>(r) >= N || parent[static_cast<std::size_t>(r)] >= 0)
        reader.Fail("scenes[" + std::to_string(s) + "]",
                    "node " + std::to_string(r) + " is not a root");
      roots.push_back(r);
    }
    // keyfit's Z-up wrapper: its children are the skeleton's roots.
    if (z_up && roots.size() == 1 && m.nodes[static_cast<std::size_t>(roots[0])].name == kUpNode) {
      const int wrapper = roots[0];
      roots = m.nodes[static_cast<std::size_t>(wrapper)].children;
      for (int r : roots) parent[static_cast<std::size_t>(r)] = -1;
    }
  } else {
    for (std::size_t i = 0; i < N; ++i)
      if (parent[i] < 0) roots.push_back(static_cast<int>(i));
  }
  std::vector<int> order_of(N, -1);
  std::vector<std::pair<int, int>> stack;  // node, parent's position in out.nodes
  for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.push_back({*r, -1});
  while (!stack.empty()) {
    const auto [i, up] = stack.back();
    stack.pop_back();
    const tinygltf::Node& node = m.nodes[static_cast<std::size_t>(i)];
    const std::string where = "nodes[" + std::to_string(i) + "]";
    if (order_of[static_cast<std::size_t>(i)] >= 0)
      reader.Fail(where, "is reached twice (a cycle)");
    GltfNode n;
    n.name = node.name.empty() ? "node" + std::to_string(i) : node.name;
    n.parent = up;
    n.gltf_index = i;
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) reader.Fail(where, "matrix needs 16 numbers");
      Eigen::Matrix4d mat;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) mat(r, c) = node.matrix[static_cast<std::size_t>(c * 4 + r)];
      const Eigen::Matrix3d rs = mat.topLeftCorner<3, 3>();
      const Eigen::Quaterniond q(rs);
      if (!(rs - q.toRotationMatrix()).isZero(1e-5))
        reader.Fail(where, "a matrix with scale or shear is not supported");
      n.translation = {mat(0, 3), mat(1, 3), mat(2, 3)};
      n.rotation = {q.x(), q.y(), q.z(), q.w()};
    }
    if (node.translation.size() == 3)
      n.translation = {node.translation[0], node.translation[1], node.translation[2]};
    if (node.rotation.size() == 4) {
      n.rotation = {node.rotation[0], node.rotation[1], node.rotation[2], node.rotation[3]};
      Normalize4(n.rotation.data());
    }
    for (double s : node.scale)
      if (std::abs(s - 1) > 1e-6) reader.Fail(where, "a scale other than 1 is not supported");
    const std::string suffix = kEndSiteSuffix;
    n.end_site = node.children.empty() && n.name.size() > suffix.size() &&
                 n.name.compare(n.name.size() - suffix.size(), suffix.size(), suffix) == 0;
    order_of[static_cast<std::size_t>(i)] = static_cast<int>(out.nodes.size());
    out.nodes.push_back(n);
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c)
      stack.push_back({*c, order_of[static_cast<std::size_t>(i)]});
  }
  out.z_up = z_up;
  if (m.animations.empty()) return out;
  const tinygltf::Animation& anim = m.animations.front();
  const tinygltf::Value& extras = anim.extras.IsObject() && anim.extras.Has("keyfit")
                                      ? anim.extras.Get("keyfit")
                                      : tinygltf::Value();
  if (extras.IsObject()) {
    out.source.file = String(extras, "source");
    out.source.frame_time_s = Number(extras, "frame_time_s", 0);
    out.source.frame_count =
        static_cast<std::size_t>(std::max(0.0, Number(extras, "frame_count", 0)));
    out.source.start_time_s = Number(extras, "start_time_s", 0);
    out.source.length_unit = String(extras, "length_unit");
    out.source.metres_per_unit = Number(extras, "metres_per_unit", 1);
    if (!(out.source.metres_per_unit > 0) || !std::isfinite(out.source.metres_per_unit))
      reader.Fail("animations[0].extras.keyfit", "metres_per_unit must be a positive number");
    if (Number(extras, "version", 1) > kExtrasVersion)
      reader.Fail("animations[0].extras.keyfit", "written by a newer keyfit");
  }
  std::map<std::pair<int, GltfPath>, bool> seen;
  std::map<int, bool> bytes_counted;
  for (std::size_t ci = 0; ci < anim.channels.size(); ++ci) {
    const tinygltf::AnimationChannel& c = anim.channels[ci];
    const std::string where = "animations[0].channels[" + std::to_string(ci) + "]";
    if (c.target_path == "scale") {
      // Passed through, but forward kinematics has no scale: only a scale of 1 is allowed.
      if (c.sampler >= 0 && static_cast<std::size_t>(c.sampler) < anim.samplers.size()) {
        std::size_t n = 0;
        for (double v : reader.Read(anim.samplers[static_cast<std::size_t>(c.sampler)].output,
                                    TINYGLTF_TYPE_VEC3, false, where + " (scale)", &n))
          if (std::abs(v - 1) > 1e-6) reader.Fail(where, "a scale other than 1 is not supported");
      }
      continue;
    }
    if (c.target_path != "rotation" && c.target_path != "translation") continue;  // weights
    if (c.target_node < 0 || static_cast<std::size_t>(c.target_node) >= N)
      reader.Fail(where, "target node " + std::to_string(c.target_node) + " does not exist");
    if (order_of[static_cast<std::size_t>(c.target_node)] < 0) continue;  // not in the scene
    if (c.sampler < 0 || static_cast<std::size_t>(c.sampler) >= anim.samplers.size())
      reader.Fail(where, "sampler " + std::to_string(c.sampler) + " does not exist");
    const tinygltf::AnimationSampler& s = anim.samplers[static_cast<std::size_t>(c.sampler)];
    GltfTrack t;
    t.node = static_cast<std::size_t>(order_of[static_cast<std::size_t>(c.target_node)]);
    t.path = c.target_path == "rotation" ? GltfPath::kRotation : GltfPath::kTranslation;
    if (!seen.emplace(std::make_pair(static_cast<int>(t.node), t.path), true).second)
      reader.Fail(where, "a second channel for the same node and path");
    const std::string swhere = "animations[0].samplers[" + std::to_string(c.sampler) + "]";
    if (s.interpolation == "LINEAR" || s.interpolation.empty())
      t.interpolation = GltfInterpolation::kLinear;
    else if (s.interpolation == "STEP")
      t.interpolation = GltfInterpolation::kStep;
    else if (s.interpolation == "CUBICSPLINE")
      t.interpolation = GltfInterpolation::kCubicSpline;
    else
      reader.Fail(swhere, "unknown interpolation '" + s.interpolation + "'");
    std::size_t keys = 0, outputs = 0;
    t.times = reader.Read(s.input, TINYGLTF_TYPE_SCALAR, false, swhere + ".input", &keys);
    for (std::size_t k = 1; k < keys; ++k)
      if (!(t.times[k] > t.times[k - 1]))
        reader.Fail(swhere + ".input", "times not increasing at key " + std::to_string(k) + " (" +
                                           std::to_string(t.times[k]) + " s after " +
                                           std::to_string(t.times[k - 1]) + " s)");
    t.values = reader.Read(s.output,
                           t.path == GltfPath::kRotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3,
                           t.path == GltfPath::kRotation, swhere + ".output", &outputs);
    if (outputs != keys * t.elements())
      reader.Fail(swhere + ".output", std::to_string(outputs) + " elements for " +
                                          std::to_string(keys) + " keys (" +
                                          std::to_string(keys * t.elements()) + " expected)");
    for (int a : {s.input, s.output})
      if (bytes_counted.emplace(a, true).second) {
        const tinygltf::Accessor& acc = m.accessors[static_cast<std::size_t>(a)];
        out.animation_bytes +=
            acc.count * tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type)) *
            static_cast<std::size_t>(
                tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType)));
      }
    out.tracks.push_back(std::move(t));
  }
  return out;
}

GltfAnimation Parse(const std::string& bytes, const std::string& path,
                    const std::map<std::string, std::string>* memory) {
  tinygltf::TinyGLTF gltf;
  Files files{memory, fs::path(path).parent_path().string()};
  gltf.SetFsCallbacks({&FileExists, &ExpandFilePath, &ReadWholeFile, &WriteWholeFile, &files});
  gltf.SetImageLoader(&SkipImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const bool binary = bytes.size() >= 4 && bytes.compare(0, 4, "glTF") == 0;
  std::string base = files.base.empty() ? "." : files.base;
  const bool ok = binary ? gltf.LoadBinaryFromMemory(&model, &err, &warn, data,
                                                     static_cast<unsigned>(bytes.size()), base)
                         : gltf.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                                    static_cast<unsigned>(bytes.size()), base);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    for (char& c : err)
      if (c == '\n') c = ';';
    throw ParseError(path, 0, 0,
                     (binary ? "glb: " : "glTF: ") + (err.empty() ? "cannot be read" : err));
  }
  GltfAnimation out = FromModel(model, path);
  out.original = std::make_shared<const tinygltf::Model>(std::move(model));
  return out;
}

}  // namespace

GltfAnimation ParseGltf(const std::string& bytes, const std::string& path) {
  const std::map<std::string, std::string> none;
  return Parse(bytes, path, &none);
}

GltfAnimation ReadGltf(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open the file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(path + ": cannot read the file");
  return Parse(bytes, path, nullptr);
}

}  // namespace keyfit
