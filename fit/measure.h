// The error of keyframe channels against samples, measured only through Channel::Evaluate:
// independent of how the keys were made. The one measure of record: the fitter's final check,
// the report written after a fit and `keyfit verify` all use MeasureChannel.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fit/kinematics.h"
#include "fit/samples.h"
#include "fit/tolerance.h"
#include "runtime/clip.h"

namespace keyfit {

struct ChannelReport {
  std::string name;
  std::size_t samples = 0;  // measured: the source's samples less the missing ones
  std::size_t missing = 0;  // samples missing from the source (gaps), not measured
  std::size_t keys = 0;
  double max_error = 0;         // in the channel's unit (angles modulo 360 degrees); inf for NaN
  double max_error_time_s = 0;  // time of the worst sample
  double rms_error = 0;
  double tolerance = 0;
  bool rotation = false;  // an angle in degrees (ChannelInfo::is_angle)
  std::size_t spans = 0;  // of the fitted channel (keys - 1, at least 1)
  // The fewest spans any piecewise cubic needs at `tolerance` (fit/lower_bound.h); 0: not
  // computed.
  std::size_t lower_bound_spans = 0;
  bool within() const noexcept { return max_error <= tolerance; }
};

// Errors as a viewer sees them, for one joint or End Site of a skeleton: the angle of the
// rotation between the fitted and the source local rotation of the joint (what Unity's rotation
// error and Maya's Euler filter reason in), and the distance between its fitted and source world
// positions (forward kinematics through every ancestor).
struct JointReport {
  std::string name;  // the joint's; an End Site is "PARENT/End Site"
  bool end_site = false;
  bool rotates = false;  // has rotation channels, so an angle
  double max_angle_deg = 0, max_angle_time_s = 0;
  double max_distance = 0, max_distance_time_s = 0;  // file units
  double angle_tolerance_deg = 0;                    // the bound it was fitted to; 0 when none
  double distance_tolerance = 0;                     // likewise, file units
  bool within() const noexcept {
    return (angle_tolerance_deg <= 0 || max_angle_deg <= angle_tolerance_deg) &&
           (distance_tolerance <= 0 || max_distance <= distance_tolerance);
  }
};

struct FitReport {
  std::vector<ChannelReport> channels;  // in clip order
  std::vector<JointReport> joints;      // in skeleton order; empty without a skeleton
  std::size_t frames = 0;
  double duration_s = 0;     // of the motion: last sample time - first
  double fit_seconds = 0;    // filled by the caller that timed the fit
  double bound_seconds = 0;  // the lower bound's time, when computed

  std::size_t TotalSamples() const noexcept;
  std::size_t TotalKeys() const noexcept;
  std::size_t TotalSpans() const noexcept;
  std::size_t TotalLowerBound() const noexcept;  // 0 unless computed for every channel
  std::size_t SampleBytes() const noexcept { return TotalSamples() * 4; }  // float32 samples
  std::size_t KeyBytes() const noexcept { return TotalKeys() * 16; }       // float32 t, v, in, out
  double KeysPerSecond() const noexcept;
  bool within() const noexcept;
  std::size_t ChannelsOutside() const noexcept;
  // Indices of channels, worst first (largest max_error / tolerance).
  std::vector<std::size_t> WorstFirst() const;
  // The joint with the largest angle error, and the one (joint or End Site) farthest from its
  // source position; joints.size() when there are none.
  std::size_t WorstAngleJoint() const noexcept;
  std::size_t WorstDistanceJoint() const noexcept;
};

// The error of an angle sample: the difference wrapped into [-180, 180] degrees.
double RotationDifferenceDeg(double fitted, double sample) noexcept;

// Evaluates `channel` at times_s[f] for every frame f of `samples` and compares with the sample
// of channel `c`: the largest and RMS error, and when the largest happened. Fills name, samples,
// keys, the errors, `tolerance` and `rotation` (from samples.infos[c]). A missing sample (NaN) is
// counted in `missing` and not measured.
ChannelReport MeasureChannel(const Channel& channel, const Samples& samples, std::size_t c,
                             double tolerance);

// Every joint and End Site of `rig` (bound to source.infos): fitted channels (matched by name,
// evaluated at the source's times) against the source, through forward kinematics. Tolerances
// of 0 mean none. leaf_angle_deg > 0 (with no angle tolerance): the joints whose rotation moves
// no point (no child) are held to it, as no distance can see them. Throws InvalidArgument naming
// a source channel that the clip lacks.
// `source_poses`, when given, are the source's (PoseSource below), else it is posed here.
// Without `distances`, the angles alone (no forward kinematics of the fit; every max_distance
// 0): for bounds on angles only.
struct SourcePoses;
std::vector<JointReport> MeasureJoints(const Clip& clip, const Samples& source, const Rig& rig,
                                       double angle_tolerance_deg, double distance_tolerance,
                                       double leaf_angle_deg = 0,
                                       const SourcePoses* source_poses = nullptr,
                                       bool distances = true);
// The source's side of MeasureJoints, once for many measures of the same source (the rounds of a
// skeletal fit): every joint's world position and local rotation at every frame. Without
// `positions`, the local rotations alone (position empty): enough for measures without distances
// (MeasureJoints refuses them for one with).
struct SourcePoses {
  std::size_t joints = 0;
  std::vector<Eigen::Vector3d> position;  // [frame * joints + joint]
  std::vector<Eigen::Quaterniond> local;  // likewise
};
SourcePoses PoseSource(const Samples& source, const Rig& rig, bool positions = true);
// The same with the fitted values given, frame-major in the source's channel order (as
// source.values).
std::vector<JointReport> MeasureJoints(const std::vector<double>& fitted, const Samples& source,
                                       const Rig& rig, double angle_tolerance_deg,
                                       double distance_tolerance, double leaf_angle_deg = 0,
                                       const SourcePoses* source_poses = nullptr,
                                       bool distances = true);
// MeasureJoints' angles (no distances) of the joints `joints` alone, each into its entry of
// *reports (one per joint of the rig; every other entry left as it is), equal to what
// MeasureJoints gives them without distances (and a distance tolerance of 0): for the rounds of a
// fit under joint bounds, where a joint's angle depends on its own channels only and a round refits
// a few joints.
void MeasureJointAngles(const std::vector<double>& fitted, const Samples& source, const Rig& rig,
                        double angle_tolerance_deg, double leaf_angle_deg,
                        const SourcePoses* source_poses, const std::vector<std::size_t>& joints,
                        std::vector<JointReport>* reports);
// Whether any joint of `rig` has `joint` as its parent.
bool HasChild(const Rig& rig, std::size_t joint) noexcept;

// Every sample channel against the clip's channel of the same name. Throws InvalidArgument naming
// a sample channel that the clip lacks.
FitReport MeasureFit(const Clip& clip, const Samples& samples, const ToleranceOptions& tolerances);
// The same with one tolerance per sample channel (infinity: measured, not bounded).
FitReport MeasureFit(const Clip& clip, const Samples& samples,
                     const std::vector<double>& channel_tolerances);
// The same of fitted values given at the samples' times (frame-major in the samples' channel
// order, as samples.values): what MeasureFit gives of a clip with those values, except keys and
// spans, which are 0 (the values' keys are the caller's to say).
FitReport MeasureFit(const std::vector<double>& fitted, const Samples& samples,
                     const std::vector<double>& channel_tolerances);

}  // namespace keyfit
