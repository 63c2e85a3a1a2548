// A skeleton's motion between its frames, as a player interpolates the frames: what a fit to a
// format whose curves are evaluated between frames (FBX) is measured against there, as glTF's
// are (convert/gltf_fit.h's ToGltfMotion, in quaternions).
#pragma once

#include <cstddef>
#include <vector>

#include "fit/kinematics.h"
#include "fit/measure.h"
#include "fit/samples.h"

namespace keyfit {

// `frames` with `inside` points in every frame span, at u = k / (inside + 1) of it (k = 1 ..
// inside): the frames themselves, unchanged, at every (inside + 1)-th sample. In between, each
// joint with three rotation channels about three distinct axes turns by its rotation slerped the
// shorter way between the two frames' (as three.js's BVHLoader plays a BVH), written as the
// equivalent triple nearest the straight line between the frames' triples (fit/euler_filter.h's
// rule); every other channel (positions, scales, a joint of one or two rotation channels, whose
// slerp the channels could not hold) straight between the frames. NaN where either frame is
// (a joint's three angles together). With `curves` (the source's own values at those times, read
// from its curves: an FBX's), each point between frames is the source's there instead, its triples
// made the equivalent nearest that straight line (samples of `curves` past those are left out:
// a take read at a finer rate may reach past the last frame). `rig` is bound to frames.infos.
// Throws InvalidArgument when `curves` has other channels, fewer samples, or a sample off a
// frame's time where a frame should be.
Samples BetweenFrames(const Rig& rig, const Samples& frames, std::size_t inside,
                      const Samples* curves = nullptr);

// A clip of linear keys at `at`'s times as a player that slerps each joint's rotation between
// its keys plays it (three.js's FBXLoader plays an FBX so, where the FBX SDK moves each Euler
// curve straight): every channel as it evaluates, but each three-axis joint whose three channels
// share their key times, inside its keys, turned by the slerp (the shorter way) from its key
// before to its key after, written as the triple nearest the curves' own. Values frame-major in
// `at`'s channels, which are the clip's, in order (MeasureJoints takes them). Throws
// InvalidArgument for a clip of another channel count.
std::vector<double> SlerpedBetweenKeys(const Clip& keys, const Rig& rig, const Samples& at);

// A report measured at BetweenFrames' samples made to count the source's frames: its frames and
// each channel's samples and missing ones those at every (inside + 1)-th of `measured`; its
// errors stay those of every sample measured.
void CountFrames(const Samples& measured, std::size_t inside, FitReport* report);

}  // namespace keyfit
