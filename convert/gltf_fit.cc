#include "convert/gltf_fit.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "fit/between_frames.h"
#include "fit/error.h"
#include "fit/units.h"
#include "io/error.h"

namespace keyfit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRefitWorldOfExtent = 0.001;  // a glTF refit's default world bound
constexpr double kScaleCapOfLargest = 0.001;   // a scale channel's cap, of its largest value
constexpr double kStepCap = 1e9;               // STEP tracks are kept: their fit is not used

// The path of a channel's track, and the joint (node) it belongs to.
GltfPath PathOf(const ChannelInfo& info) {
  if (QuaternionComponent(info.dof) >= 0) return GltfPath::kRotation;
  if (ScaleAxis(info.dof) >= 0) return GltfPath::kScale;
  if (info.dof == Dof::kOther) return GltfPath::kWeights;
  return GltfPath::kTranslation;
}
std::string NodeOf(const ChannelInfo& info) {
  const std::string suffix = ".weights";
  if (info.dof == Dof::kOther && info.joint.size() > suffix.size() &&
      info.joint.compare(info.joint.size() - suffix.size(), suffix.size(), suffix) == 0)
    return info.joint.substr(0, info.joint.size() - suffix.size());
  return info.joint;
}

// A STEP track without the keys that hold the value of the key before them: the same curve.
GltfTrack WithoutRepeats(const GltfTrack& t) {
  GltfTrack out = t;
  out.times.clear();
  out.values.clear();
  const std::size_t n = t.components();
  for (std::size_t k = 0; k < t.keys(); ++k) {
    const double* v = &t.values[k * n];
    if (k > 0 && k + 1 < t.keys() && std::equal(v, v + n, &t.values[(k - 1) * n])) continue;
    out.times.push_back(t.times[k]);
    out.values.insert(out.values.end(), v, v + n);
  }
  return out;
}

std::size_t Bytes(const std::vector<GltfTrack>& tracks) { return AnimationBytes(tracks); }

constexpr int kFinestQuaternionBits = 16;  // the QUATERNION filter's range: 4 to 16
constexpr int kCoarsestQuaternionBits = 6;
// The EXPONENTIAL filter's: 1 to 24, but meshoptimizer 0.18 wraps a mantissa of 24 bits that
// rounds up to 2^23 (1.0 at 24 bits decodes as -1.0): 23 at most.
constexpr int kFinestMantissaBits = 23;
constexpr int kCoarsestMantissaBits = 4;
// With meshopt, the fit leaves this fraction of every bound to the filters.
constexpr double kFilterRoom = 0.1;
// The checks --quantize spends finding the tracks int8 holds, after the first (all of them).
constexpr int kInt8Tries = 16;

// Marks the tracks as the options write them: LINEAR and STEP rotations as int16 (quantize, or
// meshopt's QUATERNION filter), and with quantize and no meshopt CUBICSPLINE ones whose tangents
// int16 holds (within -1 to 1 per second) and morph weights within -1 to 1 (tangents too), with
// meshopt compressed and (with `filters`) filtered at the finest bits. The fit itself runs
// without the filters (int16 and float32 values, about as fine as the finest filters, and much
// faster to round): they are set after it.
void Mark(std::vector<GltfTrack>* tracks, const GltfFitOptions& o, bool filters = false) {
  for (GltfTrack& t : *tracks) {
    const bool cubic = t.interpolation == GltfInterpolation::kCubicSpline;
    if (t.path == GltfPath::kWeights)
      t.quantized = o.quantize && !o.meshopt && NormalizedHolds(t);
    else
      t.quantized = (o.quantize || (o.meshopt && o.int16_rotations)) &&
                    t.path == GltfPath::kRotation &&
                    (!cubic || (o.quantize && !o.meshopt && NormalizedHolds(t)));
    t.meshopt = o.meshopt;
    t.filter_bits = !o.meshopt || !filters || t.path == GltfPath::kWeights ? 0
                    : t.quantized                                          ? kFinestQuaternionBits
                                                                           : kFinestMantissaBits;
    t.filtered.clear();
    t.int8 = false;
  }
}

// --- three.js's evaluation of quantized rotations ---------------------------------------------
//
// int16 rotations (the QUATERNION filter's, or --quantize's) decode to quaternions unit only to
// about 1e-5. three.js (r187) does not normalize them: QuaternionLinearInterpolant's slerpFlat
// returns the keys as they are and slerps between them without normalizing (it normalizes only
// where it falls back to a lerp), and Object3D's matrix is made of the quaternion as it is (for a
// quaternion of length s, I + s^2 (R - I)). Each such rotation scales what hangs below it a
// little, along every chain: a tenth of a millimetre at a hand. So the tracks are also posed here
// as three.js poses them and every joint's world position held to the world bound.

// A quaternion track at t as three.js r187's interpolants give it (x y z w): before the first key
// and from the last on, and for STEP, a key's value as it is (Interpolant.copySampleValue_, which
// GLTFCubicSplineInterpolant's does not normalize either). Between keys (from a key on): for
// CUBICSPLINE, the cubic normalized (GLTFCubicSplineQuaternionInterpolant); otherwise
// Quaternion.slerpFlat, which lerps and normalizes where the keys' dot product is 0.9995 or more
// and otherwise slerps without normalizing (equal keys stay as they are).
Eigen::Vector4d ThreeQuaternion(const GltfTrack& t, double time) {
  const std::vector<double>& v = t.values;
  const std::size_t e = t.elements(), value_at = e == 3 ? 4 : 0;
  auto at = [&](std::size_t k) {
    const double* q = &v[k * e * 4 + value_at];
    return Eigen::Vector4d(q[0], q[1], q[2], q[3]);
  };
  const std::size_t n = t.keys();
  if (n == 1 || time < t.times.front()) return at(0);
  if (time >= t.times.back()) return at(n - 1);
  if (t.interpolation == GltfInterpolation::kCubicSpline) {
    double out[4];
    t.Evaluate(time, out);  // the cubic, normalized
    return Eigen::Vector4d(out[0], out[1], out[2], out[3]);
  }
  const std::size_t k = static_cast<std::size_t>(
      std::upper_bound(t.times.begin(), t.times.end(), time) - t.times.begin() - 1);
  if (t.interpolation == GltfInterpolation::kStep) return at(k);
  const Eigen::Vector4d q0 = at(k);
  Eigen::Vector4d q1 = at(k + 1);
  if (q0 == q1) return q0;
  const double u = (time - t.times[k]) / (t.times[k + 1] - t.times[k]);
  double dot = q0.dot(q1);
  if (dot < 0) q1 = -q1, dot = -dot;
  if (dot < 0.9995) {
    const double theta = std::acos(dot), sin = std::sin(theta);
    return std::sin((1 - u) * theta) / sin * q0 + std::sin(u * theta) / sin * q1;
  }
  const Eigen::Vector4d lerp = (1 - u) * q0 + u * q1;
  return lerp / lerp.norm();
}

