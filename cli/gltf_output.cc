#include "cli/gltf_output.h"

#include <cmath>
#include <limits>
#include <map>

#include "fit/measure.h"
#include "fit/units.h"

namespace keyfit::cli {

GltfPrepared PrepareGltf(const PreparedFile& file, const ToleranceArgs& args) {
  if (!file.rig)
    throw UsageError("glTF output needs a skeleton: give one with --skeleton FILE.bvh");
  if (!args.overrides.empty())
    throw UsageError(
        "--tolerance PATTERN=VALUE names Euler channels; glTF output is held to "
        "--rotation-tolerance (each joint's angle), --position-tolerance and --world-tolerance");
  GltfPrepared g;
  std::vector<ChannelInfo> infos;
  ToQuaternionSkeleton(*file.rig, file.samples.values.data(), file.samples.frames(),
                       file.samples.channels(), &g.skeleton, &infos, &g.samples.values);
  g.samples.infos = std::move(infos);
  g.samples.times_s = file.samples.times_s;
  g.samples.frame_time_s = file.samples.frame_time_s;
  g.rig.emplace(g.skeleton, g.samples.infos);
  g.bounds.joint_angle_deg = file.tolerance.rotation_deg;
  g.bounds.world_distance = file.bounds.world_distance;
  const double inf = std::numeric_limits<double>::infinity();
  g.caps.assign(g.samples.channels(), inf);
  for (std::size_t c = 0; c < g.samples.channels(); ++c)
    if (QuaternionComponent(g.samples.infos[c].dof) < 0 && !args.position.empty())
      g.caps[c] = file.tolerance.position;
  if (file.unit != LengthUnit::kUnknown) g.metres_per_unit = MillimetresPer(file.unit) / 1000.0;
  return g;
}

Clip SampledAsClip(const GltfAnimation& animation, const Samples& samples) {
  std::vector<ChannelInfo> infos;
  SkeletonOf(animation, &infos);
  const std::vector<double> values = SampleGltf(animation, samples.times_s);
  PoseArray poses(samples.times_s, infos.size());
  poses.values() = values;
  return ToKeyframes(poses, infos);
}

FitReport MeasureGltf(const GltfAnimation& as_read, const GltfPrepared& prepared,
                      const std::vector<double>& tolerances) {
  const Clip clip = SampledAsClip(as_read, prepared.samples);
  FitReport report = MeasureFit(clip, prepared.samples, tolerances);
  // Keys as the file has them: each channel counts its track's keys.
  std::map<std::pair<std::string, GltfPath>, std::size_t> keys;
  for (const GltfTrack& t : as_read.tracks) keys[{as_read.nodes[t.node].name, t.path}] = t.keys();
  for (ChannelReport& r : report.channels) {
    const ChannelInfo& info =
        prepared.samples.infos[static_cast<std::size_t>(&r - report.channels.data())];
    const auto it =
        keys.find({info.joint, QuaternionComponent(info.dof) >= 0 ? GltfPath::kRotation
                                                                  : GltfPath::kTranslation});
    r.keys = it == keys.end() ? 0 : it->second;
  }
  report.joints = MeasureJoints(clip, prepared.samples, *prepared.rig,
                                prepared.bounds.joint_angle_deg, prepared.bounds.world_distance);
  return report;
}

std::vector<double> PromisedTolerances(const GltfPrepared& g, const PreparedFile& file) {
  std::vector<double> promised(g.samples.channels(), std::numeric_limits<double>::infinity());
  for (std::size_t c = 0; c < g.samples.channels(); ++c)
    if (QuaternionComponent(g.samples.infos[c].dof) < 0 &&
        (g.bounds.world_distance <= 0 || std::isfinite(g.caps[c])))
      promised[c] = std::isfinite(g.caps[c]) ? g.caps[c] : file.tolerance.position;
  return promised;
}

std::size_t DenseGltfBytes(const GltfAnimation& animation, std::size_t frames) {
  std::size_t bytes = frames * 4;  // one shared time accessor
  for (const GltfTrack& t : animation.tracks) bytes += frames * t.components() * 4;
  return bytes;
}

}  // namespace keyfit::cli
