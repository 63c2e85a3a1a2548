#include "fit/measure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "fit/error.h"

namespace keyfit {

std::size_t FitReport::TotalSamples() const noexcept {
  std::size_t n = 0;
  for (const ChannelReport& c : channels) n += c.samples;
  return n;
}

std::size_t FitReport::TotalSpans() const noexcept {
  std::size_t n = 0;
  for (const ChannelReport& c : channels) n += c.spans;
  return n;
}

std::size_t FitReport::TotalLowerBound() const noexcept {
  std::size_t n = 0;
  for (const ChannelReport& c : channels) {
    if (c.lower_bound_spans == 0) return 0;
    n += c.lower_bound_spans;
  }
  return n;
}

std::size_t FitReport::TotalKeys() const noexcept {
  std::size_t n = 0;
  for (const ChannelReport& c : channels) n += c.keys;
  return n;
}

double FitReport::KeysPerSecond() const noexcept {
  return duration_s > 0 ? static_cast<double>(TotalKeys()) / duration_s : 0.0;
}

bool FitReport::within() const noexcept {
  return ChannelsOutside() == 0 &&
         std::all_of(joints.begin(), joints.end(), [](const JointReport& j) { return j.within(); });
}

std::size_t FitReport::WorstAngleJoint() const noexcept {
  std::size_t worst = joints.size();
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (joints[j].rotates &&
        (worst == joints.size() || joints[j].max_angle_deg > joints[worst].max_angle_deg))
      worst = j;
  return worst;
}

std::size_t FitReport::WorstDistanceJoint() const noexcept {
  std::size_t worst = joints.size();
  for (std::size_t j = 0; j < joints.size(); ++j)
    if (worst == joints.size() || joints[j].max_distance > joints[worst].max_distance) worst = j;
  return worst;
}

std::size_t FitReport::ChannelsOutside() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(channels.begin(), channels.end(), [](const auto& c) { return !c.within(); }));
}

std::vector<std::size_t> FitReport::WorstFirst() const {
  std::vector<std::size_t> order(channels.size());
  std::iota(order.begin(), order.end(), 0);
  auto ratio = [&](std::size_t i) { return channels[i].max_error / channels[i].tolerance; };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return ratio(a) > ratio(b); });
  return order;
}

double RotationDifferenceDeg(double fitted, double sample) noexcept {
  // remainder(d, 360) is d itself for |d| <= 180 (at 180 the quotient 0.5 rounds to the even 0):
  // the common case without libm's call.
  const double d = fitted - sample;
  return std::fabs(d) <= 180.0 ? d : std::remainder(d, 360.0);
}

namespace {

// Channel c's report of the fitted value at each frame (fitted(f)); keys and spans left 0.
template <typename Fitted>
ChannelReport MeasureEach(const Samples& samples, std::size_t c, double tolerance, Fitted fitted) {
  const ChannelInfo& info = samples.infos[c];
  ChannelReport r;
  r.name = info.name;
  r.tolerance = tolerance;
  r.rotation = info.is_angle();
  double sum_sq = 0;
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    const double sample = samples.at(f, c);
    if (std::isnan(sample)) {  // missing: never measured
      ++r.missing;
      continue;
    }
    ++r.samples;
    const double v = fitted(f);
    const double e = std::fabs(r.rotation ? RotationDifferenceDeg(v, sample) : v - sample);
    if (!(e <= r.max_error)) {  // NaN counts as the worst
      r.max_error = std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
      r.max_error_time_s = samples.times_s[f];
    }
    sum_sq += e * e;
  }
  r.rms_error = r.samples ? std::sqrt(sum_sq / static_cast<double>(r.samples)) : 0;
  return r;
}

}  // namespace

ChannelReport MeasureChannel(const Channel& channel, const Samples& samples, std::size_t c,
                             double tolerance) {
  ChannelCursor cursor;
  ChannelReport r = MeasureEach(samples, c, tolerance, [&](std::size_t f) {
    return channel.Evaluate(samples.times_s[f], cursor);
  });
  r.keys = channel.size();
  r.spans = channel.size() > 1 ? channel.size() - 1 : 1;
  return r;
}

namespace {

// The clip's channels, matched to the source's by name, at the source's times: frames x source
// channels, frame-major.
std::vector<double> EvaluateAsSource(const Clip& clip, const Samples& source) {
  std::unordered_map<std::string, std::size_t> by_name;
  for (std::size_t c = 0; c < clip.size(); ++c) by_name.emplace(clip.infos[c].name, c);
  const std::size_t n = source.channels();
  std::vector<double> values(source.frames() * n);
  for (std::size_t s = 0; s < n; ++s) {
    const auto it = by_name.find(source.infos[s].name);
    if (it == by_name.end())
      throw InvalidArgument("the keyframes have no channel '" + source.infos[s].name + "'");
    const Channel& channel = clip.channels[it->second];
    ChannelCursor cursor;
    for (std::size_t f = 0; f < source.frames(); ++f)
      values[f * n + s] = channel.Evaluate(source.times_s[f], cursor);
  }
  return values;
}

}  // namespace