// Per joint, the worst distance (file units) of its world position as three.js poses the
// (rounded) tracks on `nodes` (the motion's nodes, one per joint, then mesh corners) from the
// motion's own, and the time of it; the whole pose when `stop_beyond` > 0 is not passed first
// (otherwise the first joint beyond it ends the count, its distance the one returned). The
// motion's positions from `poses` (PoseSource's, with positions) where given.
std::vector<std::pair<double, double>> ThreeJsDistances(const std::vector<GltfTrack>& rounded,
                                                        const GltfMotion& motion,
                                                        const std::vector<GltfNode>& nodes,
                                                        double stop_beyond = 0,
                                                        const SourcePoses* poses = nullptr) {
  const Samples& s = motion.samples;
  const std::size_t N = nodes.size(), J = motion.rig.joints();
  std::vector<std::pair<double, double>> worst(J, {0.0, 0.0});
  std::vector<const GltfTrack*> track(N * 3, nullptr);
  for (const GltfTrack& t : rounded)
    if (t.node < N && t.path != GltfPath::kWeights && t.keys() > 0)
      track[t.node * 3 + static_cast<std::size_t>(t.path)] = &t;
  PoseScratch scratch(motion.rig);
  std::vector<Eigen::Quaterniond> world_rotation(J);
  std::vector<Eigen::Vector3d> want(J);
  std::vector<Eigen::Affine3d> got(J);
  const double m = motion.metres_per_unit;
  double out[4];
  for (std::size_t f = 0; f < s.frames(); ++f) {
    const double time = s.times_s[f];
    if (poses && poses->position.size() == s.frames() * J)
      std::copy_n(poses->position.begin() + static_cast<long>(f * J), J, want.begin());
    else
      motion.rig.Pose(&s.values[f * s.channels()], scratch, world_rotation.data(), want.data());
    for (std::size_t j = 0; j < J; ++j) {
      const Joint& joint = motion.skeleton.joints[j];
      Eigen::Vector3d t(joint.offset[0] * m, joint.offset[1] * m, joint.offset[2] * m);
      Eigen::Vector3d sc(1, 1, 1);
      Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
      if (j < N) {
        const GltfNode& n = nodes[j];
        t = Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]);
        sc = Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]);
        Eigen::Vector4d q(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]);
        if (const GltfTrack* p = track[j * 3 + static_cast<std::size_t>(GltfPath::kTranslation)])
          p->Evaluate(time, out), t = Eigen::Vector3d(out[0], out[1], out[2]);
        if (const GltfTrack* p = track[j * 3 + static_cast<std::size_t>(GltfPath::kScale)])
          p->Evaluate(time, out), sc = Eigen::Vector3d(out[0], out[1], out[2]);
        if (const GltfTrack* p = track[j * 3 + static_cast<std::size_t>(GltfPath::kRotation)])
          q = ThreeQuaternion(*p, time);
        const double x = q[0], y = q[1], z = q[2], w = q[3];
        r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
      }
      Eigen::Affine3d local = Eigen::Affine3d::Identity();
      local.linear() = r * sc.asDiagonal();
      local.translation() = t;
      got[j] = joint.parent < 0 ? local : got[static_cast<std::size_t>(joint.parent)] * local;
      const double d = (got[j].translation() - want[j] * m).norm() / m;
      if (!(d <= worst[j].first)) worst[j] = {d, time};
      if (stop_beyond > 0 && !(d <= stop_beyond)) return {{d, time}};
    }
  }
  return worst;
}

// Whether a rotation track has a key value whose length is not 1 to float32: int16 rotations, and
// float rotations through the EXPONENTIAL filter with few bits, which three.js poses as they are
// at and beyond the ends, and (LINEAR, STEP) at and between keys.
bool NonUnitRotations(const std::vector<GltfTrack>& tracks) {
  for (const GltfTrack& t : tracks) {
    if (t.path != GltfPath::kRotation) continue;
    const std::size_t e = t.elements(), value_at = e == 3 ? 4 : 0;
    for (std::size_t k = 0; k < t.keys(); ++k) {
      const double* q = &t.values[k * e * 4 + value_at];
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (std::abs(n - 1) > 1e-6) return true;
    }
  }
  return false;
}

// The source's poses for the measures of one fit (PoseSource: up to kMaxKeptSourcePoses
// joint-frames, else none, and each measure poses the source itself); their positions only under
// a world bound.
struct FitPoses {
  FitPoses(const GltfMotion& motion, const SkeletalBounds& bounds)
      : kept(motion.samples.frames() * motion.rig.joints() <= kMaxKeptSourcePoses),
        poses(kept ? PoseSource(motion.samples, motion.rig, bounds.world_distance > 0)
                   : SourcePoses{}) {}
  const SourcePoses* get() const { return kept ? &poses : nullptr; }
  bool kept;
  SourcePoses poses;
};

// Each track's samples kept from one measure of a motion to the next, which then samples only the
// tracks that changed (GltfSampleCache), up to 2^24 values (134 MB) in all; else none.
struct SampleCache {
  explicit SampleCache(const GltfMotion& motion)
      : kept(motion.samples.values.size() <= (std::size_t{1} << 24)) {}
  GltfSampleCache* get() { return kept ? &cache : nullptr; }
  bool kept;
  GltfSampleCache cache;
};

// Whether every joint of the tracks (as written) meets the bounds, and every channel its
// tolerance in `held` (infinity: none); `poses` the source's (FitPoses), or nullptr; `cache`, when
// given, the samples of an earlier measure of the same motion (SampleCache).
bool Within(const std::vector<GltfTrack>& tracks, const GltfMotion& motion,
            const SkeletalBounds& bounds, const std::vector<double>& held, const SourcePoses* poses,
            GltfSampleCache* cache = nullptr) {
  if (bounds.world_distance > 0) {
    std::vector<GltfTrack> rounded = tracks;
    RoundToFloat(&rounded, motion.scene.nodes);
    if (NonUnitRotations(rounded)) {
      const auto beyond =
          ThreeJsDistances(rounded, motion, motion.scene.nodes, bounds.world_distance, poses);
      if (beyond.size() == 1 && beyond[0].first > bounds.world_distance) return false;
    }
  }
  const std::vector<double> v = SampledAsMotion(tracks, motion, cache);
  const Samples& s = motion.samples;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!(std::abs(v[i] - s.values[i]) <= held[i % s.channels()])) return false;
  for (const JointReport& r :
       MeasureJoints(v, s, motion.rig, bounds.joint_angle_deg, bounds.world_distance,
                     bounds.leaf_angle_deg, poses, /*distances=*/bounds.world_distance > 0))
    if (!r.within()) return false;
  return true;
}

// The tolerance each channel is held to apart from the bounds (its cap); infinity for the rest.
std::vector<double> Held(const GltfMotion& motion, const GltfFitOptions& options) {
  const Samples& s = motion.samples;
  std::vector<double> held(s.channels(), kInf);
  for (std::size_t c = 0; c < s.channels(); ++c) {
    if (QuaternionComponent(s.infos[c].dof) >= 0) continue;
    const double cap = options.caps.empty() ? kInf : options.caps[c];
    if (PathOf(s.infos[c]) == GltfPath::kTranslation && !std::isfinite(cap)) {
      if (options.bounds.world_distance > 0) continue;
      held[c] = options.fit.tolerance.position;
      continue;
    }
    if (cap < kStepCap) held[c] = cap;
  }
  return held;
}

// Every how many samples a skeleton's motion's stand-in has a key (SourceTracks): each frame,
// where the points inside are the frames interpolated; each sample, where they are the source's
// own curves'.
std::size_t StandInStep(const GltfMotion& motion) { return motion.curves ? 1 : motion.inside + 1; }

// The stand-in's key times: every StandInStep-th sample's.
std::vector<double> FrameTimes(const GltfMotion& motion) {
  const std::vector<double>& t = motion.samples.times_s;
  const std::size_t step = StandInStep(motion);
  if (step == 1) return t;
  std::vector<double> out(motion.frames());
  for (std::size_t f = 0; f < out.size(); ++f) out[f] = t[f * step];
  return out;
}

