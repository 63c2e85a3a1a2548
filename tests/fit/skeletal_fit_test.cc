#include "fit/skeletal_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "fit/error.h"
#include "test_kinematics.h"
#include "test_util.h"

namespace keyfit {
namespace {

const char* kDofName[] = {"Xposition", "Yposition", "Zposition",
                          "Xrotation", "Yrotation", "Zrotation"};

// A small figure: a translating, rotating root, a spine of three, two arms of three ending in End
// Sites; smooth random motion of every channel (fixed seed).
struct Figure {
  Skeleton skeleton;
  Samples samples;
};

Figure MakeFigure(std::uint64_t seed, std::size_t frames = 360) {
  Figure fig;
  auto add = [&](const std::string& name, int parent, std::array<double, 3> offset,
                 std::vector<Dof> dofs, bool end = false) {
    Joint j;
    j.name = name;
    j.parent = parent;
    j.offset = offset;
    j.channels = std::move(dofs);
    j.end_site = end;
    fig.skeleton.joints.push_back(j);
    return static_cast<int>(fig.skeleton.joints.size()) - 1;
  };
  const std::vector<Dof> zxy = {Dof::kZRotation, Dof::kXRotation, Dof::kYRotation};
  std::vector<Dof> root_dofs = {Dof::kXPosition, Dof::kYPosition, Dof::kZPosition};
  root_dofs.insert(root_dofs.end(), zxy.begin(), zxy.end());
  int p = add("hips", -1, {0, 90, 0}, root_dofs);
  p = add("spine", p, {0, 15, 0}, zxy);
  const int chest = add("chest", p, {0, 20, 0}, zxy);
  add("End Site", add("head", chest, {0, 25, 0}, zxy), {0, 15, 0}, {}, true);
  for (int side : {-1, 1}) {
    int a = add(side < 0 ? "larm" : "rarm", chest, {side * 15.0, 10, 0}, zxy);
    a = add(side < 0 ? "lfore" : "rfore", a, {side * 28.0, 0, 0}, zxy);
    a = add(side < 0 ? "lhand" : "rhand", a, {side * 25.0, 0, 0}, zxy);
    add("End Site", a, {side * 15.0, 0, 0}, {}, true);
  }
  for (const Joint& j : fig.skeleton.joints)
    for (Dof d : j.channels)
      fig.samples.infos.push_back({j.name + "." + kDofName[static_cast<int>(d)], j.name, d,
                                   IsRotation(d) ? "deg" : "units"});
  std::mt19937_64 rng(seed);
  const auto t = testing::UniformTimes(frames, 1.0 / 120);
  std::vector<std::vector<double>> channels;
  for (const ChannelInfo& info : fig.samples.infos)
    channels.push_back(testing::SmoothSignal(t, rng, info.is_angle() ? 40 : 20, 1.5));
  fig.samples.times_s = t;
  fig.samples.frame_time_s = 1.0 / 120;
  for (std::size_t f = 0; f < t.size(); ++f)
    for (const auto& ch : channels) fig.samples.values.push_back(ch[f]);
  return fig;
}

// The test-side forward kinematics of the fitted clip against the source's, at every frame.
void WorstErrors(const Figure& fig, const Clip& clip, double* distance, double* angle) {
  *distance = *angle = 0;
  std::vector<double> fitted(fig.samples.channels());
  for (std::size_t f = 0; f < fig.samples.frames(); ++f) {
    for (std::size_t c = 0; c < fitted.size(); ++c)
      fitted[c] = clip.channels[c].Evaluate(fig.samples.times_s[f]);
    const auto a = testing::TestSideFk(fig.skeleton, fig.samples.infos,
                                       fig.samples.values.data() + f * fitted.size());
    const auto b = testing::TestSideFk(fig.skeleton, fig.samples.infos, fitted.data());
    for (std::size_t j = 0; j < fig.skeleton.joints.size(); ++j) {
      *distance = std::max(*distance, (a.position[j] - b.position[j]).norm());
      if (!fig.skeleton.joints[j].end_site)
        *angle = std::max(*angle, testing::TestSideAngleDeg(a.local[j], b.local[j]));
    }
  }
}

// The two clips' keys are the same, bit for bit.
void ExpectSameKeys(const Clip& got, const Clip& want) {
  ASSERT_EQ(got.channels.size(), want.channels.size());
  for (std::size_t c = 0; c < want.channels.size(); ++c) {
    const std::vector<Keyframe>&a = got.channels[c].keys(), &k = want.channels[c].keys();
    ASSERT_EQ(a.size(), k.size()) << c;
    for (std::size_t i = 0; i < k.size(); ++i) {
      EXPECT_EQ(a[i].time_s, k[i].time_s) << c;
      EXPECT_EQ(a[i].value, k[i].value) << c;
      EXPECT_EQ(a[i].in_slope_per_s, k[i].in_slope_per_s) << c;
      EXPECT_EQ(a[i].out_slope_per_s, k[i].out_slope_per_s) << c;
    }
  }
}

TEST(SkeletalFitTest, EveryJointAndEndSiteWithinTheWorldBound) {
  for (std::uint64_t seed : {1u, 2u}) {
    const Figure fig = MakeFigure(seed);
    const Rig rig(fig.skeleton, fig.samples.infos);
    FitOptions o;
    o.threads = 1;
    for (double bound : {0.5, 2.0}) {
      SkeletalBounds b;
      b.world_distance = bound;
      const SkeletalFit fit = FitSkeletal(fig.samples, rig, o, b);
      // The source's poses given: the same clip; without their positions, refused.
      const SourcePoses poses = PoseSource(fig.samples, rig);
      ExpectSameKeys(FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, false, &poses).clip,
                     fit.clip);
      const SourcePoses rotations = PoseSource(fig.samples, rig, false);
      EXPECT_THROW(FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, false, &rotations),
                   InvalidArgument);
      double distance, angle;
      WorstErrors(fig, fit.clip, &distance, &angle);
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " bound " << bound);
      EXPECT_LE(distance, bound);
      EXPECT_GT(distance, 0.5 * bound);  // and uses the room it has
      for (const JointReport& r : fit.joints) EXPECT_LE(r.max_distance, bound) << r.name;
      // The hips get less room than the hands: their lever arm is longer.
      double hips = 0, hand = 0;
      for (std::size_t c = 0; c < fig.samples.channels(); ++c) {
        if (fig.samples.infos[c].name == "hips.Zrotation") hips = fit.channel_tolerances[c];
        if (fig.samples.infos[c].name == "lhand.Zrotation") hand = fit.channel_tolerances[c];
      }
      EXPECT_LT(hips, hand);
    }
  }
}

