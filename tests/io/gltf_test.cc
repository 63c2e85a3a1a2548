#include "io/gltf.h"

#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "convert/gltf_fit.h"
#include "fit/kinematics.h"
#include "fit/units.h"
#include "io/bvh.h"
#include "io/detail/meshopt.h"
#include "io/error.h"
#include "test_gltf.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

using testing::TempDir;

constexpr double kPi = 3.14159265358979323846;

std::string Bytes(const std::string& path);
void ExpectParseError(const std::string& path, const std::string& message);

// --- the test-side evaluator (tests/test_gltf.h), on keyfit's tracks ----------------------------

testing::TestSampler AsSampler(const GltfTrack& t) {
  testing::TestSampler s;
  s.path = t.path == GltfPath::kRotation      ? "rotation"
           : t.path == GltfPath::kTranslation ? "translation"
           : t.path == GltfPath::kScale       ? "scale"
                                              : "weights";
  s.interpolation = t.interpolation == GltfInterpolation::kStep     ? "STEP"
                    : t.interpolation == GltfInterpolation::kLinear ? "LINEAR"
                                                                    : "CUBICSPLINE";
  s.width = t.components();
  s.times = t.times;
  s.values = t.values;
  return s;
}
std::vector<double> SpecEvaluate(const GltfTrack& t, double time) {
  return testing::TestEvaluate(AsSampler(t), time);
}

GltfTrack HandMadeTrack(GltfPath path, GltfInterpolation interpolation, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  GltfTrack t;
  t.path = path;
  t.interpolation = interpolation;
  if (path == GltfPath::kWeights) t.width = 5;
  t.times = {0.0, 0.4, 0.5, 1.3, 2.0};
  const std::size_t n = t.components(), e = t.elements();
  for (std::size_t k = 0; k < t.times.size(); ++k)
    for (std::size_t j = 0; j < e; ++j) {
      std::vector<double> v(n);
      for (double& x : v) x = u(rng);
      if (path == GltfPath::kRotation && (e == 1 || j == 1)) {  // values are unit quaternions
        double norm = 0;
        for (double x : v) norm += x * x;
        for (double& x : v) x /= std::sqrt(norm);
      }
      t.values.insert(t.values.end(), v.begin(), v.end());
    }
  return t;
}

TEST(GltfTrackTest, EvaluatesAsTheSpecificationSaysForEveryInterpolationAndPath) {
  std::mt19937_64 rng(7);
  for (GltfPath path :
       {GltfPath::kTranslation, GltfPath::kRotation, GltfPath::kScale, GltfPath::kWeights})
    for (GltfInterpolation i :
         {GltfInterpolation::kStep, GltfInterpolation::kLinear, GltfInterpolation::kCubicSpline}) {
      const GltfTrack t = HandMadeTrack(path, i, rng);
      for (double time = -0.5; time <= 2.5; time += 0.0371) {
        const std::vector<double> want = SpecEvaluate(t, time);
        double got[5];
        t.Evaluate(time, got);
        for (std::size_t c = 0; c < want.size(); ++c) {
          // A quaternion and its negation are one rotation; slerp may return either.
          const double sign =
              path == GltfPath::kRotation && i == GltfInterpolation::kLinear &&
                      want[0] * got[0] + want[1] * got[1] + want[2] * got[2] + want[3] * got[3] < 0
                  ? -1
                  : 1;
          EXPECT_NEAR(sign * got[c], want[c], 1e-12) << "t " << time << " component " << c;
        }
      }
    }
}

TEST(GltfTrackTest, ACursorGivesTheSameValuesAtTimesInOrderAndOutOfIt) {
  // Evaluate with a cursor walks forward from the span it last found: in order (a step within a
  // span, across one, across many keys), backwards, at keys exactly and out of range, each value
  // bit for bit as Evaluate without one, which searches the times.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> at(-0.5, 2.5);
  for (GltfInterpolation i :
       {GltfInterpolation::kStep, GltfInterpolation::kLinear, GltfInterpolation::kCubicSpline}) {
    GltfTrack t = HandMadeTrack(GltfPath::kRotation, i, rng);
    // Forty keys, a cursor's walk of more than 8 of them from one time to the next.
    GltfTrack many = HandMadeTrack(GltfPath::kTranslation, i, rng);
    many.times.clear();
    many.values.clear();
    for (int k = 0; k < 40; ++k) {
      many.times.push_back(0.05 * k);
      for (std::size_t v = 0; v < 3 * many.elements(); ++v) many.values.push_back(at(rng));
    }
    for (const GltfTrack* track : {&t, &many}) {
      std::vector<double> times;
      for (double time = -0.5; time <= 2.5; time += 0.0371) times.push_back(time);
      for (double k : track->times) times.push_back(k);
      for (double time : {0.01, 0.9, 1.95, 0.02, 2.4, -1.0, 1.0}) times.push_back(time);
      for (int r = 0; r < 50; ++r) times.push_back(at(rng));
      std::size_t cursor = 0;
      for (double time : times) {
        double want[4], got[4];
        track->Evaluate(time, want);
        track->Evaluate(time, got, &cursor);
        for (std::size_t c = 0; c < track->components(); ++c)
          EXPECT_EQ(got[c], want[c]) << "t " << time << " component " << c;
        EXPECT_LT(cursor, track->keys());
      }
    }
  }
}

// --- quaternion curves from Euler channels -----------------------------------------------------

Skeleton OneJoint(const std::vector<Dof>& rotations) {
  Skeleton s;
  Joint j;
  j.name = "J";
  j.channels = rotations;
  s.joints.push_back(j);
  Joint end;
  end.name = "End Site";
  end.parent = 0;
  end.end_site = true;
  end.offset = {0, 10, 0};
  s.joints.push_back(end);
  return s;
}

std::vector<ChannelInfo> InfosOf(const Skeleton& s) { return BvhChannelInfos(s); }

TEST(QuaternionSkeletonTest, SignsStayContinuousThroughSeveralTurns) {
  // Three full turns about Y: the quaternion passes w = 0 (180 degrees) six times; each frame's
  // sign must be the one nearest the previous frame's, and the rotation the Euler one.
  const Skeleton s = OneJoint({Dof::kYRotation});
  const std::vector<ChannelInfo> infos = InfosOf(s);
  std::vector<double> values;
  for (int f = 0; f <= 1080; f += 3) values.push_back(f);
  const Rig rig(s, infos);
  Skeleton q;
  std::vector<ChannelInfo> qinfos;
  std::vector<double> qv;
  ToQuaternionSkeleton(rig, values.data(), values.size(), 1, &q, &qinfos, &qv);
  ASSERT_EQ(qinfos.size(), 4u);
  EXPECT_EQ(qinfos[0].name, "J.qw");
  EXPECT_GE(qv[0], 0);
  for (std::size_t f = 0; f < values.size(); ++f) {
    const double* v = &qv[f * 4];
    const double half = values[f] * kPi / 360;
    // The continuous curve: cos and sin of the half angle, never flipped.
    EXPECT_NEAR(v[0], std::cos(half), 1e-12) << values[f];
    EXPECT_NEAR(v[2], std::sin(half), 1e-12) << values[f];
    EXPECT_NEAR(v[1], 0, 1e-15);
    EXPECT_NEAR(v[3], 0, 1e-15);
  }
}

TEST(QuaternionSkeletonTest, EveryRotationOrderConvertsExactly) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> angle(-180, 180);
  const Dof X = Dof::kXRotation, Y = Dof::kYRotation, Z = Dof::kZRotation;
  for (const std::vector<Dof>& order : std::vector<std::vector<Dof>>{
           {X, Y, Z}, {X, Z, Y}, {Y, X, Z}, {Y, Z, X}, {Z, X, Y}, {Z, Y, X}, {X}, {Y, Z}}) {
    const Skeleton s = OneJoint(order);
    const std::vector<ChannelInfo> infos = InfosOf(s);
    const Rig rig(s, infos);
    std::vector<double> values;
    for (int f = 0; f < 50; ++f)
      for (std::size_t c = 0; c < order.size(); ++c) values.push_back(angle(rng));
    Skeleton q;
    std::vector<ChannelInfo> qinfos;
    std::vector<double> qv;
    ToQuaternionSkeleton(rig, values.data(), 50, order.size(), &q, &qinfos, &qv);
    for (int f = 0; f < 50; ++f) {
      const testing::TestPose want =
          testing::TestSideFk(s, infos, &values[static_cast<std::size_t>(f) * order.size()]);
      const double* v = &qv[static_cast<std::size_t>(f) * 4];
      const Eigen::Matrix3d got =
          Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized().toRotationMatrix();
      EXPECT_LT((got - want.local[0]).norm(), 1e-12) << Skeleton::RotationOrder(s.joints[0]);
    }
  }
}

// --- from channels to tracks: exact at the samples, jumps included -----------------------------