// Each track's own source, exact at the samples: a glTF source's track, or a key on every frame
// (LINEAR: as the points inside the frames were interpolated), or on every sample (where those
// are the source's curves').
std::map<std::pair<std::size_t, GltfPath>, GltfTrack> SourceTracks(const GltfMotion& motion,
                                                                   const GltfFitOptions& options) {
  std::map<std::pair<std::size_t, GltfPath>, GltfTrack> out;
  if (motion.from_gltf()) {
    for (const GltfTrack& t : motion.scene.animations[motion.animation].tracks) {
      GltfTrack& s = out[{t.node, t.path}];
      s = t.interpolation == GltfInterpolation::kStep ? WithoutRepeats(t) : t;
      if (options.meshopt) {  // as it would be written: compressed (and filtered)
        std::vector<GltfTrack> one{s};
        Mark(&one, options);
        s = one.front();
      }
    }
    return out;
  }
  const Samples& s = motion.samples;
  const std::vector<double> times = FrameTimes(motion);
  PoseArray poses(times, s.channels());
  for (std::size_t f = 0; f < times.size(); ++f)
    std::copy_n(s.values.begin() + static_cast<long>(f * StandInStep(motion) * s.channels()),
                s.channels(), poses.values().begin() + static_cast<long>(f * s.channels()));
  std::vector<GltfTrack> dense = TracksOf(motion.skeleton, ToKeyframes(poses, s.infos), times,
                                          GltfInterpolation::kLinear, motion.metres_per_unit);
  Mark(&dense, options);
  for (GltfTrack& t : dense) out[{t.node, t.path}] = std::move(t);
  return out;
}

// The tracks a fit's are weighed against: each node and path's own source (SourceTracks), which
// stands in for a fitted track that takes more bytes (or for any, from a STEP source), and their
// bytes as written, each worked out once. A source without a gap or compression, a key on every
// sample, has bytes that follow from its size alone: those sources are built only when one is to
// stand in.
class Sources {
 public:
  Sources(const GltfMotion& motion, const GltfFitOptions& options)
      : motion_(motion), options_(options) {
    const std::vector<double>& v = motion.samples.values;
    sized_ = !motion.from_gltf() && !options.meshopt &&
             std::none_of(v.begin(), v.end(), [](double x) { return std::isnan(x); });
  }

  // The source track to write in place of `t`, or nullptr. `in_rounds`: for the fit's rounds,
  // which measure each fit as written: a source that is exact as written (`sized_`: a key on
  // every frame, float32 alone between it and the samples) stands in only once they are done, so
  // that a joint is loosened by its fit's own error, not by the source's (none).
  const GltfTrack* Instead(const GltfTrack& t, bool in_rounds = false) {
    const std::pair<std::size_t, GltfPath> key{t.node, t.path};
    if (sized_ && in_rounds) return nullptr;
    if (sized_) {
      auto it = bytes_.find(key);
      if (it == bytes_.end()) {
        // A key on every sample, LINEAR, marked as the built source would be.
        std::vector<GltfTrack> shape(1);
        GltfTrack& d = shape[0];
        d.node = t.node;
        d.path = t.path;
        d.interpolation = GltfInterpolation::kLinear;
        d.width = t.width;
        d.times = FrameTimes(motion_);
        d.values.assign(d.times.size() * d.components(), 0.0);
        Mark(&shape, options_);
        it = bytes_.emplace(key, TrackBytes(d)).first;
      }
      if (!(TrackBytes(t) > it->second)) return nullptr;
    }
    if (!built_) {
      tracks_ = SourceTracks(motion_, options_);
      built_ = true;
    }
    const auto it = tracks_.find(key);
    if (it == tracks_.end()) return nullptr;
    const GltfTrack& source = it->second;
    if (source.interpolation == GltfInterpolation::kStep) return &source;
    // A source's CUBICSPLINE track never stands in where straight lines were asked for.
    if (options_.interpolation != GltfInterpolation::kCubicSpline &&
        source.interpolation == GltfInterpolation::kCubicSpline)
      return nullptr;
    auto b = bytes_.find(key);
    if (b == bytes_.end()) b = bytes_.emplace(key, TrackBytes(source)).first;
    return TrackBytes(t) > b->second ? &source : nullptr;
  }

 private:
  const GltfMotion& motion_;
  const GltfFitOptions& options_;
  bool sized_ = false, built_ = false;
  std::map<std::pair<std::size_t, GltfPath>, GltfTrack> tracks_;
  std::map<std::pair<std::size_t, GltfPath>, std::size_t> bytes_;
};

std::vector<GltfTrack> FitOnce(const GltfMotion& motion, const GltfFitOptions& options,
                               const FitPoses& poses) {
  const Samples& s = motion.samples;
  // Channels held to a tolerance are fitted inside it by what the file's float32 values and key
  // times can move them (fit/tolerance.h's LessFloat32Room).
  const std::vector<double> held = Held(motion, options);
  std::vector<double> caps = options.caps;
  if (caps.empty()) caps.assign(s.channels(), kInf);
  for (std::size_t c = 0; c < s.channels(); ++c)
    if (std::isfinite(held[c])) caps[c] = LessFloat32Room(held[c], s, c, /*times=*/true);
  Sources sources(motion, options);
  // The rounds refit some joints and leave the other tracks as they were: each fit's tracks'
  // samples kept for its next round, and for the mix's check below.
  SampleCache cubic_samples(motion), linear_samples(motion);
  auto fit_as = [&](GltfInterpolation interpolation, GltfSampleCache* kept) {
    FitOptions fit = options.fit;
    fit.keys = KeyMode::kPerJoint;  // a sampler's components share key times
    // Cubic keys tried on the frames, the points inside them held within the bounds: about as
    // small a file (0.3% smaller in all on the shared clips), a fit 1.1x to 1.6x as fast
    // (docs/performance.md). Straight lines (FitLinear) place their keys on any sample.
    fit.key_stride = motion.inside + 1;
    if (interpolation == GltfInterpolation::kLinear) fit.tangents = TangentMode::kLinear;
    auto to_gltf = [&](const Clip& clip, bool in_rounds) {
      std::vector<GltfTrack> tracks =
          TracksOf(motion.skeleton, clip, s.times_s, interpolation, motion.metres_per_unit);
      Mark(&tracks, options);
      for (GltfTrack& t : tracks)
        if (const GltfTrack* source = sources.Instead(t, in_rounds)) t = *source;
      return tracks;
    };
    // Under a joint bound alone the rounds measure the fits' own tracks where a source that is
    // exact as written would stand in (Sources::Instead): such a track's joint, within by nothing,
    // was loosened by its source's slack and missed with its own fit for the rounds left. With a
    // world bound the points share channels, and the rounds measure the stand-ins (their slack
    // lets the channels that share the points loosen: 0.7% to 6% fewer bytes there).
    const bool defer_stand_ins = !(options.bounds.world_distance > 0);
    // A motion too long for its tracks' samples to be kept (SampleCache) still samples only the
    // tracks a round changed, into the rounds' own buffer.
    GltfSampleCache in_buffer;
    in_buffer.columns = false;
    GltfSampleCache* rounds = kept ? kept : &in_buffer;
    // The rounds measured each fit as written, and the file is measured once it is written:
    // the fit's own last report (every joint's distances too) is not needed.
    const SkeletalFit result = FitSkeletal(
        s, motion.rig, fit, options.bounds, caps, 3.0,
        [&](const Clip& clip, std::vector<double>* values) {
          SampledAsMotion(to_gltf(clip, defer_stand_ins), motion, rounds, values);
        },
        /*report=*/false, poses.get());
    return to_gltf(result.clip, /*in_rounds=*/false);
  };
  std::vector<GltfTrack> out = fit_as(options.interpolation, cubic_samples.get());
  if (options.interpolation == GltfInterpolation::kCubicSpline && options.mix_linear) {
    // Straight lines are cheaper per key (one value, no tangents): where a track fitted with
    // them takes fewer bytes, use it, if the mix as written still meets every bound; else the
    // smaller of the two whole fits.
    const std::vector<GltfTrack> linear = fit_as(GltfInterpolation::kLinear, linear_samples.get());
    std::vector<GltfTrack> mix = out;
    for (std::size_t k = 0; k < mix.size() && k < linear.size(); ++k)
      if (TrackBytes(linear[k]) < TrackBytes(mix[k])) {
        mix[k] = linear[k];
        // Its samples as the straight-line fit's rounds last took them (a track that differs
        // from what an entry holds is sampled again).
        if (cubic_samples.kept) {
          auto it = linear_samples.cache.entries.find({linear[k].node, linear[k].path});
          if (it != linear_samples.cache.entries.end())
            cubic_samples.cache.entries[it->first] = std::move(it->second);
        }
      }
    if (Bytes(mix) < Bytes(out) &&
        Within(mix, motion, options.bounds, held, poses.get(), cubic_samples.get()))
      out = std::move(mix);
    else if (Bytes(linear) < Bytes(out))
      out = linear;
  }
  return out;
}

