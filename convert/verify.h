// keyfit's verify, as a library call: keys (a keyframe file, a glTF, or a sampled file such as a
// bake) measured against their source, as `keyfit verify` measures them.
#pragma once

#include <string>
#include <vector>

#include "convert/fit.h"
#include "convert/report.h"
#include "convert/tolerances.h"

namespace keyfit {

struct VerifyRequest {
  std::string source;  // the sampled source (BVH, CSV, C3D, AMC with an ASF skeleton, glTF)
  std::string keys;    // a keyframe file, a glTF, or a sampled file to compare frame by frame
  double frame_time_s = 0;
  ToleranceArgs tolerance;
  bool bound = false;     // each channel's lower bound of spans (keyframe files)
  std::string html;       // also the HTML report (keyframe files)
  std::string animation;  // glTF against glTF: only this animation ("" every one)
};

struct VerifyOutcome {
  Status status = Status::kOk;    // kOk: within; kOutsideTolerance: some sample is not
  std::string message;            // a usage or input error, naming the file and place
  std::vector<FileReport> files;  // one per glTF animation, else one
};

// How the keys are measured:
//  - a keyframe file: evaluated at every source sample, as fit measured it (the skeleton a CSV
//    was fitted with, its unit, the Euler-filtered source where the filter ran);
//  - a glTF against a skeleton's source: evaluated per Appendix C at every source frame, in
//    glTF's curve space (joint angles, world distances), lengths in the file's metres_per_unit;
//  - a glTF against a glTF: both posed as a player poses them (every node's world position, mesh
//    corners, local rotations, morph weights) at the source's keys, 3 points inside every span
//    and 120 fps, with a fit's default bounds (0.1% of what the animation moves);
//  - a sampled file: its frames joined linearly, rotations compared as rotations.
VerifyOutcome Verify(const VerifyRequest& request);

// A sampled file's frames (`clip`, a key on every frame, its skeleton `clip_skeleton`) as the
// source's channels at the source's times: each joint's Euler triples the equivalent ones nearest
// the source's, and a joint that writes its rotation otherwise (another order, axis frames or
// pre-rotations folded in) re-expressed in the source's channels. Channels are matched by name,
// else by joint and DOF (an ASF's "root.tx" is an FBX's or BVH's "root.Xposition"). Throws
// InvalidArgument naming a source channel the clip lacks.
Clip AlignedToSource(const Clip& clip, const Skeleton& clip_skeleton, const PreparedFile& source);

}  // namespace keyfit