// A fit of the figure loose enough to leave errors to measure (2 degrees, 1 unit a channel).
Clip LooseFit(const Figure& fig) {
  FitOptions o;
  o.threads = 1;
  o.tolerance.rotation_deg = 2;
  o.tolerance.position = 1;
  return FitClip(fig.samples, o);
}

TEST(SkeletalFitTest, MeasuresTheLargestErrorsWithOrWithoutTheSourcePoses) {
  // The rounds pose the source once (PoseSource) and measure against that: the same reports,
  // bit for bit, as MeasureJoints posing the source itself; poses of another length are refused.
  const Figure fig = MakeFigure(5);
  const Rig rig(fig.skeleton, fig.samples.infos);
  const Clip clip = LooseFit(fig);
  const SourcePoses poses = PoseSource(fig.samples, rig);
  const std::vector<JointReport> posed_here = MeasureJoints(clip, fig.samples, rig, 0.5, 0.5);
  const std::vector<JointReport> given = MeasureJoints(clip, fig.samples, rig, 0.5, 0.5, 0, &poses);
  ASSERT_EQ(posed_here.size(), given.size());
  double worst = 0;
  for (std::size_t j = 0; j < given.size(); ++j) {
    EXPECT_EQ(given[j].max_distance, posed_here[j].max_distance) << given[j].name;
    EXPECT_EQ(given[j].max_distance_time_s, posed_here[j].max_distance_time_s) << given[j].name;
    EXPECT_EQ(given[j].max_angle_deg, posed_here[j].max_angle_deg) << given[j].name;
    worst = std::max(worst, given[j].max_distance);
  }
  EXPECT_GT(worst, 0.5);  // errors there are, to compare
  // Angles alone (no forward kinematics of the fit): the same angles and times, no distance;
  // the source's rotations alone are enough for them, not for distances.
  const SourcePoses rotations = PoseSource(fig.samples, rig, /*positions=*/false);
  EXPECT_THROW(MeasureJoints(clip, fig.samples, rig, 0.5, 0.5, 0, &rotations), InvalidArgument);
  for (const SourcePoses* p : {static_cast<const SourcePoses*>(nullptr), &poses, &rotations}) {
    const std::vector<JointReport> angles =
        MeasureJoints(clip, fig.samples, rig, 0.5, 0, 0, p, false);
    ASSERT_EQ(angles.size(), given.size());
    for (std::size_t j = 0; j < given.size(); ++j) {
      EXPECT_EQ(angles[j].max_angle_deg, given[j].max_angle_deg) << given[j].name;
      EXPECT_EQ(angles[j].max_angle_time_s, given[j].max_angle_time_s) << given[j].name;
      EXPECT_EQ(angles[j].max_distance, 0.0) << given[j].name;
    }
  }
  // Each joint's largest angle and its time, as every frame's AngleBetweenDeg says (the first
  // frame of the largest): the measure leaves out the atan2 of angles it knows are smaller.
  const std::size_t J = rig.joints(), n = fig.samples.channels();
  std::vector<double> fitted(n);
  std::vector<double> largest(J, 0.0), at(J, 0.0);
  std::vector<Eigen::Quaterniond> rot(J), local_a(J), local_b(J);
  std::vector<Eigen::Vector3d> pos(J);
  PoseScratch scratch(rig);
  for (std::size_t f = 0; f < fig.samples.frames(); ++f) {
    const double t = fig.samples.times_s[f];
    for (std::size_t c = 0; c < n; ++c) fitted[c] = clip.channels[c].Evaluate(t);
    rig.Pose(fig.samples.values.data() + f * n, scratch, rot.data(), pos.data(), local_a.data());
    rig.Pose(fitted.data(), scratch, rot.data(), pos.data(), local_b.data());
    for (std::size_t j = 0; j < J; ++j) {
      const double a = AngleBetweenDeg(local_a[j], local_b[j]);
      if (a > largest[j]) largest[j] = a, at[j] = t;
    }
  }
  for (std::size_t j = 0; j < J; ++j) {
    if (!given[j].rotates) continue;
    EXPECT_EQ(given[j].max_angle_deg, largest[j]) << given[j].name;
    EXPECT_EQ(given[j].max_angle_time_s, at[j]) << given[j].name;
  }
  SourcePoses short_by_one = poses;
  short_by_one.position.pop_back();
  EXPECT_THROW(MeasureJoints(clip, fig.samples, rig, 0.5, 0.5, 0, &short_by_one), InvalidArgument);
}