// The largest absolute value of channel c.
double Largest(const Samples& s, std::size_t c) {
  double m = 0;
  for (std::size_t f = 0; f < s.frames(); ++f) m = std::max(m, std::fabs(s.at(f, c)));
  return m;
}

std::string MeasuredAt(const GltfMotion& motion) {
  if (!motion.from_gltf())
    return fmt::format(
        "{} times from {:g} to {:g} s: every frame and {} points inside every frame span, {}",
        motion.samples.frames(), motion.samples.times_s.front(), motion.samples.times_s.back(),
        motion.inside,
        motion.curves ? "against the source's own curves there"
                      : "as a player interpolates the frames (each rotation slerped, the rest "
                        "straight)");
  return fmt::format(
      "{} times from {:g} to {:g} s: every key of the source, 3 points inside every source span "
      "and every 1/120 s",
      motion.samples.frames(), motion.samples.times_s.front(), motion.samples.times_s.back());
}

}  // namespace

std::size_t PointsInsideFrames(double frame_time_s, double per_second, std::size_t at_least) {
  if (!(frame_time_s > 0) || !std::isfinite(frame_time_s)) return at_least;
  // A frame time as a file writes it (0.0416667 for 24 fps) is a little off 1 / fps.
  const double per_span = std::ceil(frame_time_s * per_second - 1e-4);
  return per_span > 64 ? std::max<std::size_t>(63, at_least)
                       : std::max(at_least, static_cast<std::size_t>(per_span) - 1);
}

GltfMotion ToGltfMotion(const Rig& rig, const Samples& samples, double metres_per_unit,
                        std::size_t inside, const Samples* curves) {
  GltfMotion m;
  std::vector<ChannelInfo> infos;
  std::vector<double> at_frames;
  ToQuaternionSkeleton(rig, samples.values.data(), samples.frames(), samples.channels(),
                       &m.skeleton, &infos, &at_frames);
  m.samples.infos = std::move(infos);
  m.rig = Rig(m.skeleton, m.samples.infos);
  m.scene.nodes = GltfNodesOf(m.skeleton, metres_per_unit);
  m.animation = 0;  // scene.animations is empty: not a glTF source
  m.metres_per_unit = metres_per_unit;
  m.frame_time_s = samples.frame_time_s;
  const std::size_t frames = samples.frames();
  if (inside == 0 || frames < 2) {
    m.samples.values = std::move(at_frames);
    m.samples.times_s = samples.times_s;
    m.samples.frame_time_s = samples.frame_time_s;
    return m;
  }
  m.inside = inside;
  const std::size_t C = m.samples.channels(), step = inside + 1;
  const std::size_t n = (frames - 1) * step + 1;
  m.samples.times_s.resize(n);
  m.samples.values.assign(n * C, std::numeric_limits<double>::quiet_NaN());
  std::vector<char> in_quaternion(C, 0);
  for (std::size_t j = 0; j < m.rig.joints(); ++j)
    for (int q : m.rig.binding(j).quaternion)
      if (q >= 0) in_quaternion[static_cast<std::size_t>(q)] = 1;
  // The source's own curves between the frames, in the motion's channels.
  std::vector<double> from_curves;
  if (curves) {
    if (curves->frames() < n || curves->channels() != samples.channels())
      throw InvalidArgument("the source between its frames has " +
                            std::to_string(curves->frames()) + " samples of " +
                            std::to_string(curves->channels()) + " channels, not " +
                            std::to_string(n) + " of " + std::to_string(samples.channels()));
    Skeleton skeleton;
    std::vector<ChannelInfo> curve_infos;
    ToQuaternionSkeleton(rig, curves->values.data(), n, curves->channels(), &skeleton, &curve_infos,
                         &from_curves);
    m.curves = true;
  }
  for (std::size_t f = 0; f < frames; ++f) {
    m.samples.times_s[f * step] = samples.times_s[f];
    std::copy_n(at_frames.begin() + static_cast<long>(f * C), C,
                m.samples.values.begin() + static_cast<long>(f * step * C));
  }
  for (std::size_t f = 0; f + 1 < frames; ++f) {
    const double t0 = samples.times_s[f], t1 = samples.times_s[f + 1];
    const double* a = at_frames.data() + f * C;
    const double* b = a + C;
    for (std::size_t k = 1; k <= inside; ++k) {
      const double u = static_cast<double>(k) / static_cast<double>(step);
      const std::size_t i = f * step + k;
      m.samples.times_s[i] = t0 + u * (t1 - t0);
      double* out = m.samples.values.data() + i * C;
      if (curves) {
        // The curves' values where neither frame is a gap, each quaternion the sign nearest the
        // first frame's.
        const double* v = from_curves.data() + i * C;
        for (std::size_t c = 0; c < C; ++c)
          if (!in_quaternion[c] && !std::isnan(a[c] + b[c])) out[c] = v[c];
        for (std::size_t j = 0; j < m.rig.joints(); ++j) {
          const JointBinding& jb = m.rig.binding(j);
          if (!jb.has_quaternion()) continue;
          double dot = 0, sum = 0;
          for (int q : jb.quaternion) {
            const std::size_t c = static_cast<std::size_t>(q);
            dot += v[c] * a[c];
            sum += a[c] + b[c];
          }
          if (std::isnan(sum)) continue;  // a gap
          for (int q : jb.quaternion) {
            const std::size_t c = static_cast<std::size_t>(q);
            out[c] = dot < 0 ? -v[c] : v[c];
          }
        }
        continue;
      }
      for (std::size_t c = 0; c < C; ++c)
        if (!in_quaternion[c]) out[c] = a[c] + u * (b[c] - a[c]);  // NaN from a gap at either
      for (std::size_t j = 0; j < m.rig.joints(); ++j) {
        const JointBinding& jb = m.rig.binding(j);
        if (!jb.has_quaternion()) continue;
        const auto q = [&](const double* v) {
          return Eigen::Quaterniond(v[jb.quaternion[0]], v[jb.quaternion[1]], v[jb.quaternion[2]],
                                    v[jb.quaternion[3]]);
        };
        const Eigen::Quaterniond qa = q(a), qb = q(b);
        if (!std::isfinite(qa.coeffs().sum() + qb.coeffs().sum())) continue;  // a gap
        // As glTF and three.js interpolate: the shorter way (the samples' signs are continuous).
        const Eigen::Quaterniond s = qa.slerp(u, qb).normalized();
        out[jb.quaternion[0]] = s.w();
        out[jb.quaternion[1]] = s.x();
        out[jb.quaternion[2]] = s.y();
        out[jb.quaternion[3]] = s.z();
      }
    }
  }
  return m;
}

