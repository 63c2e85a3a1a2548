#include "fit/skeletal_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fit/error.h"

namespace keyfit {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The rounds' steps. A channel whose point misses its bound by a factor s (< 1: bound / error) is
// refitted to 0.9 s of its tolerance: the error of a refit is not proportional to the tolerance,
// and the 10% spare saves a round more often than it costs keys. Once everything is within, a
// channel whose every point has slack above 5% (1.05) is loosened to 95% of its slack, and at
// most fourfold a round: errors grow less than the tolerance does, and a larger step would
// overshoot the bound on the next round and take two rounds back.
constexpr double kTighten = 0.9;
// Under a joint bound alone a joint that misses is tightened by less: what takes it over is
// mostly what writing adds (float32 key times and values, the division of each key by its
// length), which does not shrink with the tolerance, so a 10% margin cost keys everywhere on the
// joint for a miss at a few samples. On cmu_01_01 played forward and back 10 times (7.6 minutes,
// float32 times coarser as they grow) 7 joints miss the first round by 0.02% to 1.7%; at 0.97
// each meets in the second, where 0.9 took three rounds and 0.6% more bytes.
constexpr double kTightenJoint = 0.97;
constexpr double kLoosenAbove = 1.05;
constexpr double kLoosenInto = 0.95;
constexpr double kLoosenAtMost = 4.0;
constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;
// A quaternion fitted as one vector starts at this times its guaranteed split (r / 2, see
// GuaranteedSplit): 98% of the length r that bounds the angle at every sample, the 2% for what
// glTF's division of each key by its length moves between keys. Measured on the shared clips'
// joint-bound .glb (2026-12-18): 2.0 and 1.9 gave 0.3% and 1.6% more bytes.
constexpr double kVectorOptimism = 1.96;

// Each joint's largest translation from its parent over the frames (its OFFSET, or its position
// channels where it has them), in world space: through forward kinematics where the rig scales.
std::vector<double> BoneLengths(const Samples& samples, const Rig& rig) {
  std::vector<double> length(rig.joints(), 0.0);
  const std::size_t n = samples.channels();
  if (rig.scaled()) {
    PoseScratch scratch(rig);
    std::vector<Eigen::Quaterniond> rotation(rig.joints());
    std::vector<Eigen::Vector3d> position(rig.joints());
    for (std::size_t f = 0; f < samples.frames(); ++f) {
      rig.Pose(samples.values.data() + f * n, scratch, rotation.data(), position.data());
      for (std::size_t j = 0; j < rig.joints(); ++j)
        length[j] = std::max(
            length[j],
            rig.parent(j) < 0
                ? position[j].norm()
                : (position[j] - position[static_cast<std::size_t>(rig.parent(j))]).norm());
    }
    return length;
  }
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const Joint& joint = rig.skeleton().joints[j];
    const JointBinding& b = rig.binding(j);
    const bool moves = b.position[0] >= 0 || b.position[1] >= 0 || b.position[2] >= 0;
    for (std::size_t f = 0; f < (moves ? samples.frames() : 1); ++f) {
      double sq = 0;
      for (int a = 0; a < 3; ++a) {
        const int c = b.position[static_cast<std::size_t>(a)];
        const double x = c >= 0 ? samples.values[f * n + static_cast<std::size_t>(c)]
                                : joint.offset[static_cast<std::size_t>(a)];
        sq += x * x;
      }
      length[j] = std::max(length[j], std::sqrt(sq));
    }
  }
  return length;
}

