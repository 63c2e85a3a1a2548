// keyfit's glTF path: a prepared file in glTF's own curve space (quaternion rotations), the file
// as written evaluated back at every source frame, and what the report says of it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cli/common.h"
#include "cli/tolerances.h"
#include "fit/kinematics.h"
#include "fit/samples.h"
#include "fit/skeletal_fit.h"
#include "io/gltf.h"

namespace keyfit::cli {

struct GltfPrepared {
  Samples samples;         // quaternion rotations (sign-continuous) and positions, file units
  Skeleton skeleton;       // the same skeleton with quaternion DOFs
  std::optional<Rig> rig;  // bound to samples.infos
  SkeletalBounds bounds;   // the joint angle always (--rotation-tolerance), world if given
  std::vector<double> caps;
  double metres_per_unit = 1;  // 1 when the unit is unknown
};

// Converts a prepared file (which must have a skeleton) to glTF's curve space. Throws UsageError
// for what glTF output cannot honour (no skeleton, --tolerance overrides of Euler channels).
GltfPrepared PrepareGltf(const PreparedFile& file, const ToleranceArgs& args);

// The animation as a file holds it (float32), evaluated per Appendix C at the sample times: a
// clip (a key on every sample) whose channels are named as `samples`' channels.
Clip SampledAsClip(const GltfAnimation& animation, const Samples& samples);

// Every measure of the glTF as read back against the quaternion samples: rotations as joint
// angles, positions against their channel tolerance (or the world bound).
FitReport MeasureGltf(const GltfAnimation& as_read, const GltfPrepared& prepared,
                      const std::vector<double>& tolerances);

// What the report holds each channel of `g` to: a position channel to its tolerance (explicit, or
// the file's default) unless the world bound is the promise; quaternion components are measured
// (infinity), their joint angle is what is bounded.
std::vector<double> PromisedTolerances(const GltfPrepared& g, const PreparedFile& file);

// Bytes of a dense float32 glTF animation of the same tracks (a key on every frame): what the
// report compares the animation's bytes with.
std::size_t DenseGltfBytes(const GltfAnimation& animation, std::size_t frames);

}  // namespace keyfit::cli