TEST(SkeletalFitTest, MeasuresTheAnglesOfSomeJointsAloneAsTheWholeMeasureDoes) {
  // The rounds under a joint bound measure again only the joints they refitted: their angles and
  // times bit for bit as MeasureJoints gives them (with the source posed here or given), every
  // other report left as it was; a joint the rig lacks, reports of another count, are refused.
  const Figure fig = MakeFigure(5);
  const Rig rig(fig.skeleton, fig.samples.infos);
  const Clip clip = LooseFit(fig);
  const std::size_t J = rig.joints(), n = fig.samples.channels();
  std::vector<double> fitted(fig.samples.values.size());
  for (std::size_t f = 0; f < fig.samples.frames(); ++f)
    for (std::size_t c = 0; c < n; ++c)
      fitted[f * n + c] = clip.channels[c].Evaluate(fig.samples.times_s[f]);
  const SourcePoses poses = PoseSource(fig.samples, rig);
  const std::vector<JointReport> whole =
      MeasureJoints(fitted, fig.samples, rig, 0.5, 0, 0, &poses, false);
  std::vector<std::size_t> some;
  for (std::size_t j = 0; j < J; j += 2) some.push_back(j);
  for (const SourcePoses* p : {static_cast<const SourcePoses*>(nullptr), &poses}) {
    std::vector<JointReport> reports(J);
    for (JointReport& r : reports) r.max_angle_deg = -1;  // untouched unless measured
    MeasureJointAngles(fitted, fig.samples, rig, 0.5, 0, p, some, &reports);
    std::size_t measured = 0, rotating = 0;
    for (std::size_t j = 0; j < J; ++j) {
      if (j % 2 != 0) {
        EXPECT_EQ(reports[j].max_angle_deg, -1) << whole[j].name;
        continue;
      }
      ++measured;
      rotating += whole[j].rotates;
      EXPECT_EQ(reports[j].name, whole[j].name);
      EXPECT_EQ(reports[j].rotates, whole[j].rotates) << whole[j].name;
      EXPECT_EQ(reports[j].angle_tolerance_deg, whole[j].angle_tolerance_deg) << whole[j].name;
      EXPECT_EQ(reports[j].max_angle_deg, whole[j].max_angle_deg) << whole[j].name;
      EXPECT_EQ(reports[j].max_angle_time_s, whole[j].max_angle_time_s) << whole[j].name;
      EXPECT_EQ(reports[j].max_distance, 0.0) << whole[j].name;
    }
    EXPECT_GE(measured, 3u);
    EXPECT_GE(rotating, 2u);
  }
  double worst = 0;
  for (std::size_t j : some) worst = std::max(worst, whole[j].max_angle_deg);
  EXPECT_GT(worst, 0.1);  // angles there are, to compare
  std::vector<JointReport> reports(J);
  EXPECT_THROW(MeasureJointAngles(fitted, fig.samples, rig, 0.5, 0, &poses, {J}, &reports),
               InvalidArgument);
  std::vector<JointReport> fewer(J - 1);
  EXPECT_THROW(MeasureJointAngles(fitted, fig.samples, rig, 0.5, 0, &poses, some, &fewer),
               InvalidArgument);
}