TEST(ToGltfTest, TracksReproduceTheChannelsAtEverySampleIncludingAJumpBetweenFrames) {
  // Position channels with a jump at 0.45 s (between the frames at 0.4 and 0.5), one without.
  Skeleton s;
  Joint root;
  root.name = "Root";
  root.channels = {Dof::kXPosition, Dof::kYPosition};
  s.joints.push_back(root);
  Clip clip;
  clip.infos = {{"Root.Xposition", "Root", Dof::kXPosition, "units"},
                {"Root.Yposition", "Root", Dof::kYPosition, "units"}};
  auto key = [](double t, double v, double in, double out) {
    Keyframe k;
    k.time_s = t, k.value = v, k.in_slope_per_s = in, k.out_slope_per_s = out;
    k.in_rule = k.out_rule = TangentRule::kFixed;
    return k;
  };
  Keyframe jump = key(0.45, 5, 2, -1);
  jump.has_jump = true;
  jump.in_value = 1;
  clip.channels.emplace_back(std::vector<Keyframe>{key(0, 0, 0, 3), jump, key(1, 2, 1, 0)});
  clip.channels.emplace_back(std::vector<Keyframe>{key(0, 1, 0, -2), key(1, 0.5, 4, 0)});
  const std::vector<double> times = testing::UniformTimes(11, 0.1);
  const GltfScene a = ToGltf(s, clip, times, GltfInterpolation::kCubicSpline, 0.01);
  ASSERT_EQ(a.animations.size(), 1u);
  ASSERT_EQ(a.animations[0].tracks.size(), 1u);
  const GltfTrack& t = a.animations[0].tracks[0];
  EXPECT_EQ(t.times, (std::vector<double>{0, 0.4, 0.45, 1}));  // the bridge key at 0.4 s
  for (double time : times) {
    const std::vector<double> got = SpecEvaluate(t, time);
    EXPECT_NEAR(got[0], clip.channels[0].Evaluate(time) * 0.01, 1e-14) << time;
    EXPECT_NEAR(got[1], clip.channels[1].Evaluate(time) * 0.01, 1e-14) << time;
    EXPECT_NEAR(got[2], 0, 0);  // Z from the OFFSET
  }
  // The first in-tangent and the last out-tangent are 0, as the specification asks.
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(t.values[c], 0);
    EXPECT_EQ(t.values[(t.keys() * 3 - 1) * 3 + c], 0);
  }
}

// --- fitting, writing, reading ----------------------------------------------------------------

TEST(GltfMotionTest, PointsInsideFramesReachTheirRateAndAtLeastTheirFloor) {
  EXPECT_EQ(PointsInsideFrames(0.0083333), 3u);  // 120 fps: a quarter, a half, three quarters
  EXPECT_EQ(PointsInsideFrames(0.01), 3u);       // 100 fps
  EXPECT_EQ(PointsInsideFrames(0.0333333), 3u);  // 30 fps, as a BVH writes it
  EXPECT_EQ(PointsInsideFrames(1.0 / 30), 3u);
  EXPECT_EQ(PointsInsideFrames(0.04166667), 4u);  // 24 fps
  EXPECT_EQ(PointsInsideFrames(0.1), 11u);        // 10 fps
  EXPECT_EQ(PointsInsideFrames(0), 3u);           // not uniform
  // A source's own curves between frames (an FBX's): 240 a second.
  EXPECT_EQ(PointsInsideFrames(0.04166667, kCurvesPerSecond), 9u);  // 24 fps
  EXPECT_EQ(PointsInsideFrames(1.0 / 30, kCurvesPerSecond), 7u);
  EXPECT_EQ(PointsInsideFrames(1.0 / 60, kCurvesPerSecond), 3u);
  EXPECT_EQ(PointsInsideFrames(0.0083333, kCurvesPerSecond), 3u);
  EXPECT_EQ(PointsInsideFrames(0, kCurvesPerSecond), 3u);
  // An FBX's Euler curves of frames slerped: 480 a second, at least 7.
  EXPECT_EQ(PointsInsideFrames(0.0083333, kEulerPerSecond, 7), 7u);  // 120 fps
  EXPECT_EQ(PointsInsideFrames(1.0 / 30, kEulerPerSecond, 7), 15u);
  EXPECT_EQ(PointsInsideFrames(0.04166667, kEulerPerSecond, 7), 19u);
  EXPECT_EQ(PointsInsideFrames(0, kEulerPerSecond, 7), 7u);
  EXPECT_EQ(PointsInsideFrames(1.0, kEulerPerSecond, 7), 63u);  // 1 fps: 63 at most
}

// Between frames the motion is the frames as a player interpolates them: each rotation slerped
// (the shorter way), each translation straight, a gap where either frame is one.
TEST(GltfMotionTest, PointsInsideFramesAreTheFramesSlerpedAndStraight) {
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  Samples s = bvh.samples;
  s.values[5 * s.channels() + 0] = std::numeric_limits<double>::quiet_NaN();  // Hips.Xposition
  const Rig rig(bvh.skeleton, s.infos);
  const GltfMotion at = ToGltfMotion(rig, s, 0.01), inside = ToGltfMotion(rig, s, 0.01, 3);
  ASSERT_EQ(inside.frames(), s.frames());
  ASSERT_EQ(inside.samples.frames(), (s.frames() - 1) * 4 + 1);
  EXPECT_EQ(inside.samples.frame_time_s, 0);
  EXPECT_EQ(inside.frame_time_s, s.frame_time_s);
  const std::size_t C = at.samples.channels();
  for (std::size_t f = 0; f + 1 < s.frames(); ++f)
    for (std::size_t k = 0; k < 4; ++k) {
      const double u = k / 4.0;
      const std::size_t i = f * 4 + k;
      EXPECT_DOUBLE_EQ(inside.samples.times_s[i],
                       s.times_s[f] + u * (s.times_s[f + 1] - s.times_s[f]));
      for (std::size_t j = 0; j < inside.rig.joints(); ++j) {
        const JointBinding& b = inside.rig.binding(j);
        if (b.has_quaternion()) {
          auto q = [&](const std::vector<double>& v, std::size_t row) {
            const double* p = &v[row * C];
            return Eigen::Quaterniond(p[b.quaternion[0]], p[b.quaternion[1]], p[b.quaternion[2]],
                                      p[b.quaternion[3]]);
          };
          const Eigen::Quaterniond a = q(at.samples.values, f), z = q(at.samples.values, f + 1);
          const Eigen::Quaterniond got = q(inside.samples.values, i);
          // The rotation a quarter of the angle on each step: by the angle, not the components.
          const double whole = a.angularDistance(z);
          EXPECT_NEAR(a.angularDistance(got), u * whole, 1e-9);
          EXPECT_NEAR(got.angularDistance(z), (1 - u) * whole, 1e-9);
          EXPECT_NEAR(got.norm(), 1, 1e-12);
          EXPECT_GE(got.dot(a), 0);  // the sign continuous
        }
        for (int p : b.position) {
          if (p < 0) continue;
          const std::size_t c = static_cast<std::size_t>(p);
          const double a = at.samples.values[f * C + c], z = at.samples.values[(f + 1) * C + c];
          const double want = k == 0 ? a : a + u * (z - a);
          if (std::isnan(want)) {
            EXPECT_TRUE(std::isnan(inside.samples.values[i * C + c])) << f << " " << k;
          } else {
            EXPECT_NEAR(inside.samples.values[i * C + c], want, 1e-12);
          }
        }
      }
    }
  // The gap at frame 5 is a gap on both spans beside it, not at the frames around them.
  std::size_t hx = C;
  for (std::size_t c = 0; c < C; ++c)
    if (inside.samples.infos[c].name == s.infos[0].name) hx = c;
  ASSERT_LT(hx, C) << s.infos[0].name;
  EXPECT_TRUE(std::isnan(inside.samples.values[(4 * 4 + 1) * C + hx]));
  EXPECT_TRUE(std::isnan(inside.samples.values[(5 * 4 + 3) * C + hx]));
  EXPECT_FALSE(std::isnan(inside.samples.values[(4 * 4) * C + hx]));
  EXPECT_FALSE(std::isnan(inside.samples.values[(6 * 4) * C + hx]));
}

// The test clip (walk.bvh, in cm) as a glTF motion, measured inside its frames as the command's.
GltfMotion WalkMotion(const SampledFile& bvh) {
  return ToGltfMotion(Rig(bvh.skeleton, bvh.samples.infos), bvh.samples, 0.01,
                      PointsInsideFrames(bvh.samples.frame_time_s));
}

// A motion fitted and written as glTF; returns the scene as written (float-rounded).
GltfScene FitAndWrite(const std::string& path, const GltfMotion& motion,
                      const GltfFitOptions& options) {
  GltfScene scene;
  scene.nodes = motion.scene.nodes;
  GltfAnimation a;
  a.tracks = FitGltf(motion, options, &a.note);
  a.source.metres_per_unit = motion.metres_per_unit;
  scene.animations.push_back(std::move(a));
  GltfWriteOptions w;
  w.binary = HasExtension(path, ".glb");
  WriteGltf(path, &scene, w);
  return scene;
}

// The test clip as glTF, fitted and written; returns the motion.
GltfMotion FitWalk(const std::string& path, GltfInterpolation interpolation, double world,
                   GltfScene* written) {
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  GltfMotion motion = WalkMotion(bvh);
  GltfFitOptions o;
  o.bounds.joint_angle_deg = 0.5;
  o.bounds.world_distance = world;
  o.interpolation = interpolation;
  *written = FitAndWrite(path, motion, o);
  return motion;
}

