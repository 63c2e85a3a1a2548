// Fitting to bounds a viewer sees: joint angles and world positions of joints, rather than one
// tolerance per Euler channel.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "fit/fitter.h"
#include "fit/kinematics.h"
#include "fit/measure.h"
#include "fit/samples.h"
#include "runtime/clip.h"

namespace keyfit {

struct SkeletalBounds {
  double joint_angle_deg = 0;  // > 0: each joint's local rotation within this angle, degrees
  double world_distance = 0;   // > 0: each joint and End Site within this distance, file units
  // > 0 with a world bound and no joint angle: each joint whose rotation moves no point (no
  // child: no distance can see it) within this angle, degrees.
  double leaf_angle_deg = 0;
  int max_rounds = 8;  // fit-and-measure rounds before the guaranteed split

  bool any() const noexcept { return joint_angle_deg > 0 || world_distance > 0; }
};

struct SkeletalFit {
  Clip clip;
  std::vector<double> channel_tolerances;  // what each channel was fitted to, its unit
  std::vector<JointReport> joints;         // measured on `clip` by forward kinematics
  bool guaranteed_split = false;           // ended on the split that holds by construction
  int rounds = 0;                          // fit-and-measure rounds run (step 2)
};

// Fits `samples` (to which `rig` is bound) so that every joint meets the bounds at every frame,
// as forward kinematics measures it on the fitted curves:
//  1. Split the budget over the hierarchy: a joint whose rotation errs by e radians moves a point
//     of its subtree by at most e times the chain length to it, so each joint's rotation gets
//     world_distance / (n * reach), n the most error sources on any path through it, reach its
//     longest chain; translation channels get world_distance / (n * sqrt 3). A joint angle is at
//     most the sum of its channels' errors. Divided by the channel count, these bounds hold by
//     construction (the guaranteed split); the first round fits to `optimism` times them.
//  2. Fit, measure every joint and End Site, tighten the channels of the joints that miss the
//     bound (those of every ancestor, for a distance) and, once everything is within, loosen
//     each channel into the slack of what it moves, refitting only the channels that changed;
//     keep the fit with the fewest keys that is within. Under a joint bound alone each joint
//     does this on its own (its angle depends on its channels only): it keeps its own best fit,
//     goes back to it when a looser one misses, and next tries between the two.
//  3. After max_rounds with no fit within (per joint: for the joints never within), fit the
//     guaranteed split.
// `caps` (one per channel, or empty) bounds each channel's tolerance from above, e.g. an explicit
// --rotation-tolerance. Channels that no bound reaches (a leaf joint's rotation in world mode)
// are held to their cap, or to options.tolerance when there is none.
// Quaternion joints (fit/kinematics.h) take the joint-angle bound on their four components: each
// within sin(angle / 2) / 2 keeps the normalized rotation within the angle. A scale channel
// (glTF) moves the points below its joint as a rotation does: it gets world_distance times the
// joint's smallest scale / (n * reach * sqrt 3), exact where the ancestors scale uniformly (the
// rounds measure what holds either way); a translation's share is divided by the product of its
// ancestors' largest scales. Lengths (reach, bones) are in world space.
// `as_written`, when given, maps a fitted clip to what a format will store of it (float32
// rounding, say), evaluated at the sample times (frame-major, in the samples' channel order),
// into its second argument (the same buffer every round); the rounds measure that, so the file
// as written meets the bounds.
// `report` false: the fit returned is not measured whole once more (its `joints` empty), for a
// caller that measures what it makes of the fit itself; the clip is the same.
// `source_poses`, when given, are PoseSource(samples, rig, ...) for the rounds' measures (for a
// caller that fits the same source more than once): with positions unless the bounds are on
// joint angles alone and `report` is false. Else the fit poses the source itself.
using AsWritten = std::function<void(const Clip&, std::vector<double>*)>;
// The most joint-frames whose source poses a fit keeps for its rounds (56 bytes each, 117 MB); a
// longer clip's source is posed again in each round.
inline constexpr std::size_t kMaxKeptSourcePoses = std::size_t{1} << 21;
SkeletalFit FitSkeletal(const Samples& samples, const Rig& rig, const FitOptions& options,
                        const SkeletalBounds& bounds, const std::vector<double>& caps = {},
                        double optimism = 3.0, const AsWritten& as_written = {}, bool report = true,
                        const SourcePoses* source_poses = nullptr);

}  // namespace keyfit