// One thread (the rounds are the same on any number), and a joint-angle bound alone.
FitOptions OneThread() {
  FitOptions o;
  o.threads = 1;
  return o;
}
SkeletalBounds JointBound(double degrees) {
  SkeletalBounds b;
  b.joint_angle_deg = degrees;
  return b;
}

TEST(SkeletalFitTest, EveryJointAngleWithinTheJointBound) {
  const Figure fig = MakeFigure(3);
  const Rig rig(fig.skeleton, fig.samples.infos);
  FitOptions o = OneThread();
  const SkeletalBounds b = JointBound(0.5);
  const SkeletalFit fit = FitSkeletal(fig.samples, rig, o, b);
  double distance, angle;
  WorstErrors(fig, fit.clip, &distance, &angle);
  EXPECT_LE(angle, 0.5);
  EXPECT_GT(angle, 0.3);
  // Per channel 0.5 degrees lets a joint's rotation err by more than 0.5.
  const Clip per_channel = FitClip(fig.samples, o);
  WorstErrors(fig, per_channel, &distance, &angle);
  EXPECT_GT(angle, 0.5);
  // Without the last report: the same clip, no joints measured.
  ASSERT_FALSE(fit.joints.empty());
  const SkeletalFit unreported = FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, false);
  EXPECT_TRUE(unreported.joints.empty());
  ExpectSameKeys(unreported.clip, fit.clip);
  // The source's poses given (a caller fitting it twice): the same clip, and with the rotations
  // alone where there is no report; poses of another source length are refused, as the rounds
  // measure with them.
  const SourcePoses whole = PoseSource(fig.samples, rig),
                    rotations = PoseSource(fig.samples, rig, false);
  EXPECT_TRUE(rotations.position.empty());
  ASSERT_EQ(rotations.local.size(), whole.local.size());
  const SkeletalFit given = FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, true, &whole);
  ExpectSameKeys(given.clip, fit.clip);
  ASSERT_EQ(given.joints.size(), fit.joints.size());
  for (std::size_t j = 0; j < fit.joints.size(); ++j) {
    EXPECT_EQ(given.joints[j].max_angle_deg, fit.joints[j].max_angle_deg);
    EXPECT_EQ(given.joints[j].max_distance, fit.joints[j].max_distance);
  }
  ExpectSameKeys(FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, false, &rotations).clip,
                 fit.clip);
  EXPECT_THROW(FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, true, &rotations), InvalidArgument);
  SourcePoses short_by_one = rotations;
  short_by_one.local.pop_back();
  EXPECT_THROW(FitSkeletal(fig.samples, rig, o, b, {}, 3.0, {}, false, &short_by_one),
               InvalidArgument);
}

