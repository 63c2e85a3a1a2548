// Fitting for glTF: a motion in glTF's own curve space (quaternion rotations, fit/kinematics.h's
// ToQuaternionSkeleton), fitted so that the file as written, float32 and evaluated per Appendix
// C, meets joint-angle and world bounds at every sample.
#pragma once

#include <vector>

#include "fit/clip.h"
#include "fit/fitter.h"
#include "fit/kinematics.h"
#include "fit/measure.h"
#include "fit/samples.h"
#include "fit/skeletal_fit.h"
#include "io/gltf.h"
#include "io/sampled.h"

namespace keyfit {

// A motion in glTF's curve space.
struct GltfMotion {
  Samples samples;    // quaternion rotations (sign-continuous) and positions, source units
  Skeleton skeleton;  // with quaternion DOFs
  Rig rig;            // bound to samples.infos
};
// The motion of `rig` (bound to `samples`) in glTF's curve space.
GltfMotion ToGltfMotion(const Rig& rig, const Samples& samples);

struct GltfFitOptions {
  FitOptions fit;            // tolerance.position holds position channels no bound reaches
  SkeletalBounds bounds;     // joint_angle_deg > 0 always; world_distance optional (source units)
  std::vector<double> caps;  // per channel (FitSkeletal's), or empty
  GltfInterpolation interpolation = GltfInterpolation::kCubicSpline;
  // CUBICSPLINE only: also fit straight lines, and take them for the tracks where they are
  // smaller (a sampler's interpolation is its own), when the mix still meets the bounds.
  bool mix_linear = true;
  // Rotations of LINEAR tracks written as normalized int16 (half the bytes); the quantization
  // is measured with everything else.
  bool quantize = false;
  double metres_per_unit = 1;
  // The glTF the motion was read from (ReadGltfSamples), to write back with its animation
  // replaced: only its animated node paths get tracks (the rest keep their rest pose), and the
  // result carries it (GltfAnimation::original).
  const GltfAnimation* original = nullptr;
};

// Fits `motion`: keys shared by a joint's channels (one sampler), tangents per
// options.interpolation (LINEAR fits straight lines), every round measured on the animation as
// the file will hold it. A track that would take more bytes than a key on every frame becomes
// that (LINEAR, exact at the samples); with mix_linear, CUBICSPLINE tracks where a straight-line
// fit is smaller become LINEAR. With quantize, when int16 rotations cannot meet the bounds, the
// fit is repeated without (and `note` says so). The source fields are left for the caller.
GltfAnimation FitGltf(const GltfMotion& motion, const GltfFitOptions& options);

// A glTF's node animation as samples (SkeletonOf's skeleton and channels, ReadGltf's errors): at
// every key time of any track, or every frame_time_s from the first key to the last when
// frame_time_s > 0. *animation (when not null) receives the file as read.
SampledFile ReadGltfSamples(const std::string& path, double frame_time_s,
                            GltfAnimation* animation = nullptr);

// The animation evaluated per Appendix C at the samples' times: a clip (a key on every sample)
// whose channels are named as the motion's.
Clip SampledAsClip(const GltfAnimation& animation, const Samples& samples);

// The animation (as read back) against the motion: channels against `tolerances` (one per
// channel; infinity: measured, not bounded), counting each channel's track keys, and every joint
// and End Site against `bounds`.
FitReport MeasureGltf(const GltfAnimation& animation, const GltfMotion& motion,
                      const std::vector<double>& tolerances, const SkeletalBounds& bounds);

// Bytes of a dense float32 animation of the same tracks (a key on every frame, one shared time
// accessor).
std::size_t DenseGltfBytes(const GltfAnimation& animation, std::size_t frames);

}  // namespace keyfit