GltfMotion GltfRefitMotion(const GltfScene& scene, std::size_t animation, double frame_time_s) {
  GltfMotion m;
  m.scene = scene;
  m.animation = animation;
  m.metres_per_unit = 1;  // the file's own lengths: metres
  GltfAnimation& a = m.scene.animations[animation];
  a.source.metres_per_unit = 1;
  std::vector<double> times = MeasureTimes(a);
  if (times.empty()) throw InvalidArgument("animation '" + a.name + "' has no keys");
  if (frame_time_s > 0) {
    const std::size_t n = FrameCount(times.front(), times.back(), frame_time_s);
    if (n > kMaxMeasureTimes - std::min(times.size(), kMaxMeasureTimes))
      throw UnsupportedError(fmt::format(
          "animation '{}': unsupported: {} frames at {:g} s a frame and {} times of its own: "
          "more than the {} times keyfit measures (a longer frame time, --fps, takes fewer)",
          a.name, n, frame_time_s, times.size(), kMaxMeasureTimes));
    for (std::size_t f = 0; f < n; ++f)
      times.push_back(times.front() + static_cast<double>(f) * frame_time_s);
    std::sort(times.begin(), times.end());
    std::vector<double> merged;
    for (double t : times)
      if (merged.empty() || t - merged.back() >= kSameTimeS) merged.push_back(t);
    times = std::move(merged);
  }
  m.skeleton = SkeletonOf(m.scene, a, &m.samples.infos, true);
  m.samples.times_s = times;
  m.samples.values = SampleGltf(m.scene, a, times);
  m.rig = Rig(m.skeleton, m.samples.infos);
  return m;
}

std::vector<double> SampledAsMotion(std::vector<GltfTrack> tracks, const GltfMotion& motion,
                                    GltfSampleCache* cache) {
  std::vector<double> out;
  SampledAsMotion(std::move(tracks), motion, cache, &out);
  return out;
}

void SampledAsMotion(std::vector<GltfTrack> tracks, const GltfMotion& motion,
                     GltfSampleCache* cache, std::vector<double>* out) {
  RoundToFloat(&tracks, motion.scene.nodes);
  GltfAnimation a;
  a.tracks = std::move(tracks);
  a.source.metres_per_unit = motion.metres_per_unit;
  std::vector<ChannelInfo> infos;
  SkeletonOf(motion.scene, a, &infos);
  std::map<std::string, std::size_t> at;
  for (std::size_t c = 0; c < infos.size(); ++c) at[infos[c].name] = c;
  const Samples& s = motion.samples;
  std::vector<std::size_t> from(s.channels());
  for (std::size_t c = 0; c < s.channels(); ++c) {
    const auto it = at.find(s.infos[c].name);
    if (it == at.end()) throw InvalidArgument("no track holds channel '" + s.infos[c].name + "'");
    from[c] = it->second;
  }
  // Straight into `out` where the tracks' channels are the motion's, in its order.
  bool same = infos.size() == s.channels();
  for (std::size_t c = 0; c < s.channels() && same; ++c) same = from[c] == c;
  if (same) {
    SampleGltf(motion.scene, a, s.times_s, false, cache, out);
    return;
  }
  const std::vector<double> v = SampleGltf(motion.scene, a, s.times_s, false, cache);
  out->resize(s.values.size());
  for (std::size_t f = 0; f < s.frames(); ++f)
    for (std::size_t c = 0; c < s.channels(); ++c)
      (*out)[f * s.channels() + c] = v[f * infos.size() + from[c]];
}

namespace {

// The options with every bound and cap less the filters' room.
GltfFitOptions LessFilterRoom(const GltfFitOptions& options) {
  GltfFitOptions o = options;
  const double keep = 1 - kFilterRoom;
  o.bounds.joint_angle_deg *= keep;
  o.bounds.world_distance *= keep;
  o.bounds.leaf_angle_deg *= keep;
  for (double& c : o.caps)
    if (std::isfinite(c) && c < kStepCap) c *= keep;
  o.fit.tolerance.position *= keep;
  return o;
}

// Lowers the meshopt filters' bits while the tracks still meet the bounds and get smaller: for
// each kind (QUATERNION, EXPONENTIAL) the fewest bits all its tracks can take (bisection), then
// for each track, largest first, one or two bits fewer. False (the tracks as they were) when even
// the finest bits miss a bound. `cache`: a SampleCache's, or nullptr.
bool LowerFilterBits(std::vector<GltfTrack>* tracks, const GltfMotion& motion,
                     const SkeletalBounds& bounds, const std::vector<double>& held,
                     const SourcePoses* poses, GltfSampleCache* cache) {
  const std::vector<GltfTrack> unrounded = *tracks;
  // Each try changes some tracks' bits: the others' samples are kept from try to try (`cache`).
  auto within = [&](const std::vector<GltfTrack>& t) {
    return Within(t, motion, bounds, held, poses, cache);
  };
  auto filtered = [](const GltfTrack& t) { return t.meshopt && t.filter_bits > 0; };
  // Each track as written with some bits, rounded once (RoundToFloat keeps a rounded track).
  std::map<std::pair<std::size_t, int>, GltfTrack> rounded;
  auto with = [&](const std::vector<int>& bits) {
    std::vector<GltfTrack> out(unrounded.size());
    for (std::size_t k = 0; k < out.size(); ++k) {
      auto [it, fresh] = rounded.emplace(std::make_pair(k, bits[k]), unrounded[k]);
      if (fresh) {
        it->second.filter_bits = bits[k];
        std::vector<GltfTrack> one{it->second};
        RoundToFloat(&one, motion.scene.nodes);
        it->second = std::move(one.front());
      }
      out[k] = it->second;
    }
    return out;
  };
  std::vector<int> bits(tracks->size());
  for (std::size_t k = 0; k < bits.size(); ++k) bits[k] = (*tracks)[k].filter_bits;
  if (!within(with(bits))) return false;
  for (const bool quaternion : {true, false}) {
    int lo = quaternion ? kCoarsestQuaternionBits : kCoarsestMantissaBits;
    int hi = quaternion ? kFinestQuaternionBits : kFinestMantissaBits;  // meets the bounds
    auto of_kind = [&](int b) {
      std::vector<int> v = bits;
      for (std::size_t k = 0; k < v.size(); ++k)
        if (filtered(unrounded[k]) && unrounded[k].quantized == quaternion) v[k] = b;
      return v;
    };
    while (lo < hi) {
      const int mid = (lo + hi) / 2;
      if (within(with(of_kind(mid))))
        hi = mid;
      else
        lo = mid + 1;
    }
    bits = of_kind(hi);
  }
  std::vector<std::size_t> order;
  for (std::size_t k = 0; k < tracks->size(); ++k)
    if (filtered(unrounded[k])) order.push_back(k);
  std::vector<GltfTrack> now = with(bits);
  std::vector<std::size_t> bytes(now.size());
  for (std::size_t k = 0; k < now.size(); ++k) bytes[k] = TrackBytes(now[k]);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return bytes[a] > bytes[b]; });
  for (std::size_t k : order)
    for (const int less : {2, 1}) {
      const int lowest = unrounded[k].quantized ? 4 : 1;
      if (bits[k] - less < lowest) continue;
      std::vector<int> v = bits;
      v[k] -= less;
      const std::vector<GltfTrack> next = with(v);
      const std::size_t b = TrackBytes(next[k]);
      if (b >= bytes[k] || !within(next)) continue;
      bits = v;
      bytes[k] = b;
      break;
    }
  *tracks = with(bits);
  return true;
}

