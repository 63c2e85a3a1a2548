// Keyframe channels: Hermite keys with tangent rules, extrapolation, and allocation-free
// evaluation with a caller-owned cursor for sequential playback. Part of the runtime
// (keyfit::runtime): the standard library only, no exception thrown, no process-wide state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/hermite.h"

namespace keyfit {

// How a key's slope on one side is derived. In and out rules may differ (broken tangents).
enum class TangentRule {
  kFlat,     // slope 0
  kLinear,   // towards the previous key (in) / the next key (out)
  kSmooth,   // Catmull-Rom: (p[k+1] - p[k-1]) / (t[k+1] - t[k-1]); linear at the ends and at jumps
  kFixed,    // the stored slope, as it is
  kClamped,  // smooth, but flat at a local extremum and limited so no span overshoots its keys
  kStep,     // the value holds until the next key (on the out side of a key, or the in side of
             // the next key: either makes the span between them a step)
};

// What a channel does before its first key or after its last, chosen independently.
// Example, keys (0 s, 0) and (1 s, 2) with slope 2 at both ends, evaluated at t = 2.5 s:
//   kConstant 2, kLinear 2 + 2 * 1.5 = 5, kCycle f(0.5) = 1, kCycleOffset f(0.5) + 2 * 2 = 5,
//   kBounce f(0.5) = 1 (period 2 runs backwards from 2 s to 3 s).
enum class Extrapolation {
  kConstant,     // hold the end value
  kLinear,       // continue along the end slope
  kCycle,        // repeat the whole channel
  kCycleOffset,  // repeat, shifted by the value change of one period for every period
  kBounce,       // repeat, alternating forwards and backwards
};

std::string_view ToString(TangentRule rule) noexcept;
std::string_view ToString(Extrapolation mode) noexcept;
// Parse the names ToString gives ("flat", "cycle_offset", ...); false when unknown.
bool ParseTangentRule(std::string_view text, TangentRule* rule) noexcept;
bool ParseExtrapolation(std::string_view text, Extrapolation* mode) noexcept;

// One key. A value discontinuity is a key whose value arriving from the left (in_value)
// differs from its value leaving to the right (value): set has_jump. Evaluating exactly at the
// key time returns `value` (channels are right-continuous); the limit from the left is in_value.
struct Keyframe {
  double time_s = 0;
  double value = 0;            // the value at the key and leaving it
  double in_slope_per_s = 0;   // used as it is for kFixed, otherwise computed by Precompute
  double out_slope_per_s = 0;  // likewise
  TangentRule in_rule = TangentRule::kSmooth;
  TangentRule out_rule = TangentRule::kSmooth;
  bool has_jump = false;
  double in_value = 0;  // the value arriving from the left; meaningful only when has_jump

  double ArrivingValue() const noexcept { return has_jump ? in_value : value; }
};

// Remembers the last span a channel was evaluated in, so sequential playback is O(1) a sample.
// Owned by the caller; one per channel and per playback stream.
struct ChannelCursor {
  std::size_t span = 0;
};

// Why `keys` cannot make a channel, naming the key ("key 2: time 0.5 s is not after key 1's
// time 1 s (key times must increase strictly)"), or "" when they can: every time, value and
// slope finite, times strictly increasing.
std::string CheckKeys(const std::vector<Keyframe>& keys);

// A sequence of keys in strictly increasing time order plus extrapolation on either side.
// The keys are set as a whole; every setter recomputes tangents and span coefficients.
class Channel {
 public:
  Channel() = default;
  // The channel of `keys`, which must pass CheckKeys: keys that do not make an empty channel
  // (Make says why; offline code has fit/checked_channel.h's MakeChannel, which throws).
  explicit Channel(std::vector<Keyframe> keys, Extrapolation pre = Extrapolation::kConstant,
                   Extrapolation post = Extrapolation::kConstant);
  // Errors as values: *out becomes the channel of `keys` and "" is returned, or what CheckKeys
  // says is returned and *out is left as it was.
  static std::string Make(std::vector<Keyframe> keys, Extrapolation pre, Extrapolation post,
                          Channel* out);

  // Sets the keys and returns true when they pass CheckKeys; else returns false and leaves the
  // channel as it was. A ClipSampler bound to a clip of this channel must then be invalidated.
  bool SetKeys(std::vector<Keyframe> keys);
  void SetExtrapolation(Extrapolation pre, Extrapolation post) noexcept;

