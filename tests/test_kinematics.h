// A test-side forward kinematics, written apart from fit/kinematics.cc (rotation matrices from
// Eigen's AngleAxis, channels found by joint and DOF): an independent check of the library's.
#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "fit/skeleton.h"
#include "runtime/clip.h"

namespace keyfit::testing {

struct TestPose {
  std::vector<Eigen::Matrix3d> local, world;  // per joint
  std::vector<Eigen::Vector3d> position;      // world, per joint
  std::vector<Eigen::Vector3d> translation;   // local (the offset or the position channels)
};

// One frame: values in the order of `infos` (found by their joint and DOF).
TestPose TestSideFk(const Skeleton& skeleton, const std::vector<ChannelInfo>& infos,
                    const double* values);

// The pose a fraction u of the way from a to b (frames of `skeleton`) as a player interpolates
// them: each local rotation slerped the shorter way, each local translation straight.
TestPose TestSideBetween(const Skeleton& skeleton, const TestPose& a, const TestPose& b, double u);

// The angle between two rotation matrices, degrees.
double TestSideAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace keyfit::testing