TEST(GltfFileTest, RoundTripsThroughGlbAndGltfWithBin) {
  const TempDir dir;
  for (const char* name : {"walk.glb", "walk.gltf"}) {
    GltfScene written;
    FitWalk(dir.Path(name), GltfInterpolation::kCubicSpline, 0, &written);
    const GltfScene back = ReadGltf(dir.Path(name));
    ASSERT_EQ(back.nodes.size(), written.nodes.size()) << name;
    for (std::size_t j = 0; j < back.nodes.size(); ++j) {
      EXPECT_EQ(back.nodes[j].name, written.nodes[j].name);
      EXPECT_EQ(back.nodes[j].parent, written.nodes[j].parent);
      EXPECT_EQ(back.nodes[j].translation, written.nodes[j].translation);
      EXPECT_EQ(back.nodes[j].end_site, written.nodes[j].end_site);
    }
    ASSERT_EQ(back.animations.size(), 1u);
    const GltfAnimation& b = back.animations[0];
    const GltfAnimation& w = written.animations[0];
    ASSERT_EQ(b.tracks.size(), w.tracks.size());
    for (std::size_t k = 0; k < b.tracks.size(); ++k) {
      EXPECT_EQ(b.tracks[k].times, w.tracks[k].times);    // written is float-rounded
      EXPECT_EQ(b.tracks[k].values, w.tracks[k].values);  // bit for bit
      EXPECT_EQ(b.tracks[k].interpolation, w.tracks[k].interpolation);
    }
    EXPECT_EQ(b.animation_bytes, w.animation_bytes);
    // One count of bytes: what the writer wrote, what the fit counts, read back.
    EXPECT_EQ(w.animation_bytes, AnimationBytes(w.tracks));
    EXPECT_EQ(b.source.metres_per_unit, 0.01);
  }
  EXPECT_TRUE(std::filesystem::exists(dir.Path("walk.bin")));
}

// Every joint's rotation and every joint's and End Site's world position, played here from the
// file (the test's own reader, Appendix C and 4x4 forward kinematics) against the source's
// test-side forward kinematics: within the bounds at every frame, and at `inside` points inside
// each frame span against the frames interpolated as a player does (TestSideBetween). Node j is
// joint j. As three.js plays the file: the world positions alone (its matrices of quaternions not
// unit are not rotations). Returns the worst distance.
double ExpectWithinBy(testing::TestPlayer player, const std::string& path, const Skeleton& source,
                      const Samples& samples, double angle_deg, double world_units,
                      double metres_per_unit, std::size_t inside = 0) {
  const bool three = player == testing::TestPlayer::kThreeJs;
  const testing::TestGltf g = testing::ReadTestGltf(path);
  const std::size_t J = source.joints.size();
  std::vector<bool> rotates(J, false);
  for (const testing::TestSampler& s : testing::TestSamplers(g, 0))
    if (s.path == "rotation") rotates[static_cast<std::size_t>(s.node)] = true;
  double worst_angle = 0, worst_distance = 0;
  auto compare = [&](const testing::TestPose& want, double time) {
    const testing::TestScenePose got = testing::TestPlay(g, 0, time, player);
    for (std::size_t j = 0; j < J; ++j) {
      if (rotates[j] && !three)
        worst_angle = std::max(worst_angle, testing::TestSideAngleDeg(
                                                got.local[j].topLeftCorner<3, 3>(), want.local[j]));
      // Under keyfit's Z-up node (not a joint), the joints' world is that node's child's.
      const Eigen::Vector3d p = got.world[j].topRightCorner<3, 1>() / metres_per_unit;
      worst_distance = std::max(worst_distance, (p - want.position[j]).norm());
    }
  };
  auto frame = [&](std::size_t f) {
    return testing::TestSideFk(source, samples.infos, &samples.values[f * samples.channels()]);
  };
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    const testing::TestPose want = frame(f);
    compare(want, samples.times_s[f]);
    if (f + 1 == samples.frames() || inside == 0) continue;
    const testing::TestPose next = frame(f + 1);
    for (std::size_t k = 1; k <= inside; ++k) {
      const double u = static_cast<double>(k) / static_cast<double>(inside + 1);
      compare(testing::TestSideBetween(source, want, next, u),
              samples.times_s[f] + u * (samples.times_s[f + 1] - samples.times_s[f]));
    }
  }
  if (world_units > 0) {
    EXPECT_LE(worst_distance, world_units);
  }
  if (!three) {
    EXPECT_LE(worst_angle, angle_deg);
    EXPECT_GT(worst_angle, 0.2 * angle_deg);  // a real fit, not a key on every frame
  }
  return worst_distance;
}

void ExpectWithinBySpec(const std::string& path, const Skeleton& source, const Samples& samples,
                        double angle_deg, double world_units, double metres_per_unit,
                        std::size_t inside = 0) {
  ExpectWithinBy(testing::TestPlayer::kSpecification, path, source, samples, angle_deg, world_units,
                 metres_per_unit, inside);
}

TEST(GltfFitTest, CubicAndLinearFitsAreWithinTheirBoundsByTheSpecification) {
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  for (GltfInterpolation i : {GltfInterpolation::kCubicSpline, GltfInterpolation::kLinear})
    for (double world : {0.0, 0.1}) {
      GltfScene written;
      const GltfMotion motion = FitWalk(dir.Path("w.glb"), i, world, &written);
      ASSERT_EQ(motion.inside, 3u);
      ExpectWithinBySpec(dir.Path("w.glb"), bvh.skeleton, bvh.samples, 0.5, world, 0.01, 3);
      const GltfScene back = ReadGltf(dir.Path("w.glb"));
      for (const GltfTrack& t : back.animations[0].tracks)
        if (i == GltfInterpolation::kLinear) {
          EXPECT_EQ(t.interpolation, i);
        }
      // Smaller than a key on every frame; CUBICSPLINE at the angle bound alone much smaller.
      const std::size_t dense = DenseGltfBytes(back.animations[0].tracks, bvh.samples.frames());
      EXPECT_LT(back.animations[0].animation_bytes, dense);
      if (i == GltfInterpolation::kCubicSpline && world == 0) {
        EXPECT_LT(back.animations[0].animation_bytes, dense / 4);
      }
    }
}

// The walk fitted with `o` as it is (p.glb in dir) and with --quantize (q.glb): the two scenes.
std::pair<GltfScene, GltfScene> FitPlainAndQuantized(const TempDir& dir, const GltfMotion& motion,
                                                     GltfFitOptions o) {
  o.quantize = false;
  GltfScene plain = FitAndWrite(dir.Path("p.glb"), motion, o);
  o.quantize = true;
  return {std::move(plain), FitAndWrite(dir.Path("q.glb"), motion, o)};
}

// The sampler of channel c of a glTF's JSON animation, and the accessor of its output.
const nlohmann::json& SamplerOf(const nlohmann::json& anim, const nlohmann::json& channel) {
  return anim["samplers"][channel["sampler"].get<std::size_t>()];
}
const nlohmann::json& OutputOf(const nlohmann::json& doc, const nlohmann::json& sampler) {
  return doc["accessors"][sampler["output"].get<std::size_t>()];
}

TEST(GltfFitTest, QuantizedLinearRotationsAreInt16InTheFileAndStillWithinTheBounds) {
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  const GltfMotion motion = WalkMotion(bvh);
  GltfFitOptions o;
  o.bounds.joint_angle_deg = 0.5;
  o.bounds.world_distance = 0.1;
  o.interpolation = GltfInterpolation::kLinear;
  const auto [plain, quantized] = FitPlainAndQuantized(dir, motion, o);
  const testing::TestGltf g = testing::ReadTestGltf(dir.Path("q.glb"));
  std::size_t shorts = 0;
  const nlohmann::json& anim = g.json["animations"][0];
  for (const nlohmann::json& c : anim["channels"]) {
    const nlohmann::json& out = OutputOf(g.json, SamplerOf(anim, c));
    if (c["target"]["path"] == "rotation") {
      EXPECT_EQ(out["componentType"], 5122);
      EXPECT_EQ(out["normalized"], true);
      ++shorts;
    }
  }
  EXPECT_EQ(shorts, 15u);
  // Values read back are those the writer rounded to: k / 32767 exactly.
  const GltfScene back = ReadGltf(dir.Path("q.glb"));
  for (const GltfTrack& t : back.animations[0].tracks)
    if (t.path == GltfPath::kRotation) {
      for (double v : t.values) EXPECT_EQ(std::round(v * 32767) / 32767, v);
    }
  ExpectWithinBySpec(dir.Path("q.glb"), bvh.skeleton, bvh.samples, 0.5, 0.1, 0.01, motion.inside);
  EXPECT_LT(quantized.animations[0].animation_bytes,
            0.75 * static_cast<double>(plain.animations[0].animation_bytes));
  EXPECT_EQ(quantized.animations[0].animation_bytes,
            AnimationBytes(quantized.animations[0].tracks));
  // A dense animation's bytes as DenseGltfBytes says them.
  PoseArray poses(motion.samples.times_s, motion.samples.channels());
  poses.values() = motion.samples.values;
  GltfScene dense;
  dense.nodes = motion.scene.nodes;
  dense.animations.emplace_back();
  dense.animations[0].tracks = TracksOf(motion.skeleton, ToKeyframes(poses, motion.samples.infos),
                                        motion.samples.times_s, GltfInterpolation::kLinear, 0.01);
  WriteGltf(dir.Path("d.glb"), &dense, GltfWriteOptions{});
  EXPECT_EQ(dense.animations[0].animation_bytes,
            DenseGltfBytes(dense.animations[0].tracks, motion.samples.frames()));
}

