#include "cli/gltf_output.h"

#include <cmath>
#include <limits>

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
  g.motion = ToGltfMotion(*file.rig, file.samples);
  g.bounds.joint_angle_deg = file.tolerance.rotation_deg;
  g.bounds.world_distance = file.bounds.world_distance;
  g.caps.assign(g.motion.samples.channels(), std::numeric_limits<double>::infinity());
  for (std::size_t c = 0; c < g.caps.size(); ++c)
    if (QuaternionComponent(g.motion.samples.infos[c].dof) < 0 && !args.position.empty())
      g.caps[c] = file.tolerance.position;
  if (file.unit != LengthUnit::kUnknown) g.metres_per_unit = MillimetresPer(file.unit) / 1000.0;
  return g;
}

std::vector<double> PromisedTolerances(const GltfPrepared& g, const PreparedFile& file) {
  std::vector<double> promised(g.caps.size(), std::numeric_limits<double>::infinity());
  for (std::size_t c = 0; c < g.caps.size(); ++c)
    if (QuaternionComponent(g.motion.samples.infos[c].dof) < 0 &&
        (g.bounds.world_distance <= 0 || std::isfinite(g.caps[c])))
      promised[c] = std::isfinite(g.caps[c]) ? g.caps[c] : file.tolerance.position;
  return promised;
}

}  // namespace keyfit::cli