// The guaranteed split (step 1), per channel: the share of the bounds each channel gets so that
// they hold by construction; infinity for a channel no bound reaches.
std::vector<double> GuaranteedSplit(const Samples& samples, const Rig& rig,
                                    const SkeletalBounds& bounds) {
  const std::size_t J = rig.joints(), C = samples.channels();
  const auto parent = [&](std::size_t j) { return rig.parent(j); };
  // The hierarchy: reach (the longest chain below a joint) and, per point, the error sources on
  // its path (rotations of strict ancestors, translations of itself and its ancestors).
  const std::vector<double> bone = BoneLengths(samples, rig);
  std::vector<double> reach(J, 0.0);
  for (std::size_t j = J; j-- > 0;)
    if (parent(j) >= 0) {
      const std::size_t p = static_cast<std::size_t>(parent(j));
      reach[p] = std::max(reach[p], bone[j] + reach[j]);
    }
  auto translates = [&](std::size_t j) { return rig.binding(j).translates(); };
  std::vector<int> sources(J, 0);  // on the path to each point
  for (std::size_t j = 0; j < J; ++j) {
    const int up = parent(j);
    const JointBinding* above = up >= 0 ? &rig.binding(static_cast<std::size_t>(up)) : nullptr;
    sources[j] =
        (above ? sources[static_cast<std::size_t>(up)] + above->rotates() + above->scales() : 0) +
        (translates(j) ? 1 : 0);
  }
  // Each joint's smallest scale over the frames (1 where nothing scales).
  std::vector<double> smallest_scale(J, 1.0);
  for (std::size_t j = 0; j < J; ++j) {
    const Joint& joint = rig.skeleton().joints[j];
    const JointBinding& b = rig.binding(j);
    double lo = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const int c = b.scale[static_cast<std::size_t>(a)];
      if (c < 0) {
        lo = std::min(lo, std::fabs(joint.scale[static_cast<std::size_t>(a)]));
        continue;
      }
      for (std::size_t f = 0; f < samples.frames(); ++f)
        lo = std::min(lo, std::fabs(samples.at(f, static_cast<std::size_t>(c))));
    }
    smallest_scale[j] = lo;
  }
  // How much the ancestors' scales can stretch a joint's translation into world space: the
  // product of their largest scales (1 where nothing scales).
  std::vector<double> stretch_above(J, 1.0);
  for (std::size_t j = 0; j < J; ++j) {
    const int up = parent(j);
    if (up < 0) continue;
    const std::size_t p = static_cast<std::size_t>(up);
    const Joint& joint = rig.skeleton().joints[p];
    const JointBinding& b = rig.binding(p);
    double hi = 0;
    for (int a = 0; a < 3; ++a) {
      const int c = b.scale[static_cast<std::size_t>(a)];
      if (c < 0) {
        hi = std::max(hi, std::fabs(joint.scale[static_cast<std::size_t>(a)]));
        continue;
      }
      for (std::size_t f = 0; f < samples.frames(); ++f)
        hi = std::max(hi, std::fabs(samples.at(f, static_cast<std::size_t>(c))));
    }
    stretch_above[j] = stretch_above[p] * hi;
  }
  // The most sources on any path through a joint's rotation (points strictly below) and through
  // its translation (its subtree).
  std::vector<int> through_rotation(J, 0), through_translation(J, 0);
  for (std::size_t j = J; j-- > 0;) {
    through_translation[j] = std::max(through_translation[j], sources[j]);
    if (parent(j) >= 0) {
      const std::size_t p = static_cast<std::size_t>(parent(j));
      through_rotation[p] = std::max(through_rotation[p], through_translation[j]);
      through_translation[p] = std::max(through_translation[p], through_translation[j]);
    }
  }

  std::vector<double> guaranteed(C, kInf);
  for (std::size_t j = 0; j < J; ++j) {
    const JointBinding& b = rig.binding(j);
    double angle = kInf;  // the joint's rotation bound, degrees
    if (bounds.joint_angle_deg > 0) angle = bounds.joint_angle_deg;
    if (!(bounds.joint_angle_deg > 0) && bounds.leaf_angle_deg > 0 && b.rotates() &&
        !HasChild(rig, j))
      angle = bounds.leaf_angle_deg;
    if (bounds.world_distance > 0 && reach[j] > 0 && through_rotation[j] > 0)
      angle = std::min(
          angle, bounds.world_distance / (through_rotation[j] * reach[j]) * kDegreesPerRadian);
    for (int r = 0; r < b.rotations; ++r) {
      const std::size_t c = static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)]);
      guaranteed[c] = angle / b.rotations;
    }
    // A fitted q' = q + d of the unit source q with |d| <= r is seen from the origin within
    // asin(r) of q (4-D), so its rotation is within twice that: 2 asin(r) = angle when r =
    // sin(angle / 2). Components each within e have |d| <= 2e: e = r / 2 (and a vector of them
    // within r / 2, fitted as one, is within by twice as much). glTF writes each key divided by
    // its length, which moves the curve between keys a little (under 1% of r on the shared clips):
    // r / 2 leaves room for that.
    if (b.has_quaternion() && angle < kInf)
      for (int c : b.quaternion)
        guaranteed[static_cast<std::size_t>(c)] =
            std::sin(std::min(angle, 180.0) / kDegreesPerRadian / 2) / 2;
    for (int a = 0; a < 3; ++a) {
      const int c = b.position[static_cast<std::size_t>(a)];
      if (c < 0) continue;
      if (bounds.world_distance > 0)
        guaranteed[static_cast<std::size_t>(c)] =
            bounds.world_distance / (std::max(1, through_translation[j]) * std::sqrt(3.0) *
                                     std::max(stretch_above[j], 1e-300));
    }
    for (int a = 0; a < 3; ++a) {
      const int c = b.scale[static_cast<std::size_t>(a)];
      if (c < 0 || !(bounds.world_distance > 0) || !(reach[j] > 0) || through_rotation[j] == 0)
        continue;
      guaranteed[static_cast<std::size_t>(c)] = bounds.world_distance * smallest_scale[j] /
                                                (through_rotation[j] * reach[j] * std::sqrt(3.0));
    }
  }
  return guaranteed;
}

