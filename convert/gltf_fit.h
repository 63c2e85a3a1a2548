// Fitting for glTF: a motion in glTF's own curve space (quaternion rotations, translations,
// scales, morph weights), fitted so that the file as written, float32 and evaluated per Appendix
// C, meets its bounds at every time it is measured at. Two sources: a skeleton's motion (BVH,
// ASF/AMC, CSV with a skeleton: ToGltfMotion, measured at its frames and at points inside each
// frame span as a player interpolates them) and a glTF's own animations (GltfRefitMotion: the
// source curve measured at its keys, 3 points inside every span and 120 fps).
#pragma once

#include <string>
#include <vector>

#include "convert/report.h"
#include "convert/tolerances.h"
#include "fit/fitter.h"
#include "fit/kinematics.h"
#include "fit/measure.h"
#include "fit/samples.h"
#include "fit/skeletal_fit.h"
#include "io/gltf.h"
#include "runtime/clip.h"

namespace keyfit {

// A motion in glTF's curve space: samples of SkeletonOf-style channels on the scene's nodes.
struct GltfMotion {
  GltfScene scene;  // the nodes; for a glTF source, the file as read
  // For a glTF source, which of scene.animations was sampled (the tracks kept where they are
  // STEP, the node paths it animates); scene.animations.size() for a skeleton's motion.
  std::size_t animation = 0;
  Samples samples;    // quaternion rotations (sign-continuous), positions (source units), ...
  Skeleton skeleton;  // the nodes as joints (then, for a glTF source, mesh corners as End Sites)
  Rig rig;            // bound to samples.infos
  double metres_per_unit = 1;
  // A skeleton's motion: its frames are every (inside + 1)-th sample, and between each two come
  // `inside` points as a player interpolates the frames (each rotation slerped, the rest
  // straight), or the source's own curves' values there (`curves`), where the fit is measured
  // too. frame_time_s is the source's (samples.frame_time_s is 0 when there are points inside).
  std::size_t inside = 0;
  bool curves = false;  // the points inside are the source's own curves' (ToGltfMotion)
  double frame_time_s = 0;
  std::size_t frames() const noexcept { return (samples.frames() + inside) / (inside + 1); }
  bool from_gltf() const noexcept { return animation < scene.animations.size(); }
};

// How many points inside each frame span a skeleton's motion is measured at: enough for
// `per_second` (120: 4 at 24 fps), and at least `at_least` (3: a quarter, a half and three
// quarters: where the source turns fast in one frame, the middle alone leaves the quarters
// unbounded). The rates the fits use:
// - kSlerpedPerSecond, a glTF (quaternions) of frames a player slerps;
// - kCurvesPerSecond, the source's own curves between its frames (an FBX's): a fit and its
//   source, both cubic there, part further between points 1/120 s apart than at them (the 1 mm
//   fits of mixamo_running were 1.005 mm off as the FBX SDK played them at 960 fps; within at
//   1/240 s);
// - kEulerPerSecond with at least 7, an FBX (Euler curves) of frames slerped, held to joint or
//   world bounds (BetweenFramesOf, convert/formats.h): where the source turns far in one frame,
//   or near gimbal lock, Euler curves and the slerp part between 3 points (cmu_05_20's FBX at
//   1 mm was 17 mm off as the SDK played it at 960 fps, bandai_ds2's at 30 fps 5.2 mm; with
//   these, within at 1920 fps).
inline constexpr double kSlerpedPerSecond = 120, kCurvesPerSecond = 240, kEulerPerSecond = 480;
std::size_t PointsInsideFrames(double frame_time_s, double per_second = kSlerpedPerSecond,
                               std::size_t at_least = 3);

// The motion of `rig` (bound to `samples`) in glTF's curve space, on nodes one per joint, with
// `inside` points inside each frame span (a gap where either frame is one): the frames
// interpolated as a player does, or with `curves` (the source at those times, in `samples`'
// channels: an FBX's curves read there; samples past them left out) the source's own values.
// Throws InvalidArgument for curves of other channels or fewer samples.
GltfMotion ToGltfMotion(const Rig& rig, const Samples& samples, double metres_per_unit,
                        std::size_t inside = 0, const Samples* curves = nullptr);

// Animation `animation` of `scene` (read from a file) as a motion sampled at MeasureTimes (and,
// with frame_time_s > 0, every frame_time_s from its first key as well).
GltfMotion GltfRefitMotion(const GltfScene& scene, std::size_t animation, double frame_time_s);

struct GltfFitOptions {
  FitOptions fit;            // tolerance.position holds position channels no bound reaches
  SkeletalBounds bounds;     // joint angle and/or world distance (source units), leaf angle
  std::vector<double> caps;  // per channel (FitSkeletal's), or empty
  GltfInterpolation interpolation = GltfInterpolation::kCubicSpline;
  // CUBICSPLINE only: also fit straight lines, and take them for the tracks where they are
  // smaller (a sampler's interpolation is its own), when the mix still meets the bounds.
  bool mix_linear = true;
  // Rotations of LINEAR tracks (and CUBICSPLINE ones whose tangents int16 holds) and morph
  // weights within -1 to 1 written as normalized int16 (half the bytes), and as int8 where the
  // tracks still meet every bound (rotations only under a world bound, as three.js poses them);
  // the quantization is measured with everything else.
  bool quantize = false;
  // EXT_meshopt_compression: every track compressed, LINEAR and STEP rotations as int16 through
  // the QUATERNION filter (as with quantize), the other tracks' floats through the EXPONENTIAL
  // filter; the fit leaves room in every bound for the filters, whose bits are then lowered, a
  // kind of track at a time and then a track at a time, while the tracks as written still meet
  // every bound and get smaller.
  bool meshopt = false;
  // meshopt: LINEAR and STEP rotations as int16 (the QUATERNION filter); false: floats (the
  // EXPONENTIAL filter), which FitGltf falls back to where int16 cannot meet the bounds.
  bool int16_rotations = true;
};

// Fits `motion`: keys shared by a joint's channels (one sampler), tangents per
// options.interpolation (LINEAR fits straight lines), every round measured on the tracks as the
// file will hold them. A track that would take more bytes than its source's (a glTF source's own
// track, or a key on every sample) is the source's. STEP tracks of a glTF source stay as they are
// (less keys that repeat the value before them). With quantize (or meshopt), when int16 rotations
// cannot meet the bounds, the fit is repeated without (meshopt: with float rotations, then
// uncompressed) and *note says so. The tracks target the motion's scene's nodes.
std::vector<GltfTrack> FitGltf(const GltfMotion& motion, const GltfFitOptions& options,
                               std::string* note);

// A pose held for the whole animation needs no track: each one-key track (not of weights) is
// folded into its node's rest transform (own_nodes: the nodes are keyfit's, written new for a
// skeleton) or, on a file's own nodes, dropped where it holds the node's rest value (to float32).
// The same pose at every time, a track less (a rotation folded is normalized, as a node's must be).
void FoldStillTracks(std::vector<GltfTrack>* tracks, std::vector<GltfNode>* nodes, bool own_nodes);

// The tracks (rounded as the file holds them) evaluated at the motion's sample times, in the
// motion's channel order. Throws InvalidArgument naming a channel the tracks lack. With `cache`
// (kept from call to call on the same motion), a track as rounded the same as last time is not
// evaluated again (SampleGltf).
std::vector<double> SampledAsMotion(std::vector<GltfTrack> tracks, const GltfMotion& motion,
                                    GltfSampleCache* cache = nullptr);
// The same into `out` (resized: a buffer kept from call to call is not allocated again).
void SampledAsMotion(std::vector<GltfTrack> tracks, const GltfMotion& motion,
                     GltfSampleCache* cache, std::vector<double>* out);

// An animation (as read back) against the motion: channels against `tolerances` (one per
// channel; infinity: measured, not bounded), counting each channel's track keys, and every joint
// and End Site against `bounds`.
FitReport MeasureGltf(const GltfAnimation& animation, const GltfScene& scene,
                      const GltfMotion& motion, const std::vector<double>& tolerances,
                      const SkeletalBounds& bounds);

// Another glTF's animation against a glTF source's motion (GltfRefitMotion's), as a player sees
// both: every node's world position (mesh corners too) posed from each file's own nodes, rest
// transforms and curves, each node's local rotation, and the motion's channels (morph weights
// among them) against `tolerances`. Nodes are matched by name (JointNames); a node the other file
// lacks is an InvalidArgument.
FitReport MeasureGltfAgainst(const GltfMotion& motion, const std::vector<double>& tolerances,
                             const SkeletalBounds& bounds, const GltfScene& other,
                             std::size_t other_animation);

// Bytes of a dense float32 animation of the same tracks (a key on every frame, one shared time
// accessor).
std::size_t DenseGltfBytes(const std::vector<GltfTrack>& tracks, std::size_t frames);

// --- the policy: what a request's tolerances become for a glTF output -------------------------

// A prepared file (which must have a skeleton) as a glTF motion with its bounds: the joint angle
// where a rotation tolerance is given or no world bound is, the world bound given, the leaf angle
// where only a world bound is; position caps where a position tolerance is given. The points
// inside the frames are the frames interpolated as a player does, or `resample`'s (the source
// read again at a finer frame time, where it has curves between its frames). Throws
// UsageError for what glTF output cannot honour (no skeleton, --tolerance overrides of Euler
// channels, a length of unknown unit: give --units or --scale).
struct GltfPlan {
  GltfMotion motion;
  SkeletalBounds bounds;
  std::vector<double> caps;      // per channel
  std::vector<double> promised;  // per channel, what the report holds it to (inf: measured only)
  std::string measured_at;       // the times measured, as the report says them
};
GltfPlan PlanGltf(const PreparedFile& file, const ToleranceArgs& args, double metres_per_unit,
                  const Resample& resample = {});

// The request's tolerances for animation `animation` of a glTF (its unit the metre): a world
// bound (given, or 0.1% of the extent of what the animation moves, mesh corners included), the
// joint angle where --rotation-tolerance is given (else the leaf angle, 0.5 degrees), morph
// weights within args.weight_tolerance, scales within 0.1% of their largest value, positions
// within --position-tolerance where given. Fills *file with what the report says of it.
GltfPlan PlanGltfRefit(const GltfScene& scene, std::size_t animation, const ToleranceArgs& args,
                       double frame_time_s, FileReport* file);

}  // namespace keyfit
