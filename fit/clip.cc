#include "fit/clip.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

namespace keyfit {
namespace {

constexpr std::pair<Dof, std::string_view> kDofNames[] = {
    {Dof::kXPosition, "Xposition"}, {Dof::kYPosition, "Yposition"},
    {Dof::kZPosition, "Zposition"}, {Dof::kXRotation, "Xrotation"},
    {Dof::kYRotation, "Yrotation"}, {Dof::kZRotation, "Zrotation"},
};

bool EndsWithNoCase(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i])
      return false;
  return true;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

std::string_view ToString(Dof dof) noexcept {
  for (const auto& [d, name] : kDofNames)
    if (d == dof) return name;
  return "other";
}

bool ParseBvhDof(std::string_view keyword, Dof* dof) noexcept {
  for (const auto& [d, name] : kDofNames)
    if (name == keyword) return *dof = d, true;
  return false;
}

ChannelInfo InfoFromName(std::string name) {
  ChannelInfo info;
  const std::size_t dot = name.rfind('.');
  std::string_view suffix = name;
  if (dot != std::string::npos) {
    info.joint = name.substr(0, dot);
    suffix = std::string_view(name).substr(dot + 1);
  }
  if (!ParseBvhDof(suffix, &info.dof)) info.dof = Dof::kOther;
  const bool rotation = info.is_rotation() || EndsWithNoCase(name, "rotation");
  info.unit = rotation ? "deg" : "units";
  info.name = std::move(name);
  return info;
}

PoseArray::PoseArray(std::size_t frames, std::size_t channels, double frame_time_s,
                     double start_time_s)
    : frames_(frames),
      channels_(channels),
      frame_time_s_(frame_time_s),
      start_time_s_(start_time_s),
      values_(frames * channels) {}

void PoseArray::CopyFrame(std::size_t frame, Pose& pose) const noexcept {
  std::memcpy(pose.values.data(), Frame(frame), channels_ * sizeof(double));
}

double Clip::start_time_s() const noexcept {
  double t = kInf;
  for (const Channel& c : channels)
    if (!c.empty()) t = std::min(t, c.start_time_s());
  return t == kInf ? 0 : t;
}

double Clip::end_time_s() const noexcept {
  double t = -kInf;
  for (const Channel& c : channels)
    if (!c.empty()) t = std::max(t, c.end_time_s());
  return t == -kInf ? 0 : t;
}

std::size_t Clip::KeyCount() const noexcept {
  std::size_t n = 0;
  for (const Channel& c : channels) n += c.size();
  return n;
}

ClipSampler::ClipSampler(const Clip& clip)
    : clip_(&clip),
      cursors_(clip.size()),
      lo_(clip.size(), kInf),
      hi_(clip.size(), -kInf),
      origin_(clip.size()),
      inv_dt_(clip.size()),
      a_(clip.size()),
      b_(clip.size()),
      c_(clip.size()),
      d_(clip.size()),
      scalar_(clip.size(), 0) {}

void ClipSampler::Refresh(std::size_t i, double t) noexcept {
  const Channel& ch = clip_->channels[i];
  const std::size_t n = ch.size();
  scalar_[i] = 0;
  a_[i] = b_[i] = c_[i] = 0;
  origin_[i] = 0;
  inv_dt_[i] = 1;
  if (n == 0) {
    d_[i] = 0;
    lo_[i] = -kInf, hi_[i] = kInf;
    return;
  }
  const auto& times = ch.times();
  if (n >= 2 && t >= times.front() && t < times.back()) {
    const std::size_t k = ch.FindSpan(t, cursors_[i]);
    const CubicCoefficients& q = ch.span_coefficients(k);
    a_[i] = q.a, b_[i] = q.b, c_[i] = q.c, d_[i] = q.d;
    origin_[i] = times[k];
    inv_dt_[i] = ch.span_inverse_length(k);
    lo_[i] = times[k], hi_[i] = times[k + 1];
    return;
  }
  // Outside the keys (or exactly on the last one): constant holds are cached as a constant
  // cubic; everything else is left to Channel::Evaluate, sample by sample.
  const bool before = t < times.front();
  const Extrapolation mode = before ? ch.pre() : ch.post();
  if (t == times.back()) {  // exactly on the last key (or the only one)
    scalar_[i] = 1;
    lo_[i] = t, hi_[i] = std::nextafter(t, kInf);
  } else if (mode == Extrapolation::kConstant || (n == 1 && mode != Extrapolation::kLinear)) {
    d_[i] = ch.Evaluate(t, cursors_[i]);
    if (before) lo_[i] = -kInf, hi_[i] = times.front();
    else lo_[i] = std::nextafter(times.back(), kInf), hi_[i] = kInf;
  } else {
    scalar_[i] = 1;
    lo_[i] = kInf, hi_[i] = -kInf;  // look again next time
  }
}

void ClipSampler::Evaluate(double t, Pose& pose) noexcept {
  if (pose.values.size() != clip_->size()) pose.values.resize(clip_->size());
  Evaluate(t, pose.values.data());
}

void ClipSampler::Evaluate(double t, double* out) noexcept {
  const std::size_t n = clip_->size();
  bool any_scalar = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(t >= lo_[i] && t < hi_[i])) Refresh(i, t);
    any_scalar |= scalar_[i] != 0;
  }
  const double* a = a_.data();
  const double* b = b_.data();
  const double* c = c_.data();
  const double* d = d_.data();
  const double* origin = origin_.data();
  const double* inv_dt = inv_dt_.data();
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (t - origin[i]) * inv_dt[i];
    out[i] = ((a[i] * u + b[i]) * u + c[i]) * u + d[i];
  }
  if (any_scalar) {
    for (std::size_t i = 0; i < n; ++i)
      if (scalar_[i]) out[i] = clip_->channels[i].Evaluate(t, cursors_[i]);
  }
}

PoseArray Bake(const Clip& clip, double frame_time_s, std::size_t frame_count,
               double start_time_s) {
  PoseArray poses(frame_count, clip.size(), frame_time_s, start_time_s);
  ClipSampler sampler(clip);
  for (std::size_t f = 0; f < frame_count; ++f) sampler.Evaluate(poses.FrameTime(f), poses.Frame(f));
  return poses;
}

Clip ToKeyframes(const PoseArray& poses, const std::vector<ChannelInfo>& infos) {
  Clip clip;
  clip.infos = infos;
  clip.channels.reserve(poses.channels());
  for (std::size_t c = 0; c < poses.channels(); ++c) {
    std::vector<Keyframe> keys(poses.frames());
    for (std::size_t f = 0; f < poses.frames(); ++f) {
      keys[f].time_s = poses.FrameTime(f);
      keys[f].value = poses.at(f, c);
      keys[f].in_rule = keys[f].out_rule = TangentRule::kLinear;
    }
    clip.channels.emplace_back(std::move(keys));
  }
  return clip;
}

}  // namespace keyfit