TEST(SkeletalFitTest, UnderAJointBoundEachJointFitsWhateverTheOthersDo) {
  // A joint's angle depends on its own channels only, so each joint searches its own tolerance:
  // its keys are the same whatever the other joints' motion (rounds that chose one whole fit for
  // every joint together would tie each joint's keys to the others').
  const Figure fig = MakeFigure(6), other = MakeFigure(7);
  const Rig rig(fig.skeleton, fig.samples.infos);
  FitOptions o = OneThread();
  const SkeletalBounds b = JointBound(0.5);
  const SkeletalFit all = FitSkeletal(fig.samples, rig, o, b);
  const std::size_t n = fig.samples.channels();
  std::size_t compared = 0;
  for (const Joint& joint : fig.skeleton.joints) {
    if (joint.end_site) continue;
    // The figure's motion for this joint, another figure's for every other channel.
    Samples mixed = other.samples;
    for (std::size_t c = 0; c < n; ++c)
      if (fig.samples.infos[c].joint == joint.name)
        for (std::size_t f = 0; f < mixed.frames(); ++f)
          mixed.values[f * n + c] = fig.samples.values[f * n + c];
    const SkeletalFit fit = FitSkeletal(mixed, rig, o, b);
    for (std::size_t c = 0; c < n; ++c) {
      if (fig.samples.infos[c].joint != joint.name || !fig.samples.infos[c].is_angle()) continue;
      const Channel& a = all.clip.channels[c];
      const Channel& m = fit.clip.channels[c];
      SCOPED_TRACE(fig.samples.infos[c].name);
      ASSERT_EQ(a.size(), m.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a.keys()[i].time_s, m.keys()[i].time_s);
        EXPECT_EQ(a.keys()[i].value, m.keys()[i].value);
      }
      EXPECT_EQ(all.channel_tolerances[c], fit.channel_tolerances[c]);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 30u);  // the ten joints' rotations
  double distance, angle;
  WorstErrors(fig, all.clip, &distance, &angle);
  EXPECT_LE(angle, 0.5);
}

TEST(SkeletalFitTest, UnderAJointBoundTheRoundsAreUnpolishedAndTheEndIsPolishedWithinTheBound) {
  // The rounds fit without step 5 and the end is polished once: the same key times as with no
  // polish at all, other values (closer to the samples) where the polish kept the joint within.
  if (!KEYFIT_HAVE_CERES) GTEST_SKIP() << "step 5 needs Ceres";
  const Figure fig = MakeFigure(8);
  const Rig rig(fig.skeleton, fig.samples.infos);
  FitOptions o = OneThread();
  const SkeletalBounds b = JointBound(0.5);
  const SkeletalFit polished = FitSkeletal(fig.samples, rig, o, b);
  o.polish = false;
  const SkeletalFit plain = FitSkeletal(fig.samples, rig, o, b);
  std::size_t moved = 0;
  for (std::size_t c = 0; c < fig.samples.channels(); ++c) {
    const Channel& p = polished.clip.channels[c];
    const Channel& q = plain.clip.channels[c];
    ASSERT_EQ(p.size(), q.size()) << fig.samples.infos[c].name;
    bool same = true;
    for (std::size_t k = 0; k < p.size(); ++k) {
      EXPECT_EQ(p.keys()[k].time_s, q.keys()[k].time_s) << fig.samples.infos[c].name;
      same = same && p.keys()[k].value == q.keys()[k].value;
    }
    moved += same ? 0 : 1;
    // Least squares from the same keys, moved back only as far as the tolerance needs: no worse.
    double sq_p = 0, sq_q = 0;
    for (std::size_t f = 0; f < fig.samples.frames(); ++f) {
      const double t = fig.samples.times_s[f], y = fig.samples.at(f, c);
      sq_p += (p.Evaluate(t) - y) * (p.Evaluate(t) - y);
      sq_q += (q.Evaluate(t) - y) * (q.Evaluate(t) - y);
    }
    EXPECT_LE(sq_p, sq_q * (1 + 1e-9)) << fig.samples.infos[c].name;
  }
  EXPECT_GT(moved, 10u);
  for (const SkeletalFit* fit : {&polished, &plain}) {
    double distance, angle;
    WorstErrors(fig, fit->clip, &distance, &angle);
    EXPECT_LE(angle, 0.5);
    // The reports are those of the clip returned (each joint's fit may be of another round).
    const std::vector<JointReport> measured = MeasureJoints(fit->clip, fig.samples, rig, 0.5, 0);
    ASSERT_EQ(fit->joints.size(), measured.size());
    for (std::size_t j = 0; j < measured.size(); ++j) {
      EXPECT_LE(fit->joints[j].max_angle_deg, 0.5) << measured[j].name;
      EXPECT_EQ(fit->joints[j].max_angle_deg, measured[j].max_angle_deg) << measured[j].name;
      EXPECT_EQ(fit->joints[j].max_distance, measured[j].max_distance) << measured[j].name;
    }
  }
}