// Writes quantized tracks as int8 where the tracks still meet the bounds: morph weights, and
// rotations under a world bound only (int8 quaternions are unit only to a few 1e-3, and three.js,
// which does not normalize them, then stretches what hangs below by up to about 0.7%, which
// Within measures as three.js poses it only there). All at once; else in an order (weights first,
// then rotations by the chain that hangs below the track's node, shortest first: an int8 step
// moves least there; then larger tracks first), the longest run of that order the tracks still
// meet the bounds with (bisection), the track after it left int16, and so on while tries are
// left: about log2(tracks) checks a run, not a check a track. `cache`: a SampleCache's, or
// nullptr.
void LowerToInt8(std::vector<GltfTrack>* tracks, const GltfMotion& motion,
                 const SkeletalBounds& bounds, const std::vector<double>& held,
                 const SourcePoses* poses, GltfSampleCache* cache) {
  const bool world = bounds.world_distance > 0;
  std::vector<std::size_t> rest;
  for (std::size_t k = 0; k < tracks->size(); ++k) {
    const GltfTrack& t = (*tracks)[k];
    if (t.quantized && !t.meshopt && (world || t.path == GltfPath::kWeights)) rest.push_back(k);
  }
  if (rest.empty()) return;
  // The longest chain below each node (rest lengths, nodes after their parents).
  const std::vector<GltfNode>& nodes = motion.scene.nodes;
  std::vector<double> below(nodes.size(), 0);
  for (std::size_t n = nodes.size(); n-- > 0;) {
    const int p = nodes[n].parent;
    if (p < 0 || static_cast<std::size_t>(p) >= n) continue;
    const auto& t = nodes[n].translation;
    below[static_cast<std::size_t>(p)] =
        std::max(below[static_cast<std::size_t>(p)],
                 below[n] + std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]));
  }
  std::vector<std::size_t> bytes(tracks->size());
  for (std::size_t k : rest) bytes[k] = TrackBytes((*tracks)[k]);
  auto lever = [&](std::size_t k) {
    const std::size_t n = (*tracks)[k].node;
    if ((*tracks)[k].path == GltfPath::kWeights) return -1.0;
    return n < below.size() ? below[n] : 0.0;
  };
  std::stable_sort(rest.begin(), rest.end(), [&](std::size_t a, std::size_t b) {
    return lever(a) != lever(b) ? lever(a) < lever(b) : bytes[a] > bytes[b];
  });
  // Whether the tracks meet the bounds with the first `n` of `rest` int8 too.
  std::vector<GltfTrack> now = *tracks;
  auto with = [&](std::size_t n) {
    std::vector<GltfTrack> t = now;
    for (std::size_t i = 0; i < n; ++i) t[rest[i]].int8 = true;
    return t;
  };
  int tries = kInt8Tries;
  if (Within(with(rest.size()), motion, bounds, held, poses, cache)) {
    *tracks = with(rest.size());
    return;
  }
  std::size_t fails = rest.size();  // the first `fails` of rest miss a bound
  while (tries > 0) {
    std::size_t meets = 0;
    while (fails - meets > 1 && tries > 0) {
      const std::size_t mid = (meets + fails) / 2;
      --tries;
      if (Within(with(mid), motion, bounds, held, poses, cache))
        meets = mid;
      else
        fails = mid;
    }
    now = with(meets);
    if (fails - meets > 1) break;  // out of tries inside a run
    // rest[meets] is the track that took them over: it stays int16; the tracks after it next.
    rest.erase(rest.begin(), rest.begin() + static_cast<long>(meets) + 1);
    if (rest.empty() || tries-- <= 0) break;
    if (Within(with(rest.size()), motion, bounds, held, poses, cache)) {
      now = with(rest.size());
      break;
    }
    fails = rest.size();
  }
  *tracks = std::move(now);
}

}  // namespace

std::vector<GltfTrack> FitGltf(const GltfMotion& motion, const GltfFitOptions& options,
                               std::string* note) {
  const std::vector<double> held = Held(motion, options);
  // The source's poses, once for every fit and measure below (the bounds only scale between
  // them: their positions are wanted or not alike).
  const FitPoses poses(motion, options.bounds);
  SampleCache checks(motion);  // the tracks' samples from check to check below
  GltfFitOptions used = options;
  std::vector<GltfTrack> out = FitOnce(motion, used.meshopt ? LessFilterRoom(used) : used, poses);
  const bool int16 = options.quantize || (options.meshopt && options.int16_rotations);
  if (int16 && !Within(out, motion, options.bounds, held, poses.get(), checks.get())) {
    // int16 steps (up to about 0.004 degrees a joint) can be more than a tight bound allows.
    used.quantize = false;
    used.int16_rotations = false;
    out = FitOnce(motion, used.meshopt ? LessFilterRoom(used) : used, poses);
    if (note)
      *note = options.meshopt ? "--compress meshopt: int16 rotations cannot meet these bounds; "
                                "rotations written as float32 through the EXPONENTIAL filter"
                              : "--quantize: int16 rotations and weights cannot meet these bounds; "
                                "written as float32";
  }
  if (used.meshopt && !Within(out, motion, options.bounds, held, poses.get(), checks.get())) {
    used.meshopt = false;
    out = FitOnce(motion, used, poses);
    if (note)
      *note = "--compress meshopt: the bounds cannot be met compressed; written uncompressed";
  }
  if (used.quantize && !used.meshopt)
    LowerToInt8(&out, motion, options.bounds, held, poses.get(), checks.get());
  if (used.meshopt) {
    // The filters at their finest, lowered; or, when even the finest miss a bound, none (the
    // codec alone: the values the fit measured).
    Mark(&out, used, /*filters=*/true);
    if (!LowerFilterBits(&out, motion, options.bounds, held, poses.get(), checks.get()))
      Mark(&out, used, /*filters=*/false);
  }
  return out;
}

void FoldStillTracks(std::vector<GltfTrack>* tracks, std::vector<GltfNode>* nodes, bool own_nodes) {
  std::vector<GltfTrack> rounded = *tracks;
  RoundToFloat(&rounded, *nodes);
  std::vector<GltfTrack> kept;
  for (std::size_t k = 0; k < tracks->size(); ++k) {
    const GltfTrack& t = rounded[k];
    const bool still = t.keys() == 1 && t.path != GltfPath::kWeights && t.node < nodes->size();
    if (!still) {
      kept.push_back((*tracks)[k]);
      continue;
    }
    GltfNode& n = (*nodes)[t.node];
    // The value alone (a one-key CUBICSPLINE track holds in-tangent, value, out-tangent).
    const std::size_t c = t.components();
    const double* v = &t.values[t.interpolation == GltfInterpolation::kCubicSpline ? c : 0];
    std::array<double, 4> value{v[0], v[1], v[2], c == 4 ? v[3] : 0.0};
    if (t.path == GltfPath::kRotation) {  // a node's rotation is a unit quaternion
      const double len = std::sqrt(value[0] * value[0] + value[1] * value[1] + value[2] * value[2] +
                                   value[3] * value[3]);
      for (double& x : value) x = static_cast<double>(static_cast<float>(x / len));
    }
    double* rest = t.path == GltfPath::kRotation      ? n.rotation.data()
                   : t.path == GltfPath::kTranslation ? n.translation.data()
                                                      : n.scale.data();
    const bool same = std::equal(
        value.begin(), value.begin() + static_cast<long>(c), rest,
        [](double a, double b) { return static_cast<float>(a) == static_cast<float>(b); });
    if (!same && !own_nodes) {
      kept.push_back((*tracks)[k]);
      continue;
    }
    if (own_nodes) std::copy(value.begin(), value.begin() + static_cast<long>(c), rest);
  }
  *tracks = std::move(kept);
}