  const std::vector<Keyframe>& keys() const noexcept { return keys_; }
  std::size_t size() const noexcept { return keys_.size(); }
  bool empty() const noexcept { return keys_.empty(); }
  Extrapolation pre() const noexcept { return pre_; }
  Extrapolation post() const noexcept { return post_; }
  double start_time_s() const noexcept { return keys_.empty() ? 0 : times_.front(); }
  double end_time_s() const noexcept { return keys_.empty() ? 0 : times_.back(); }

  // Value at time t (an empty channel evaluates to 0). Allocation-free and noexcept.
  double Evaluate(double t) const noexcept;
  double Evaluate(double t, ChannelCursor& cursor) const noexcept;
  // Derivative with respect to time, in value per second.
  double EvaluateDerivative(double t) const noexcept;
  double EvaluateDerivative(double t, ChannelCursor& cursor) const noexcept;

  // Span index k with times[k] <= t < times[k+1] for t inside [start, end), clamped to the
  // first and last span outside it; needs at least two keys. Uses and updates the cursor.
  std::size_t FindSpan(double t, ChannelCursor& cursor) const noexcept;
  // Binary search alone (no cursor).
  std::size_t FindSpanBinary(double t) const noexcept;

  // One span, everything evaluation reads in one cache line: valid for t0 <= t < t1, value
  // EvaluateCubic(q, (t - t0) * inv_dt).
  struct alignas(64) Span {
    double t0, t1, inv_dt;
    CubicCoefficients q;
  };
  const Span& span(std::size_t k) const noexcept { return spans_[k]; }
  std::size_t span_count() const noexcept { return spans_.size(); }
  const std::vector<double>& times() const noexcept { return times_; }

 private:
  double EvaluateSlow(double t, ChannelCursor& cursor) const noexcept;
  void Precompute();
  // Maps t outside [start, end] into it; returns the mapped time, and sets the value offset
  // and derivative sign that the extrapolation mode implies. Returns false when t is handled
  // by constant or linear extrapolation (then *value holds the result).
  bool MapOutside(double t, bool derivative, double* mapped, double* offset, double* sign,
                  double* value) const noexcept;
  double EvaluateInside(double t, ChannelCursor& cursor) const noexcept;
  double EvaluateDerivativeInside(double t, ChannelCursor& cursor) const noexcept;

  std::vector<Keyframe> keys_;
  Extrapolation pre_ = Extrapolation::kConstant;
  Extrapolation post_ = Extrapolation::kConstant;
  // Precomputed: key times, contiguous for the binary search, and per span its times, 1 / length
  // and the cubic in normalized time u = (t - t0) * inv_dt.
  std::vector<double> times_;
  std::vector<Span> spans_;
};

// --- inline hot path -------------------------------------------------------------------------

inline std::size_t Channel::FindSpan(double t, ChannelCursor& cursor) const noexcept {
  const std::size_t spans = spans_.size();
  std::size_t k = cursor.span;
  if (k < spans) {
    if (t >= spans_[k].t0) {
      if (t < spans_[k].t1) return k;
      if (k + 1 < spans && t < spans_[k + 1].t1) return cursor.span = k + 1;
    }
  }
  return cursor.span = FindSpanBinary(t);
}

inline double Channel::EvaluateInside(double t, ChannelCursor& cursor) const noexcept {
  const Span& s = spans_[FindSpan(t, cursor)];
  return EvaluateCubic(s.q, (t - s.t0) * s.inv_dt);
}

// The hot path: the cursor's span, then everything else out of line.
inline double Channel::Evaluate(double t, ChannelCursor& cursor) const noexcept {
  const std::size_t k = cursor.span;
  if (k < spans_.size()) {
    const Span& s = spans_[k];
    if (t >= s.t0 && t < s.t1) return EvaluateCubic(s.q, (t - s.t0) * s.inv_dt);
  }
  return EvaluateSlow(t, cursor);
}

// Random access: straight to the binary search.
inline double Channel::Evaluate(double t) const noexcept {
  const std::size_t n = times_.size();
  if (n >= 2 && t >= times_[0] && t < times_[n - 1]) {
    const Span& s = spans_[FindSpanBinary(t)];
    return EvaluateCubic(s.q, (t - s.t0) * s.inv_dt);
  }
  ChannelCursor cursor;
  return EvaluateSlow(t, cursor);
}

inline double Channel::EvaluateDerivative(double t) const noexcept {
  ChannelCursor cursor;
  return EvaluateDerivative(t, cursor);
}

}  // namespace keyfit
