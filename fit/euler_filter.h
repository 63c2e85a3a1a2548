// The Euler filter: makes each joint's rotation channels continuous as curves without changing a
// single rotation.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fit/kinematics.h"
#include "fit/samples.h"

namespace keyfit {

struct EulerFilterReport {
  struct FilteredJoint {
    std::string name;
    std::size_t flipped_frames = 0;  // frames whose triple was replaced by the other family
  };
  std::vector<FilteredJoint> joints;  // the joints where a flip was needed, in skeleton order
};

// For every joint of `rig` with three rotation channels about three distinct axes, in any order,
// replaces each frame's triple (a, b, c) (in listed order) by the equivalent triple nearest, in
// the sum of absolute differences, to the previous frame's filtered one: among (a, b, c) and
// (a + 180, 180 - b, c + 180), each component shifted by the multiple of 360 nearest the previous
// frame. Every frame's rotation is unchanged (both triples are the same rotation); what changes
// is that a representation flip no longer jumps. Joints with one or two rotation channels only
// lose 360-degree wraps (as the fitter's unwrapping does). `rig` must be bound to samples->infos.
EulerFilterReport ApplyEulerFilter(const Rig& rig, Samples* samples);

// The triple equivalent to `cur` (b.rotations angles, in listed order) nearest `near`, by the rule
// above, into `best`; true when it is of the other family (a + 180, 180 - b, c + 180).
bool NearestEquivalent(const JointBinding& b, const double* cur, const double* near, double* best);

// Rotations compared as rotations: for every joint of `rig` (bound to `reference`'s channels),
// replaces each frame's triple in `values` (frames x channels, in the reference's layout) by the
// equivalent triple nearest, by the same rule, to the reference's triple of that frame. What each
// frame's values rotate by is unchanged; a channel's difference from the reference is then that
// of the rotations, not of how two files happen to write them.
void AlignEulerTo(const Rig& rig, const Samples& reference, std::vector<double>* values);

}  // namespace keyfit
