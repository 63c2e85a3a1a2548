// Forward kinematics: the world rotation and position of every joint and End Site of a skeleton,
// frame by frame, from its channels. Rotations are Eigen quaternions (Euler channels' half-angle
// sines and cosines from a vectorized polynomial of keyfit's own, fit/detail/sincos.h); with
// scale, the world's linear parts are 3x3 matrices.
//
// The convention is BVH's: a joint's local transform is a translation, then its rotation
// channels applied in the order the file lists them (CHANNELS ... Zrotation Xrotation Yrotation
// is R = Rz * Rx * Ry acting on column vectors), angles in degrees; with an axis frame A (ASF),
// the rotation is A R A^-1. A joint with quaternion channels (w, x, y, z, glTF's form) rotates by
// the normalized quaternion, as glTF's Appendix C says. The translation is the
// joint's OFFSET, except along an axis where the joint has a position channel, which replaces it.
// End Sites have their OFFSET and no rotation. World: R_j = R_parent R_local, p_j = p_parent +
// R_parent t_j. A joint that no channel rotates has its rest rotation (Joint::rotation: glTF's).
// With scale (glTF: scale channels or a rest scale other than 1) the local transform is
// T R S, as glTF's, and the world's linear part L_j = L_parent R_local S_j carries the scale:
// p_j = p_parent + L_parent t_j.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fit/skeleton.h"
#include "runtime/clip.h"

namespace keyfit {

// Where one joint's DOFs are in a channel list.
struct JointBinding {
  std::array<int, 3> position{-1, -1, -1};  // channel of X, Y, Z position; -1 where none
  std::array<int, 3> rotation{-1, -1, -1};  // channels of the rotations, in the listed order
  std::array<int, 3> axis{0, 0, 0};         // their axes (0 X, 1 Y, 2 Z)
  int rotations = 0;                        // how many of rotation[] are used
  // Channels of the w, x, y, z components of a quaternion rotation (glTF's form); -1 where
  // none. A joint has Euler rotation channels or a quaternion, not both.
  std::array<int, 4> quaternion{-1, -1, -1, -1};
  std::array<int, 3> scale{-1, -1, -1};  // channels of the X, Y, Z scale; -1 where none
  bool has_quaternion() const noexcept { return quaternion[0] >= 0; }
  bool rotates() const noexcept { return rotations > 0 || has_quaternion(); }
  bool scales() const noexcept { return scale[0] >= 0 || scale[1] >= 0 || scale[2] >= 0; }
  bool translates() const noexcept {
    return position[0] >= 0 || position[1] >= 0 || position[2] >= 0;
  }
};

class Rig;

// Scratch space for Rig::Pose, sized for one rig: reusing it makes Pose allocation-free.
class PoseScratch {
 public:
  explicit PoseScratch(const Rig& rig);

 private:
  friend class Rig;
  std::vector<double> degrees_, sin_, cos_;
  std::vector<Eigen::Matrix3d> linear_;  // world linear parts, for rigs with scale
};

// A skeleton bound to a channel list: which channel drives which DOF of which joint.
class Rig {
 public:
  Rig() = default;
  // Binds each joint's DOFs (Joint::channels) to the channel whose ChannelInfo has the joint's
  // name and that DOF. Throws InvalidArgument naming a joint DOF that no channel has, or a
  // channel listed twice.
  Rig(const Skeleton& skeleton, const std::vector<ChannelInfo>& channels);

  const Skeleton& skeleton() const noexcept { return skeleton_; }
  std::size_t joints() const noexcept { return skeleton_.joints.size(); }
  const JointBinding& binding(std::size_t joint) const noexcept { return bindings_[joint]; }
  // Joints whose every ancestor comes first (file order is such an order).
  int parent(std::size_t joint) const noexcept { return skeleton_.joints[joint].parent; }

  // The local rotation of a joint from one frame's channel values (degrees).
  Eigen::Quaterniond LocalRotation(std::size_t joint, const double* values) const noexcept;
  // Every joint's and End Site's world rotation and position, and (when local_rotation is not
  // null) local rotation, for one frame of channel values in the order of the channel list the
  // rig was bound to. `scratch` must be made for this rig. No allocation. With scale, positions
  // are exact and world_rotation is the product of the rotations alone. With world_rotation and
  // world_position both null, the local rotations alone (the same), without forward kinematics.
  void Pose(const double* values, PoseScratch& scratch, Eigen::Quaterniond* world_rotation,
            Eigen::Vector3d* world_position,
            Eigen::Quaterniond* local_rotation = nullptr) const noexcept;
  std::size_t rotation_channels() const noexcept { return rotation_channels_.size(); }
  // Whether any joint scales (a scale channel, or a rest scale other than 1).
  bool scaled() const noexcept { return scaled_; }

 private:
  Skeleton skeleton_;
  std::vector<JointBinding> bindings_;
  std::vector<Eigen::Vector3d> offsets_;
  std::vector<int> rotation_channels_;    // every joint's, in joint order then listed order
  std::vector<Eigen::Quaterniond> axes_;  // per joint, its axis frame
  std::vector<std::uint8_t> has_axis_;
  std::vector<Eigen::Quaterniond> pre_, post_;  // per joint, FBX's pre- and inverse post-rotation
  std::vector<std::uint8_t> has_frame_;
  std::vector<Eigen::Quaterniond> rest_rotation_;  // per joint, where no channel rotates it
  std::vector<Eigen::Vector3d> rest_scale_;        // per joint, where no channel scales it
  bool scaled_ = false;
};

// The same motion on a skeleton without axis frames (what BVH can hold): each joint that rotates
// gets Zrotation Xrotation Yrotation channels (after its position channels), the values of its
// local rotation decomposed in that order and made continuous by the Euler filter; positions as
// they are. values: frames x channels in the rig's channel order; *out_values: frames x
// out_skeleton's channels in skeleton order (as BVH lists them). Throws InvalidArgument for a
// joint that scales (a scale channel, or a rest scale other than 1): BVH holds no scale. With
// keep_rest_scale (FBX's nodes hold one), a rest scale stays the joint's; a scale channel still
// throws.
void ToEulerSkeleton(const Rig& rig, const double* values, std::size_t frames, std::size_t channels,
                     Skeleton* out_skeleton, std::vector<double>* out_values,
                     bool keep_rest_scale = false);

// The same motion with each rotating joint's local rotation as four quaternion channels
// "JOINT.qw" .. "JOINT.qz" (after its position channels; the axis frame folded in), the sign of
// each frame's quaternion chosen nearest the previous frame's (never q then -q; w >= 0 on the
// first frame), so that each component is a continuous curve. Positions as they are.
void ToQuaternionSkeleton(const Rig& rig, const double* values, std::size_t frames,
                          std::size_t channels, Skeleton* out_skeleton,
                          std::vector<ChannelInfo>* out_infos, std::vector<double>* out_values);

// The channel name suffixes of quaternion DOFs ("qw" .. "qz"), of position DOFs as BVH names
// them ("Xposition" ...), empty for the rest.
std::string QuaternionChannelSuffix(Dof dof);

// The angle of the rotation between a and b, in degrees, in [0, 180].
double AngleBetweenDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) noexcept;
// The same in two steps: the lengths of the vector and scalar parts of a^-1 b (v and w; the angle
// grows with v / w), then the angle of those.
void RotationParts(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double* v,
                   double* w) noexcept;
double AngleOfPartsDeg(double v, double w) noexcept;

}  // namespace keyfit
