#include "fit/kinematics.h"

#include <cmath>
#include <map>
#include <utility>

#include "fit/error.h"

namespace keyfit {
namespace {

constexpr double kHalfDegree = 3.14159265358979323846 / 360.0;  // radians per degree, halved

int PositionAxis(Dof d) {
  return d == Dof::kXPosition ? 0 : d == Dof::kYPosition ? 1 : d == Dof::kZPosition ? 2 : -1;
}
int RotationAxis(Dof d) {
  return d == Dof::kXRotation ? 0 : d == Dof::kYRotation ? 1 : d == Dof::kZRotation ? 2 : -1;
}

// The rotation of `deg` degrees about one axis, as a quaternion.
Eigen::Quaterniond AxisRotation(int axis, double deg) noexcept {
  const double h = deg * kHalfDegree;
  const double s = std::sin(h), c = std::cos(h);
  return Eigen::Quaterniond(c, axis == 0 ? s : 0, axis == 1 ? s : 0, axis == 2 ? s : 0);
}

}  // namespace

Rig::Rig(const Skeleton& skeleton, const std::vector<ChannelInfo>& channels) : skeleton_(skeleton) {
  std::map<std::pair<std::string, Dof>, int> index;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const auto [it, fresh] =
        index.emplace(std::make_pair(channels[c].joint, channels[c].dof), static_cast<int>(c));
    if (!fresh && channels[c].dof != Dof::kOther)
      throw InvalidArgument("channel '" + channels[c].name + "' drives the same DOF as '" +
                            channels[static_cast<std::size_t>(it->second)].name + "'");
  }
  bindings_.resize(skeleton.joints.size());
  offsets_.resize(skeleton.joints.size());
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    offsets_[j] = Eigen::Vector3d(joint.offset[0], joint.offset[1], joint.offset[2]);
    JointBinding& b = bindings_[j];
    for (Dof d : joint.channels) {
      const auto it = index.find({joint.name, d});
      if (it == index.end())
        throw InvalidArgument("joint '" + joint.name + "' has a DOF that no channel drives");
      if (const int a = PositionAxis(d); a >= 0)
        b.position[static_cast<std::size_t>(a)] = it->second;
      if (const int a = RotationAxis(d); a >= 0 && b.rotations < 3) {
        b.rotation[static_cast<std::size_t>(b.rotations)] = it->second;
        b.axis[static_cast<std::size_t>(b.rotations)] = a;
        ++b.rotations;
      }
    }
  }
}

Eigen::Quaterniond Rig::LocalRotation(std::size_t j, const double* values) const noexcept {
  const JointBinding& b = bindings_[j];
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int r = 0; r < b.rotations; ++r) {
    const std::size_t i = static_cast<std::size_t>(r);
    q = q * AxisRotation(b.axis[i], values[b.rotation[i]]);
  }
  return q;
}

void Rig::Pose(const double* values, Eigen::Quaterniond* world_rotation,
               Eigen::Vector3d* world_position) const noexcept {
  for (std::size_t j = 0; j < bindings_.size(); ++j) {
    const JointBinding& b = bindings_[j];
    Eigen::Vector3d t = offsets_[j];
    for (int a = 0; a < 3; ++a)
      if (b.position[static_cast<std::size_t>(a)] >= 0)
        t[a] = values[b.position[static_cast<std::size_t>(a)]];
    const Eigen::Quaterniond local = LocalRotation(j, values);
    const int p = skeleton_.joints[j].parent;
    if (p < 0) {
      world_rotation[j] = local;
      world_position[j] = t;
    } else {
      const std::size_t up = static_cast<std::size_t>(p);
      world_position[j] = world_position[up] + world_rotation[up] * t;
      world_rotation[j] = world_rotation[up] * local;
    }
  }
}

WorldPositions WorldPositionsOf(const Rig& rig, const double* values, std::size_t frames,
                                std::size_t channels) {
  WorldPositions out;
  out.joints = rig.joints();
  out.positions.resize(frames * out.joints);
  std::vector<Eigen::Quaterniond> rotations(out.joints);
  for (std::size_t f = 0; f < frames; ++f)
    rig.Pose(values + f * channels, rotations.data(), out.positions.data() + f * out.joints);
  return out;
}

LocalRotations LocalRotationsOf(const Rig& rig, const double* values, std::size_t frames,
                                std::size_t channels) {
  LocalRotations out;
  out.joints = rig.joints();
  out.rotations.resize(frames * out.joints);
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t j = 0; j < out.joints; ++j)
      out.rotations[f * out.joints + j] = rig.LocalRotation(j, values + f * channels);
  return out;
}

double AngleBetweenDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) noexcept {
  // |<a, b>| = cos(angle / 2); atan2 of the two halves stays accurate near 0 and 180.
  const Eigen::Quaterniond d = a.conjugate() * b;
  const double v = d.vec().norm(), w = std::fabs(d.w());
  return 2.0 * std::atan2(v, w) * (180.0 / 3.14159265358979323846);
}

}  // namespace keyfit