TEST(GltfFitTest, QuantizedRotationsAreInt8WhereAWorldBoundStillHoldsAsThreeJsPlaysThem) {
  // --quantize under a world bound: a rotation track is normalized int8 where the whole still
  // meets the bound as three.js plays it (no normalizing of the keys); under a joint bound alone
  // (which does not measure what three.js stretches) every one stays int16.
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  const GltfMotion motion = WalkMotion(bvh);
  auto component_types = [](const std::string& path) {
    std::map<int, std::size_t> types;
    for (const auto& [type, n] : testing::OutputTypes(testing::ReadTestGltf(path), 0, "rotation"))
      types[type.first] += n;
    return types;
  };
  GltfFitOptions o;
  o.bounds.joint_angle_deg = 0;
  o.bounds.world_distance = 0.5;  // 5 mm
  o.interpolation = GltfInterpolation::kLinear;
  const auto [plain, quantized] = FitPlainAndQuantized(dir, motion, o);
  std::map<int, std::size_t> types = component_types(dir.Path("q.glb"));
  EXPECT_GT(types[5120], 0u);
  EXPECT_GT(types[5122], 0u);  // not every track: the bound decides
  const GltfScene back = ReadGltf(dir.Path("q.glb"));
  std::vector<GltfTrack> as_int16 = quantized.animations[0].tracks;
  std::size_t int8 = 0;
  for (GltfTrack& t : as_int16)
    if (t.int8) {
      ++int8;
      t.int8 = false;
    }
  EXPECT_EQ(int8, types[5120]);
  for (const GltfTrack& t : back.animations[0].tracks)
    if (t.path == GltfPath::kRotation) {
      std::size_t on_bytes = 0;
      for (double v : t.values) on_bytes += std::round(v * 127) / 127 == v;
      // An int8 track's values are k / 127 exactly (an int16 one's only by chance).
      if (on_bytes == t.values.size()) --int8;
    }
  EXPECT_EQ(int8, 0u);
  // One count of bytes, and smaller than the same tracks as int16.
  EXPECT_EQ(quantized.animations[0].animation_bytes,
            AnimationBytes(quantized.animations[0].tracks));
  EXPECT_LT(AnimationBytes(quantized.animations[0].tracks), AnimationBytes(as_int16));
  // Within the bound as three.js plays the file.
  ExpectWithinBy(testing::TestPlayer::kThreeJs, dir.Path("q.glb"), bvh.skeleton, bvh.samples, 0,
                 0.5, 0.01, motion.inside);
  // A joint bound alone, however loose: int16 only.
  o.bounds.joint_angle_deg = 5;
  o.bounds.world_distance = 0;
  FitPlainAndQuantized(dir, motion, o);
  types = component_types(dir.Path("q.glb"));
  EXPECT_EQ(types[5120], 0u);
  EXPECT_GT(types[5122], 0u);
  // RoundToFloat refuses int8 but on a quantized track written uncompressed.
  GltfTrack t = quantized.animations[0].tracks[0];
  for (const GltfTrack& q : quantized.animations[0].tracks)
    if (q.int8) t = q;
  ASSERT_TRUE(t.int8);
  for (const bool meshopt : {false, true}) {
    std::vector<GltfTrack> one{t};
    one[0].quantized = meshopt;
    one[0].meshopt = meshopt;
    EXPECT_THROW(RoundToFloat(&one, {}), InvalidArgument) << meshopt;
  }
}

// The animation accessors' buffer views of a written glTF, and their EXT_meshopt_compression.
std::vector<nlohmann::json> AnimationViews(const testing::TestGltf& g) {
  std::vector<nlohmann::json> out;
  for (const nlohmann::json& anim : g.json["animations"])
    for (const nlohmann::json& s : anim["samplers"])
      for (const char* key : {"input", "output"})
        out.push_back(
            g.json["bufferViews"][g.json["accessors"][s[key].get<std::size_t>()]["bufferView"]
                                      .get<std::size_t>()]);
  return out;
}

TEST(GltfFitTest, MeshoptFitsAreCompressedSmallerAndStillWithinTheBoundsByTheSpecification) {
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  const GltfMotion motion = WalkMotion(bvh);
  for (double world : {0.1, 1.0}) {
    GltfFitOptions o;
    o.bounds.joint_angle_deg = 0.5;
    o.bounds.world_distance = world;
    const GltfScene plain = FitAndWrite(dir.Path("p.glb"), motion, o);
    o.meshopt = true;
    const GltfScene packed = FitAndWrite(dir.Path("m.glb"), motion, o);
    EXPECT_EQ(packed.animations[0].note, "");
    // The file: every animation view compressed, the extension required, its fallback buffer
    // without bytes of its own; LINEAR rotations through the QUATERNION filter, with fewer bits
    // than the finest somewhere (the bits were lowered).
    const testing::TestGltf g = testing::ReadTestGltf(dir.Path("m.glb"));
    EXPECT_EQ(g.json["extensionsRequired"], nlohmann::json::array({"EXT_meshopt_compression"}));
    ASSERT_EQ(g.json["buffers"].size(), 2u);
    EXPECT_FALSE(g.json["buffers"][1].contains("uri"));
    EXPECT_EQ(g.json["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"], true);
    std::set<std::string> filters;
    for (const nlohmann::json& v : AnimationViews(g)) {
      ASSERT_TRUE(v.contains("extensions"));
      EXPECT_EQ(v["buffer"], 1);
      filters.insert(v["extensions"]["EXT_meshopt_compression"].value("filter", "NONE"));
    }
    EXPECT_TRUE(filters.count("QUATERNION")) << world;
    EXPECT_TRUE(filters.count("NONE"));  // the key times
    bool lowered = false;
    for (const GltfTrack& t : packed.animations[0].tracks) {
      EXPECT_TRUE(t.meshopt);
      lowered =
          lowered || (t.quantized && t.filter_bits < 16) || (!t.quantized && t.filter_bits < 23);
    }
    EXPECT_TRUE(lowered) << world;
    // Played by the test's own reader (meshoptimizer's decoder, Appendix C): within the bounds.
    ExpectWithinBySpec(dir.Path("m.glb"), bvh.skeleton, bvh.samples, 0.5, world, 0.01,
                       motion.inside);
    // keyfit's reader decodes the values the writer rounded to, bit for bit.
    const GltfScene back = ReadGltf(dir.Path("m.glb"));
    ASSERT_EQ(back.animations[0].tracks.size(), packed.animations[0].tracks.size());
    for (std::size_t k = 0; k < back.animations[0].tracks.size(); ++k) {
      EXPECT_EQ(back.animations[0].tracks[k].times, packed.animations[0].tracks[k].times);
      EXPECT_EQ(back.animations[0].tracks[k].values, packed.animations[0].tracks[k].values);
    }
    // One count of bytes (compressed), read back too; well under the uncompressed fit's.
    EXPECT_EQ(packed.animations[0].animation_bytes, AnimationBytes(packed.animations[0].tracks));
    EXPECT_NEAR(static_cast<double>(back.animations[0].animation_bytes),
                static_cast<double>(packed.animations[0].animation_bytes),
                4.0 * static_cast<double>(back.animations[0].tracks.size()));
    EXPECT_LT(packed.animations[0].animation_bytes,
              0.7 * static_cast<double>(plain.animations[0].animation_bytes))
        << world;
  }
}

// three.js poses a rotation's key value as it is: from the last key on, before the first, and
// (LINEAR) at keys and between them. Through the filters (int16 words, float mantissas of few bits)
// those values are unit only to 1e-5 to 1e-3, and each scales what hangs below it. The fit holds
// three.js's pose to the world bound too, and the report says three.js's distance where it is the
// larger (played here by the tests' own model of three.js, tests/test_gltf.h).
TEST(GltfFitTest, MeshoptFitsMeetTheWorldBoundAsThreeJsPosesThemAndTheReportSaysSo) {
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  const GltfMotion motion = WalkMotion(bvh);
  for (GltfInterpolation i : {GltfInterpolation::kCubicSpline, GltfInterpolation::kLinear})
    for (double world : {0.5, 3.0}) {
      GltfFitOptions o;
      o.bounds.joint_angle_deg = 2;
      o.bounds.world_distance = world;
      o.interpolation = i;
      o.meshopt = true;
      FitAndWrite(dir.Path("m.glb"), motion, o);
      const double three = ExpectWithinBy(testing::TestPlayer::kThreeJs, dir.Path("m.glb"),
                                          bvh.skeleton, bvh.samples, 2, world, 0.01, motion.inside);
      const GltfScene back = ReadGltf(dir.Path("m.glb"));
      const FitReport report = MeasureGltf(
          back.animations[0], back, motion,
          std::vector<double>(motion.samples.channels(), std::numeric_limits<double>::infinity()),
          o.bounds);
      double reported = 0;
      for (const JointReport& j : report.joints) reported = std::max(reported, j.max_distance);
      EXPECT_GE(reported, three - 1e-6 * world) << static_cast<int>(i) << " " << world;
      EXPECT_LE(reported, world);
    }
}

