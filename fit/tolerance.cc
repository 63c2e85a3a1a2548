#include "fit/tolerance.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "fit/error.h"
#include "fit/samples.h"

namespace keyfit {

double LessFloat32Room(double tolerance, const Samples& samples, std::size_t c, bool times) {
  return std::max(0.5 * tolerance, tolerance - Float32Room(samples, c, times));
}

double Float32Room(const Samples& samples, std::size_t c, bool times) {
  double largest = 0, speed = 0, previous = std::nan(""), previous_t = 0;
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    const double v = samples.at(f, c);
    if (std::isnan(v)) continue;
    largest = std::max(largest, std::fabs(v));
    if (!std::isnan(previous))
      speed = std::max(speed, std::fabs(v - previous) / (samples.times_s[f] - previous_t));
    previous = v, previous_t = samples.times_s[f];
  }
  const double last = samples.frames() ? std::fabs(samples.times_s.back()) : 0;
  return (largest + (times ? speed * last : 0)) * std::ldexp(1.0, -22);
}

bool GlobMatch(std::string_view p, std::string_view s) noexcept {
  // Iterative matcher with one backtrack point for the last '*': linear in practice.
  std::size_t pi = 0, si = 0, star = std::string_view::npos, mark = 0;
  while (si < s.size()) {
    if (pi < p.size() && (p[pi] == '?' || p[pi] == s[si])) {
      ++pi, ++si;
    } else if (pi < p.size() && p[pi] == '*') {
      star = pi++;
      mark = si;
    } else if (star != std::string_view::npos) {
      pi = star + 1;
      si = ++mark;
    } else {
      return false;
    }
  }
  while (pi < p.size() && p[pi] == '*') ++pi;
  return pi == p.size();
}

double ToleranceOptions::For(const ChannelInfo& info) const noexcept {
  double tol = info.is_angle() ? rotation_deg : position;
  for (const ToleranceOverride& o : overrides)
    if (GlobMatch(o.pattern, info.name)) tol = o.value;
  return tol;
}

void ToleranceOptions::Validate() const {
  auto check = [](double v, const std::string& what) {
    if (!(v > 0) || !std::isfinite(v))
      throw InvalidArgument(what + " must be a number greater than 0");
  };
  check(rotation_deg, "rotation tolerance");
  check(position, "position tolerance");
  for (const ToleranceOverride& o : overrides) check(o.value, "tolerance for '" + o.pattern + "'");
}

ToleranceOverride ParseToleranceOverride(const std::string& text) {
  const std::size_t eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0)
    throw InvalidArgument("expected PATTERN=VALUE, got '" + text + "'");
  ToleranceOverride o;
  o.pattern = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  // std::from_chars: the same in every C locale a host program may have set (strtod is not).
  const char* first = value.data() + (!value.empty() && value[0] == '+' ? 1 : 0);
  const auto [end, error] = std::from_chars(first, value.data() + value.size(), o.value);
  if (value.empty() || error != std::errc() || end != value.data() + value.size() ||
      !(o.value > 0) || !std::isfinite(o.value))
    throw InvalidArgument("tolerance in '" + text + "' must be a positive number");
  return o;
}

}  // namespace keyfit
