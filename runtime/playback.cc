#include "runtime/playback.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "runtime/detail/portable.h"

namespace keyfit {
namespace {

// The largest coefficient the float path takes: a cubic's terms, each at most this, sum within
// float's range (3.4e38) with room for the Horner steps' products; a clip with a larger number
// plays exactly (in double) instead.
constexpr double kFloatLimit = 1e30;

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Cycles(Extrapolation mode) noexcept {
  return mode == Extrapolation::kCycle || mode == Extrapolation::kCycleOffset ||
         mode == Extrapolation::kBounce;
}

// A held value: u is (t - 0) * 0 = 0, so the cubic is d for every finite t.
PlaybackClip::Record Held(double start, double value, std::uint32_t channel) {
  return {start, 0, 0, 0, 0, 0, value, channel, 0};
}

// An extrapolated end, as Channel::Evaluate gives it outside the keys.
PlaybackClip::Record End(const Channel& ch, bool before, double start, std::uint32_t channel) {
  const std::size_t n = ch.size();
  const Keyframe& key = before ? ch.keys().front() : ch.keys().back();
  const double value = before ? key.ArrivingValue() : key.value;
  Extrapolation mode = before ? ch.pre() : ch.post();
  if (n < 2 && mode != Extrapolation::kLinear) mode = Extrapolation::kConstant;
  if (mode == Extrapolation::kLinear) {
    // value + slope * (t - end): u = (t - end) * 1, then ((0 u + 0) u + slope) u + value.
    const double slope = before ? key.in_slope_per_s : key.out_slope_per_s;
    return {start, key.time_s, 1, 0, 0, slope, value, channel, 0};
  }
  PlaybackClip::Record r = Held(start, value, channel);
  r.fallback = Cycles(mode) ? 1 : 0;
  return r;
}

}  // namespace

PlaybackClip::PlaybackClip(const Clip& clip) {
  const std::size_t n = clip.size();
  fallback_index_.assign(n, -1);
  for (std::size_t c = 0; c < n; ++c) {
    const Channel& ch = clip.channels[c];
    const auto id = static_cast<std::uint32_t>(c);
    if (ch.empty()) {
      records_.push_back(Held(-kInf, 0, id));
      continue;
    }
    if (ch.size() >= 2 && (Cycles(ch.pre()) || Cycles(ch.post()))) {
      fallback_index_[c] = static_cast<int>(fallback_channels_.size());
      fallback_channels_.push_back(ch);
    }
    records_.push_back(End(ch, true, -kInf, id));
    for (std::size_t k = 0; k < ch.span_count(); ++k) {
      const Channel::Span& s = ch.span(k);
      records_.push_back({s.t0, s.t0, s.inv_dt, s.q.a, s.q.b, s.q.c, s.q.d, id, 0});
    }
    // From the last key on: exactly there the key's value, after it the end (linear gives the
    // value at the key too; a cycling end hands the instant to Channel::Evaluate, which gives it).
    records_.push_back(End(ch, false, ch.end_time_s(), id));
  }
  for (const Record& r : records_)
    for (double v : {r.t0, r.a * r.inv_dt * r.inv_dt * r.inv_dt, r.b * r.inv_dt * r.inv_dt,
                     r.c * r.inv_dt, r.d})
      float_ok_ = float_ok_ && std::fabs(v) <= kFloatLimit;
  std::stable_sort(records_.begin(), records_.end(), [](const Record& x, const Record& y) {
    return x.start < y.start || (x.start == y.start && x.channel < y.channel);
  });
  starts_.reserve(records_.size());
  for (const Record& r : records_) starts_.push_back(r.start);
  if (float_ok_) {
    std::vector<std::uint32_t> previous_fallback(n, 0);
    float_records_.reserve(records_.size());
    for (const Record& r : records_) {
      const bool flip = r.fallback != previous_fallback[r.channel];
      previous_fallback[r.channel] = r.fallback;
      float_records_.push_back({r.t0, static_cast<float>(r.a * r.inv_dt * r.inv_dt * r.inv_dt),
                                static_cast<float>(r.b * r.inv_dt * r.inv_dt),
                                static_cast<float>(r.c * r.inv_dt), static_cast<float>(r.d),
                                r.channel | (flip ? kFlip : 0)});
    }
  }
  channel_begin_.assign(n + 1, 0);
  for (const Record& r : records_) ++channel_begin_[r.channel + 1];
  for (std::size_t c = 0; c < n; ++c) channel_begin_[c + 1] += channel_begin_[c];
  channel_records_.resize(records_.size());
  std::vector<std::size_t> fill(channel_begin_.begin(), channel_begin_.end() - 1);
  for (std::size_t i = 0; i < records_.size(); ++i)
    channel_records_[fill[records_[i].channel]++] = static_cast<std::uint32_t>(i);
}

void PlaybackContext::Bind(const PlaybackClip& clip, PlaybackPrecision precision) {
  clip_ = &clip;
  const std::size_t n = clip.channels();
  precision_ = precision == PlaybackPrecision::kFloat && clip.float_ok()
                   ? PlaybackPrecision::kFloat
                   : PlaybackPrecision::kExact;
  const bool f = precision_ == PlaybackPrecision::kFloat;
  for (auto* v : {&t0_, &inv_dt_, &a_, &b_, &c_, &d_}) v->assign(f ? 0 : n, 0.0);
  for (auto* v : {&ft0_, &fa_, &fb_, &fc_, &fd_}) v->assign(f ? n : 0, 0.0f);
  base_ = 0;
  fallback_.assign(n, 0);
  position_.assign(n, 0);
  cursors_.assign(n, {});
  fallbacks_ = 0;
  positioned_ = false;
  next_ = 0;
}

void PlaybackContext::Unbind() noexcept {
  clip_ = nullptr;
  for (auto* v : {&t0_, &inv_dt_, &a_, &b_, &c_, &d_}) v->clear();
  for (auto* v : {&ft0_, &fa_, &fb_, &fc_, &fd_}) v->clear();
  fallback_.clear();
  position_.clear();
  cursors_.clear();
  fallbacks_ = 0;
  positioned_ = false;
}

void PlaybackContext::Load(std::size_t i) noexcept {
  const PlaybackClip::Record& r = clip_->records_[i];
  const std::size_t c = r.channel;
  if (precision_ == PlaybackPrecision::kFloat) {
    const PlaybackClip::FloatRecord& f = clip_->float_records_[i];
    ft0_[c] = static_cast<float>(f.t0 - base_);
    fa_[c] = f.a, fb_[c] = f.b, fc_[c] = f.c, fd_[c] = f.d;
  } else {
    t0_[c] = r.t0, inv_dt_[c] = r.inv_dt, a_[c] = r.a, b_[c] = r.b, c_[c] = r.c, d_[c] = r.d;
  }
  if (KEYFIT_UNLIKELY(r.fallback != fallback_[c])) {
    fallback_[c] = static_cast<std::uint8_t>(r.fallback);
    fallbacks_ += r.fallback ? 1 : std::size_t(-1);
  }
}

void PlaybackContext::Seek(double t) noexcept {
  if (!clip_) return;
  const auto& records = clip_->records_;
  const auto& index = clip_->channel_records_;
  for (std::size_t c = 0; c + 1 < clip_->channel_begin_.size(); ++c) {
    // The channel's last record that has started by t (its first, before everything).
    const auto* first = index.data() + clip_->channel_begin_[c];
    const auto* last = index.data() + clip_->channel_begin_[c + 1];
    const auto* it = std::upper_bound(
        first, last, t, [&](double x, std::uint32_t i) { return x < records[i].start; });
    const auto* at = it == first ? first : it - 1;
    position_[c] = static_cast<std::uint32_t>(at - first);
    Load(*at);
  }
  next_ = static_cast<std::size_t>(
      std::upper_bound(records.begin(), records.end(), t,
                       [](double x, const PlaybackClip::Record& r) { return x < r.start; }) -
      records.begin());
  last_t_ = t;
  positioned_ = t == t;  // a NaN leaves the context to seek again
}

void PlaybackContext::Rebase(double t) noexcept {
  base_ = t;
  const auto& records = clip_->records_;
  const std::uint32_t* index = clip_->channel_records_.data();
  for (std::size_t c = 0; c < position_.size(); ++c)
    ft0_[c] = static_cast<float>(records[index[clip_->channel_begin_[c] + position_[c]]].t0 - t);
}

void PlaybackContext::StepBack(double t) noexcept {
  const auto& records = clip_->records_;
  const std::uint32_t* index = clip_->channel_records_.data();
  for (std::size_t c = 0; c < position_.size(); ++c) {
    const std::uint32_t* list = index + clip_->channel_begin_[c];
    std::uint32_t p = position_[c];
    if (!(records[list[p]].start > t)) continue;
    // A few steps back, then (a long jump) a binary search of the channel's records.
    for (int steps = 0; p > 0 && records[list[p]].start > t && steps < 8; ++steps) --p;
    if (p > 0 && records[list[p]].start > t) {
      const std::uint32_t* it = std::upper_bound(
          list, list + p, t, [&](double x, std::uint32_t i) { return x < records[i].start; });
      p = it == list ? 0 : static_cast<std::uint32_t>(it - 1 - list);
    }
    position_[c] = p;
    Load(list[p]);
  }
  next_ = static_cast<std::size_t>(
      std::upper_bound(records.begin(), records.end(), t,
                       [](double x, const PlaybackClip::Record& r) { return x < r.start; }) -
      records.begin());
  last_t_ = t;
}

namespace {

// Every channel's cubic at t: no branch, so it vectorizes (an AVX2 version is chosen at run
// time; no FMA, so the values are bit for bit those of Channel::Evaluate).
KEYFIT_CLONES_AVX2 void EvaluateAll(double t, std::size_t n, const double* KEYFIT_RESTRICT t0,
                                    const double* KEYFIT_RESTRICT inv_dt,
                                    const double* KEYFIT_RESTRICT a,
                                    const double* KEYFIT_RESTRICT b,
                                    const double* KEYFIT_RESTRICT c,
                                    const double* KEYFIT_RESTRICT d, double* KEYFIT_RESTRICT out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (t - t0[i]) * inv_dt[i];
    out[i] = ((a[i] * u + b[i]) * u + c[i]) * u + d[i];
  }
}

// The same in float32 (t relative to the base), written as doubles; FMA where the CPU has it.
KEYFIT_CLONES_V3 void EvaluateAllFloat(float t, std::size_t n, const float* KEYFIT_RESTRICT t0,
                                       const float* KEYFIT_RESTRICT a,
                                       const float* KEYFIT_RESTRICT b,
                                       const float* KEYFIT_RESTRICT c,
                                       const float* KEYFIT_RESTRICT d,
                                       double* KEYFIT_RESTRICT out) {
  for (std::size_t i = 0; i < n; ++i) {
    const float s = t - t0[i];
    out[i] = ((a[i] * s + b[i]) * s + c[i]) * s + d[i];
  }
}

}  // namespace