TEST(GltfFitTest, ATrackThatFitsLargerThanAKeyOnEverySampleIsWrittenWithOne) {
  // One joint's rotation is noise: CUBICSPLINE keys on most samples take more bytes than a LINEAR
  // key on every sample, which stands in for that track (plain and compressed); the rest fit.
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  Samples noisy = bvh.samples;
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> u(-20, 20);
  std::string joint;
  for (std::size_t c = 0; c < noisy.channels(); ++c) {
    if (!noisy.infos[c].is_angle()) continue;
    if (joint.empty()) joint = noisy.infos[c].joint;
    if (noisy.infos[c].joint != joint) continue;
    for (std::size_t f = 0; f < noisy.frames(); ++f)
      noisy.values[f * noisy.channels() + c] += u(rng);
  }
  const Rig rig(bvh.skeleton, noisy.infos);
  // Measured inside the frames too, the key on every frame stands in (exact there: LINEAR).
  for (std::size_t inside : {0, 3})
    for (bool meshopt : {false, true}) {
      SCOPED_TRACE(meshopt ? "meshopt" : "plain");
      SCOPED_TRACE(inside);
      const GltfMotion motion = ToGltfMotion(rig, noisy, 0.01, inside);
      std::size_t node = motion.scene.nodes.size();
      for (std::size_t n = 0; n < motion.scene.nodes.size(); ++n)
        if (motion.scene.nodes[n].name == joint) node = n;
      ASSERT_LT(node, motion.scene.nodes.size());
      GltfFitOptions o;
      o.fit.threads = 1;
      o.bounds.joint_angle_deg = 0.5;
      o.mix_linear = false;
      o.meshopt = meshopt;
      const std::vector<GltfTrack> tracks = FitGltf(motion, o, nullptr);
      std::size_t cubic = 0, dense = 0;
      for (const GltfTrack& t : tracks) {
        if (t.node == node && t.path == GltfPath::kRotation) {
          EXPECT_EQ(t.interpolation, GltfInterpolation::kLinear);
          EXPECT_EQ(t.keys(), noisy.frames());  // at the sample times (as float32)
          ++dense;
        } else if (t.interpolation == GltfInterpolation::kCubicSpline) {
          ++cubic;
        }
      }
      EXPECT_EQ(dense, 1u);
      EXPECT_GT(cubic, 5u);
    }
  // The rounds weigh that joint by its own fit, not by the key on every frame (no error) that
  // stands in for it once they end, which had it loosened and refitted for every round left:
  // it is fitted no more often than the same joint of the walk as it is (each joint searches
  // alone under a joint bound), one fit of the noisy joint once.
  auto groups_fitted = [&](const Samples& samples) {
    const GltfMotion motion = ToGltfMotion(Rig(bvh.skeleton, samples.infos), samples, 0.01, 3);
    FitStats stats;
    GltfFitOptions o;
    o.fit.threads = 1;
    o.fit.stats = &stats;
    o.bounds.joint_angle_deg = 0.5;
    o.mix_linear = false;
    FitGltf(motion, o, nullptr);
    return stats.groups.load();
  };
  const std::size_t walk = groups_fitted(bvh.samples), with_noise = groups_fitted(noisy);
  EXPECT_LE(with_noise, walk) << walk;
}

TEST(GltfFitTest, StillTracksFoldIntoTheRestPoseAndThePoseStaysTheSame) {
  GltfScene scene;
  scene.nodes.resize(3);
  scene.nodes[1].parent = 0;
  scene.nodes[2].parent = 1;
  scene.nodes[1].translation = {0, 0.5, 0};
  scene.animations.emplace_back();
  auto track = [](std::size_t node, GltfPath path, GltfInterpolation i, std::vector<double> times,
                  std::vector<double> values) {
    GltfTrack t;
    t.node = node;
    t.path = path;
    t.interpolation = i;
    t.times = std::move(times);
    t.values = std::move(values);
    return t;
  };
  const double h = std::sqrt(0.5);
  std::vector<GltfTrack>& tracks = scene.animations[0].tracks;
  tracks = {
      track(0, GltfPath::kTranslation, GltfInterpolation::kLinear, {0, 1}, {0, 0, 0, 1, 0, 0}),
      // still, not the rest: folded into node 0 on keyfit's own nodes only
      track(0, GltfPath::kRotation, GltfInterpolation::kLinear, {0.5}, {0, h, 0, h}),
      // still and the rest value (a CUBICSPLINE key: in-tangent, value, out-tangent)
      track(1, GltfPath::kTranslation, GltfInterpolation::kCubicSpline, {0.2},
            {9, 9, 9, 0, 0.5, 0, 9, 9, 9}),
      track(2, GltfPath::kRotation, GltfInterpolation::kLinear, {0, 1}, {0, 0, 0, 1, h, 0, 0, h})};
  const std::vector<double> times = {0, 0.25, 0.5, 1, 1.5};
  GltfAnimation& a = scene.animations[0];
  a.source.metres_per_unit = 1;
  const std::vector<double> before = SampleGltf(scene, a, times, true);
  // On a file's own nodes: only the track that holds the rest value goes.
  std::vector<GltfTrack> theirs = tracks;
  std::vector<GltfNode> their_nodes = scene.nodes;
  FoldStillTracks(&theirs, &their_nodes, false);
  EXPECT_EQ(theirs.size(), 3u);
  EXPECT_EQ(their_nodes[0].rotation, scene.nodes[0].rotation);
  // On keyfit's: both still tracks go, node 0's rest turns by the held rotation.
  FoldStillTracks(&tracks, &scene.nodes, true);
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(tracks[0].node, 0u);
  EXPECT_EQ(tracks[1].node, 2u);
  EXPECT_NEAR(scene.nodes[0].rotation[1], h, 1e-7);
  EXPECT_NEAR(scene.nodes[0].rotation[3], h, 1e-7);
  const std::vector<double> after = SampleGltf(scene, a, times, true);
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < after.size(); ++i) EXPECT_NEAR(after[i], before[i], 1e-7) << i;
}

TEST(GltfSampleTest, ACacheGivesTheSameValuesAndResamplesWhatChanged) {
  // Two nodes, a rotation and a translation each; sampled with a cache, then again with one track
  // changed, then at other times: every call equals sampling without the cache, bit for bit.
  GltfScene scene;
  scene.nodes.resize(2);
  scene.nodes[1].parent = 0;
  scene.animations.emplace_back();
  GltfAnimation& a = scene.animations[0];
  a.source.metres_per_unit = 0.01;
  auto track = [](std::size_t node, GltfPath path, GltfInterpolation i, std::vector<double> times,
                  std::vector<double> values) {
    GltfTrack t;
    t.node = node, t.path = path, t.interpolation = i;
    t.times = std::move(times), t.values = std::move(values);
    return t;
  };
  const double h = std::sqrt(0.5);
  a.tracks = {
      track(0, GltfPath::kTranslation, GltfInterpolation::kLinear, {0, 1}, {0, 0, 0, 1, 2, 3}),
      track(0, GltfPath::kRotation, GltfInterpolation::kLinear, {0, 1}, {0, 0, 0, 1, 0, h, 0, h}),
      track(1, GltfPath::kTranslation, GltfInterpolation::kCubicSpline, {0, 1},
            {0, 0, 0, 0, 1, 0, 1, 1, 1, 1, 1, 1, 0, 2, 0, 0, 0, 0}),
      // the second key the first's negation: the samples' sign follows the previous time's
      track(1, GltfPath::kRotation, GltfInterpolation::kStep, {0, 0.5},
            {h, 0, 0, h, -h, 0, 0, -h})};
  const std::vector<double> times = {0, 0.2, 0.5, 0.7, 1, 1.3};
  GltfSampleCache cache;
  EXPECT_EQ(SampleGltf(scene, a, times, false, &cache), SampleGltf(scene, a, times));
  EXPECT_EQ(cache.entries.size(), 4u);
  a.tracks[2].values[4] = 3;  // node 1's first translation key moves
  const std::vector<double> changed = SampleGltf(scene, a, times);
  EXPECT_EQ(SampleGltf(scene, a, times, false, &cache), changed);
  EXPECT_EQ(cache.entries.at({1, GltfPath::kTranslation}).track.values[4], 3);
  const std::vector<double> other = {0.1, 0.9};
  EXPECT_EQ(SampleGltf(scene, a, other, false, &cache), SampleGltf(scene, a, other));
  EXPECT_EQ(cache.times, other);
  a.source.metres_per_unit = 1;  // translations in other units: not the cached columns
  EXPECT_EQ(SampleGltf(scene, a, other, false, &cache), SampleGltf(scene, a, other));
  // Into a buffer kept from call to call: whatever it held before, the same values.
  std::vector<double> kept(100, 7.0);
  SampleGltf(scene, a, times, false, &cache, &kept);
  EXPECT_EQ(kept, SampleGltf(scene, a, times));
  SampleGltf(scene, a, other, false, nullptr, &kept);
  EXPECT_EQ(kept, SampleGltf(scene, a, other));

  // Without the columns: each call into the buffer the last one filled samples only the tracks
  // that changed, and takes the others' columns from the buffer as it is.
  GltfSampleCache in_buffer;
  in_buffer.columns = false;
  std::vector<double> buffer;
  SampleGltf(scene, a, times, false, &in_buffer, &buffer);
  EXPECT_EQ(buffer, SampleGltf(scene, a, times));
  for (const auto& [key, entry] : in_buffer.entries) EXPECT_TRUE(entry.columns.empty());
  // Channels: node 0's translation (0-2) and rotation (3-6), node 1's (7-9, 10-13).
  const std::size_t N = 14;
  ASSERT_EQ(buffer.size(), times.size() * N);
  buffer[2 * N + 0] = 99;      // node 0's translation, as the buffer holds it: kept
  a.tracks[3].times[1] = 0.7;  // node 1's rotation changes: sampled again
  SampleGltf(scene, a, times, false, &in_buffer, &buffer);
  std::vector<double> want = SampleGltf(scene, a, times);
  EXPECT_EQ(buffer[2 * N + 0], 99);
  want[2 * N + 0] = 99;
  EXPECT_EQ(buffer, want);
  // A buffer of another size (or a fresh one) is every track sampled again.
  buffer.assign(3, 99.0);
  SampleGltf(scene, a, times, false, &in_buffer, &buffer);
  EXPECT_EQ(buffer, SampleGltf(scene, a, times));
  EXPECT_EQ(SampleGltf(scene, a, times, false, &in_buffer), SampleGltf(scene, a, times));
}

