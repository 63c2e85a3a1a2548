#include "runtime/clip.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <utility>

#include "runtime/detail/portable.h"

namespace keyfit {

bool ChannelInfo::InGap(double t) const noexcept {
  const auto it = std::upper_bound(gaps.begin(), gaps.end(), t,
                                   [](double x, const Gap& g) { return x < g.from_s; });
  return it != gaps.begin() && std::prev(it)->Holds(t);
}
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<double> UniformTimes(std::size_t frames, double frame_time_s, double start_time_s) {
  std::vector<double> times(frames);
  for (std::size_t f = 0; f < frames; ++f)
    times[f] = start_time_s + static_cast<double>(f) * frame_time_s;
  return times;
}

}  // namespace

PoseArray::PoseArray(std::size_t frames, std::size_t channels, double frame_time_s,
                     double start_time_s)
    : channels_(channels),
      frame_time_s_(frame_time_s),
      times_s_(UniformTimes(frames, frame_time_s, start_time_s)),
      values_(frames * channels) {}

PoseArray::PoseArray(std::vector<double> times_s, std::size_t channels)
    : channels_(channels), times_s_(std::move(times_s)), values_(times_s_.size() * channels) {}

bool PoseArray::CopyFrame(std::size_t frame, double* out, std::size_t size) const noexcept {
  if (frame >= frames() || size != channels_) return false;
  if (size) std::memcpy(out, Frame(frame), size * sizeof(double));
  return true;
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

void ClipSampler::Bind(const Clip& clip) {
  const std::size_t n = clip.size();
  clip_ = &clip;
  cursors_.assign(n, {});
  for (auto* v : {&lo_, &hi_, &t0_, &inv_dt_, &a_, &b_, &c_, &d_}) v->assign(n, 0.0);
  stale_.assign(n, 0);
  Invalidate();
}

void ClipSampler::Unbind() noexcept {
  clip_ = nullptr;
  for (auto* v : {&lo_, &hi_, &t0_, &inv_dt_, &a_, &b_, &c_, &d_}) v->clear();
  cursors_.clear();
  stale_.clear();
}

void ClipSampler::Invalidate() noexcept {
  for (std::size_t i = 0; i < lo_.size(); ++i) Forget(i);
}

bool ClipSampler::Invalidate(std::size_t channel) noexcept {
  if (channel >= lo_.size()) return false;
  Forget(channel);
  return true;
}

// An empty range: the next Evaluate finds the channel stale and re-reads it.
void ClipSampler::Forget(std::size_t i) noexcept {
  lo_[i] = kInf, hi_[i] = -kInf;
  cursors_[i] = {};
}

double ClipSampler::Refresh(std::size_t i, double t) noexcept {
  const Channel& ch = clip_->channels[i];
  ChannelCursor& cursor = cursors_[i];
  auto cache = [&](double lo, double hi, double t0, double inv_dt, const CubicCoefficients& q) {
    lo_[i] = lo, hi_[i] = hi, t0_[i] = t0, inv_dt_[i] = inv_dt;
    a_[i] = q.a, b_[i] = q.b, c_[i] = q.c, d_[i] = q.d;
  };
  // Playback forwards: the next span, most of the time.
  const std::size_t next = cursor.span + 1;
  if (next < ch.span_count()) {
    const Channel::Span& s = ch.span(next);
    if (t >= s.t0 && t < s.t1) {
      cursor.span = next;
      cache(s.t0, s.t1, s.t0, s.inv_dt, s.q);
      return EvaluateCubic(s.q, (t - s.t0) * s.inv_dt);
    }
  }
  const double value = ch.Evaluate(t, cursor);
  const std::size_t n = ch.size();
  const auto& times = ch.times();
  if (n >= 2 && t >= times.front() && t < times.back()) {
    const Channel::Span& s = ch.span(cursor.span);
    cache(s.t0, s.t1, s.t0, s.inv_dt, s.q);
    return value;
  }
  // Outside the keys, a held end value is cached as a constant; cyclic and linear
  // extrapolation, and the instant of the last key, are left to Channel::Evaluate each time.
  const bool before = n > 0 && t < times.front();
  const Extrapolation mode = before ? ch.pre() : ch.post();
  const bool constant =
      n == 0 || mode == Extrapolation::kConstant || (n == 1 && mode != Extrapolation::kLinear);
  if (n == 0) {
    cache(-kInf, kInf, 0, 1, {0, 0, 0, 0});
  } else if (constant && before) {
    cache(-kInf, times.front(), 0, 1, {0, 0, 0, value});
  } else if (constant && t > times.back()) {
    cache(std::nextafter(times.back(), kInf), kInf, 0, 1, {0, 0, 0, value});
  } else {
    cache(kInf, -kInf, 0, 1, {0, 0, 0, 0});
  }
  return value;
}

namespace {

// Pass 1: every channel's cached cubic, and whether t has left its range. No branches, so it
// vectorizes; built for AVX2 as well as the baseline, chosen at run time (no FMA: the results
// stay bit for bit those of Channel::Evaluate).
KEYFIT_CLONES_AVX2 std::uint64_t EvaluateCached(
    double t, std::size_t n, const double* KEYFIT_RESTRICT lo, const double* KEYFIT_RESTRICT hi,
    const double* KEYFIT_RESTRICT t0, const double* KEYFIT_RESTRICT inv_dt,
    const double* KEYFIT_RESTRICT a, const double* KEYFIT_RESTRICT b,
    const double* KEYFIT_RESTRICT c, const double* KEYFIT_RESTRICT d, double* KEYFIT_RESTRICT out,
    std::uint64_t* KEYFIT_RESTRICT stale) {
  std::uint64_t any = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (t - t0[i]) * inv_dt[i];
    out[i] = ((a[i] * u + b[i]) * u + c[i]) * u + d[i];
    const std::uint64_t s = (t < lo[i]) | (t >= hi[i]) | (t != t);
    stale[i] = s;
    any |= s;
  }
  return any;
}

}  // namespace