bool PlaybackContext::Evaluate(double t, double* out, std::size_t size) noexcept {
  const std::size_t n = channels();
  if (!clip_ || size != n) return false;
  if (!positioned_ || t != t) {
    Seek(t);
  } else if (t < last_t_) {
    StepBack(t);
  } else if (precision_ == PlaybackPrecision::kFloat) {
    // The float records: half the bytes, no conversion but t0's; a record that changes the
    // channel's fallback (rare) is loaded whole.
    const double* starts = clip_->starts_.data();
    const PlaybackClip::FloatRecord* records = clip_->float_records_.data();
    const std::size_t end = clip_->float_records_.size();
    std::size_t next = next_;
    float *t0 = ft0_.data(), *a = fa_.data(), *b = fb_.data(), *c = fc_.data(), *d = fd_.data();
    std::uint32_t* position = position_.data();
    const double base = base_;
    for (; next < end && starts[next] <= t; ++next) {
      const PlaybackClip::FloatRecord& r = records[next];
      if (KEYFIT_UNLIKELY(r.channel & PlaybackClip::kFlip)) {
        ++position[r.channel & ~PlaybackClip::kFlip];
        Load(next);
        continue;
      }
      const std::size_t k = r.channel;
      t0[k] = static_cast<float>(r.t0 - base), a[k] = r.a, b[k] = r.b, c[k] = r.c, d[k] = r.d;
      ++position[k];
    }
    next_ = next;
    last_t_ = t;
  } else {
    const double* starts = clip_->starts_.data();
    const PlaybackClip::Record* records = clip_->records_.data();
    const std::size_t end = clip_->records_.size();
    std::size_t next = next_;
    // Load, inline with the state's pointers hoisted: six stores into the channel's slots (the
    // fallback bookkeeping only when it changes). Calling Load here measured 10% slower.
    double *t0 = t0_.data(), *inv_dt = inv_dt_.data(), *a = a_.data(), *b = b_.data(),
           *c = c_.data(), *d = d_.data();
    std::uint32_t* position = position_.data();
    for (; next < end && starts[next] <= t; ++next) {
      const PlaybackClip::Record& r = records[next];
      const std::size_t k = r.channel;
      t0[k] = r.t0, inv_dt[k] = r.inv_dt, a[k] = r.a, b[k] = r.b, c[k] = r.c, d[k] = r.d;
      ++position[k];
      if (KEYFIT_UNLIKELY(r.fallback != fallback_[k])) Load(next);
    }
    next_ = next;
    last_t_ = t;
  }
  if (precision_ == PlaybackPrecision::kFloat) {
    if (!(t >= base_ && t - base_ <= 1.0)) Rebase(t);  // |t - base| <= 1 s keeps float times fine
    EvaluateAllFloat(static_cast<float>(t - base_), n, ft0_.data(), fa_.data(), fb_.data(),
                     fc_.data(), fd_.data(), out);
  } else {
    EvaluateAll(t, n, t0_.data(), inv_dt_.data(), a_.data(), b_.data(), c_.data(), d_.data(), out);
  }
  if (fallbacks_) {
    for (std::size_t c = 0; c < n; ++c)
      if (fallback_[c])
        out[c] =
            clip_->fallback_channels_[static_cast<std::size_t>(clip_->fallback_index_[c])].Evaluate(
                t, cursors_[c]);
  }
  return true;
}

double FloatPlaybackBound(double a, double b, double c, double d, double length) noexcept {
  a = std::fabs(a), b = std::fabs(b), c = std::fabs(c), d = std::fabs(d);
  return 0x1p-24 * (8 * (a + b + c + d) + (3 * a + 2 * b + c) * (4 + 2 / length));
}

double FloatPlaybackBoundLinear(double value, double slope, double seconds_past) noexcept {
  return 0x1p-24 * (3 * std::fabs(value) + std::fabs(slope) * (5 * std::fabs(seconds_past) + 4));
}

}  // namespace keyfit