TEST(MeshoptFilterTest, QuaternionWordsDecodeNearTheRotationAndNearUnitLength) {
  std::mt19937_64 rng(24);
  std::normal_distribution<double> n(0, 1);
  for (int bits : {8, 12, 16}) {
    std::vector<double> q(4000);
    for (std::size_t k = 0; k < q.size(); k += 4) {
      double len = 0;
      for (std::size_t c = 0; c < 4; ++c) len += (q[k + c] = n(rng)) * q[k + c];
      for (std::size_t c = 0; c < 4; ++c) q[k + c] /= std::sqrt(len);
    }
    const std::vector<std::int16_t> d =
        detail::UnfilterQuaternion(detail::QuaternionFilter(q, bits));
    // meshoptimizer's own words, for comparison: the choice is never worse in length.
    std::vector<float> f(q.begin(), q.end());
    std::vector<std::int16_t> own(q.size());
    meshopt_encodeFilterQuat(own.data(), q.size() / 4, 8, bits, f.data());
    own = detail::UnfilterQuaternion(own);
    double worst_len = 0, worst_own_len = 0, worst_angle = 0;
    for (std::size_t k = 0; k < q.size(); k += 4) {
      double len = 0, own_len = 0, dot = 0;
      for (std::size_t c = 0; c < 4; ++c) {
        len += d[k + c] / 32767.0 * (d[k + c] / 32767.0);
        own_len += own[k + c] / 32767.0 * (own[k + c] / 32767.0);
        dot += d[k + c] / 32767.0 * q[k + c];
      }
      worst_len = std::max(worst_len, std::abs(std::sqrt(len) - 1));
      worst_own_len = std::max(worst_own_len, std::abs(std::sqrt(own_len) - 1));
      worst_angle =
          std::max(worst_angle, 2 * std::acos(std::min(1.0, std::abs(dot) / std::sqrt(len))));
    }
    EXPECT_LE(worst_len, worst_own_len) << bits;
    EXPECT_LT(worst_len, 3e-5) << bits;
    // A component's step is 1/sqrt(2) / (2^(bits-1) - 1); the rotation within about two steps.
    EXPECT_LT(worst_angle, 4.0 / std::sqrt(2) / ((1 << (bits - 1)) - 1)) << bits;
    EXPECT_GT(worst_angle, 0.1 / std::sqrt(2) / ((1 << (bits - 1)) - 1))
        << bits;  // really quantized
  }
}

TEST(GltfFitTest, QuantizedCubicRotationsAreInt16WhereInt16HoldsTheirTangents) {
  // --quantize with CUBICSPLINE: a rotation track whose tangents are within -1 to 1 per second is
  // normalized int16, tangents and all; one with a faster tangent stays float; the file as the
  // specification plays it within the bound, and smaller than without.
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  const GltfMotion motion = WalkMotion(bvh);
  GltfFitOptions o;
  o.bounds.joint_angle_deg = 0.5;
  o.mix_linear = false;  // every track CUBICSPLINE
  const auto [plain, quantized] = FitPlainAndQuantized(dir, motion, o);
  const testing::TestGltf g = testing::ReadTestGltf(dir.Path("q.glb"));
  const GltfScene back = ReadGltf(dir.Path("q.glb"));
  const nlohmann::json& anim = g.json["animations"][0];
  std::size_t shorts = 0, floats = 0;
  for (std::size_t c = 0; c < anim["channels"].size(); ++c) {
    const nlohmann::json& channel = anim["channels"][c];
    const nlohmann::json& sampler = SamplerOf(anim, channel);
    if (channel["target"]["path"] != "rotation" ||
        sampler.value("interpolation", "") != "CUBICSPLINE")
      continue;
    const nlohmann::json& out = OutputOf(g.json, sampler);
    const GltfTrack& t = back.animations[0].tracks[c];
    ASSERT_EQ(t.path, GltfPath::kRotation);
    if (out["componentType"] == 5122) {
      EXPECT_EQ(out["normalized"], true);
      ++shorts;
      for (double v : t.values) EXPECT_EQ(std::round(v * 32767) / 32767, v);  // k / 32767
    } else {
      EXPECT_EQ(out["componentType"], 5126);
      ++floats;
      EXPECT_FALSE(Int16Tangents(t));  // float only where int16 cannot hold a tangent
    }
  }
  EXPECT_GT(shorts, 0u);
  ExpectWithinBySpec(dir.Path("q.glb"), bvh.skeleton, bvh.samples, 0.5, 0, 0.01, motion.inside);
  EXPECT_LT(quantized.animations[0].animation_bytes, plain.animations[0].animation_bytes);
  // RoundToFloat refuses an int16 CUBICSPLINE rotation with a tangent int16 cannot hold.
  GltfTrack fast;
  fast.interpolation = GltfInterpolation::kCubicSpline;
  fast.times = {0, 1};
  fast.values = {0, 0, 1.5, 0, 0, 0,      0, 1,      0, 0, 1.5, 0,
                 0, 0, 1.5, 0, 0, 0.7071, 0, 0.7071, 0, 0, 0,   0};
  fast.quantized = true;
  EXPECT_FALSE(Int16Tangents(fast));
  std::vector<GltfTrack> tracks{fast};
  EXPECT_THROW(RoundToFloat(&tracks, {}), InvalidArgument);
  tracks[0].values[2] = tracks[0].values[10] = tracks[0].values[14] = 0.5;
  EXPECT_TRUE(Int16Tangents(tracks[0]));
  RoundToFloat(&tracks, {});
  EXPECT_EQ(tracks[0].values[2], std::round(0.5 * 32767) / 32767);
}

TEST(GltfMeasureTimesTest, KeysSpanningMoreThanKeyfitMeasuresAreUnsupported) {
  // Every 1/120 s of an hour is measured; keys spanning 1e6 s would be 1.2e8 times (the fuzzer's
  // file ran out of memory): unsupported, the animation named, before anything is allocated.
  GltfAnimation a;
  a.name = "Long";
  GltfTrack t;
  t.interpolation = GltfInterpolation::kLinear;
  t.times = {0, 1, 3600};
  t.values = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  a.tracks = {t};
  const std::vector<double> hour = MeasureTimes(a);
  EXPECT_GE(hour.size(), 3600u * 120);
  EXPECT_LE(hour.size(), 3600u * 120 + 8);
  // Many keys in a short time are what the file holds: measured, however many tracks share them.
  GltfAnimation dense;
  dense.name = "Dense";
  GltfTrack d = t;
  d.times.resize(4000);
  d.values.assign(4 * d.times.size(), 0.0);
  for (std::size_t k = 0; k < d.times.size(); ++k) d.times[k] = k / 400.0, d.values[4 * k + 3] = 1;
  dense.tracks.assign(300, d);  // 1.2 million keys, 4.8 million times before they are merged
  const std::vector<double> shared = MeasureTimes(dense);
  EXPECT_GE(shared.size(), 4 * 3999u);
  EXPECT_LE(shared.size(), 4 * 4000u + 1200);
  a.tracks[0].times.back() = 1e6;
  try {
    MeasureTimes(a);
    ADD_FAILURE() << "no error";
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("animation 'Long': unsupported: its keys span 1e+06 s"),
              std::string::npos)
        << e.what();
  }
}

