#include "io/gltf_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <utility>

#include "io/error.h"

namespace keyfit {

GltfMotion ToGltfMotion(const Rig& rig, const Samples& samples) {
  GltfMotion m;
  std::vector<ChannelInfo> infos;
  ToQuaternionSkeleton(rig, samples.values.data(), samples.frames(), samples.channels(),
                       &m.skeleton, &infos, &m.samples.values);
  m.samples.infos = std::move(infos);
  m.samples.times_s = samples.times_s;
  m.samples.frame_time_s = samples.frame_time_s;
  m.rig = Rig(m.skeleton, m.samples.infos);
  return m;
}

SampledFile ReadGltfSamples(const std::string& path, double frame_time_s,
                            GltfAnimation* animation) {
  GltfAnimation a = ReadGltf(path);
  SampledFile file;
  file.path = path;
  file.format = SampleFormat::kGltf;
  file.skeleton = SkeletonOf(a, &file.samples.infos);
  std::vector<double> times;
  for (const GltfTrack& t : a.tracks) times.insert(times.end(), t.times.begin(), t.times.end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  if (times.empty())
    throw ParseError(path, 0, 0, "the file has no rotation or translation animation");
  if (frame_time_s > 0) {
    const double n = std::floor((times.back() - times.front()) / frame_time_s + 1e-6) + 1;
    if (n > 1e8) throw ParseError(path, 0, 0, "more than 100 million frames at that frame time");
    std::vector<double> grid(static_cast<std::size_t>(n));
    for (std::size_t f = 0; f < grid.size(); ++f)
      grid[f] = times.front() + static_cast<double>(f) * frame_time_s;
    times = std::move(grid);
    file.samples.frame_time_s = frame_time_s;
  } else if (times.size() > 1) {
    // The key times' step, when they are uniform (to a float32's precision).
    const double step = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
    bool uniform = true;
    for (std::size_t k = 1; k < times.size() && uniform; ++k)
      uniform = std::abs(times[k] - times[k - 1] - step) <= 1e-5 * step + 1e-6;
    if (uniform) file.samples.frame_time_s = step;
  }
  file.samples.times_s = times;
  file.samples.values = SampleGltf(a, times);
  if (animation) *animation = std::move(a);
  return file;
}

Clip SampledAsClip(const GltfAnimation& animation, const Samples& samples) {
  std::vector<ChannelInfo> infos;
  SkeletonOf(animation, &infos);
  PoseArray poses(samples.times_s, infos.size());
  poses.values() = SampleGltf(animation, samples.times_s);
  return ToKeyframes(poses, infos);
}

namespace {

std::size_t TrackBytes(const GltfTrack& t) {
  return t.keys() * (4 + (t.quantized ? 2 : 4) * t.components() * t.elements());
}

// Marks the LINEAR rotations to be written as int16.
void Quantize(GltfAnimation* a) {
  for (GltfTrack& t : a->tracks)
    t.quantized =
        t.path == GltfPath::kRotation && t.interpolation != GltfInterpolation::kCubicSpline;
}

// The animation (as written, float32) at the motion's sample times, in the motion's channel
// order: what the fit's rounds measure.
std::vector<double> SampledAsMotion(GltfAnimation a, const GltfMotion& motion) {
  RoundToFloat(&a);
  std::vector<ChannelInfo> infos;
  SkeletonOf(a, &infos);
  std::map<std::string, std::size_t> at;
  for (std::size_t c = 0; c < infos.size(); ++c) at[infos[c].name] = c;
  const Samples& s = motion.samples;
  std::vector<std::size_t> from(s.channels());
  for (std::size_t c = 0; c < s.channels(); ++c) from[c] = at.at(s.infos[c].name);
  const std::vector<double> v = SampleGltf(a, s.times_s);
  std::vector<double> out(s.values.size());
  for (std::size_t f = 0; f < s.frames(); ++f)
    for (std::size_t c = 0; c < s.channels(); ++c)
      out[f * s.channels() + c] = v[f * infos.size() + from[c]];
  return out;
}

// Whether every joint of `a` (as written, float32) meets the bounds, and every channel its
// tolerance in `held` (infinity: none).
bool Within(const GltfAnimation& a, const GltfMotion& motion, const SkeletalBounds& bounds,
            const std::vector<double>& held) {
  const std::vector<double> v = SampledAsMotion(a, motion);
  const Samples& s = motion.samples;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!(std::abs(v[i] - s.values[i]) <= held[i % s.channels()])) return false;
  for (const JointReport& r :
       MeasureJoints(v, s, motion.rig, bounds.joint_angle_deg, bounds.world_distance))
    if (!r.within()) return false;
  return true;
}

// Tracks only where the original file animated the node path; its node indices.
void KeepOriginalPaths(const GltfAnimation& original, GltfAnimation* a) {
  std::set<std::pair<std::size_t, GltfPath>> animated;
  for (const GltfTrack& t : original.tracks) animated.insert({t.node, t.path});
  std::vector<GltfTrack> kept;
  for (GltfTrack& t : a->tracks)
    if (animated.count({t.node, t.path})) kept.push_back(std::move(t));
  a->tracks = std::move(kept);
  for (std::size_t j = 0; j < a->nodes.size() && j < original.nodes.size(); ++j)
    a->nodes[j].gltf_index = original.nodes[j].gltf_index;
  a->original = original.original;
  a->z_up = original.z_up;
}

std::size_t Bytes(const GltfAnimation& a) {
  std::size_t n = 0;
  for (const GltfTrack& t : a.tracks) n += TrackBytes(t);
  return n;
}

}  // namespace

namespace {

// The tolerance each position channel is held to (no world bound, or a cap); infinity for the
// rest.
std::vector<double> PositionsHeld(const GltfMotion& motion, const GltfFitOptions& options) {
  const Samples& s = motion.samples;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> held(s.channels(), inf);
  for (std::size_t c = 0; c < s.channels(); ++c) {
    if (QuaternionComponent(s.infos[c].dof) >= 0) continue;
    const double cap = options.caps.empty() ? inf : options.caps[c];
    if (options.bounds.world_distance > 0 && !std::isfinite(cap)) continue;
    held[c] = std::isfinite(cap) ? cap : options.fit.tolerance.position;
  }
  return held;
}

GltfAnimation FitGltfOnce(const GltfMotion& motion, const GltfFitOptions& options);

}  // namespace

GltfAnimation FitGltf(const GltfMotion& motion, const GltfFitOptions& options) {
  GltfAnimation out = FitGltfOnce(motion, options);
  if (options.quantize && !Within(out, motion, options.bounds, PositionsHeld(motion, options))) {
    // int16 steps (up to about 0.004 degrees a joint) can be more than a tight bound allows.
    GltfFitOptions plain = options;
    plain.quantize = false;
    out = FitGltfOnce(motion, plain);
    out.note = "--quantize: int16 rotations cannot meet these bounds; written as float32";
  }
  return out;
}

namespace {

GltfAnimation FitGltfOnce(const GltfMotion& motion, const GltfFitOptions& options) {
  const Samples& s = motion.samples;
  // Position channels held to a tolerance are fitted a little inside it (PositionsHeld).
  const std::vector<double> held = PositionsHeld(motion, options);
  std::vector<double> caps = options.caps;
  if (caps.empty()) caps.assign(s.channels(), std::numeric_limits<double>::infinity());
  const double last = s.times_s.empty() ? 0 : std::abs(s.times_s.back());
  for (std::size_t c = 0; c < s.channels(); ++c) {
    if (!std::isfinite(held[c])) continue;
    // The file rounds values and key times to float32, which moves a channel by up to about
    // 2^-24 of its largest value and of its largest step over the clip's last time.
    double largest = 0, speed = 0;
    for (std::size_t f = 0; f < s.frames(); ++f) {
      largest = std::max(largest, std::abs(s.at(f, c)));
      if (f > 0)
        speed = std::max(speed,
                         std::abs(s.at(f, c) - s.at(f - 1, c)) / (s.times_s[f] - s.times_s[f - 1]));
    }
    const double rounding = 4 * (largest + speed * last) * std::ldexp(1.0, -24);
    caps[c] = std::max(0.5 * held[c], held[c] - rounding);
  }
  // A key on every frame, for the tracks where a fit would take more bytes than that.
  PoseArray poses(s.times_s, s.channels());
  poses.values() = s.values;
  GltfAnimation dense = ToGltf(motion.skeleton, ToKeyframes(poses, s.infos), s.times_s,
                               GltfInterpolation::kLinear, options.metres_per_unit);
  if (options.quantize) Quantize(&dense);
  auto fit_as = [&](GltfInterpolation interpolation) {
    FitOptions fit = options.fit;
    fit.keys = KeyMode::kPerJoint;  // a sampler's components share key times
    if (interpolation == GltfInterpolation::kLinear) fit.tangents = TangentMode::kLinear;
    auto to_gltf = [&](const Clip& clip) {
      GltfAnimation a =
          ToGltf(motion.skeleton, clip, s.times_s, interpolation, options.metres_per_unit);
      if (options.quantize) Quantize(&a);
      for (std::size_t k = 0; k < a.tracks.size(); ++k)
        if (TrackBytes(a.tracks[k]) > TrackBytes(dense.tracks[k])) a.tracks[k] = dense.tracks[k];
      if (options.original) KeepOriginalPaths(*options.original, &a);
      return a;
    };
    const SkeletalFit result =
        FitSkeletal(s, motion.rig, fit, options.bounds, caps, 3.0,
                    [&](const Clip& clip) { return SampledAsMotion(to_gltf(clip), motion); });
    return to_gltf(result.clip);
  };
  GltfAnimation out = fit_as(options.interpolation);
  if (options.interpolation == GltfInterpolation::kCubicSpline && options.mix_linear) {
    // Straight lines are cheaper per key (one value, no tangents): where a track fitted with
    // them takes fewer bytes, use it, if the mix as written still meets every bound; else the
    // smaller of the two whole fits.
    const GltfAnimation linear = fit_as(GltfInterpolation::kLinear);
    GltfAnimation mix = out;
    for (std::size_t k = 0; k < mix.tracks.size(); ++k)
      if (TrackBytes(linear.tracks[k]) < TrackBytes(mix.tracks[k]))
        mix.tracks[k] = linear.tracks[k];
    if (Bytes(mix) < Bytes(out) && Within(mix, motion, options.bounds, held))
      out = std::move(mix);
    else if (Bytes(linear) < Bytes(out))
      out = linear;
  }
  out.source.metres_per_unit = options.metres_per_unit;
  return out;
}

}  // namespace

FitReport MeasureGltf(const GltfAnimation& animation, const GltfMotion& motion,
                      const std::vector<double>& tolerances, const SkeletalBounds& bounds) {
  const Clip clip = SampledAsClip(animation, motion.samples);
  FitReport report = MeasureFit(clip, motion.samples, tolerances);
  // Keys as the file has them: each channel counts its track's keys.
  std::map<std::pair<std::string, GltfPath>, std::size_t> keys;
  for (const GltfTrack& t : animation.tracks)
    keys[{animation.nodes[t.node].name, t.path}] = t.keys();
  for (std::size_t c = 0; c < report.channels.size(); ++c) {
    const ChannelInfo& info = motion.samples.infos[c];
    const GltfPath path =
        QuaternionComponent(info.dof) >= 0 ? GltfPath::kRotation : GltfPath::kTranslation;
    const auto it = keys.find({info.joint, path});
    report.channels[c].keys = it == keys.end() ? 0 : it->second;
  }
  report.joints = MeasureJoints(clip, motion.samples, motion.rig, bounds.joint_angle_deg,
                                bounds.world_distance);
  return report;
}

std::size_t DenseGltfBytes(const GltfAnimation& animation, std::size_t frames) {
  std::size_t bytes = frames * 4;
  for (const GltfTrack& t : animation.tracks) bytes += frames * t.components() * 4;
  return bytes;
}

}  // namespace keyfit