// The figure's motion as quaternions (glTF's form): its skeleton into *skeleton.
Samples AsQuaternions(const Figure& fig, Skeleton* skeleton) {
  const Rig euler(fig.skeleton, fig.samples.infos);
  Samples q;
  ToQuaternionSkeleton(euler, fig.samples.values.data(), fig.samples.frames(),
                       fig.samples.channels(), skeleton, &q.infos, &q.values);
  q.times_s = fig.samples.times_s;
  q.frame_time_s = fig.samples.frame_time_s;
  return q;
}

// The index of the joint named `name` (which the skeleton has).
std::size_t JointNamed(const Skeleton& skeleton, const std::string& name) {
  std::size_t j = 0;
  while (j < skeleton.joints.size() && skeleton.joints[j].name != name) ++j;
  EXPECT_LT(j, skeleton.joints.size()) << name;
  return j;
}

// The figure as quaternions (*skeleton, *q) fitted with per-joint keys to a 0.5-degree joint bound.
SkeletalFit FitQuaternions(const Figure& fig, Skeleton* skeleton, Samples* q) {
  *q = AsQuaternions(fig, skeleton);
  FitOptions o = OneThread();
  o.keys = KeyMode::kPerJoint;
  return FitSkeletal(*q, Rig(*skeleton, q->infos), o, JointBound(0.5));
}

// The largest angle (degrees) between a quaternion joint's fitted rotation (its four channels,
// normalized) and the source's, at every `step`-th frame, measured here from the components.
double WorstAngleDeg(const Clip& clip, const Samples& q, const JointBinding& b,
                     std::size_t step = 1) {
  constexpr double kDegree = 3.14159265358979323846 / 180;
  double worst = 0;
  for (std::size_t f = 0; f < q.frames(); f += step) {
    double dot = 0, norm = 0;
    for (int c : b.quaternion) {
      const double v = clip.channels[static_cast<std::size_t>(c)].Evaluate(q.times_s[f]);
      dot += v * q.at(f, static_cast<std::size_t>(c));
      norm += v * v;
    }
    worst =
        std::max(worst, 2 * std::acos(std::min(1.0, std::fabs(dot) / std::sqrt(norm))) / kDegree);
  }
  return worst;
}

