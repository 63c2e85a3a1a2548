#include "test_kinematics.h"

#include <cmath>
#include <map>
#include <string>

namespace keyfit::testing {

TestPose TestSideFk(const Skeleton& skeleton, const std::vector<ChannelInfo>& infos,
                    const double* values) {
  std::map<std::pair<std::string, Dof>, double> by_dof;  // channels by joint and DOF
  for (std::size_t c = 0; c < infos.size(); ++c) by_dof[{infos[c].joint, infos[c].dof}] = values[c];
  const double rad = 3.14159265358979323846 / 180;
  TestPose pose;
  for (const Joint& j : skeleton.joints) {
    Eigen::Vector3d t(j.offset[0], j.offset[1], j.offset[2]);
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    for (Dof d : j.channels) {
      const int k = static_cast<int>(d);
      const double v = by_dof.at({j.name, d});
      if (k < 3) t[k] = v;
      if (k >= 3)
        r = r * Eigen::AngleAxisd(v * rad, Eigen::Vector3d::Unit(k - 3)).toRotationMatrix();
    }
    // An axis frame A (ASF): the joint turns by A R A^-1.
    const Eigen::Quaterniond axis(j.axis[0], j.axis[1], j.axis[2], j.axis[3]);
    r = axis.toRotationMatrix() * r * axis.toRotationMatrix().transpose();
    pose.local.push_back(r);
    pose.translation.push_back(t);
    if (j.parent < 0) {
      pose.world.push_back(r);
      pose.position.push_back(t);
    } else {
      const std::size_t p = static_cast<std::size_t>(j.parent);
      pose.position.push_back(pose.position[p] + pose.world[p] * t);
      pose.world.push_back(pose.world[p] * r);
    }
  }
  return pose;
}

TestPose TestSideBetween(const Skeleton& skeleton, const TestPose& a, const TestPose& b, double u) {
  TestPose pose;
  for (std::size_t k = 0; k < skeleton.joints.size(); ++k) {
    const Eigen::Quaterniond qa(a.local[k]);
    Eigen::Quaterniond qb(b.local[k]);
    if (qa.dot(qb) < 0) qb.coeffs() *= -1;
    // Slerp by its definition: qa (qa^-1 qb)^u.
    const Eigen::AngleAxisd step(qa.conjugate() * qb);
    const Eigen::Matrix3d r =
        (qa * Eigen::Quaterniond(Eigen::AngleAxisd(u * step.angle(), step.axis())))
            .toRotationMatrix();
    const Eigen::Vector3d t = a.translation[k] + u * (b.translation[k] - a.translation[k]);
    pose.local.push_back(r);
    pose.translation.push_back(t);
    const int parent = skeleton.joints[k].parent;
    if (parent < 0) {
      pose.world.push_back(r);
      pose.position.push_back(t);
    } else {
      const std::size_t p = static_cast<std::size_t>(parent);
      pose.position.push_back(pose.position[p] + pose.world[p] * t);
      pose.world.push_back(pose.world[p] * r);
    }
  }
  return pose;
}

double TestSideAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / 3.14159265358979323846;
}

}  // namespace keyfit::testing
