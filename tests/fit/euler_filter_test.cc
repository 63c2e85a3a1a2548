#include "fit/euler_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "fit/fitter.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

constexpr double kPi = 3.14159265358979323846;

Dof RotationDof(char axis) {
  return axis == 'X' ? Dof::kXRotation : axis == 'Y' ? Dof::kYRotation : Dof::kZRotation;
}

// One joint with three rotation channels in `order`, driven along a smooth path of rotations,
// written as Euler triples that flip families and wrap by 360 at random frames: what exporters do.
struct FlippyClip {
  Skeleton skeleton;
  Samples samples;
  std::vector<Eigen::Matrix3d> truth;
};

FlippyClip MakeFlippy(const std::string& order, std::uint64_t seed) {
  FlippyClip c;
  Joint j;
  j.name = "neck";
  for (char a : order) j.channels.push_back(RotationDof(a));
  c.skeleton.joints = {j};
  for (char a : order)
    c.samples.infos.push_back(
        {"neck." + std::string(1, a) + "rotation", "neck", RotationDof(a), "deg"});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const int frames = 400;
  const int axis[3] = {order[0] - 'X', order[1] - 'X', order[2] - 'X'};
  for (int f = 0; f < frames; ++f) {
    const double t = f / 120.0;
    // A smooth path of moderate turns about every axis (away from gimbal lock in every order,
    // where Euler angles move fast however they are written).
    const Eigen::Matrix3d r =
        (Eigen::AngleAxisd(0.8 * std::sin(1.3 * t), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.6 * std::sin(0.7 * t + 1), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.9 * std::sin(2.1 * t + 2), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    c.truth.push_back(r);
    // Eigen's decomposition: first angle in [0, pi], the others in [-pi, pi]: it flips families.
    Eigen::Vector3d e = r.eulerAngles(axis[0], axis[1], axis[2]) * (180 / kPi);
    if (u(rng) < 0.3) e = Eigen::Vector3d(e[0] + 180, 180 - e[1], e[2] + 180);  // the other family
    for (int k = 0; k < 3; ++k) e[k] += 360.0 * std::floor(u(rng) * 3 - 1);     // and wraps
    c.samples.times_s.push_back(t);
    for (int k = 0; k < 3; ++k) c.samples.values.push_back(e[k]);
  }
  c.samples.frame_time_s = 1.0 / 120;
  return c;
}

TEST(EulerFilterTest, FlipsAndWrapsBecomeContinuousCurvesOfTheSameRotations) {
  for (const std::string order : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    for (std::uint64_t seed : {1u, 2u}) {
      FlippyClip c = MakeFlippy(order, seed);
      const Samples source = c.samples;
      const Rig rig(c.skeleton, c.samples.infos);
      const EulerFilterReport report = ApplyEulerFilter(rig, &c.samples);
      SCOPED_TRACE(order + " seed " + std::to_string(seed));
      EXPECT_EQ(report.joints.size(), 1u);
      double worst_step = 0, worst_source_step = 0, worst_angle = 0;
      for (std::size_t f = 0; f < c.samples.frames(); ++f) {
        const testing::TestPose filtered =
            testing::TestSideFk(c.skeleton, c.samples.infos, c.samples.values.data() + 3 * f);
        worst_angle =
            std::max(worst_angle, testing::TestSideAngleDeg(filtered.local[0], c.truth[f]));
        if (f == 0) continue;
        for (int k = 0; k < 3; ++k) {
          worst_step = std::max(worst_step, std::fabs(c.samples.at(f, k) - c.samples.at(f - 1, k)));
          worst_source_step =
              std::max(worst_source_step, std::fabs(source.at(f, k) - source.at(f - 1, k)));
        }
      }
      EXPECT_LT(worst_angle, 1e-5);       // the same rotation at every frame
      EXPECT_GT(worst_source_step, 170);  // the source jumps ...
      EXPECT_LT(worst_step, 12);          // ... the filtered curves do not
    }
  }
}

std::size_t JumpKeys(const Clip& clip) {
  std::size_t n = 0;
  for (const Channel& c : clip.channels)
    for (const Keyframe& k : c.keys()) n += k.has_jump;
  return n;
}

// Flips fitted as they are become jump keys (and many keys); filtered, none, and far fewer keys.
TEST(EulerFilterTest, FlipsNoLongerBecomeJumpKeys) {
  for (const std::string order : {"XYZ", "ZXY", "YZX"}) {
    FlippyClip c = MakeFlippy(order, 7);
    FitOptions o;
    o.threads = 1;
    const Clip raw = FitClip(c.samples, o);
    const Rig rig(c.skeleton, c.samples.infos);
    ApplyEulerFilter(rig, &c.samples);
    const Clip filtered = FitClip(c.samples, o);
    SCOPED_TRACE(order);
    EXPECT_GT(JumpKeys(raw), 20u);
    EXPECT_EQ(JumpKeys(filtered), 0u);
    EXPECT_LT(filtered.KeyCount() * 3, raw.KeyCount());
  }
}

TEST(EulerFilterTest, OneOrTwoRotationChannelsOnlyLoseWraps) {
  Joint j;
  j.name = "knee";
  j.channels = {Dof::kXRotation, Dof::kZRotation};
  Skeleton skeleton;
  skeleton.joints = {j};
  Samples s = testing::MakeClip({"knee.Xrotation", "knee.Zrotation"},
                                {{170, -175, -160, 178}, {10, 20, 30, 40}}, {0, 1, 2, 3}, 1);
  s.infos[0].joint = s.infos[1].joint = "knee";
  const Rig rig(skeleton, s.infos);
  const EulerFilterReport report = ApplyEulerFilter(rig, &s);
  EXPECT_TRUE(report.joints.empty());
  EXPECT_EQ(s.ChannelValues(0), (std::vector<double>{170, 185, 200, 178}));
  EXPECT_EQ(s.ChannelValues(1), (std::vector<double>{10, 20, 30, 40}));
}

// Two writings of the same motion (one flipping families and wrapping at random frames, one
// filtered) align frame by frame to the same triples: the channel differences of the same
// rotations vanish, while the rotations stay what each frame wrote.
TEST(EulerFilterTest, AlignedTriplesOfTheSameRotationsEqualTheReference) {
  for (const std::string order : {"XYZ", "ZXY", "YZX", "ZYX"}) {
    FlippyClip c = MakeFlippy(order, 3);
    const Rig rig(c.skeleton, c.samples.infos);
    Samples reference = c.samples;
    ApplyEulerFilter(rig, &reference);
    std::vector<double> other = c.samples.values;  // the flippy writing
    double before = 0, after = 0, worst_angle = 0;
    for (std::size_t i = 0; i < other.size(); ++i)
      before = std::max(before, std::fabs(other[i] - reference.values[i]));
    AlignEulerTo(rig, reference, &other);
    for (std::size_t f = 0; f < reference.frames(); ++f) {
      for (int k = 0; k < 3; ++k)
        after = std::max(after, std::fabs(other[f * 3 + k] - reference.values[f * 3 + k]));
      const testing::TestPose aligned =
          testing::TestSideFk(c.skeleton, c.samples.infos, other.data() + 3 * f);
      worst_angle = std::max(worst_angle, testing::TestSideAngleDeg(aligned.local[0], c.truth[f]));
    }
    SCOPED_TRACE(order);
    EXPECT_GT(before, 170);
    EXPECT_LT(after, 1e-9);
    EXPECT_LT(worst_angle, 1e-5);
  }
}

}  // namespace
}  // namespace keyfit