TEST(SkeletalFitTest, UnderAJointBoundAQuaternionIsFittedAsOneVector) {
  // The figure as quaternions (glTF's): under a joint bound with per-joint keys each joint's four
  // components are one vector, fitted from 98% of the length sin(0.25 degrees) that bounds the
  // angle at every sample (not the components apart from half of it): every frame's angle is
  // within 0.5 degrees (measured here from the components, normalized) and most joints keep that
  // start (components apart at it would miss the bound).
  Figure fig = MakeFigure(9);
  const std::size_t n = fig.samples.channels();
  for (std::size_t c = 0; c < n; ++c)
    if (fig.samples.infos[c].joint == "lhand")
      for (std::size_t f = 0; f < fig.samples.frames(); ++f)
        fig.samples.values[f * n + c] = fig.samples.values[c];
  Skeleton skeleton;
  Samples q;
  const SkeletalFit fit = FitQuaternions(fig, &skeleton, &q);
  const Rig rig(skeleton, q.infos);
  const std::size_t still = JointNamed(skeleton, "lhand");
  constexpr double kDegree = 3.14159265358979323846 / 180;
  const double r = std::sin(0.25 * kDegree);
  std::size_t joints = 0, at_start = 0;
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const JointBinding& b = rig.binding(j);
    if (!b.has_quaternion()) continue;
    ++joints;
    const std::size_t w = static_cast<std::size_t>(b.quaternion[0]);
    at_start += std::fabs(fit.channel_tolerances[w] - 0.98 * r) <= 1e-12 * r;
    const double worst = WorstAngleDeg(fit.clip, q, b);
    EXPECT_LE(worst, 0.5) << skeleton.joints[j].name;
    if (j != still) {
      EXPECT_GT(worst, 0.4) << skeleton.joints[j].name;
    }
  }
  EXPECT_EQ(joints, 10u);
  EXPECT_GE(at_start, 7u);
  // A still joint (the left hand, one key a component) is not loosened round after round: it has
  // no fewer keys to find, and the rounds end when the others do.
  EXPECT_EQ(fit.clip.channels[static_cast<std::size_t>(rig.binding(still).quaternion[0])].size(),
            1u);
  EXPECT_LE(fit.rounds, 3);
}

TEST(SkeletalFitTest, TheGuaranteedSplitHoldsWithoutMeasuring) {
  const Figure fig = MakeFigure(4);
  const Rig rig(fig.skeleton, fig.samples.infos);
  FitOptions o;
  o.threads = 1;
  SkeletalBounds b;
  b.world_distance = 1.0;
  b.joint_angle_deg = 1.0;
  b.max_rounds = 0;  // straight to the split that holds by construction
  const SkeletalFit fit = FitSkeletal(fig.samples, rig, o, b);
  EXPECT_TRUE(fit.guaranteed_split);
  double distance, angle;
  WorstErrors(fig, fit.clip, &distance, &angle);
  EXPECT_LE(distance, 1.0);
  EXPECT_LE(angle, 1.0);
}

// A figure of `frames` (3,600: thousands of keys) whose left hand's channels are each frame 0's
// value plus move(u) degrees, u the frame's place in the clip (0 to 1).
Figure FigureWithHand(const std::function<double(double)>& move, std::size_t frames = 3600) {
  Figure fig = MakeFigure(9, frames);
  const std::size_t n = fig.samples.channels();
  for (std::size_t c = 0; c < n; ++c)
    if (fig.samples.infos[c].joint == "lhand")
      for (std::size_t f = 0; f < frames; ++f)
        fig.samples.values[f * n + c] =
            fig.samples.values[c] + move(static_cast<double>(f) / static_cast<double>(frames));
  return fig;
}

TEST(SkeletalFitTest, UnderAJointBoundTheRoundsEndWhenWhatIsLeftToSaveIsSmall) {
  // A long clip (3,600 frames, thousands of keys) where the left hand only tilts 1.5 degrees and
  // back: two keys a component hold it far inside its bound, so the rounds loosen it, miss with
  // one key, and would try tolerances between the two for every round left, each a round of the
  // whole clip, for at most a key a component. They end instead, the hand on its best fit.
  const Figure fig = FigureWithHand([](double u) { return 1.5 * (1 - std::fabs(2 * u - 1)); });
  Skeleton skeleton;
  Samples q;
  const SkeletalFit fit = FitQuaternions(fig, &skeleton, &q);
  const Rig rig(skeleton, q.infos);
  EXPECT_LE(fit.rounds, 2);
  const std::size_t hand = JointNamed(skeleton, "lhand");
  EXPECT_EQ(fit.clip.channels[static_cast<std::size_t>(rig.binding(hand).quaternion[0])].size(),
            2u);
  EXPECT_GT(fit.clip.KeyCount(), 4000u);
  // Every joint within, measured here from the curves (every third frame).
  for (std::size_t j = 0; j < rig.joints(); ++j)
    if (rig.binding(j).has_quaternion()) {
      EXPECT_LE(WorstAngleDeg(fit.clip, q, rig.binding(j), 3), 0.5) << skeleton.joints[j].name;
    }
}

