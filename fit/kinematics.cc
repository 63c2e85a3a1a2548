#include "fit/kinematics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "fit/detail/sincos.h"
#include "fit/error.h"
#include "fit/euler_filter.h"

namespace keyfit {
namespace {

constexpr double kPi = 3.14159265358979323846;

int PositionAxis(Dof d) {
  return d == Dof::kXPosition ? 0 : d == Dof::kYPosition ? 1 : d == Dof::kZPosition ? 2 : -1;
}
int RotationAxis(Dof d) {
  return d == Dof::kXRotation ? 0 : d == Dof::kYRotation ? 1 : d == Dof::kZRotation ? 2 : -1;
}

// The rotation about one axis whose half angle has sine s and cosine c, as a quaternion.
Eigen::Quaterniond AxisRotation(int axis, double s, double c) noexcept {
  return Eigen::Quaterniond(c, axis == 0 ? s : 0, axis == 1 ? s : 0, axis == 2 ? s : 0);
}

// The product of a joint's axis rotations, in listed order, from their half-angle sines and
// cosines.
Eigen::Quaterniond Compose(const JointBinding& b, const double* s, const double* c) noexcept {
  if (b.rotations == 0) return Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q = AxisRotation(b.axis[0], s[0], c[0]);
  for (int r = 1; r < b.rotations; ++r) {
    const std::size_t i = static_cast<std::size_t>(r);
    q = q * AxisRotation(b.axis[i], s[i], c[i]);
  }
  return q;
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
  const std::size_t J = skeleton.joints.size();
  // A channel of a joint the skeleton lacks would be fitted without the skeleton seeing it.
  std::set<std::string> joints;
  for (const Joint& j : skeleton.joints) joints.insert(j.name);
  for (const ChannelInfo& c : channels)
    if (c.dof != Dof::kOther && !joints.count(c.joint))
      throw InvalidArgument("channel '" + c.name + "': the skeleton has no joint '" + c.joint +
                            "'");
  bindings_.resize(J);
  offsets_.resize(J);
  axes_.resize(J);
  has_axis_.resize(J);
  pre_.resize(J);
  post_.resize(J);
  has_frame_.resize(J);
  rest_rotation_.resize(J);
  rest_scale_.resize(J);
  for (std::size_t j = 0; j < J; ++j) {
    const Joint& joint = skeleton.joints[j];
    offsets_[j] = Eigen::Vector3d(joint.offset[0], joint.offset[1], joint.offset[2]);
    axes_[j] = Eigen::Quaterniond(joint.axis[0], joint.axis[1], joint.axis[2], joint.axis[3]);
    has_axis_[j] = joint.has_axis();
    pre_[j] = Eigen::Quaterniond(joint.pre_rotation[0], joint.pre_rotation[1],
                                 joint.pre_rotation[2], joint.pre_rotation[3]);
    post_[j] = Eigen::Quaterniond(joint.post_rotation[0], joint.post_rotation[1],
                                  joint.post_rotation[2], joint.post_rotation[3]);
    has_frame_[j] = joint.has_frame();
    rest_rotation_[j] = Eigen::Quaterniond(joint.rotation[0], joint.rotation[1], joint.rotation[2],
                                           joint.rotation[3]);
    rest_scale_[j] = Eigen::Vector3d(joint.scale[0], joint.scale[1], joint.scale[2]);
    scaled_ = scaled_ || joint.has_scale();
    JointBinding& b = bindings_[j];
    for (Dof d : joint.channels) {
      const auto it = index.find({joint.name, d});
      if (it == index.end())
        throw InvalidArgument("joint '" + joint.name + "' has a DOF that no channel drives");
      if (const int a = PositionAxis(d); a >= 0)
        b.position[static_cast<std::size_t>(a)] = it->second;
      if (const int a = ScaleAxis(d); a >= 0) {
        b.scale[static_cast<std::size_t>(a)] = it->second;
        scaled_ = true;
      }
      if (const int q = QuaternionComponent(d); q >= 0) {
        b.quaternion[static_cast<std::size_t>(q)] = it->second;
        continue;
      }
      if (const int a = RotationAxis(d); a >= 0 && b.rotations < 3) {
        b.rotation[static_cast<std::size_t>(b.rotations)] = it->second;
        b.axis[static_cast<std::size_t>(b.rotations)] = a;
        ++b.rotations;
        rotation_channels_.push_back(it->second);
      }
    }
    const bool some =
        std::any_of(b.quaternion.begin(), b.quaternion.end(), [](int c) { return c >= 0; });
    const bool all =
        std::all_of(b.quaternion.begin(), b.quaternion.end(), [](int c) { return c >= 0; });
    if (some && (!all || b.rotations > 0))
      throw InvalidArgument("joint '" + joint.name +
                            "' needs all four quaternion channels and no Euler rotation channels");
  }
}

PoseScratch::PoseScratch(const Rig& rig)
    : degrees_(rig.rotation_channels()),
      sin_(rig.rotation_channels()),
      cos_(rig.rotation_channels()),
      linear_(rig.scaled() ? rig.joints() : 0) {}

namespace {

// A quaternion joint's rotation: its channels' quaternion, normalized (identity when zero).
Eigen::Quaterniond QuaternionOf(const JointBinding& b, const double* values) noexcept {
  Eigen::Quaterniond q(values[b.quaternion[0]], values[b.quaternion[1]], values[b.quaternion[2]],
                       values[b.quaternion[3]]);
  const double n = q.norm();
  if (!(n > 0)) return n == 0 ? Eigen::Quaterniond::Identity() : q;  // NaN stays NaN
  q.coeffs() /= n;
  return q;
}

}  // namespace

Eigen::Quaterniond Rig::LocalRotation(std::size_t j, const double* values) const noexcept {
  const JointBinding& b = bindings_[j];
  if (b.has_quaternion()) return QuaternionOf(b, values);
  if (b.rotations == 0) return rest_rotation_[j];
  double deg[3], sin[3], cos[3];
  for (int r = 0; r < b.rotations; ++r) deg[r] = values[b.rotation[static_cast<std::size_t>(r)]];
  detail::SinCosHalfDegrees(deg, sin, cos, static_cast<std::size_t>(b.rotations));
  Eigen::Quaterniond q = Compose(b, sin, cos);
  if (has_axis_[j]) q = axes_[j] * q * axes_[j].conjugate();
  return has_frame_[j] ? pre_[j] * q * post_[j] : q;
}

void Rig::Pose(const double* values, PoseScratch& scratch, Eigen::Quaterniond* world_rotation,
               Eigen::Vector3d* world_position, Eigen::Quaterniond* local_rotation) const noexcept {
  // Every rotation channel's half-angle sine and cosine in one vectorized pass, then the joints.
  const std::size_t n = rotation_channels_.size();
  for (std::size_t i = 0; i < n; ++i) scratch.degrees_[i] = values[rotation_channels_[i]];
  detail::SinCosHalfDegrees(scratch.degrees_.data(), scratch.sin_.data(), scratch.cos_.data(), n);
  std::size_t next = 0;
  for (std::size_t j = 0; j < bindings_.size(); ++j) {
    const JointBinding& b = bindings_[j];
    Eigen::Vector3d t = offsets_[j];
    for (int a = 0; a < 3; ++a)
      if (b.position[static_cast<std::size_t>(a)] >= 0)
        t[a] = values[b.position[static_cast<std::size_t>(a)]];
    Eigen::Quaterniond local =
        b.has_quaternion() ? QuaternionOf(b, values)
        : b.rotations == 0 ? rest_rotation_[j]
                           : Compose(b, scratch.sin_.data() + next, scratch.cos_.data() + next);
    if (!b.has_quaternion() && b.rotations > 0) {
      if (has_axis_[j]) local = axes_[j] * local * axes_[j].conjugate();
      if (has_frame_[j]) local = pre_[j] * local * post_[j];
    }
    next += static_cast<std::size_t>(b.rotations);
    if (local_rotation) local_rotation[j] = local;
    if (!world_position) continue;  // local rotations alone
    const int p = skeleton_.joints[j].parent;
    const std::size_t up = static_cast<std::size_t>(p);
    if (scaled_) {
      // T R S: the world's linear part carries every ancestor's scale.
      Eigen::Vector3d s = rest_scale_[j];
      for (int a = 0; a < 3; ++a)
        if (b.scale[static_cast<std::size_t>(a)] >= 0)
          s[a] = values[b.scale[static_cast<std::size_t>(a)]];
      const Eigen::Matrix3d linear = local.toRotationMatrix() * s.asDiagonal();
      scratch.linear_[j] = p < 0 ? linear : scratch.linear_[up] * linear;
      world_position[j] = p < 0 ? t : Eigen::Vector3d(world_position[up] + scratch.linear_[up] * t);
      world_rotation[j] = p < 0 ? local : world_rotation[up] * local;
      continue;
    }
    if (p < 0) {
      world_rotation[j] = local;
      world_position[j] = t;
    } else {
      world_position[j] = world_position[up] + world_rotation[up] * t;
      world_rotation[j] = world_rotation[up] * local;
    }
  }
}

void ToEulerSkeleton(const Rig& rig, const double* values, std::size_t frames, std::size_t channels,
                     Skeleton* out_skeleton, std::vector<double>* out_values,
                     bool keep_rest_scale) {
  Skeleton& out = *out_skeleton;
  out = rig.skeleton();
  std::vector<ChannelInfo> infos;
  for (std::size_t j = 0; j < out.joints.size(); ++j) {
    Joint& joint = out.joints[j];
    joint.axis = {1, 0, 0, 0};
    joint.pre_rotation = joint.post_rotation = {1, 0, 0, 0};
    const bool rotates = rig.binding(j).rotates() || joint.has_rest_rotation();
    joint.rotation = {1, 0, 0, 0};
    std::vector<Dof> dofs;
    for (Dof d : joint.channels) {
      if (ScaleAxis(d) >= 0 || (joint.has_scale() && !keep_rest_scale))
        throw InvalidArgument("joint '" + joint.name + "': BVH's Euler channels hold no scale");
      if (PositionAxis(d) >= 0) dofs.push_back(d);
    }
    if (rotates) dofs.insert(dofs.end(), {Dof::kZRotation, Dof::kXRotation, Dof::kYRotation});
    joint.channels = dofs;
    for (Dof d : dofs)
      infos.push_back({joint.name + "." + std::to_string(static_cast<int>(d)), joint.name, d,
                       IsRotation(d) ? "deg" : "units"});
  }
  const std::size_t n = infos.size();
  Samples converted;
  converted.infos = infos;
  converted.values.assign(frames * n, 0.0);
  converted.times_s.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    const double* v = values + f * channels;
    std::size_t c = 0;
    for (std::size_t j = 0; j < out.joints.size(); ++j) {
      const JointBinding& b = rig.binding(j);
      for (Dof d : out.joints[j].channels) {
        const int a = PositionAxis(d);  // the joint's non-rotation DOFs are positions alone
        if (a < 0) continue;
        converted.values[f * n + c++] = v[b.position[static_cast<std::size_t>(a)]];
      }
      if (!b.rotates() && !rig.skeleton().joints[j].has_rest_rotation()) continue;
      // R = Rz(a) Rx(b) Ry(c): Eigen's angles about axes 2, 0, 1 in that order.
      const Eigen::Vector3d e =
          rig.LocalRotation(j, v).toRotationMatrix().eulerAngles(2, 0, 1) * (180 / kPi);
      for (int k = 0; k < 3; ++k) converted.values[f * n + c++] = e[k];
    }
  }
  // Continuous curves: the filter picks, frame to frame, the nearest of the equivalent triples.
  const Rig euler(out, infos);
  ApplyEulerFilter(euler, &converted);
  *out_values = std::move(converted.values);
}

std::string QuaternionChannelSuffix(Dof dof) {
  switch (dof) {
    case Dof::kQuatW:
      return "qw";
    case Dof::kQuatX:
      return "qx";
    case Dof::kQuatY:
      return "qy";
    case Dof::kQuatZ:
      return "qz";
    case Dof::kXPosition:
      return "Xposition";
    case Dof::kYPosition:
      return "Yposition";
    case Dof::kZPosition:
      return "Zposition";
    default:
      return "";
  }
}

void ToQuaternionSkeleton(const Rig& rig, const double* values, std::size_t frames,
                          std::size_t channels, Skeleton* out_skeleton,
                          std::vector<ChannelInfo>* out_infos, std::vector<double>* out_values) {
  Skeleton& out = *out_skeleton;
  out = rig.skeleton();
  std::vector<ChannelInfo>& infos = *out_infos;
  infos.clear();
  for (std::size_t j = 0; j < out.joints.size(); ++j) {
    Joint& joint = out.joints[j];
    joint.axis = {1, 0, 0, 0};
    joint.pre_rotation = joint.post_rotation = {1, 0, 0, 0};
    std::vector<Dof> dofs;
    for (Dof d : joint.channels)
      if (PositionAxis(d) >= 0) dofs.push_back(d);
    if (rig.binding(j).rotates())
      dofs.insert(dofs.end(), {Dof::kQuatW, Dof::kQuatX, Dof::kQuatY, Dof::kQuatZ});
    joint.channels = dofs;
    for (Dof d : dofs)
      infos.push_back({joint.name + "." + QuaternionChannelSuffix(d), joint.name, d,
                       QuaternionComponent(d) >= 0 ? "" : "units"});
  }
  const std::size_t n = infos.size();
  std::vector<double>& vals = *out_values;
  vals.assign(frames * n, 0.0);
  std::vector<Eigen::Quaterniond> previous(out.joints.size(), Eigen::Quaterniond::Identity());
  for (std::size_t f = 0; f < frames; ++f) {
    const double* v = values + f * channels;
    std::size_t c = 0;
    for (std::size_t j = 0; j < out.joints.size(); ++j) {
      const JointBinding& b = rig.binding(j);
      for (Dof d : out.joints[j].channels) {
        const int a = PositionAxis(d);
        if (a < 0) continue;
        vals[f * n + c++] = v[b.position[static_cast<std::size_t>(a)]];
      }
      if (!b.rotates()) continue;
      Eigen::Quaterniond q = rig.LocalRotation(j, v);
      // The sign nearest the previous frame's (on the first frame, w >= 0).
      const double dot = f == 0 ? q.w() : q.coeffs().dot(previous[j].coeffs());
      if (dot < 0) q.coeffs() = -q.coeffs();
      previous[j] = q;
      vals[f * n + c++] = q.w();
      vals[f * n + c++] = q.x();
      vals[f * n + c++] = q.y();
      vals[f * n + c++] = q.z();
    }
  }
}

void RotationParts(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double* v,
                   double* w) noexcept {
  const Eigen::Quaterniond d = a.conjugate() * b;
  *v = d.vec().norm();
  *w = std::fabs(d.w());
}

double AngleOfPartsDeg(double v, double w) noexcept {
  // |<a, b>| = cos(angle / 2); atan2 of the two halves stays accurate near 0 and 180.
  return 2.0 * std::atan2(v, w) * (180.0 / 3.14159265358979323846);
}

double AngleBetweenDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) noexcept {
  double v, w;
  RotationParts(a, b, &v, &w);
  return AngleOfPartsDeg(v, w);
}

}  // namespace keyfit
