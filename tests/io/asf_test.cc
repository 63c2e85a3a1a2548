#include "io/asf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "fit/error.h"
#include "fit/fitter.h"
#include "fit/kinematics.h"
#include "fit/measure.h"
#include "io/bvh.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/keyfile.h"
#include "io/sampled.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

std::string Other(const std::string& name) { return testing::MocapDir() + "/other/" + name; }

void ExpectSameAxes(const Skeleton& a, const Skeleton& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t j = 0; j < a.joints.size(); ++j) EXPECT_EQ(a.joints[j].axis, b.joints[j].axis);
}

TEST(AsfTest, EveryErrorHasItsExactMessage) {
  using testing::TestData;
  const testing::BadFileCase asf_cases[] = {
      {"bad_angle_unit.asf", 7, 9, "unknown angle unit 'grad' (expected deg or rad)"},
      {"bad_hierarchy.asf", 49, 16, "bone 'leg' is not in :bonedata"},
      {"bad_dof.asf", 33, 12, "unknown DOF 'l' (expected rx, ry, rz, tx, ty or tz)"},
  };
  for (const auto& c : asf_cases) {
    try {
      ReadAsf(TestData(std::string("bad/") + c.file));
      ADD_FAILURE() << c.file;
    } catch (const ParseError& e) {
      EXPECT_EQ(e.message(), c.message) << c.file;
      EXPECT_EQ(e.line(), c.line) << c.file;
      EXPECT_EQ(e.column(), c.column) << c.file;
    }
  }
  const AsfSkeleton tiny = ReadAsf(TestData("asf/tiny.asf"));
  const testing::BadFileCase amc_cases[] = {
      {"unknown_bone.amc", 8, 1, "(the ASF's path is in the message)"},
      {"dof_count.amc", 7, 1, "bone 'neck' has 2 DOFs in the ASF, got 3 values"},
  };
  for (const auto& c : amc_cases) {
    try {
      ReadAmc(TestData(std::string("bad/") + c.file), tiny, 1.0 / 120);
      ADD_FAILURE() << c.file;
    } catch (const ParseError& e) {
      const std::string expected = std::string(c.file) == "unknown_bone.amc"
                                       ? "bone 'leg' is not in the ASF (" + tiny.path + ")"
                                       : std::string(c.message);
      EXPECT_EQ(e.message(), expected) << c.file;
      EXPECT_EQ(e.line(), c.line) << c.file;
      EXPECT_EQ(e.column(), c.column) << c.file;
    }
  }
  EXPECT_THROW(ParseAsf("", "empty.asf"), ParseError);
  // Parents in a loop: neither bone hangs from the root.
  const std::string loop =
      ":root\n order TX TY TZ RX RY RZ\n:bonedata\n begin\n name a\n end\n begin\n name b\n end\n"
      ":hierarchy\n begin\n a b\n b a\n end\n";
  testing::ExpectThrowsWithMessage<ParseError>(
      [&] { ParseAsf(loop, "loop.asf"); },
      "loop.asf: :hierarchy: bone 'a' is not reached from the root (its parents form a loop)");
  EXPECT_THROW(ParseAsf(":root\n order TX TY TZ RX RY RZ\n", "no_bones.asf"), ParseError);
  EXPECT_THROW(ParseAmc("1\nroot 0 0 0 0 0 0\n", "a.amc", tiny, 0), ParseError);  // no rate
}

// The tiny skeleton by hand: a spine of 10 up, a neck of 5 up and an arm of 8 along x from the
// spine's end; the arm's axis frame is turned -90 degrees about z, so its rx turns about -y.
TEST(AsfTest, KinematicsByHand) {
  const AsfSkeleton asf = ReadAsf(testing::TestData("asf/tiny.asf"));
  auto pose = [&](const std::string& frame) {
    const SampledFile f = ParseAmc("1\n" + frame, "hand.amc", asf, 0.1);
    const Rig rig(f.skeleton, f.samples.infos);
    PoseScratch scratch(rig);
    std::vector<Eigen::Quaterniond> r(rig.joints());
    std::vector<Eigen::Vector3d> p(rig.joints());
    rig.Pose(f.samples.values.data(), scratch, r.data(), p.data());
    std::map<std::string, Eigen::Vector3d> at;
    for (std::size_t j = 0; j < rig.joints(); ++j) {
      const Joint& joint = f.skeleton.joints[j];
      at[joint.end_site ? f.skeleton.joints[static_cast<std::size_t>(joint.parent)].name + "/end"
                        : joint.name] = p[j];
    }
    return at;
  };
  auto near = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return (a - b).norm() < 1e-9;
  };
  const std::string rest = "root 0 0 0 0 0 0\nspine 0 0 0\nneck 0 0\narm 0\n";
  auto at = pose(rest);
  EXPECT_TRUE(near(at["neck"], {0, 10, 0}));
  EXPECT_TRUE(near(at["neck/end"], {0, 15, 0}));
  EXPECT_TRUE(near(at["arm/end"], {8, 10, 0}));
  at = pose("root 0 0 0 0 0 0\nspine 0 0 90\nneck 0 0\narm 0\n");  // spine rz 90
  EXPECT_TRUE(near(at["neck"], {-10, 0, 0}));
  EXPECT_TRUE(near(at["arm/end"], {-10, 8, 0}));
  at = pose("root 1 2 3 0 0 0\nspine 0 0 0\nneck 0 0\narm 90\n");  // arm rx 90, root moved
  EXPECT_TRUE(near(at["arm/end"], {1, 12, 11}));
}