TEST(MeshoptFilterTest, ExponentialWordsKeepFullScaleValuesAtTheFinestBitsKeyfitUses) {
  // meshoptimizer 0.18 at 24 bits: 1.0 (a quaternion's w, a unit scale) decodes as -1.0.
  const std::vector<double> v = {1.0, -1.0, 0.5, 0.999999, 90.0, -0.001};
  const std::vector<float> at23 =
      detail::UnfilterExponential(detail::ExponentialFilter(v, 3, 23), 3);
  // Within 2^-21 of the largest component of its element (the exponent is shared).
  for (std::size_t i = 0; i < v.size(); ++i)
    EXPECT_NEAR(at23[i], v[i], std::ldexp(i < 3 ? 1.0 : 90.0, -21)) << i;
  GltfTrack t;
  t.path = GltfPath::kTranslation;
  t.interpolation = GltfInterpolation::kLinear;
  t.times = {0, 1};
  t.values = v;
  t.meshopt = true;
  t.filter_bits = 24;
  std::vector<GltfTrack> tracks{t};
  EXPECT_THROW(RoundToFloat(&tracks, {}), InvalidArgument);
}

TEST(GltfReadTest, MeshoptViewsDecodeToWhatGltfpackWroteUncompressed) {
  if (std::system("command -v gltfpack >/dev/null 2>&1") != 0) GTEST_SKIP() << "no gltfpack";
  const TempDir dir;
  GltfScene dense;
  FitWalk(dir.Path("walk.glb"), GltfInterpolation::kLinear, 0, &dense);
  for (const char* flags : {"", "-c", "-cc"}) {
    const std::string out = dir.Path(std::string("pack") + flags + ".glb");
    ASSERT_EQ(std::system(("gltfpack -i " + dir.Path("walk.glb") + " -o " + out + " " + flags +
                           " >/dev/null 2>&1")
                              .c_str()),
              0);
  }
  const GltfScene plain = ReadGltf(dir.Path("pack.glb"));
  const GltfScene c = ReadGltf(dir.Path("pack-c.glb"));
  ASSERT_EQ(plain.animations.size(), 1u);
  ASSERT_EQ(c.animations[0].tracks.size(), plain.animations[0].tracks.size());
  for (std::size_t k = 0; k < c.animations[0].tracks.size(); ++k) {
    EXPECT_EQ(c.animations[0].tracks[k].times, plain.animations[0].tracks[k].times);
    EXPECT_EQ(c.animations[0].tracks[k].values, plain.animations[0].tracks[k].values);
  }
  EXPECT_LT(c.animations[0].animation_bytes, plain.animations[0].animation_bytes);
  // Said in the scene's notes (keyfit info prints them); the uncompressed file has none such.
  auto says = [](const GltfScene& s) {
    return std::any_of(s.notes.begin(), s.notes.end(), [](const std::string& n) {
      return n.rfind("EXT_meshopt_compression: ", 0) == 0;
    });
  };
  EXPECT_TRUE(says(c));
  EXPECT_FALSE(says(plain));
  // -cc: another quantization, compressed harder; as played by the test's reader, keyfit's
  // reading of it is the same curve at every key.
  const GltfScene cc = ReadGltf(dir.Path("pack-cc.glb"));
  const testing::TestGltf g = testing::ReadTestGltf(dir.Path("pack-cc.glb"));
  const std::vector<testing::TestSampler> samplers = testing::TestSamplers(g, 0);
  ASSERT_EQ(samplers.size(), cc.animations[0].tracks.size());
  for (std::size_t k = 0; k < samplers.size(); ++k) {
    EXPECT_EQ(samplers[k].times, cc.animations[0].tracks[k].times);
    ASSERT_EQ(samplers[k].values.size(), cc.animations[0].tracks[k].values.size());
    for (std::size_t i = 0; i < samplers[k].values.size(); ++i)
      EXPECT_NEAR(samplers[k].values[i], cc.animations[0].tracks[k].values[i], 1e-7);
  }
}

