#include "runtime/channel.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

namespace keyfit {
namespace {

constexpr std::pair<TangentRule, std::string_view> kRuleNames[] = {
    {TangentRule::kFlat, "flat"},       {TangentRule::kLinear, "linear"},
    {TangentRule::kSmooth, "smooth"},   {TangentRule::kFixed, "fixed"},
    {TangentRule::kClamped, "clamped"}, {TangentRule::kStep, "step"},
};
constexpr std::pair<Extrapolation, std::string_view> kExtrapolationNames[] = {
    {Extrapolation::kConstant, "constant"}, {Extrapolation::kLinear, "linear"},
    {Extrapolation::kCycle, "cycle"},       {Extrapolation::kCycleOffset, "cycle_offset"},
    {Extrapolation::kBounce, "bounce"},
};

std::string KeyName(std::size_t k) { return "key " + std::to_string(k); }

std::string Number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

}  // namespace

std::string_view ToString(TangentRule rule) noexcept {
  for (const auto& [r, name] : kRuleNames)
    if (r == rule) return name;
  return "?";
}

std::string_view ToString(Extrapolation mode) noexcept {
  for (const auto& [m, name] : kExtrapolationNames)
    if (m == mode) return name;
  return "?";
}

bool ParseTangentRule(std::string_view text, TangentRule* rule) noexcept {
  for (const auto& [r, name] : kRuleNames)
    if (name == text) return *rule = r, true;
  return false;
}

bool ParseExtrapolation(std::string_view text, Extrapolation* mode) noexcept {
  for (const auto& [m, name] : kExtrapolationNames)
    if (name == text) return *mode = m, true;
  return false;
}

std::string CheckKeys(const std::vector<Keyframe>& keys) {
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const Keyframe& key = keys[k];
    if (!std::isfinite(key.time_s)) return KeyName(k) + ": time is not finite";
    if (!std::isfinite(key.value) || (key.has_jump && !std::isfinite(key.in_value)))
      return KeyName(k) + ": value is not finite";
    if (!std::isfinite(key.in_slope_per_s) || !std::isfinite(key.out_slope_per_s))
      return KeyName(k) + ": slope is not finite";
    if (k > 0 && !(key.time_s > keys[k - 1].time_s))
      return KeyName(k) + ": time " + Number(key.time_s) + " s is not after " + KeyName(k - 1) +
             "'s time " + Number(keys[k - 1].time_s) + " s (key times must increase strictly)";
  }
  return "";
}

Channel::Channel(std::vector<Keyframe> keys, Extrapolation pre, Extrapolation post)
    : pre_(pre), post_(post) {
  SetKeys(std::move(keys));
}

std::string Channel::Make(std::vector<Keyframe> keys, Extrapolation pre, Extrapolation post,
                          Channel* out) {
  std::string error = CheckKeys(keys);
  if (!error.empty()) return error;
  *out = Channel(std::move(keys), pre, post);
  return error;
}

bool Channel::SetKeys(std::vector<Keyframe> keys) {
  if (!CheckKeys(keys).empty()) return false;
  keys_ = std::move(keys);
  Precompute();
  return true;
}

void Channel::SetExtrapolation(Extrapolation pre, Extrapolation post) noexcept {
  pre_ = pre;
  post_ = post;
}

// Precompute runs two passes, in this order:
//  1. Tangents. Every rule reads only key times and values (never another key's slope), so
//     each key's in and out slopes are computed independently, in one pass over the keys.
//     kFixed keeps the stored slope; the others overwrite it, so keys() shows what is used.
//  2. Span coefficients. Each span k reads the leaving value and out slope of key k and the
//     arriving value and in slope of key k + 1, all final after pass 1; it stores the power-form
//     cubic in u = (t - t_k) / (t_{k+1} - t_k), with the slopes scaled by the span length, and
//     1 / (t_{k+1} - t_k). Spans whose left key's out rule or right key's in rule is kStep hold
//     the left key's value.
// SetKeys is the only way to change keys, and it always reruns both passes.
void Channel::Precompute() {
  const std::size_t n = keys_.size();
  times_.resize(n);
  for (std::size_t k = 0; k < n; ++k) times_[k] = keys_[k].time_s;

  // Secants to the left and right of key k, NaN where there is no neighbour.
  auto secant_in = [&](std::size_t k) {
    return (keys_[k].ArrivingValue() - keys_[k - 1].value) / (times_[k] - times_[k - 1]);
  };
  auto secant_out = [&](std::size_t k) {
    return (keys_[k + 1].ArrivingValue() - keys_[k].value) / (times_[k + 1] - times_[k]);
  };
  for (std::size_t k = 0; k < n; ++k) {
    Keyframe& key = keys_[k];
    const bool has_prev = k > 0, has_next = k + 1 < n;
    const double d_in = has_prev ? secant_in(k) : (has_next ? secant_out(k) : 0.0);
    const double d_out = has_next ? secant_out(k) : d_in;
    // Catmull-Rom needs both neighbours and a continuous value; otherwise it is linear.
    const bool interior = has_prev && has_next && !key.has_jump;
    const double catmull = interior ? (keys_[k + 1].ArrivingValue() - keys_[k - 1].value) /
                                          (times_[k + 1] - times_[k - 1])
                                    : 0.0;
    auto slope = [&](TangentRule rule, double linear, double stored) {
      switch (rule) {
        case TangentRule::kFlat:
        case TangentRule::kStep:
          return 0.0;
        case TangentRule::kLinear:
          return linear;
        case TangentRule::kSmooth:
          return interior ? catmull : linear;
        case TangentRule::kClamped: {
          if (!interior) return linear;
          if (d_in * d_out <= 0) return 0.0;  // a local extremum (or a flat neighbour)
          // Fritsch-Carlson: a slope within 3x of both secants, of their sign, keeps both
          // adjacent spans monotone, so they never leave the range of their keys.
          const double limit = 3.0 * std::min(std::fabs(d_in), std::fabs(d_out));
          return std::copysign(std::min(std::fabs(catmull), limit), d_in);
        }
        case TangentRule::kFixed:
          return stored;
      }
      return stored;
    };
    key.in_slope_per_s = slope(key.in_rule, d_in, key.in_slope_per_s);
    key.out_slope_per_s = slope(key.out_rule, d_out, key.out_slope_per_s);
  }

  const std::size_t spans = n >= 2 ? n - 1 : 0;
  spans_.resize(spans);
  for (std::size_t k = 0; k < spans; ++k) {
    const Keyframe& k0 = keys_[k];
    const Keyframe& k1 = keys_[k + 1];
    const double dt = times_[k + 1] - times_[k];
    Span& s = spans_[k];
    s.t0 = times_[k];
    s.t1 = times_[k + 1];
    s.inv_dt = 1.0 / dt;
    if (k0.out_rule == TangentRule::kStep || k1.in_rule == TangentRule::kStep) {
      s.q = {0, 0, 0, k0.value};
    } else {
      s.q = HermiteToCubic(k0.value, k0.out_slope_per_s * dt, k1.ArrivingValue(),
                           k1.in_slope_per_s * dt);
    }
  }
}