FitReport MeasureGltf(const GltfAnimation& animation, const GltfScene& scene,
                      const GltfMotion& motion, const std::vector<double>& tolerances,
                      const SkeletalBounds& bounds) {
  GltfAnimation a = animation;
  a.source.metres_per_unit = motion.metres_per_unit;
  std::vector<ChannelInfo> infos;
  SkeletonOf(scene, a, &infos);
  std::map<std::string, std::size_t> at;
  for (std::size_t c = 0; c < infos.size(); ++c) at[infos[c].name] = c;
  const Samples& s = motion.samples;
  // A path no track drives (FoldStillTracks folded it into the node) holds the node's rest value.
  const bool every_path = std::any_of(s.infos.begin(), s.infos.end(),
                                      [&](const ChannelInfo& i) { return !at.count(i.name); });
  if (every_path) {
    SkeletonOf(scene, a, &infos, false, true);
    at.clear();
    for (std::size_t c = 0; c < infos.size(); ++c) at[infos[c].name] = c;
  }
  const std::vector<double> v = SampleGltf(scene, a, s.times_s, every_path);
  std::vector<double> values(s.values.size());
  for (std::size_t c = 0; c < s.channels(); ++c) {
    const auto it = at.find(s.infos[c].name);
    if (it == at.end()) throw InvalidArgument("the glTF has no channel '" + s.infos[c].name + "'");
    for (std::size_t f = 0; f < s.frames(); ++f)
      values[f * s.channels() + c] = v[f * infos.size() + it->second];
  }
  // Sign as the source's: a quaternion and its negation are the same rotation.
  for (std::size_t j = 0; j < motion.rig.joints(); ++j) {
    const JointBinding& b = motion.rig.binding(j);
    if (!b.has_quaternion()) continue;
    for (std::size_t f = 0; f < s.frames(); ++f) {
      double dot = 0;
      for (int q : b.quaternion)
        dot += values[f * s.channels() + static_cast<std::size_t>(q)] *
               s.at(f, static_cast<std::size_t>(q));
      if (dot < 0)
        for (int q : b.quaternion) values[f * s.channels() + static_cast<std::size_t>(q)] *= -1;
    }
  }
  FitReport report = MeasureFit(values, s, tolerances);
  // Keys as the file has them: each channel counts its track's keys.
  const std::vector<std::string> names = JointNames(scene);
  std::map<std::pair<std::string, GltfPath>, std::size_t> keys;
  for (const GltfTrack& t : a.tracks) keys[{names[t.node], t.path}] = t.keys();
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    const auto it = keys.find({NodeOf(s.infos[c]), PathOf(s.infos[c])});
    ChannelReport& r = report.channels[c];
    r.keys = it == keys.end() ? 0 : it->second;
    r.spans = r.keys > 1 ? r.keys - 1 : 1;
  }
  report.joints = MeasureJoints(values, s, motion.rig, bounds.joint_angle_deg,
                                bounds.world_distance, bounds.leaf_angle_deg);
  // int16 rotations: the distance is the larger of the specification's evaluation and
  // three.js's (which does not normalize them).
  if (NonUnitRotations(a.tracks) && scene.nodes.size() == motion.scene.nodes.size()) {
    const auto three = ThreeJsDistances(a.tracks, motion, scene.nodes);
    for (std::size_t j = 0; j < report.joints.size() && j < three.size(); ++j)
      if (three[j].first > report.joints[j].max_distance) {
        report.joints[j].max_distance = three[j].first;
        report.joints[j].max_distance_time_s = three[j].second;
      }
  }
  // A skeleton's motion measured inside its frames too: the frames and samples are the source's.
  CountFrames(s, motion.inside, &report);
  return report;
}

FitReport MeasureGltfAgainst(const GltfMotion& motion, const std::vector<double>& tolerances,
                             const SkeletalBounds& bounds, const GltfScene& other,
                             std::size_t other_animation) {
  const Samples& s = motion.samples;
  const GltfAnimation& src = motion.scene.animations[motion.animation];
  GltfAnimation b = other.animations.at(other_animation);
  b.source.metres_per_unit = 1;
  // Both files' whole state at the motion's times, each on its own nodes.
  std::vector<ChannelInfo> infos_a, infos_b;
  const Skeleton ska = SkeletonOf(motion.scene, src, &infos_a, true, true);
  const Skeleton skb = SkeletonOf(other, b, &infos_b, true, true);
  const std::vector<double> va = SampleGltf(motion.scene, src, s.times_s, true);
  const std::vector<double> vb = SampleGltf(other, b, s.times_s, true);
  const Rig rig_a(ska, infos_a), rig_b(skb, infos_b);
  // Joints matched by name (a corner by its node's name and its own).
  auto key = [](const Skeleton& sk, std::size_t j) {
    const Joint& joint = sk.joints[j];
    return joint.end_site && joint.parent >= 0
               ? sk.joints[static_cast<std::size_t>(joint.parent)].name + "/" + joint.name
               : joint.name;
  };
  std::map<std::string, std::size_t> in_b;
  for (std::size_t j = 0; j < skb.joints.size(); ++j) in_b[key(skb, j)] = j;
  std::vector<std::size_t> match(ska.joints.size());
  for (std::size_t j = 0; j < ska.joints.size(); ++j) {
    const auto it = in_b.find(key(ska, j));
    if (it == in_b.end()) throw InvalidArgument("the glTF has no node '" + key(ska, j) + "'");
    match[j] = it->second;
  }
  // The motion's channels, from the other file's state.
  std::map<std::string, std::size_t> at_b;
  for (std::size_t c = 0; c < infos_b.size(); ++c) at_b[infos_b[c].name] = c;
  std::vector<double> values(s.values.size());
  for (std::size_t c = 0; c < s.channels(); ++c) {
    const auto it = at_b.find(s.infos[c].name);
    if (it == at_b.end())
      throw InvalidArgument("the glTF has no channel '" + s.infos[c].name + "'");
    for (std::size_t f = 0; f < s.frames(); ++f)
      values[f * s.channels() + c] = vb[f * infos_b.size() + it->second];
  }
  for (std::size_t j = 0; j < motion.rig.joints(); ++j) {
    const JointBinding& jb = motion.rig.binding(j);
    if (!jb.has_quaternion()) continue;
    for (std::size_t f = 0; f < s.frames(); ++f) {
      double dot = 0;
      for (int q : jb.quaternion)
        dot += values[f * s.channels() + static_cast<std::size_t>(q)] *
               s.at(f, static_cast<std::size_t>(q));
      if (dot < 0)
        for (int q : jb.quaternion) values[f * s.channels() + static_cast<std::size_t>(q)] *= -1;
    }
  }
  FitReport report = MeasureFit(values, s, tolerances);
  const std::vector<std::string> names = JointNames(other);
  std::map<std::pair<std::string, GltfPath>, std::size_t> keys;
  for (const GltfTrack& t : b.tracks) keys[{names[t.node], t.path}] = t.keys();
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    const auto it = keys.find({NodeOf(s.infos[c]), PathOf(s.infos[c])});
    ChannelReport& r = report.channels[c];
    r.keys = it == keys.end() ? 0 : it->second;
    r.spans = r.keys > 1 ? r.keys - 1 : 1;
  }
  // Joints: which are bounded, as the motion's own measure says; the errors, from both poses.
  report.joints = MeasureJoints(s.values, s, motion.rig, bounds.joint_angle_deg,
                                bounds.world_distance, bounds.leaf_angle_deg);
  PoseScratch scratch_a(rig_a), scratch_b(rig_b);
  const std::size_t JA = rig_a.joints(), JB = rig_b.joints();
  std::vector<Eigen::Quaterniond> ra(JA), rb(JB), la(JA), lb(JB);
  std::vector<Eigen::Vector3d> pa(JA), pb(JB);
  for (std::size_t f = 0; f < s.frames(); ++f) {
    rig_a.Pose(va.data() + f * infos_a.size(), scratch_a, ra.data(), pa.data(), la.data());
    rig_b.Pose(vb.data() + f * infos_b.size(), scratch_b, rb.data(), pb.data(), lb.data());
    for (std::size_t j = 0; j < JA && j < report.joints.size(); ++j) {
      JointReport& r = report.joints[j];
      const double d = (pb[match[j]] - pa[j]).norm();
      if (!(d <= r.max_distance)) {
        r.max_distance = std::isnan(d) ? kInf : d;
        r.max_distance_time_s = s.times_s[f];
      }
      if (!ska.joints[j].end_site) {
        const double a = AngleBetweenDeg(la[j], lb[match[j]]);
        if (!(a <= r.max_angle_deg)) {
          r.max_angle_deg = std::isnan(a) ? kInf : a;
          r.max_angle_time_s = s.times_s[f];
        }
        r.rotates = true;
      }
    }
  }
  return report;
}