TEST(AsfTest, ReadsTheCmuSkeletonAndMotion) {
  KEYFIT_NEEDS_MOCAP();
  const AsfSkeleton asf = ReadAsf(Other("cmu_01.asf"));
  EXPECT_EQ(asf.bones.size(), 30u);
  EXPECT_DOUBLE_EQ(asf.length_multiplier, 0.45);
  EXPECT_EQ(asf.channels.size(), 62u);
  EXPECT_EQ(asf.channels[0].name, "root.tx");
  EXPECT_EQ(asf.channels[6].name, "lfemur.rx");
  const SampledFile amc = ReadAmc(Other("cmu_01_01.amc"), asf, 1.0 / 120);
  EXPECT_EQ(amc.samples.frames(), 2751u);
  EXPECT_EQ(amc.samples.at(0, 0), 9.37216);
  EXPECT_EQ(amc.samples.at(0, 6), 4.00236);  // lfemur.rx, whatever the AMC line order
}

// The same take as the fairmotion BVH (its frame k + 1 is the AMC's frame k; its joints are the
// root and the ASF's bones, in the same order, under other names). Every joint's world rotation
// agrees, so the axis frames, DOF orders and hierarchy are read right; world positions agree on
// every joint whose chain to the root keeps the ASF's bone lengths: that BVH puts the children of
// thorax and of the wrists at their parent's start (it drops those bones' lengths), so the neck,
// arms and hands are off there by exactly those lengths.
TEST(AsfTest, KinematicsAgreeWithTheSameTakeAsBvh) {
  KEYFIT_NEEDS_MOCAP();
  const AsfSkeleton asf = ReadAsf(Other("cmu_01.asf"));
  const SampledFile amc = ReadAmc(Other("cmu_01_01.amc"), asf, 1.0 / 120);
  const SampledFile bvh = ReadBvh(testing::MocapDir() + "/cmu_01_01_jumps_fairmotion.bvh");
  std::vector<std::size_t> bvh_joint;
  for (std::size_t j = 0; j < bvh.skeleton.joints.size(); ++j)
    if (!bvh.skeleton.joints[j].end_site) bvh_joint.push_back(j);
  ASSERT_EQ(bvh_joint.size(), asf.bones.size() + 1);
  std::map<std::string, std::size_t> asf_joint;
  for (std::size_t j = 0; j < asf.skeleton.joints.size(); ++j)
    if (!asf.skeleton.joints[j].end_site) asf_joint[asf.skeleton.joints[j].name] = j;
  const Rig rig(asf.skeleton, amc.samples.infos);
  const std::set<std::string> kept_lengths = {"root",  "lhipjoint", "lfemur",    "ltibia", "lfoot",
                                              "ltoes", "rhipjoint", "rfemur",    "rtibia", "rfoot",
                                              "rtoes", "lowerback", "upperback", "thorax"};
  double worst_angle = 0, worst_distance = 0;
  std::vector<Eigen::Quaterniond> rot(rig.joints());
  std::vector<Eigen::Vector3d> pos(rig.joints());
  PoseScratch scratch(rig);
  for (std::size_t f = 0; f < amc.samples.frames(); f += 5) {
    rig.Pose(amc.samples.values.data() + f * amc.samples.channels(), scratch, rot.data(),
             pos.data());
    const auto b =
        testing::TestSideFk(bvh.skeleton, bvh.samples.infos,
                            bvh.samples.values.data() + (f + 1) * bvh.samples.channels());
    for (std::size_t k = 0; k <= asf.bones.size(); ++k) {
      const std::string name = k == 0 ? "root" : asf.bones[k - 1].name;
      const std::size_t a = asf_joint.at(name);
      worst_angle = std::max(
          worst_angle, testing::TestSideAngleDeg(rot[a].toRotationMatrix(), b.world[bvh_joint[k]]));
      if (kept_lengths.count(name))
        worst_distance = std::max(worst_distance, (pos[a] - b.position[bvh_joint[k]]).norm());
    }
  }
  EXPECT_LT(worst_angle, 0.01);      // degrees; the BVH keeps 4 to 5 decimals
  EXPECT_LT(worst_distance, 0.002);  // units (a human is about 26 tall)
}

