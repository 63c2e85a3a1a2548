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

void Clip::Evaluate(double t, Pose& pose) const {
  pose.values.resize(channels.size());
  for (std::size_t c = 0; c < channels.size(); ++c) pose.values[c] = channels[c].Evaluate(t);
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
    : clip_(&clip), cursors_(clip.size()), active_(clip.size(), Active{kInf, -kInf, 0, 1, {}}) {}

double ClipSampler::Refresh(std::size_t i, double t) noexcept {
  const Channel& ch = clip_->channels[i];
  ChannelCursor& cursor = cursors_[i];
  Active& a = active_[i];
  // Playback forwards: the next span, most of the time.
  const std::size_t next = cursor.span + 1;
  if (next < ch.span_count()) {
    const Channel::Span& s = ch.span(next);
    if (t >= s.t0 && t < s.t1) {
      cursor.span = next;
      a = {s.t0, s.t1, s.t0, s.inv_dt, s.q};
      return EvaluateCubic(s.q, (t - s.t0) * s.inv_dt);
    }
  }
  const double value = ch.Evaluate(t, cursor);
  const std::size_t n = ch.size();
  const auto& times = ch.times();
  if (n >= 2 && t >= times.front() && t < times.back()) {
    const Channel::Span& s = ch.span(cursor.span);
    a = {s.t0, s.t1, s.t0, s.inv_dt, s.q};
    return value;
  }
  // Outside the keys, a held end value is cached as a constant; cyclic and linear
  // extrapolation, and the instant of the last key, are left to Channel::Evaluate each time.
  const bool before = n > 0 && t < times.front();
  const Extrapolation mode = before ? ch.pre() : ch.post();
  const bool constant = n == 0 || mode == Extrapolation::kConstant ||
                        (n == 1 && mode != Extrapolation::kLinear);
  if (n == 0) {
    a = {-kInf, kInf, 0, 1, {0, 0, 0, 0}};
  } else if (constant && before) {
    a = {-kInf, times.front(), 0, 1, {0, 0, 0, value}};
  } else if (constant && t > times.back()) {
    a = {std::nextafter(times.back(), kInf), kInf, 0, 1, {0, 0, 0, value}};
  } else {
    a = {kInf, -kInf, 0, 1, {}};
  }
  return value;
}

void ClipSampler::Evaluate(double t, Pose& pose) noexcept {
  if (pose.values.size() != clip_->size()) pose.values.resize(clip_->size());
  Evaluate(t, pose.values.data());
}

void ClipSampler::Evaluate(double t, double* out) noexcept {
  const std::size_t n = active_.size();
  const Active* a = active_.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (__builtin_expect(t >= a[i].lo && t < a[i].hi, 1)) {
      out[i] = EvaluateCubic(a[i].q, (t - a[i].t0) * a[i].inv_dt);
    } else {
      out[i] = Refresh(i, t);
    }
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
