// A skeleton's motion written as glTF or FBX (keyfit fit IN.bvh -o OUT.glb / OUT.fbx) through the
// library's entry points (convert/fit.h, convert/bake.h), played between the source's frames. For
// glTF the source as a player interpolates its frames is its LINEAR glTF (keyfit bake: a key on
// every frame, rotations slerped between them), and the tests' own player (tests/test_gltf.h)
// plays both at 3 points inside every frame span and every 1/120 s; for FBX, the FBX read at 120
// fps is posed by the tests' own forward kinematics (tests/test_kinematics.h) against the frames
// slerped there.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include "convert/bake.h"
#include "convert/fit.h"
#include "convert/verify.h"
#include "io/bvh.h"
#include "io/fbx.h"
#include "test_gltf.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::TempDir;
using testing::TestGltf;

// A 3-joint arm at 30 fps (cm) whose elbow swings 120 degrees and back twice a second: up to 25
// degrees in one frame, where a curve through the frames strays far from the straight way
// between them.
std::string FastArmBvh() {
  std::string s =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n  JOINT Arm\n  {\n    OFFSET 0 10 0\n    CHANNELS 3 "
      "Zrotation Xrotation Yrotation\n    JOINT Elbow\n    {\n      OFFSET 0 30 0\n      "
      "CHANNELS 3 Zrotation Xrotation Yrotation\n      End Site\n      {\n        OFFSET 0 30 "
      "0\n      }\n    }\n  }\n}\nMOTION\nFrames: 60\nFrame Time: 0.0333333\n";
  const double pi = 3.14159265358979323846;
  for (int f = 0; f < 60; ++f) {
    const double t = f / 30.0;
    const double elbow = 60 * std::sin(2 * pi * 2 * t) + 10 * std::sin(2 * pi * 0.3 * t);
    const double arm = 20 * std::sin(2 * pi * 0.5 * t);
    s += std::to_string(5 * t) + " 90 0 0 0 0 " + std::to_string(arm) + " 0 " +
         std::to_string(0.3 * arm) + " " + std::to_string(elbow) + " " +
         std::to_string(0.2 * elbow) + " 0\n";
  }
  return s;
}

// The worst world distance between two glTFs' nodes (the same names, in the same order) at every
// 1/120 s and at 3 points inside every span of `source`'s samplers.
double WorstDistance(const TestGltf& source, const TestGltf& fitted) {
  std::set<double> times;
  double lo = 1e300, hi = -1e300;
  for (const testing::TestSampler& s : testing::TestSamplers(source, 0)) {
    lo = std::min(lo, s.times.front());
    hi = std::max(hi, s.times.back());
    for (std::size_t k = 0; k + 1 < s.times.size(); ++k)
      for (int q = 1; q < 4; ++q) times.insert(s.times[k] + (s.times[k + 1] - s.times[k]) * q / 4);
  }
  for (double f = std::ceil(lo * 120); f / 120 <= hi; f += 1) times.insert(f / 120);
  double worst = 0;
  const std::size_t n = source.json["nodes"].size();
  EXPECT_EQ(fitted.json["nodes"].size(), n);
  for (double t : times) {
    const testing::TestScenePose a = testing::TestPlay(source, 0, t);
    const testing::TestScenePose b = testing::TestPlay(fitted, 0, t);
    for (std::size_t i = 0; i < n; ++i)
      worst = std::max(
          worst, (a.world[i].topRightCorner<3, 1>() - b.world[i].topRightCorner<3, 1>()).norm());
  }
  return worst;
}

// The arm (FastArmBvh at `bvh`) fitted to `output` at a 1 mm world bound, one thread.
FitRequest ArmRequest(const std::string& bvh, const std::string& output) {
  FitRequest r;
  r.inputs = {bvh};
  r.output = output;
  r.threads = 1;
  r.tolerance.units = "cm";
  r.tolerance.world = "1mm";
  return r;
}

// Fits r: one file, its report's frames the source's though measured at `inside` points inside
// each frame span too, and the report saying so.
void FitArm(const FitRequest& r, std::size_t inside, FileReport* fr) {
  CheckFitRequest(r);
  const FitOutcome o = Fit(r, 0);
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  ASSERT_EQ(o.files.size(), 1u);
  *fr = o.files[0];
  EXPECT_EQ(fr->report.frames, 60u);
  EXPECT_NE(fr->measured_at.find(" " + std::to_string(inside) + " points inside every frame span"),
            std::string::npos)
      << fr->measured_at;
}

// The worst distance of any joint a report holds.
double WorstOf(const FitReport& report) {
  double worst = 0;
  for (const JointReport& j : report.joints) worst = std::max(worst, j.max_distance);
  return worst;
}

// `keyfit verify` of a fit's output against its source: it measures at the times the fit did
// (the same `measured at`); its worst distance.
double VerifiedWorst(const FitRequest& r, const FileReport& fit) {
  VerifyRequest v;
  v.source = r.inputs.at(0);
  v.keys = r.output;
  v.tolerance = r.tolerance;
  const VerifyOutcome checked = Verify(v);
  EXPECT_EQ(checked.status, Status::kOk) << checked.message;
  if (checked.files.size() != 1) {
    ADD_FAILURE() << checked.files.size() << " files verified";
    return -1;
  }
  EXPECT_EQ(checked.files[0].measured_at, fit.measured_at);
  return WorstOf(checked.files[0].report);
}

TEST(GltfBetweenFramesTest, AFastBvhIsWithinTheWorldBoundBetweenItsFramesAsAPlayerSeesIt) {
  const TempDir dir;
  const std::string bvh = dir.Path("arm.bvh");
  std::ofstream(bvh) << FastArmBvh();
  BakeRequest dense;
  dense.input = bvh;
  dense.output = dir.Path("arm.dense.glb");
  dense.units = "cm";
  ASSERT_EQ(Bake(dense).status, Status::kOk);
  for (bool linear : {false, true}) {
    SCOPED_TRACE(linear ? "LINEAR" : "CUBICSPLINE");
    FitRequest r = ArmRequest(bvh, dir.Path(linear ? "arm.linear.glb" : "arm.glb"));
    r.linear = linear;
    FileReport fr;
    ASSERT_NO_FATAL_FAILURE(FitArm(r, 3, &fr));
    // Fewer keys than frames (LINEAR needs the elbow's every frame), and within the bound
    // between the frames as the test plays them.
    const TestGltf fitted = testing::ReadTestGltf(r.output);
    std::size_t keys = 0, tracks = 0;
    for (const testing::TestSampler& s : testing::TestSamplers(fitted, 0)) {
      keys += s.times.size();
      ++tracks;
    }
    EXPECT_LT(keys, (linear ? 3 : 2) * 60 * tracks / 4);
    const double worst = WorstDistance(testing::ReadTestGltf(dense.output), fitted);
    EXPECT_LE(worst, 0.001 * (1 + 1e-5) + 1e-7);
    EXPECT_GT(worst, 0.0005);  // a real fit, not a key on every frame
    // verify measures the same times: the same worst distance as the fit reported.
    EXPECT_EQ(VerifiedWorst(r, fr), WorstOf(fr.report));
  }
}

TEST(FbxBetweenFramesTest, AFastBvhsFbxIsWithinTheWorldBoundBetweenItsFrames) {
  const TempDir dir;
  const std::string bvh = dir.Path("arm.bvh");
  std::ofstream(bvh) << FastArmBvh();
  const FitRequest r = ArmRequest(bvh, dir.Path("arm.fbx"));
  FileReport fr;
  // An FBX's Euler curves are held to the frames slerped at 480 points a second (15 inside a
  // 30 fps span), where a glTF's quaternions are held at 3.
  ASSERT_NO_FATAL_FAILURE(FitArm(r, 15, &fr));
  // The source's frames and, 31 times inside each span, the frames slerped; the FBX's curves read
  // at those times (every 32nd of a frame, twice as often as keyfit measures). Each joint and the
  // End Site, posed by the tests' own kinematics.
  constexpr std::size_t kPer = 32;
  const SampledFile src = ReadBvh(bvh);
  const SampledFile fbx = ReadFbx(r.output, "", src.samples.frame_time_s / kPer);
  ASSERT_EQ(fbx.samples.frames(), 59u * kPer + 1);
  ASSERT_EQ(fbx.skeleton.joints.size(), src.skeleton.joints.size());
  const std::size_t C = src.samples.channels(), D = fbx.samples.channels();
  double worst = 0, at_frames = 0;
  for (std::size_t i = 0; i < fbx.samples.frames(); ++i) {
    const std::size_t f = i / kPer, k = i % kPer;
    const testing::TestPose a =
        testing::TestSideFk(src.skeleton, src.samples.infos, src.samples.values.data() + f * C);
    const testing::TestPose want =
        k == 0
            ? a
            : testing::TestSideBetween(src.skeleton, a,
                                       testing::TestSideFk(src.skeleton, src.samples.infos,
                                                           src.samples.values.data() + (f + 1) * C),
                                       static_cast<double>(k) / kPer);
    const testing::TestPose got =
        testing::TestSideFk(fbx.skeleton, fbx.samples.infos, fbx.samples.values.data() + i * D);
    for (std::size_t j = 0; j < want.position.size(); ++j) {
      const double d = (got.position[j] - want.position[j]).norm();
      worst = std::max(worst, d);
      if (k == 0) at_frames = std::max(at_frames, d);
    }
  }
  EXPECT_LE(worst, 0.1 * (1 + 1e-5) + 1e-7);  // 1 mm in cm
  EXPECT_GT(worst, 0.05);                     // a real fit, not a key on every frame
  // The keys: fewer than one a frame, though the bound holds between the frames.
  double keys = 0;
  for (const ChannelReport& c : fr.report.channels) keys += static_cast<double>(c.keys);
  EXPECT_LT(keys, 0.5 * 60 * static_cast<double>(fr.report.channels.size()));
  // verify measures the same times and the same worst distance.
  EXPECT_NEAR(VerifiedWorst(r, fr), WorstOf(fr.report), 1e-9);
  EXPECT_NEAR(worst, WorstOf(fr.report), 1e-6);  // what the tests see is what keyfit reported
}

// An FBX source has curves between its frames: a fit of it (here keyfit's FBX of the arm, 30 fps)
// is measured against them at 240 points a second, 7 inside each frame span, where a BVH's frames
// slerped are measured at 120 (3 inside), and verify measures the same times.
TEST(FbxBetweenFramesTest, AnFbxSourceIsMeasuredOnItsOwnCurvesAt240ASecond) {
  const TempDir dir;
  const std::string bvh = dir.Path("arm.bvh");
  std::ofstream(bvh) << FastArmBvh();
  FileReport arm;
  ASSERT_NO_FATAL_FAILURE(FitArm(ArmRequest(bvh, dir.Path("arm.fbx")), 15, &arm));
  for (const char* out : {"refit.glb", "refit.fbx"}) {
    SCOPED_TRACE(out);
    const FitRequest r = ArmRequest(dir.Path("arm.fbx"), dir.Path(out));
    CheckFitRequest(r);
    const FitOutcome o = Fit(r, 0);
    ASSERT_EQ(o.status, Status::kOk) << o.message;
    ASSERT_EQ(o.files.size(), 1u);
    const FileReport& fr = o.files[0];
    EXPECT_EQ(fr.report.frames, 60u);
    EXPECT_NE(fr.measured_at.find("every frame and 7 points inside every frame span"),
              std::string::npos)
        << fr.measured_at;
    EXPECT_NE(fr.measured_at.find("the source's own curves there"), std::string::npos)
        << fr.measured_at;
    EXPECT_LE(WorstOf(fr.report), 0.1 * (1 + 1e-5));
    EXPECT_NEAR(VerifiedWorst(r, fr), WorstOf(fr.report), 1e-6);
  }
}

// A bounded fit's FBX is held, read back, to its bounds: the CMU ASF/AMC take read at 30 fps
// passes its root through Y = -90 degrees at 67.19 s, where the root's angles worked out from the
// rotation read back (an ASF joint: its axes are not the FBX's) are degrees from the fit's though
// the rotation is within. It was refused, held to the fit's own split among the channels.
TEST(FbxBetweenFramesTest, AnAsfTakeThroughGimbalLockIsWrittenWithinItsWorldBound) {
  KEYFIT_NEEDS_MOCAP();
  const TempDir dir;
  FitRequest r;
  r.inputs = {testing::MocapDir() + "/other/cmu_01.asf",
              testing::MocapDir() + "/other/cmu_01_01.amc"};
  r.output = dir.Path("take.fbx");
  r.threads = 2;
  r.frame_time_s = 1.0 / 30;
  r.tolerance.world = "0.5";
  CheckFitRequest(r);
  const FitOutcome o = Fit(r, 0);
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  ASSERT_EQ(o.files.size(), 1u);
  const FileReport& fr = o.files[0];
  EXPECT_NE(fr.measured_at.find(" 15 points inside every frame span"), std::string::npos)
      << fr.measured_at;
  EXPECT_LE(WorstOf(fr.report), 0.5);
  EXPECT_GT(WorstOf(fr.report), 0.25);  // a fit to the bound, not a key on every sample
  // The root's angles read back at 67.19 s are far from the source's: what the fit no longer
  // holds the file to (the bound holds the rotation).
  double root_worst = 0;
  for (const ChannelReport& c : fr.report.channels)
    if (c.name.rfind("root.r", 0) == 0) root_worst = std::max(root_worst, c.max_error);
  EXPECT_GT(root_worst, 1.0);
  // verify measures the same times, to the same bound, and finds the file within.
  VerifyRequest v;
  v.source = r.inputs[1];
  v.keys = r.output;
  v.frame_time_s = r.frame_time_s;
  v.tolerance = r.tolerance;
  v.tolerance.skeleton = r.inputs[0];
  const VerifyOutcome checked = Verify(v);
  ASSERT_EQ(checked.status, Status::kOk) << checked.message;
  ASSERT_EQ(checked.files.size(), 1u);
  EXPECT_EQ(checked.files[0].measured_at, fr.measured_at);
  EXPECT_NEAR(WorstOf(checked.files[0].report), WorstOf(fr.report), 1e-9);
}

TEST(FbxBetweenFramesTest, ABoundFloat32CannotHoldIsRefusedNamingTheJoint) {
  const TempDir dir;
  const std::string bvh = dir.Path("arm.bvh");
  std::ofstream(bvh) << FastArmBvh();
  FitRequest r = ArmRequest(bvh, dir.Path("arm.fbx"));
  r.tolerance.world = "0.000001mm";  // below float32's step at the arm's lengths
  CheckFitRequest(r);
  const FitOutcome o = Fit(r, 0);
  EXPECT_EQ(o.status, Status::kOutsideTolerance);
  EXPECT_NE(o.message.find("not written: the fit is outside tolerance: joint '"), std::string::npos)
      << o.message;
  EXPECT_NE(o.message.find("over its bound of 1e-07 (the source's length units)"),
            std::string::npos)
      << o.message;
  EXPECT_FALSE(std::ifstream(r.output).good());
}

}  // namespace
}  // namespace keyfit