TEST(SkeletalFitTest, UnderAJointBoundAJointLoosenedToNoFewerKeysIsNotLoosenedAgain) {
  // A short clip (a few hundred keys) where the left hand turns 3 degrees at an even pace: two
  // keys a component hold it far inside its bound, and one cannot. Loosened fourfold, it keeps
  // its two keys, and the rounds then end, where they loosened it for every round left (each a
  // key or more in a thousand of the clip's), the fit the same.
  const Figure fig = FigureWithHand([](double u) { return 3 * u; }, 360);
  Skeleton skeleton;
  Samples q;
  const SkeletalFit fit = FitQuaternions(fig, &skeleton, &q);
  const Rig rig(skeleton, q.infos);
  const std::size_t hand = JointNamed(skeleton, "lhand");
  EXPECT_EQ(fit.clip.channels[static_cast<std::size_t>(rig.binding(hand).quaternion[0])].size(),
            2u);
  EXPECT_LT(fit.clip.KeyCount(), 1000u);
  EXPECT_LE(fit.rounds, 3);
  for (std::size_t j = 0; j < rig.joints(); ++j)
    if (rig.binding(j).has_quaternion()) {
      EXPECT_LE(WorstAngleDeg(fit.clip, q, rig.binding(j)), 0.5) << skeleton.joints[j].name;
    }
}

TEST(SkeletalFitTest, UnderAJointBoundTheRoundsEndWhenALooserTryCouldSaveLittle) {
  // The left hand swings slowly (tens of keys) in a clip of thousands, and is written with 1.2
  // times its fit's error: it misses at first, meets once tightened, and a try halfway back could
  // save a few per cent of its keys, under 0.1% of the clip's, though far more than one key a
  // component. The rounds end there, the hand on the fit that met.
  const Figure fig = FigureWithHand([](double u) { return 20 * std::sin(8 * M_PI * u); });
  Skeleton skeleton;
  const Samples q = AsQuaternions(fig, &skeleton);
  const Rig rig(skeleton, q.infos);
  const std::size_t hand = JointNamed(skeleton, "lhand");
  const auto& components = rig.binding(hand).quaternion;
  auto as_written = [&](const Clip& clip, std::vector<double>* out) {
    out->resize(q.values.size());
    for (std::size_t f = 0; f < q.frames(); ++f)
      for (std::size_t c = 0; c < q.channels(); ++c)
        (*out)[f * q.channels() + c] = clip.channels[c].Evaluate(q.times_s[f]);
    for (int c : components)
      for (std::size_t f = 0; f < q.frames(); ++f) {
        double& v = (*out)[f * q.channels() + static_cast<std::size_t>(c)];
        v = q.at(f, static_cast<std::size_t>(c)) + 1.2 * (v - q.at(f, static_cast<std::size_t>(c)));
      }
  };
  FitOptions o = OneThread();
  o.keys = KeyMode::kPerJoint;
  const SkeletalFit fit = FitSkeletal(q, rig, o, JointBound(0.5), {}, 3.0, as_written);
  const std::size_t hand_keys =
      4 * fit.clip.channels[static_cast<std::size_t>(components[0])].size();
  // More keys than the rounds' old test (all but one a component: 0.1% of the clip's) let end,
  // under 2% of the clip's.
  EXPECT_GE(hand_keys, 4 + fit.clip.KeyCount() / 1000)
      << hand_keys << " of " << fit.clip.KeyCount();
  EXPECT_LT(hand_keys * 50, fit.clip.KeyCount()) << hand_keys << " of " << fit.clip.KeyCount();
  EXPECT_EQ(fit.rounds, 2);
  for (const JointReport& r : fit.joints) EXPECT_TRUE(r.within()) << r.name;
  // The hand as written (1.2 times the curves' error) within, measured here.
  EXPECT_LE(1.2 * WorstAngleDeg(fit.clip, q, rig.binding(hand)), 0.5 * 1.001);
}

}  // namespace
}  // namespace keyfit
