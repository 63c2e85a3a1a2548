// The command line's glTF side: a prepared file's tolerances as glTF output honours them.
#pragma once

#include <string>
#include <vector>

#include "cli/common.h"
#include "cli/tolerances.h"
#include "io/gltf_fit.h"

namespace keyfit::cli {

struct GltfPrepared {
  GltfMotion motion;
  SkeletalBounds bounds;  // the joint angle always (--rotation-tolerance), world if given
  std::vector<double> caps;
  double metres_per_unit = 1;  // 1 when the unit is unknown
};

// Converts a prepared file (which must have a skeleton) to glTF's curve space. Throws UsageError
// for what glTF output cannot honour (no skeleton, --tolerance overrides of Euler channels).
GltfPrepared PrepareGltf(const PreparedFile& file, const ToleranceArgs& args);

// What the report holds each channel to: a position channel to its tolerance (explicit, or the
// file's default) unless the world bound is the promise; quaternion components are measured
// (infinity), their joint angle is what is bounded.
std::vector<double> PromisedTolerances(const GltfPrepared& g, const PreparedFile& file);

}  // namespace keyfit::cli