std::size_t Channel::FindSpanBinary(double t) const noexcept {
  // The last key time <= t, without branches to mispredict: halve the range with a conditional
  // move. Clamped to the first and last span.
  const double* base = times_.data();
  std::size_t n = times_.size();
  while (n > 1) {
    const std::size_t half = n / 2;
    base = base[half] <= t ? base + half : base;
    n -= half;
  }
  const std::size_t k = static_cast<std::size_t>(base - times_.data());
  const std::size_t last_span = spans_.size() - 1;
  return k > last_span ? last_span : k;
}

double Channel::EvaluateSlow(double t, ChannelCursor& cursor) const noexcept {
  const std::size_t n = times_.size();
  if (n >= 2 && t >= times_[0] && t < times_[n - 1]) return EvaluateInside(t, cursor);
  if (n == 0) return 0;
  if (t == times_[n - 1]) return keys_[n - 1].value;
  double mapped, offset, sign, value;
  if (!MapOutside(t, false, &mapped, &offset, &sign, &value)) return value;
  return EvaluateInside(mapped, cursor) + offset;
}

bool Channel::MapOutside(double t, bool derivative, double* mapped, double* offset, double* sign,
                         double* value) const noexcept {
  const std::size_t n = keys_.size();
  const bool before = t < times_[0];
  if (!before && !(t > times_[n - 1])) {  // NaN
    *value = t;
    return false;
  }
  const Keyframe& end = before ? keys_[0] : keys_[n - 1];
  const double end_time = before ? times_[0] : times_[n - 1];
  const double end_value = before ? end.ArrivingValue() : end.value;
  const double end_slope = before ? end.in_slope_per_s : end.out_slope_per_s;
  Extrapolation mode = before ? pre_ : post_;
  if (n < 2 && mode != Extrapolation::kLinear) mode = Extrapolation::kConstant;
  switch (mode) {
    case Extrapolation::kConstant:
      *value = derivative ? 0.0 : end_value;
      return false;
    case Extrapolation::kLinear:
      *value = derivative ? end_slope : end_value + end_slope * (t - end_time);
      return false;
    case Extrapolation::kCycle:
    case Extrapolation::kCycleOffset:
    case Extrapolation::kBounce:
      break;
  }
  const double t0 = times_[0];
  const double period = times_[n - 1] - t0;
  const double cycles = std::floor((t - t0) / period);
  double r = (t - t0) - cycles * period;
  r = std::clamp(r, 0.0, period);
  *sign = 1.0;
  *offset = 0.0;
  if (mode == Extrapolation::kBounce && std::fmod(std::fabs(cycles), 2.0) == 1.0) {
    *mapped = times_[n - 1] - r;
    *sign = -1.0;
  } else {
    *mapped = t0 + r;
    if (mode == Extrapolation::kCycleOffset && !derivative)
      *offset = cycles * (keys_[n - 1].value - keys_[0].value);
  }
  return true;
}

double Channel::EvaluateDerivativeInside(double t, ChannelCursor& cursor) const noexcept {
  const Span& s = spans_[FindSpan(t, cursor)];
  return EvaluateCubicDerivative(s.q, (t - s.t0) * s.inv_dt) * s.inv_dt;
}

double Channel::EvaluateDerivative(double t, ChannelCursor& cursor) const noexcept {
  const std::size_t n = times_.size();
  if (n >= 2 && t >= times_[0] && t <= times_[n - 1]) return EvaluateDerivativeInside(t, cursor);
  if (n == 0) return 0;
  if (n == 1 && t == times_[0]) return keys_[0].out_slope_per_s;
  double mapped, offset, sign, value;
  if (!MapOutside(t, true, &mapped, &offset, &sign, &value)) return value;
  return sign * EvaluateDerivativeInside(mapped, cursor);
}

}  // namespace keyfit