bool HasChild(const Rig& rig, std::size_t joint) noexcept {
  for (std::size_t k = joint + 1; k < rig.joints(); ++k)
    if (rig.parent(k) == static_cast<int>(joint)) return true;
  return false;
}

namespace {

// Joint j's report before any frame is measured: its name, what it is held to.
JointReport EmptyReport(const Rig& rig, std::size_t j, double angle_tolerance_deg,
                        double distance_tolerance, double leaf_angle_deg) {
  const Joint& joint = rig.skeleton().joints[j];
  JointReport r;
  r.end_site = joint.end_site;
  // An End Site goes by its joint's name ("Hand/End Site"); a named one too ("Cube/corner 3").
  r.name =
      joint.end_site && joint.parent >= 0
          ? rig.skeleton().joints[static_cast<std::size_t>(joint.parent)].name + "/" + joint.name
          : joint.name;
  r.rotates = rig.binding(j).rotates();
  r.angle_tolerance_deg = r.rotates ? angle_tolerance_deg : 0;
  if (r.rotates && !(angle_tolerance_deg > 0) && leaf_angle_deg > 0 && !HasChild(rig, j))
    r.angle_tolerance_deg = leaf_angle_deg;
  r.distance_tolerance = distance_tolerance;
  return r;
}

// RotationParts of a joint's largest angle so far.
struct AngleParts {
  double v = 0, w = 1;
};

// The angle between a joint's source and fitted local rotations at time t taken into its report
// where it is the largest so far.
void TakeAngle(const Eigen::Quaterniond& source, const Eigen::Quaterniond& fitted, double t,
               AngleParts* largest, JointReport* r) {
  double v, w;
  RotationParts(source, fitted, &v, &w);
  // Below 90 degrees the angle grows with v / w fast enough that a ratio a billionth under that
  // of the largest so far is a smaller angle after atan2's rounding too: no atan2.
  if (w > v && v * largest->w * (1 + 1e-9) < largest->v * w) return;
  const double a = AngleOfPartsDeg(v, w);
  if (!(a <= r->max_angle_deg)) {
    r->max_angle_deg = std::isnan(a) ? std::numeric_limits<double>::infinity() : a;
    r->max_angle_time_s = t;
    *largest = {v, w};
  }
}

}  // namespace

std::vector<JointReport> MeasureJoints(const Clip& clip, const Samples& source, const Rig& rig,
                                       double angle_tolerance_deg, double distance_tolerance,
                                       double leaf_angle_deg, const SourcePoses* source_poses,
                                       bool distances) {
  return MeasureJoints(EvaluateAsSource(clip, source), source, rig, angle_tolerance_deg,
                       distance_tolerance, leaf_angle_deg, source_poses, distances);
}

SourcePoses PoseSource(const Samples& source, const Rig& rig, bool positions) {
  const std::size_t J = rig.joints(), n = source.channels();
  SourcePoses out;
  out.joints = J;
  if (positions) out.position.resize(source.frames() * J);
  out.local.resize(source.frames() * J);
  std::vector<Eigen::Quaterniond> rotation(J);
  PoseScratch scratch(rig);
  for (std::size_t f = 0; f < source.frames(); ++f)
    rig.Pose(source.values.data() + f * n, scratch, positions ? rotation.data() : nullptr,
             positions ? &out.position[f * J] : nullptr, &out.local[f * J]);
  return out;
}

std::vector<JointReport> MeasureJoints(const std::vector<double>& fitted, const Samples& source,
                                       const Rig& rig, double angle_tolerance_deg,
                                       double distance_tolerance, double leaf_angle_deg,
                                       const SourcePoses* source_poses, bool distances) {
  if (fitted.size() != source.values.size())
    throw InvalidArgument("fitted values: one per sample expected");
  const std::size_t J = rig.joints(), n = source.channels();
  if (source_poses &&
      (source_poses->joints != J || source_poses->local.size() != source.frames() * J ||
       (distances && source_poses->position.size() != source.frames() * J)))
    throw InvalidArgument(distances
                              ? "source poses: a position and rotation per joint and frame of "
                                "this rig expected"
                              : "source poses: one per joint and frame of this rig expected");
  std::vector<JointReport> out(J);
  for (std::size_t j = 0; j < J; ++j)
    out[j] = EmptyReport(rig, j, angle_tolerance_deg, distance_tolerance, leaf_angle_deg);
  std::vector<Eigen::Quaterniond> rot_a(J), rot_b(J), own_local_a(J), local_b(J);
  std::vector<Eigen::Vector3d> own_pos_a(J), pos_b(J);
  PoseScratch scratch(rig);
  std::vector<AngleParts> largest(J);
  for (std::size_t f = 0; f < source.frames(); ++f) {
    const double t = source.times_s[f];
    const double* fit = fitted.data() + f * n;
    const Eigen::Vector3d* pos_a = own_pos_a.data();
    const Eigen::Quaterniond* local_a = own_local_a.data();
    if (source_poses) {
      if (distances) pos_a = &source_poses->position[f * J];
      local_a = &source_poses->local[f * J];
    } else {
      rig.Pose(source.values.data() + f * n, scratch, distances ? rot_a.data() : nullptr,
               distances ? own_pos_a.data() : nullptr, own_local_a.data());
    }
    rig.Pose(fit, scratch, distances ? rot_b.data() : nullptr, distances ? pos_b.data() : nullptr,
             local_b.data());
    for (std::size_t j = 0; j < J; ++j) {
      JointReport& r = out[j];
      const double d = distances ? (pos_b[j] - pos_a[j]).norm() : 0.0;
      if (!(d <= r.max_distance)) {
        r.max_distance = std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
        r.max_distance_time_s = t;
      }
      if (r.rotates) TakeAngle(local_a[j], local_b[j], t, &largest[j], &r);
    }
  }
  return out;
}

