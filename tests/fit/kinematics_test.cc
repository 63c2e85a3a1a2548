#include "fit/kinematics.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "fit/error.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

const char* kDofName[] = {"Xposition", "Yposition", "Zposition",
                          "Xrotation", "Yrotation", "Zrotation"};

// A root with the given rotation order (and optionally positions), a child 10 up, and an End Site
// 5 along x from the child.
struct Chain {
  Skeleton skeleton;
  std::vector<ChannelInfo> infos;
};

Chain MakeChain(const std::string& order, bool positions) {
  Chain c;
  Joint root;
  root.name = "root";
  root.offset = {1, 2, 3};
  if (positions) root.channels = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
  for (char axis : order)
    root.channels.push_back(axis == 'X'   ? Dof::kXRotation
                            : axis == 'Y' ? Dof::kYRotation
                                          : Dof::kZRotation);
  Joint child;
  child.name = "child";
  child.parent = 0;
  child.offset = {0, 10, 0};
  child.channels = {Dof::kZRotation, Dof::kXRotation, Dof::kYRotation};
  Joint end;
  end.name = "End Site";
  end.parent = 1;
  end.end_site = true;
  end.offset = {5, 0, 0};
  c.skeleton.joints = {root, child, end};
  for (const Joint& j : c.skeleton.joints)
    for (Dof d : j.channels)
      c.infos.push_back({j.name + "." + kDofName[static_cast<int>(d)], j.name, d, "deg"});
  return c;
}

void ExpectNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

struct Posed {
  std::vector<Eigen::Quaterniond> rotation;
  std::vector<Eigen::Vector3d> position;
};
Posed PoseOf(const Chain& c, const std::vector<double>& values) {
  const Rig rig(c.skeleton, c.infos);
  Posed p{std::vector<Eigen::Quaterniond>(3), std::vector<Eigen::Vector3d>(3)};
  PoseScratch scratch(rig);
  rig.Pose(values.data(), scratch, p.rotation.data(), p.position.data());
  return p;
}

// A 90-degree turn about each axis, by hand: the child (10 up) and the End Site (5 along x from
// it, the child not turned) land where the turn takes them, for every order listing that axis.
TEST(KinematicsTest, NinetyDegreeTurnsAboutEachAxisForEveryOrder) {
  for (const std::string order : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    const Chain c = MakeChain(order, false);
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> v(6, 0.0);
      v[order.find("XYZ"[axis])] = 90;
      const Posed p = PoseOf(c, v);
      const Eigen::Vector3d root(1, 2, 3);
      // Rx(90): y -> z, x -> x; Ry(90): x -> -z, y -> y; Rz(90): y -> -x, x -> y.
      const Eigen::Vector3d up[] = {{0, 0, 10}, {0, 10, 0}, {-10, 0, 0}};
      const Eigen::Vector3d along[] = {{5, 0, 0}, {0, 0, -5}, {0, 5, 0}};
      SCOPED_TRACE(order + " axis " + "XYZ"[axis]);
      ExpectNear(p.position[0], root);
      ExpectNear(p.position[1], root + up[axis]);
      ExpectNear(p.position[2], root + up[axis] + along[axis]);
    }
  }
}

// Order matters: Z then X is not X then Z. ZX: R = Rz(90) Rx(90) takes up (0,10,0) to (0,0,10);
// XZ: R = Rx(90) Rz(90) takes it to (-10,0,0).
TEST(KinematicsTest, CompositionsFollowTheListedOrder) {
  const Chain zxy = MakeChain("ZXY", false), xzy = MakeChain("XZY", false);
  ExpectNear(PoseOf(zxy, {90, 90, 0, 0, 0, 0}).position[1], Eigen::Vector3d(1, 2, 13));
  ExpectNear(PoseOf(xzy, {90, 90, 0, 0, 0, 0}).position[1], Eigen::Vector3d(-9, 2, 3));
  // The child's own turn moves its End Site, not itself: Z 90 at the child takes x to y.
  const Posed p = PoseOf(zxy, {0, 0, 0, 90, 0, 0});
  ExpectNear(p.position[1], Eigen::Vector3d(1, 12, 3));
  ExpectNear(p.position[2], Eigen::Vector3d(1, 17, 3));
}

TEST(KinematicsTest, PositionChannelsReplaceTheOffset) {
  const Chain c = MakeChain("ZXY", true);
  const Posed p = PoseOf(c, {7, 8, 9, 0, 0, 0, 0, 0, 0});
  ExpectNear(p.position[0], Eigen::Vector3d(7, 8, 9));
  ExpectNear(p.position[1], Eigen::Vector3d(7, 18, 9));
}

TEST(KinematicsTest, AgreesWithATestSideFkOnRandomPosesOfEveryOrder) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> angle(-400, 400), pos(-50, 50);
  for (const std::string order : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    const Chain c = MakeChain(order, true);
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<double> v(9);
      for (int i = 0; i < 3; ++i) v[i] = pos(rng);
      for (int i = 3; i < 9; ++i) v[i] = angle(rng);
      const Posed p = PoseOf(c, v);
      const testing::TestPose t = testing::TestSideFk(c.skeleton, c.infos, v.data());
      for (int j = 0; j < 3; ++j) {
        ExpectNear(p.position[j], t.position[j], 1e-9);
        EXPECT_LT(testing::TestSideAngleDeg(p.rotation[j].toRotationMatrix(), t.world[j]), 1e-5);
      }
    }
  }
}

TEST(KinematicsTest, AngleBetweenRotations) {
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  EXPECT_EQ(AngleBetweenDeg(id, id), 0);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()));
  EXPECT_NEAR(AngleBetweenDeg(q, q), 0, 1e-12);
  EXPECT_NEAR(AngleBetweenDeg(id, q), 0.5 * 180 / 3.14159265358979323846, 1e-10);
  const Eigen::Quaterniond minus(-q.w(), -q.x(), -q.y(), -q.z());  // the same rotation
  EXPECT_NEAR(AngleBetweenDeg(q, minus), 0, 1e-12);
  const Eigen::Quaterniond r(Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(AngleBetweenDeg(q * r, q), 3.0 * 180 / 3.14159265358979323846, 1e-9);
}

TEST(KinematicsTest, BindingNamesWhatIsMissing) {
  Chain c = MakeChain("ZXY", false);
  c.infos.pop_back();  // child.Yrotation
  testing::ExpectThrowsWithMessage<InvalidArgument>(
      [&] { Rig(c.skeleton, c.infos); }, "joint 'child' has a DOF that no channel drives");
  // A channel of a joint the skeleton has not: refused, not fitted unseen by the skeleton.
  Chain d = MakeChain("ZXY", false);
  d.infos.push_back(ChannelInfo("prop.Xrotation", "prop", Dof::kXRotation, "deg"));
  testing::ExpectThrowsWithMessage<InvalidArgument>(
      [&] { Rig(d.skeleton, d.infos); },
      "channel 'prop.Xrotation': the skeleton has no joint 'prop'");
}

}  // namespace
}  // namespace keyfit