std::size_t DenseGltfBytes(const std::vector<GltfTrack>& tracks, std::size_t frames) {
  std::size_t bytes = frames * 4;
  for (const GltfTrack& t : tracks) bytes += frames * t.components() * 4;
  return bytes;
}

GltfPlan PlanGltf(const PreparedFile& file, const ToleranceArgs& args, double metres_per_unit,
                  const Resample& resample) {
  if (!file.rig)
    throw UsageError("glTF output needs a skeleton: give one with --skeleton FILE.bvh");
  if (!args.overrides.empty())
    throw UsageError(
        "--tolerance PATTERN=VALUE names Euler channels; glTF output is held to "
        "--rotation-tolerance (each joint's angle), --position-tolerance and --world-tolerance");
  GltfPlan g;
  const std::size_t inside =
      file.samples.frames() > 1
          ? PointsInsideFrames(file.samples.frame_time_s,
                               resample ? kCurvesPerSecond : kSlerpedPerSecond)
          : 0;
  std::optional<Samples> curves;
  if (resample && inside > 0)
    curves = resample(file.samples.frame_time_s / static_cast<double>(inside + 1));
  g.motion =
      ToGltfMotion(*file.rig, file.samples, metres_per_unit, inside, curves ? &*curves : nullptr);
  if (g.motion.inside > 0) g.measured_at = MeasuredAt(g.motion);
  // The user's tolerance governs: with a world bound and no rotation tolerance, the world bound
  // is the bound, and the angle only holds the joints no distance sees.
  const bool world = file.bounds.world_distance > 0;
  if (args.rotation_given || !world)
    g.bounds.joint_angle_deg = file.tolerance.rotation_deg;
  else
    g.bounds.leaf_angle_deg = file.tolerance.rotation_deg;
  g.bounds.world_distance = file.bounds.world_distance;
  const Samples& s = g.motion.samples;
  g.caps.assign(s.channels(), kInf);
  g.promised.assign(s.channels(), kInf);
  for (std::size_t c = 0; c < s.channels(); ++c) {
    if (QuaternionComponent(s.infos[c].dof) >= 0) continue;
    if (!args.position.empty()) g.caps[c] = file.tolerance.position;
    if (!world || std::isfinite(g.caps[c]))
      g.promised[c] = std::isfinite(g.caps[c]) ? g.caps[c] : file.tolerance.position;
  }
  return g;
}

GltfPlan PlanGltfRefit(const GltfScene& scene, std::size_t animation, const ToleranceArgs& args,
                       double frame_time_s, FileReport* file) {
  if (!args.units.empty() && args.units != "m")
    throw UsageError("--units " + args.units +
                     ": a glTF's lengths are metres (the specification's unit), and lengths "
                     "given with a unit (1mm, 0.5cm) are converted");
  if (!args.overrides.empty())
    throw UsageError(
        "--tolerance PATTERN=VALUE names Euler channels; a glTF refit is held to "
        "--world-tolerance, --rotation-tolerance (each node's angle), --position-tolerance and "
        "--weight-tolerance");
  GltfPlan g;
  try {
    g.motion = GltfRefitMotion(scene, animation, frame_time_s);
  } catch (const UnsupportedError& e) {  // the animation's: named with its file
    throw UnsupportedError(file->input + ": " + e.what());
  }
  const Samples& s = g.motion.samples;
  const GltfAnimation& anim = g.motion.scene.animations[animation];
  // The world bound: given, or 0.1% of the extent of what the animation moves.
  const std::string extent_note = [&] {
    if (!args.world.empty()) {
      g.bounds.world_distance = LengthOption("--world-tolerance", args.world, LengthUnit::kMetre);
      return std::string("given");
    }
    const Rig& rig = g.motion.rig;
    std::vector<bool> moved(rig.joints(), false);
    for (std::size_t j = 0; j < rig.joints(); ++j) {
      const JointBinding& b = rig.binding(j);
      moved[j] = b.translates() || b.rotates() || b.scales() ||
                 (rig.parent(j) >= 0 && moved[static_cast<std::size_t>(rig.parent(j))]);
    }
    PoseScratch scratch(rig);
    std::vector<Eigen::Quaterniond> r(rig.joints());
    std::vector<Eigen::Vector3d> p(rig.joints());
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = -lo;
    for (std::size_t f = 0; f < s.frames(); ++f) {
      rig.Pose(s.values.data() + f * s.channels(), scratch, r.data(), p.data());
      for (std::size_t j = 0; j < rig.joints(); ++j)
        if (moved[j]) lo = lo.cwiseMin(p[j]), hi = hi.cwiseMax(p[j]);
    }
    const double extent = lo.x() <= hi.x() ? (hi - lo).norm() : 0;
    if (!(extent > 0)) {
      g.bounds.world_distance = 0.001;
      return std::string("1 mm (what the animation moves has no extent)");
    }
    g.bounds.world_distance = kRefitWorldOfExtent * extent;
    return fmt::format("0.1% of the {:.4g} m that the animation moves spans", extent);
  }();
  if (args.rotation_given)
    g.bounds.joint_angle_deg = args.options.rotation_deg;
  else
    g.bounds.leaf_angle_deg = args.options.rotation_deg;  // its default, 0.5
  const double position = args.position.empty() ? 0
                                                : LengthOption("--position-tolerance",
                                                               args.position, LengthUnit::kMetre);
  g.caps.assign(s.channels(), kInf);
  g.promised.assign(s.channels(), kInf);
  std::set<std::pair<std::string, GltfPath>> step;
  const std::vector<std::string> names = JointNames(g.motion.scene);
  for (const GltfTrack& t : anim.tracks)
    if (t.interpolation == GltfInterpolation::kStep) step.insert({names[t.node], t.path});
  for (std::size_t c = 0; c < s.channels(); ++c) {
    const ChannelInfo& info = s.infos[c];
    const GltfPath path = PathOf(info);
    if (step.count({NodeOf(info), path})) {
      g.caps[c] = kStepCap;
      continue;
    }
    switch (path) {
      case GltfPath::kTranslation:
        if (position > 0) g.caps[c] = g.promised[c] = position;
        break;
      case GltfPath::kScale:
        g.caps[c] = g.promised[c] = kScaleCapOfLargest * std::max(Largest(s, c), 1e-12);
        break;
      case GltfPath::kWeights:
        g.caps[c] = g.promised[c] = args.weight_tolerance;
        break;
      case GltfPath::kRotation:
        break;
    }
  }
  g.measured_at = MeasuredAt(g.motion);
  file->animation = anim.name;
  file->length_unit = "m";
  file->mm_per_unit = 1000;
  file->unit_reason = "glTF's (its lengths are metres)";
  file->position_note = args.position.empty() ? "the world bound holds translations" : "given";
  file->joint_angle_bound_deg = g.bounds.joint_angle_deg;
  file->world_bound = g.bounds.world_distance;
  file->leaf_angle_bound_deg = g.bounds.leaf_angle_deg;
  file->measured_at = g.measured_at;
  file->joint_nodes.assign(g.motion.skeleton.joints.size(), -1);
  for (std::size_t j = 0; j < scene.nodes.size(); ++j)
    file->joint_nodes[j] = scene.nodes[j].gltf_index;
  file->input_note =
      fmt::format("world bound {:.4g} mm: {}", g.bounds.world_distance * 1000, extent_note);
  return g;
}

}  // namespace keyfit