void MeasureJointAngles(const std::vector<double>& fitted, const Samples& source, const Rig& rig,
                        double angle_tolerance_deg, double leaf_angle_deg,
                        const SourcePoses* source_poses, const std::vector<std::size_t>& joints,
                        std::vector<JointReport>* reports) {
  if (fitted.size() != source.values.size())
    throw InvalidArgument("fitted values: one per sample expected");
  const std::size_t J = rig.joints(), n = source.channels();
  if (reports->size() != J) throw InvalidArgument("reports: one per joint of this rig expected");
  if (source_poses &&
      (source_poses->joints != J || source_poses->local.size() != source.frames() * J))
    throw InvalidArgument("source poses: one per joint and frame of this rig expected");
  std::vector<std::size_t> rotating;
  for (std::size_t j : joints) {
    if (j >= J) throw InvalidArgument("joint " + std::to_string(j) + ": not a joint of this rig");
    (*reports)[j] = EmptyReport(rig, j, angle_tolerance_deg, 0, leaf_angle_deg);
    if ((*reports)[j].rotates) rotating.push_back(j);
  }
  std::vector<AngleParts> largest(rotating.size());
  for (std::size_t f = 0; f < source.frames(); ++f) {
    const double* fit = fitted.data() + f * n;
    for (std::size_t k = 0; k < rotating.size(); ++k) {
      const std::size_t j = rotating[k];
      const Eigen::Quaterniond a = source_poses
                                       ? source_poses->local[f * J + j]
                                       : rig.LocalRotation(j, source.values.data() + f * n);
      TakeAngle(a, rig.LocalRotation(j, fit), source.times_s[f], &largest[k], &(*reports)[j]);
    }
  }
}

FitReport MeasureFit(const Clip& clip, const Samples& samples, const ToleranceOptions& tolerances) {
  std::vector<double> tol(samples.channels());
  for (std::size_t c = 0; c < tol.size(); ++c) tol[c] = tolerances.For(samples.infos[c]);
  return MeasureFit(clip, samples, tol);
}

FitReport MeasureFit(const Clip& clip, const Samples& samples,
                     const std::vector<double>& channel_tolerances) {
  if (channel_tolerances.size() != samples.channels())
    throw InvalidArgument("one tolerance per channel expected");
  std::unordered_map<std::string, std::size_t> by_name;
  for (std::size_t c = 0; c < clip.size(); ++c) by_name.emplace(clip.infos[c].name, c);
  FitReport report;
  report.frames = samples.frames();
  report.duration_s = samples.frames() > 1 ? samples.times_s.back() - samples.times_s.front() : 0.0;
  report.channels.reserve(samples.channels());
  for (std::size_t s = 0; s < samples.channels(); ++s) {
    const ChannelInfo& info = samples.infos[s];
    const auto it = by_name.find(info.name);
    if (it == by_name.end())
      throw InvalidArgument("the keyframes have no channel '" + info.name + "'");
    report.channels.push_back(
        MeasureChannel(clip.channels[it->second], samples, s, channel_tolerances[s]));
  }
  return report;
}

FitReport MeasureFit(const std::vector<double>& fitted, const Samples& samples,
                     const std::vector<double>& channel_tolerances) {
  if (channel_tolerances.size() != samples.channels())
    throw InvalidArgument("one tolerance per channel expected");
  if (fitted.size() != samples.values.size())
    throw InvalidArgument("one fitted value per sample expected");
  FitReport report;
  report.frames = samples.frames();
  report.duration_s = samples.frames() > 1 ? samples.times_s.back() - samples.times_s.front() : 0.0;
  report.channels.reserve(samples.channels());
  const std::size_t n = samples.channels();
  for (std::size_t c = 0; c < n; ++c)
    report.channels.push_back(MeasureEach(samples, c, channel_tolerances[c],
                                          [&](std::size_t f) { return fitted[f * n + c]; }));
  return report;
}

}  // namespace keyfit