// Which points (joints, End Sites) each channel moves, and whose angle it is part of (-1: none).
struct Influence {
  std::vector<std::vector<std::size_t>> moves;
  std::vector<int> angle_of;
};
Influence InfluenceOf(const Rig& rig, std::size_t C) {
  const std::size_t J = rig.joints();
  const auto parent = [&](std::size_t j) { return rig.parent(j); };
  Influence out;
  std::vector<std::vector<std::size_t>>& moves = out.moves;
  std::vector<int>& angle_of = out.angle_of;
  moves.resize(C);
  angle_of.assign(C, -1);
  for (std::size_t p = 0; p < J; ++p) {
    for (int a = static_cast<int>(p); a >= 0; a = parent(static_cast<std::size_t>(a))) {
      const std::size_t ja = static_cast<std::size_t>(a);
      const JointBinding& b = rig.binding(ja);
      for (int k = 0; k < 3; ++k)
        if (b.position[static_cast<std::size_t>(k)] >= 0)
          moves[static_cast<std::size_t>(b.position[static_cast<std::size_t>(k)])].push_back(p);
      std::vector<int> rotation(b.rotation.begin(), b.rotation.begin() + b.rotations);
      if (b.has_quaternion()) rotation.assign(b.quaternion.begin(), b.quaternion.end());
      if (ja == p) {
        for (int c : rotation) angle_of[static_cast<std::size_t>(c)] = static_cast<int>(p);
        continue;  // a point's own rotation and scale do not move it
      }
      for (int c : rotation) moves[static_cast<std::size_t>(c)].push_back(p);
      for (int c : b.scale)
        if (c >= 0) moves[static_cast<std::size_t>(c)].push_back(p);
    }
  }
  return out;
}

}  // namespace

