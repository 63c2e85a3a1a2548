// A hierarchy of joints: what a BVH HIERARCHY (or, later, an ASF) describes. The skeleton is part
// of the model, not of a format, so that kinematics and joint-space errors live in fit/.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "runtime/clip.h"

namespace keyfit {

// A joint or End Site, in file order (parents before children, depth first).
struct Joint {
  std::string name;                       // "End Site" for end sites
  int parent = -1;                        // index into Skeleton::joints; -1 for a root
  std::array<double, 3> offset{0, 0, 0};  // from the parent, in the file's length unit
  std::vector<Dof> channels;              // in the order the file lists them
  bool end_site = false;
  // The joint's axis frame, a unit quaternion (w, x, y, z): its local rotation is A R A^-1, R the
  // product of its rotation channels. Identity for BVH; an ASF bone's `axis`.
  std::array<double, 4> axis{1, 0, 0, 0};
  bool has_axis() const noexcept { return axis != std::array<double, 4>{1, 0, 0, 0}; }
  // Constant rotations either side of the channels' (unit quaternions w, x, y, z), FBX's
  // pre-rotation and inverse post-rotation: the local rotation of a joint with rotation channels is
  // pre_rotation (A R A^-1) post_rotation. Identity for BVH, ASF and glTF.
  std::array<double, 4> pre_rotation{1, 0, 0, 0};
  std::array<double, 4> post_rotation{1, 0, 0, 0};
  bool has_frame() const noexcept {
    return pre_rotation != std::array<double, 4>{1, 0, 0, 0} ||
           post_rotation != std::array<double, 4>{1, 0, 0, 0};
  }
  // The joint's rotation (a unit quaternion w, x, y, z) where no channel rotates it, and its scale
  // along its own axes where no channel scales it: a glTF node's rest rotation and scale.
  // Identity and 1 for BVH and ASF.
  std::array<double, 4> rotation{1, 0, 0, 0};
  std::array<double, 3> scale{1, 1, 1};
  bool has_rest_rotation() const noexcept { return rotation != std::array<double, 4>{1, 0, 0, 0}; }
  bool has_scale() const noexcept { return scale != std::array<double, 3>{1, 1, 1}; }
};

struct Skeleton {
  std::vector<Joint> joints;
  bool empty() const noexcept { return joints.empty(); }
  // The rotation order of a joint as its rotation channels appear, e.g. "ZXY" ("" if none).
  static std::string RotationOrder(const Joint& joint);
};

}  // namespace keyfit