// For BVH the axis frames are folded into each joint's rotation: the converted skeleton and
// values have the same world poses, frame by frame, and continuous curves.
TEST(AsfTest, ToEulerSkeletonKeepsEveryWorldPose) {
  KEYFIT_NEEDS_MOCAP();
  const AsfSkeleton asf = ReadAsf(Other("cmu_01.asf"));
  const SampledFile amc = ReadAmc(Other("cmu_01_01.amc"), asf, 1.0 / 120);
  const Samples& s = amc.samples;
  const Rig rig(asf.skeleton, s.infos);
  Skeleton euler;
  std::vector<double> values;
  ToEulerSkeleton(rig, s.values.data(), s.frames(), s.channels(), &euler, &values);
  std::vector<ChannelInfo> infos;
  const char* names[] = {"Xposition", "Yposition", "Zposition",
                         "Xrotation", "Yrotation", "Zrotation"};
  for (const Joint& j : euler.joints) {
    EXPECT_FALSE(j.has_axis());
    for (Dof d : j.channels)
      infos.push_back({j.name + "." + names[static_cast<int>(d)], j.name, d, "deg"});
  }
  const std::size_t n = infos.size();
  ASSERT_EQ(values.size(), s.frames() * n);
  double worst = 0, worst_step = 0;
  for (std::size_t f = 0; f < s.frames(); f += 3) {
    const auto a = testing::TestSideFk(asf.skeleton, s.infos, s.values.data() + f * s.channels());
    const auto b = testing::TestSideFk(euler, infos, values.data() + f * n);
    for (std::size_t j = 0; j < a.position.size(); ++j)
      worst = std::max(worst, (a.position[j] - b.position[j]).norm());
    if (f >= 3)
      for (std::size_t c = 0; c < n; ++c)
        worst_step = std::max(worst_step, std::fabs(values[f * n + c] - values[(f - 3) * n + c]));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_step, 60);  // degrees in 3 frames: no flips left (the fastest joint turns ~30)
}

// Written back: the ASF reads as the same skeleton, the AMC as the same values to 6 decimals.
TEST(AsfTest, WriteThenReadIsTheSameSkeletonAndMotion) {
  KEYFIT_NEEDS_MOCAP();
  const AsfSkeleton asf = ReadAsf(Other("cmu_01.asf"));
  const SampledFile amc = ReadAmc(Other("cmu_01_01.amc"), asf, 1.0 / 120);
  const AsfSkeleton back = ParseAsf(FormatAsf(asf.skeleton), "back.asf");
  ASSERT_EQ(back.skeleton.joints.size(), asf.skeleton.joints.size());
  for (std::size_t j = 0; j < asf.skeleton.joints.size(); ++j) {
    const Joint& a = asf.skeleton.joints[j];
    const Joint& b = back.skeleton.joints[j];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.parent, b.parent);
    EXPECT_EQ(a.channels, b.channels);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.offset[k], b.offset[k], 1e-9) << a.name;
    // The same rotation (q and -q are one).
    const double dot = std::fabs(a.axis[0] * b.axis[0] + a.axis[1] * b.axis[1] +
                                 a.axis[2] * b.axis[2] + a.axis[3] * b.axis[3]);
    EXPECT_NEAR(dot, 1.0, 1e-12) << a.name;
  }
  const SampledFile again =
      ParseAmc(FormatAmc(asf.skeleton, amc.samples.infos, amc.samples.values.data(),
                         amc.samples.frames(), "back.asf"),
               "back.amc", back, 1.0 / 120);
  ASSERT_EQ(again.samples.values.size(), amc.samples.values.size());
  for (std::size_t i = 0; i < amc.samples.values.size(); ++i)
    ASSERT_NEAR(again.samples.values[i], amc.samples.values[i], 5.000001e-7) << i;  // 6 decimals
  // A BVH's skeleton is not an ASF's.
  const SampledFile walk = ReadBvh(testing::TestData("walk.bvh"));
  EXPECT_THROW(FormatAsf(walk.skeleton), InvalidArgument);
}

// The CMU take fitted within tolerance as written and read back, and baked to CSV and read again.
TEST(AsfTest, TheCmuTakeFitsWithinToleranceAndBakesBack) {
  KEYFIT_NEEDS_MOCAP();
  const AsfSkeleton asf = ReadAsf(Other("cmu_01.asf"));
  const SampledFile amc = ReadAmc(Other("cmu_01_01.amc"), asf, 1.0 / 120);
  FitOptions o;
  o.threads = 2;
  const KeyFile written{DescribeSource(amc), FitClip(amc.samples, o)};
  const KeyFile back = ParseKeyFile(FormatKeyFile(written), "amc.keys.json");
  EXPECT_EQ(back.source.format, SampleFormat::kAmc);
  ExpectSameAxes(asf.skeleton, back.source.skeleton);
  EXPECT_LE(testing::WorstRatio(back.clip, amc.samples, 0.5, 0.1), 1.0);
  const FitReport r = MeasureFit(back.clip, amc.samples, o.tolerance);
  EXPECT_TRUE(r.within());
  EXPECT_LT(r.TotalKeys() * 10, r.TotalSamples());
  const PoseArray baked = Bake(back.clip, amc.samples.times_s);
  std::vector<std::string> names;
  for (const ChannelInfo& i : back.clip.infos) names.push_back(i.name);
  const SampledFile csv =
      ParseCsv(FormatCsv(names, baked.times_s(), baked.values().data()), "amc.csv");
  EXPECT_LE(testing::WorstRatio(back.clip, csv.samples, 1e-9, 1e-9), 1.0);
}

}  // namespace
}  // namespace keyfit