SkeletalFit FitSkeletal(const Samples& samples, const Rig& rig, const FitOptions& options,
                        const SkeletalBounds& bounds, const std::vector<double>& caps,
                        double optimism, const AsWritten& as_written, bool report,
                        const SourcePoses* source_poses) {
  samples.Validate();
  if (!bounds.any()) throw InvalidArgument("no joint or world bound to fit to");
  if (!caps.empty() && caps.size() != samples.channels())
    throw InvalidArgument("caps: one per channel expected");
  const std::size_t C = samples.channels();
  // Where only joint angles are bounded (no world distance), a joint's angle depends on its own
  // channels alone, so each joint searches its own tolerance (below), and with per-joint keys a
  // quaternion's four components are fitted as one vector (FitOptions::vectors): the length of
  // their errors' vector is what bounds the angle, so one component may take all of it where
  // the others take none.
  const bool per_joint = !(bounds.world_distance > 0);
  FitOptions vector_options = options;
  std::vector<bool> in_vector(C, false);
  if (per_joint && options.keys == KeyMode::kPerJoint) {
    vector_options.vectors.assign(C, -1);
    for (std::size_t j = 0; j < rig.joints(); ++j)
      if (rig.binding(j).has_quaternion())
        for (int c : rig.binding(j).quaternion) {
          vector_options.vectors[static_cast<std::size_t>(c)] = static_cast<int>(j);
          in_vector[static_cast<std::size_t>(c)] = true;
        }
  }

  // The guaranteed split, per channel.
  std::vector<double> guaranteed = GuaranteedSplit(samples, rig, bounds);
  std::vector<double> cap(C);
  for (std::size_t c = 0; c < C; ++c) {
    cap[c] = caps.empty() ? kInf : caps[c];
    if (guaranteed[c] == kInf && cap[c] == kInf) cap[c] = options.tolerance.For(samples.infos[c]);
    guaranteed[c] = std::min(guaranteed[c], cap[c]);
  }

  SkeletalFit out;
  out.clip.infos = samples.infos;
  out.clip.channels.resize(C);
  std::vector<double> tol(C), fitted_at(C, -1.0);
  // A vector starts near the length that bounds its angle at every sample (kVectorOptimism); the
  // rounds tighten a joint that the written file's rounding or normalization takes over, and
  // loosen one whose angle leaves room (the length counts error along the quaternion too).
  for (std::size_t c = 0; c < C; ++c)
    tol[c] = std::min(cap[c], guaranteed[c] == kInf
                                  ? kInf
                                  : guaranteed[c] * (in_vector[c] ? kVectorOptimism : optimism));

  // Per joint (no world bound): each joint keeps its best fit (the fewest keys within), a joint
  // that misses after loosening goes back to that fit rather than being refitted tighter, and its
  // next try lies between the two. With a world bound the points share channels, and the rounds
  // keep the whole fit with the fewest keys instead.
  // Fits the channels whose tolerance changed since they were last fitted (with --keys
  // per-joint, every channel of a joint with one that changed). Under a joint bound alone the
  // rounds fit without step 5 (the joint least-squares pass moves no key, lowers the RMS error
  // by under 1% and takes a quarter to a half of a fit's time), and each joint's fit is polished
  // once at the end where that keeps it within. With a world bound every round is polished (the
  // points share channels: polishing a fit that the rounds brought to the bound would miss it
  // somewhere more often than not, and rounds without it ended on up to 9% more bytes).
  FitOptions rough = vector_options;
  rough.polish = options.polish && !per_joint;
  // Straight lines have no step 5: nothing to polish at the end.
  const bool polish_at_end =
      rough.polish != options.polish && options.tangents != TangentMode::kLinear;
  std::vector<std::size_t> refitted;  // the channels the last refit fitted
  auto refit = [&] {
    std::vector<bool> changed(C);
    for (std::size_t c = 0; c < C; ++c) changed[c] = tol[c] != fitted_at[c];
    refitted = RefitChannels(samples, rough, tol, changed, &out.clip);
    for (std::size_t c : refitted) fitted_at[c] = tol[c];
  };
  // The source's poses, once for every round's measure (the caller's, or its own up to
  // kMaxKeptSourcePoses joint-frames); their positions only where a measure takes distances.
  const bool positions = !per_joint || report;
  if (source_poses && positions && source_poses->position.size() != samples.frames() * rig.joints())
    throw InvalidArgument("source poses: positions expected (a world bound, or a report)");
  const bool keep_poses = !source_poses && samples.frames() * rig.joints() <= kMaxKeptSourcePoses;
  const SourcePoses own_poses = keep_poses ? PoseSource(samples, rig, positions) : SourcePoses{};
  const SourcePoses* poses = source_poses ? source_poses : keep_poses ? &own_poses : nullptr;
  std::vector<double> written;  // as_written's values, kept from round to round
  // Under a joint bound alone the rounds measure angles only; the fit returned, everything.
  auto measure = [&](bool distances) {
    if (as_written) as_written(out.clip, &written);
    out.joints =
        as_written ? MeasureJoints(written, samples, rig, bounds.joint_angle_deg,
                                   bounds.world_distance, bounds.leaf_angle_deg, poses, distances)
                   : MeasureJoints(out.clip, samples, rig, bounds.joint_angle_deg,
                                   bounds.world_distance, bounds.leaf_angle_deg, poses, distances);
  };
  const bool round_distances = !per_joint;

  // Which points (joints, End Sites) each channel moves, and whose angle it is part of.
  const Influence influence = InfluenceOf(rig, C);
  const std::vector<std::vector<std::size_t>>& moves = influence.moves;
  const std::vector<int>& angle_of = influence.angle_of;
  // How far each point (angle) is from its bound: bound / error, > 1 within.
  auto slack = [&](std::size_t c) {
    double s = kInf;
    if (bounds.world_distance > 0)
      for (std::size_t p : moves[c])
        s = std::min(
            s, out.joints[p].distance_tolerance / std::max(out.joints[p].max_distance, 1e-300));
    if (angle_of[c] >= 0) {
      const JointReport& r = out.joints[static_cast<std::size_t>(angle_of[c])];
      if (r.angle_tolerance_deg > 0)
        s = std::min(s, r.angle_tolerance_deg / std::max(r.max_angle_deg, 1e-300));
    }
    return s;
  };
  // Under a joint bound alone a joint's angle depends on its own channels: after the first
  // round only the joints the last refit fitted are measured again (their angles as the whole
  // measure gives them), the others keep their reports.
  auto measure_refitted = [&] {
    std::vector<bool> again(rig.joints(), false);
    for (std::size_t c : refitted)
      if (angle_of[c] >= 0) again[static_cast<std::size_t>(angle_of[c])] = true;
    std::vector<std::size_t> joints;
    for (std::size_t j = 0; j < again.size(); ++j)
      if (again[j]) joints.push_back(j);
    as_written(out.clip, &written);
    MeasureJointAngles(written, samples, rig, bounds.joint_angle_deg, bounds.leaf_angle_deg, poses,
                       joints, &out.joints);
  };
  auto all_within = [&] {
    return std::all_of(out.joints.begin(), out.joints.end(),
                       [](const JointReport& r) { return r.within(); });
  };

  // The joint whose angle each channel is part of, or that shares its key times (--keys
  // per-joint: a translation refitted with its joint's rotation); -1: none.
  std::vector<int> owner = angle_of;
  if (per_joint && options.keys == KeyMode::kPerJoint)
    for (std::size_t c = 0; c < C; ++c)
      for (std::size_t d = 0; d < C && owner[c] < 0; ++d)
        if (angle_of[d] >= 0 && !samples.infos[c].joint.empty() &&
            samples.infos[d].joint == samples.infos[c].joint)
          owner[c] = angle_of[d];
  std::vector<std::vector<std::size_t>> owned(rig.joints());
  for (std::size_t c = 0; c < C; ++c)
    if (per_joint && owner[c] >= 0) owned[static_cast<std::size_t>(owner[c])].push_back(c);
  struct JointBest {
    std::size_t keys = std::numeric_limits<std::size_t>::max();
    std::vector<Channel> channels;  // of owned[j], in its order
    std::vector<double> tolerances;
    JointReport report;
    bool found() const { return keys != std::numeric_limits<std::size_t>::max(); }
  };
  std::vector<JointBest> joint_best(rig.joints());
  std::vector<double> missed_at(C, kInf);  // the smallest tolerance at which its joint missed
  auto keys_of = [&](std::size_t j) {
    std::size_t k = 0;
    for (std::size_t c : owned[j]) k += out.clip.channels[c].size();
    return k;
  };
  auto restore = [&](std::size_t j) {
    const JointBest& b = joint_best[j];
    for (std::size_t i = 0; i < owned[j].size(); ++i) {
      const std::size_t c = owned[j][i];
      out.clip.channels[c] = b.channels[i];
      tol[c] = fitted_at[c] = b.tolerances[i];
    }
    out.joints[j] = b.report;
  };

  // Per joint, whether the next round is worth its time: it refits a channel of no joint, or a
  // joint with no fit within yet, or joints whose best fits could lose (at most all but one key
  // a channel) 0.1% or more of the keys. A joint of few keys can go on trying tolerances between
  // one it met and one it missed for every round left, at the cost of a round of the whole clip
  // (its tracks sampled as written) each time, for a key or none.
  auto worth_another_round = [&] {
    std::size_t could_save = 0;
    std::vector<bool> counted(owned.size(), false);
    for (std::size_t c = 0; c < C; ++c) {
      if (tol[c] == fitted_at[c]) continue;
      if (owner[c] < 0) return true;
      const auto j = static_cast<std::size_t>(owner[c]);
      if (!joint_best[j].found()) return true;
      if (counted[j]) continue;
      counted[j] = true;
      // Keys go as the tolerance to about -1/4 for cubic spans (errors as the span to the
      // fourth), -1/2 for straight lines: at most as -1/2, from the joint's best to the looser
      // of its channels' next tolerances.
      const JointBest& b = joint_best[j];
      double ratio = 1;  // best / next
      for (std::size_t i = 0; i < owned[j].size(); ++i)
        ratio = std::min(ratio, b.tolerances[i] / tol[owned[j][i]]);
      const double fewer = static_cast<double>(b.keys) * (1 - std::sqrt(ratio));
      could_save += std::min(b.keys - owned[j].size(), static_cast<std::size_t>(std::ceil(fewer)));
    }
    return could_save * 1000 >= out.clip.KeyCount();
  };

  // Rounds: tighten the channels of what misses its bound; once everything is within (per
  // joint: once its joint is), loosen each channel by the slack of everything it moves, keeping
  // the fit with the fewest keys.
  SkeletalFit best;
  std::size_t best_keys = std::numeric_limits<std::size_t>::max();
  int rounds = 0;
  std::vector<bool> settled(owned.size(), false);
  for (int round = 0; round < bounds.max_rounds; ++round) {
    ++rounds;
    refit();
    if (per_joint && round > 0 && as_written)
      measure_refitted();
    else
      measure(round_distances);
    std::vector<bool> refit_now(owned.size(), false);
    for (std::size_t c : refitted)
      if (owner[c] >= 0) refit_now[static_cast<std::size_t>(owner[c])] = true;
    for (std::size_t j = 0; j < owned.size(); ++j) {
      if (owned[j].empty()) continue;
      JointBest& b = joint_best[j];
      if (!out.joints[j].within()) {
        if (!b.found()) continue;
        for (std::size_t c : owned[j]) missed_at[c] = std::min(missed_at[c], fitted_at[c]);
        restore(j);
        continue;
      }
      const std::size_t k = keys_of(j);
      // Refitted looser, within, and no fewer keys than its best: it is not loosened again.
      if (refit_now[j] && k == b.keys) settled[j] = true;
      if (k >= b.keys) continue;
      b.keys = k;
      b.channels.clear();
      b.tolerances.clear();
      for (std::size_t c : owned[j]) {
        b.channels.push_back(out.clip.channels[c]);
        b.tolerances.push_back(fitted_at[c]);
      }
      b.report = out.joints[j];
    }
    const bool within = all_within();
    if (!per_joint && within && out.clip.KeyCount() < best_keys) {
      best_keys = out.clip.KeyCount();
      best = out;
      best.channel_tolerances = fitted_at;
    }
    // A joint whose channels have one key each has no fewer to find: it is not loosened; nor is
    // one settled (a looser fit kept as many keys).
    std::vector<bool> fewest(owned.size(), false);
    for (std::size_t j = 0; j < owned.size(); ++j)
      fewest[j] = !owned[j].empty() && (keys_of(j) == owned[j].size() || settled[j]);
    bool changed = false;
    for (std::size_t c = 0; c < C; ++c) {
      const double s = slack(c);
      if (!std::isfinite(s)) continue;
      double next = tol[c];
      if (s < 1) {
        next = std::max(guaranteed[c], tol[c] * s * (per_joint ? kTightenJoint : kTighten));
      } else if ((within || per_joint) && s > kLoosenAbove &&
                 !(owner[c] >= 0 && per_joint && fewest[static_cast<std::size_t>(owner[c])])) {
        next = std::min(cap[c], tol[c] * std::min(kLoosenAtMost, kLoosenInto * s));
        // Not as far as a tolerance that missed: halfway there (geometrically), while that is
        // more than the smallest step.
        if (next >= missed_at[c])
          next = missed_at[c] > tol[c] * kLoosenAbove ? std::sqrt(tol[c] * missed_at[c]) : tol[c];
      }
      if (next != tol[c]) tol[c] = next, changed = true;
    }
    if (!changed) break;
    if (per_joint && !worth_another_round()) break;
  }
  if (per_joint) {
    // Each joint at its best fit; one that never met its bound at the guaranteed split.
    bool missing = false;
    for (std::size_t j = 0; j < owned.size(); ++j) {
      if (owned[j].empty()) continue;
      if (joint_best[j].found()) {
        restore(j);
        continue;
      }
      missing = true;
      for (std::size_t c : owned[j]) tol[c] = guaranteed[c];
    }
    if (missing) {
      refit();
      measure(round_distances);
      out.guaranteed_split = true;
    }
    out.channel_tolerances = fitted_at;
  } else if (best_keys == std::numeric_limits<std::size_t>::max()) {
    tol = guaranteed;
    refit();
    measure(true);
    out.guaranteed_split = true;
    out.channel_tolerances = fitted_at;
  } else {
    out = std::move(best);
  }
  out.rounds = rounds;
  if (!per_joint) return out;
  if (polish_at_end) {
    // Step 5 on the fit the rounds ended on (the joint least-squares pass, on the keys as they
    // are), measured, and kept for each joint that still meets its bound.
    const SkeletalFit unpolished = out;
    PolishChannels(samples, vector_options, out.channel_tolerances, &out.clip);
    measure(false);
    for (std::size_t j = 0; j < owned.size(); ++j) {
      if (owned[j].empty() || out.joints[j].within()) continue;
      for (std::size_t c : owned[j]) out.clip.channels[c] = unpolished.clip.channels[c];
    }
  }
  // Each joint's angle as measured with its fit, its distances (not bounded here) with every
  // other joint's: the whole fit measured once more.
  if (report)
    measure(true);
  else
    out.joints.clear();
  return out;
}

}  // namespace keyfit