bool ClipSampler::Evaluate(double t, double* out, std::size_t size) noexcept {
  const std::size_t n = lo_.size();
  if (!clip_ || size != n || clip_->channels.size() != n) return false;
  if (!EvaluateCached(t, n, lo_.data(), hi_.data(), t0_.data(), inv_dt_.data(), a_.data(),
                      b_.data(), c_.data(), d_.data(), out, stale_.data()))
    return true;
  // Pass 2: the channels whose span ended.
  for (std::size_t i = 0; i < n; ++i)
    if (stale_[i]) out[i] = Refresh(i, t);
  return true;
}

PoseArray Bake(const Clip& clip, double frame_time_s, std::size_t frame_count,
               double start_time_s) {
  PoseArray poses(frame_count, clip.size(), frame_time_s, start_time_s);
  ClipSampler sampler(clip);
  for (std::size_t f = 0; f < frame_count; ++f)
    sampler.Evaluate(poses.FrameTime(f), poses.Frame(f), clip.size());
  return poses;
}

PoseArray Bake(const Clip& clip, std::vector<double> times_s) {
  PoseArray poses(std::move(times_s), clip.size());
  ClipSampler sampler(clip);
  for (std::size_t f = 0; f < poses.frames(); ++f)
    sampler.Evaluate(poses.FrameTime(f), poses.Frame(f), clip.size());
  return poses;
}

Clip ToKeyframes(const PoseArray& poses, const std::vector<ChannelInfo>& infos) {
  Clip clip;
  clip.infos = infos;
  clip.channels.reserve(poses.channels());
  for (std::size_t c = 0; c < poses.channels(); ++c) {
    std::vector<Keyframe> keys;
    keys.reserve(poses.frames());
    const auto missing = [&](std::size_t f) { return std::isnan(poses.at(f, c)); };
    clip.infos[c].gaps =
        GapsOf(poses.frames(), missing, [&](std::size_t f) { return poses.FrameTime(f); });
    for (std::size_t f = 0; f < poses.frames(); ++f) {
      const double v = poses.at(f, c);
      if (missing(f)) continue;  // part of a gap
      Keyframe& k = keys.emplace_back();
      k.time_s = poses.FrameTime(f);
      k.value = v;
      k.in_rule = k.out_rule = TangentRule::kLinear;
    }
    if (keys.empty()) keys.emplace_back().time_s = poses.frames() ? poses.FrameTime(0) : 0.0;
    clip.channels.emplace_back(std::move(keys));
  }
  return clip;
}

}  // namespace keyfit