TEST(GltfReadTest, BadMeshoptViewsAreErrorsThatNameTheView) {
  const TempDir dir;
  const SampledFile bvh = ReadBvh(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  const GltfMotion motion = WalkMotion(bvh);
  GltfFitOptions o;
  o.bounds.joint_angle_deg = 1;
  o.meshopt = true;
  FitAndWrite(dir.Path("m.gltf"), motion, o);
  const nlohmann::json good = nlohmann::json::parse(Bytes(dir.Path("m.gltf")));
  std::size_t view = 0;
  while (!good["bufferViews"][view].contains("extensions")) ++view;
  const std::string at =
      "bufferViews[" + std::to_string(view) + "].extensions.EXT_meshopt_compression";
  struct Case {
    const char* member;
    nlohmann::json value;
    std::string message;
  };
  const std::vector<Case> cases = {{"byteLength", 3, at + ": the compressed bytes do not decode"},
                                   {"byteStride", 6, at + ": byteStride 6"},
                                   {"mode", "STRIPS", at + ": mode 'STRIPS'"},
                                   {"filter", "WAVELET", at + ": filter 'WAVELET'"},
                                   {"count", 1000000, "do not fit the view's"},
                                   {"byteOffset", 1 << 30, at + ": its bytes run past buffer 0"},
                                   {"buffer", 1, "the view's own buffer 1 cannot hold it"}};
  for (const Case& c : cases) {
    nlohmann::json bad = good;
    bad["bufferViews"][view]["extensions"]["EXT_meshopt_compression"][c.member] = c.value;
    std::ofstream(dir.Path("bad.gltf")) << bad.dump();
    std::filesystem::copy_file(dir.Path("m.bin"), dir.Path("bad.bin"),
                               std::filesystem::copy_options::overwrite_existing);
    ExpectParseError(dir.Path("bad.gltf"), c.message);
  }
  nlohmann::json huge = good;
  huge["buffers"][1]["byteLength"] = 1LL << 40;
  std::ofstream(dir.Path("huge.gltf")) << huge.dump();
  std::filesystem::copy_file(dir.Path("m.bin"), dir.Path("huge.bin"));
  ExpectParseError(dir.Path("huge.gltf"), "buffers[1]: a fallback of 1099511627776 bytes");
}

TEST(GltfFileTest, AZUpSourceGoesUnderANodeThatTurnsItToYUpAndComesBackWithout) {
  const TempDir dir;
  GltfScene a;
  FitWalk(dir.Path("y.glb"), GltfInterpolation::kCubicSpline, 0, &a);
  a.z_up = true;
  WriteGltf(dir.Path("z.glb"), &a, GltfWriteOptions{});
  const GltfScene back = ReadGltf(dir.Path("z.glb"));
  EXPECT_TRUE(back.z_up);
  ASSERT_EQ(back.nodes.size(), a.nodes.size());  // the wrapper is not a joint
  EXPECT_EQ(back.nodes[0].parent, -1);
  EXPECT_EQ(SampleGltf(back, back.animations[0], {0.5, 1.5}),
            SampleGltf(a, a.animations[0], {0.5, 1.5}));
  const testing::TestGltf g = testing::ReadTestGltf(dir.Path("z.glb"));
  ASSERT_EQ(g.json["scenes"][0]["nodes"].size(), 1u);
  const nlohmann::json& up = g.json["nodes"][g.json["scenes"][0]["nodes"][0].get<std::size_t>()];
  EXPECT_EQ(up["name"], "keyfit_up");
  EXPECT_EQ(up["children"], nlohmann::json::array({0}));
  // The wrapper maps +Z to +Y.
  const Eigen::Quaterniond q(up["rotation"][3], up["rotation"][0], up["rotation"][1],
                             up["rotation"][2]);
  EXPECT_LT((q * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // And the inverse bind matrices include it: Hips' rest world position is turned.
  const std::vector<double> ibm =
      testing::TestAccessor(g, g.json["skins"][0]["inverseBindMatrices"].get<int>());
  Eigen::Matrix4d inv;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) inv(r, c) = ibm[static_cast<std::size_t>(c * 4 + r)];
  const Eigen::Vector3d rest = inv.inverse().topRightCorner<3, 1>();
  const Eigen::Vector3d offset(a.nodes[0].translation[0], a.nodes[0].translation[1],
                               a.nodes[0].translation[2]);
  EXPECT_LT((rest - q * offset).norm(), 1e-6);
}

TEST(GltfFitTest, EveryMocapClipIsWithinTheJointAngleAndWorldBoundsByTheSpecification) {
  KEYFIT_NEEDS_MOCAP();
  for (const std::string& path : testing::MocapClips()) {
    SCOPED_TRACE(path);
    const SampledFile bvh = ReadBvh(path);
    const Rig rig(bvh.skeleton, bvh.samples.infos);
    const std::size_t inside = PointsInsideFrames(bvh.samples.frame_time_s);
    const GltfMotion motion = ToGltfMotion(rig, bvh.samples, 1.0, inside);
    // A world bound of 0.1% of the skeleton's height (about 1.7 mm on a person).
    const double world = 0.001 * RestExtent(bvh.skeleton);
    for (double w : {0.0, world}) {
      GltfFitOptions o;
      o.bounds.joint_angle_deg = 0.5;
      o.bounds.world_distance = w;
      const TempDir dir;
      FitAndWrite(dir.Path("clip.glb"), motion, o);
      ExpectWithinBySpec(dir.Path("clip.glb"), bvh.skeleton, bvh.samples, 0.5, w, 1.0, inside);
    }
  }
}

// --- bad files ---------------------------------------------------------------------------------

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void ExpectParseError(const std::string& path, const std::string& message) {
  try {
    ReadGltf(path);
    ADD_FAILURE() << path << ": no error, expected " << message;
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

// A hand-written glTF (the JSON built here, the buffer a data: URI): one node with a rotation
// sampler whose times, outputs and output component type are given.
std::string Base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned b0 = static_cast<unsigned char>(bytes[i]);
    const unsigned b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const unsigned b2 = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    out += k[b0 >> 2];
    out += k[((b0 & 3) << 4) | (b1 >> 4)];
    out += i + 1 < bytes.size() ? k[((b1 & 15) << 2) | (b2 >> 6)] : '=';
    out += i + 2 < bytes.size() ? k[b2 & 63] : '=';
  }
  return out;
}

struct HandMade {
  std::vector<float> times = {0, 0.5, 1};
  std::vector<double> rotations = {
      0, 0,          0, 1,          0, 0.38268343,
      0, 0.92387953, 0, 0.70710678, 0, 0.70710678};  // x y z w: 0, 45, 90 degrees about Y
  std::string interpolation = "LINEAR";
  int component_type = 5126;  // FLOAT; 5122 SHORT (normalized)
  int output_count = -1;      // -1: as many as the data
};

std::string HandMadeGltf(const HandMade& h) {
  std::string bin(reinterpret_cast<const char*>(h.times.data()), h.times.size() * 4);
  const std::size_t out_offset = bin.size();
  for (double v : h.rotations) {
    if (h.component_type == 5126) {
      const float f = static_cast<float>(v);
      bin.append(reinterpret_cast<const char*>(&f), 4);
    } else {
      const std::int16_t s = static_cast<std::int16_t>(std::lround(v * 32767));
      bin.append(reinterpret_cast<const char*>(&s), 2);
    }
  }
  while (bin.size() % 4) bin += '\0';
  const std::size_t elements = h.rotations.size() / 4;
  const int count = h.output_count >= 0 ? h.output_count : static_cast<int>(elements);
  const std::size_t out_bytes = bin.size() - out_offset;
  return "{\"asset\": {\"version\": \"2.0\"}, \"scene\": 0, \"scenes\": [{\"nodes\": [0]}],"
         "\"nodes\": [{\"name\": \"Root\", \"children\": [1]}, {\"name\": \"Tip\", "
         "\"translation\": [0, 1, 0]}],"
         "\"buffers\": [{\"byteLength\": " +
         std::to_string(bin.size()) + ", \"uri\": \"data:application/octet-stream;base64," +
         Base64(bin) +
         "\"}],"
         "\"bufferViews\": [{\"buffer\": 0, \"byteLength\": " +
         std::to_string(out_offset) +
         "}, {\"buffer\": 0, \"byteOffset\": " + std::to_string(out_offset) +
         ", \"byteLength\": " + std::to_string(out_bytes) +
         "}],"
         "\"accessors\": [{\"bufferView\": 0, \"componentType\": 5126, \"count\": " +
         std::to_string(h.times.size()) +
         ", \"type\": \"SCALAR\"}, {\"bufferView\": 1, "
         "\"componentType\": " +
         std::to_string(h.component_type) +
         (h.component_type == 5126 ? "" : ", \"normalized\": true") +
         ", \"count\": " + std::to_string(count) +
         ", \"type\": \"VEC4\"}],"
         "\"animations\": [{\"samplers\": [{\"input\": 0, \"output\": 1, "
         "\"interpolation\": \"" +
         h.interpolation +
         "\"}], \"channels\": [{\"sampler\": 0, "
         "\"target\": {\"node\": 0, \"path\": \"rotation\"}}]}]}";
}

TEST(GltfReadTest, LinearStepAndCubicSamplersWithFloatAndInt16Outputs) {
  const TempDir dir;
  HandMade h;
  for (const std::string interpolation : {"LINEAR", "STEP"})
    for (int type : {5126, 5122}) {
      h.interpolation = interpolation;
      h.component_type = type;
      testing::WriteText(dir.Path("h.gltf"), HandMadeGltf(h));
      const GltfScene a = ReadGltf(dir.Path("h.gltf"));
      ASSERT_EQ(a.nodes.size(), 2u);
      EXPECT_EQ(a.nodes[1].parent, 0);
      ASSERT_EQ(a.animations.size(), 1u);
      ASSERT_EQ(a.animations[0].tracks.size(), 1u);
      const GltfTrack& t = a.animations[0].tracks[0];
      double q[4];
      t.Evaluate(0.25, q);  // halfway from 0 to 45 degrees about Y
      const double angle = 2 * std::atan2(q[1], q[3]) * 180 / kPi;
      EXPECT_NEAR(angle, interpolation == "STEP" ? 0 : 22.5, type == 5126 ? 1e-5 : 5e-3)
          << interpolation << " " << type;
    }
  // CUBICSPLINE: three elements per key (in-tangent, value, out-tangent), all zero tangents.
  h.interpolation = "CUBICSPLINE";
  h.component_type = 5126;
  const std::vector<double> values = h.rotations;
  h.rotations.clear();
  for (std::size_t k = 0; k < 3; ++k) {
    h.rotations.insert(h.rotations.end(), 4, 0.0);
    h.rotations.insert(h.rotations.end(), values.begin() + static_cast<long>(k * 4),
                       values.begin() + static_cast<long>(k * 4 + 4));
    h.rotations.insert(h.rotations.end(), 4, 0.0);
  }
  testing::WriteText(dir.Path("c.gltf"), HandMadeGltf(h));
  const GltfScene c = ReadGltf(dir.Path("c.gltf"));
  ASSERT_EQ(c.animations[0].tracks.size(), 1u);
  const GltfTrack& ct = c.animations[0].tracks[0];
  double q[4];
  ct.Evaluate(0.25, q);  // the Hermite basis at u = 1/2 with flat tangents, normalized
  const std::vector<double> want = SpecEvaluate(ct, 0.25);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(q[i], want[static_cast<std::size_t>(i)], 1e-12);
}

TEST(GltfReadTest, BadFilesAreErrorsThatNameTheFileAndThePlace) {
  const TempDir dir;
  GltfScene written;
  FitWalk(dir.Path("good.glb"), GltfInterpolation::kCubicSpline, 0, &written);
  FitWalk(dir.Path("good.gltf"), GltfInterpolation::kCubicSpline, 0, &written);
  const std::string glb = Bytes(dir.Path("good.glb"));
  testing::WriteText(dir.Path("truncated.glb"), glb.substr(0, glb.size() / 2));
  ExpectParseError(dir.Path("truncated.glb"), "glb: ");

  std::filesystem::rename(dir.Path("good.bin"), dir.Path("elsewhere.bin"));
  ExpectParseError(dir.Path("good.gltf"), "good.bin");

  HandMade h;
  h.output_count = 50;  // the output accessor claims more than its view holds
  testing::WriteText(dir.Path("range.gltf"), HandMadeGltf(h));
  ExpectParseError(dir.Path("range.gltf"),
                   "animations[0].samplers[0].output: accessor 1: count 50 is more than its "
                   "buffers hold");
  h = HandMade();
  h.times = {0, 1, 0.5};
  testing::WriteText(dir.Path("times.gltf"), HandMadeGltf(h));
  ExpectParseError(dir.Path("times.gltf"),
                   "animations[0].samplers[0].input: times not increasing at key 2");
  h = HandMade();
  h.component_type = 5125;  // UNSIGNED_INT
  testing::WriteText(dir.Path("type.gltf"), HandMadeGltf(h));
  ExpectParseError(dir.Path("type.gltf"),
                   "accessor 1: componentType 5125: float or a normalized integer expected");
  h = HandMade();
  h.times = {0, 1};  // three rotations for two keys
  testing::WriteText(dir.Path("count.gltf"), HandMadeGltf(h));
  ExpectParseError(dir.Path("count.gltf"), "3 elements for 2 keys");
}

TEST(GltfWriteTest, KeyTimesThatCollapseInFloat32AreRefusedAndNothingIsWritten) {
  const TempDir dir;
  GltfScene a;
  GltfNode root;
  root.name = "Root";
  a.nodes.push_back(root);
  GltfTrack t;
  t.path = GltfPath::kTranslation;
  t.interpolation = GltfInterpolation::kLinear;
  t.times = {0, 1, 1 + 1e-12};  // equal in float32
  t.values = {0, 0, 0, 1, 1, 1, 2, 2, 2};
  a.animations.emplace_back();
  a.animations[0].tracks.push_back(t);
  EXPECT_THROW(WriteGltf(dir.Path("bad.gltf"), &a, GltfWriteOptions{false, true}), InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir.Path("bad.gltf")));
}

}  // namespace
}  // namespace keyfit
