#include "fit/units.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include "fit/error.h"

namespace keyfit {

std::string_view ToString(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::kMetre:
      return "m";
    case LengthUnit::kCentimetre:
      return "cm";
    case LengthUnit::kMillimetre:
      return "mm";
    case LengthUnit::kInch:
      return "in";
    case LengthUnit::kUnknown:
      break;
  }
  return "unknown";
}

bool ParseLengthUnit(std::string_view text, LengthUnit* unit) noexcept {
  for (LengthUnit u :
       {LengthUnit::kMetre, LengthUnit::kCentimetre, LengthUnit::kMillimetre, LengthUnit::kInch}) {
    if (text == ToString(u)) return *unit = u, true;
  }
  return false;
}

double MillimetresPer(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::kMetre:
      return 1000;
    case LengthUnit::kCentimetre:
      return 10;
    case LengthUnit::kMillimetre:
      return 1;
    case LengthUnit::kInch:
      return 25.4;
    case LengthUnit::kUnknown:
      break;
  }
  return 0;
}

double RestExtent(const Skeleton& skeleton) {
  std::vector<std::array<double, 3>> p(skeleton.joints.size());
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};
  bool first = true;
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    for (int a = 0; a < 3; ++a) {
      const double base = joint.parent >= 0 ? p[static_cast<std::size_t>(joint.parent)][a] : 0.0;
      p[j][a] = base + joint.offset[a];
      lo[a] = first ? p[j][a] : std::min(lo[a], p[j][a]);
      hi[a] = first ? p[j][a] : std::max(hi[a], p[j][a]);
    }
    first = false;
  }
  return std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
}

UnitGuess InferLengthUnit(const Skeleton& skeleton) {
  UnitGuess g;
  g.extent = RestExtent(skeleton);
  const auto joints = std::count_if(skeleton.joints.begin(), skeleton.joints.end(),
                                    [](const Joint& j) { return !j.end_site; });
  char size[64];
  std::snprintf(size, sizeof size, "%.4g", g.extent);
  if (joints < 8) {
    g.reason = "a skeleton of " + std::to_string(joints) +
               " joints is not clearly human (8 or more are needed to infer the unit)";
    return g;
  }
  // A person 1.2 to 2.3 m tall (or wide, arms out), in each unit.
  for (LengthUnit u :
       {LengthUnit::kMetre, LengthUnit::kCentimetre, LengthUnit::kMillimetre, LengthUnit::kInch}) {
    const double mm = g.extent * MillimetresPer(u);
    if (mm >= 1200 && mm <= 2300) {
      g.unit = u;
      char metres[32];
      std::snprintf(metres, sizeof metres, "%.2f", mm / 1000);
      g.reason = std::to_string(joints) + " joints, " + size + " units tall at rest: a human " +
                 metres + " m tall only if the unit is " + std::string(ToString(u));
      return g;
    }
  }
  g.reason = std::to_string(joints) + " joints, " + size +
             " units tall at rest: not a human's height (1.2 to 2.3 m) in m, cm, mm or in";
  return g;
}

Length ParseLength(std::string_view text) {
  const std::string s(text);
  // std::from_chars: the same in every C locale a host program may have set (strtod is not).
  double value = 0;
  const char* first = s.data() + (!s.empty() && s[0] == '+' ? 1 : 0);
  const auto parsed = std::from_chars(first, s.data() + s.size(), value);
  const char* end = parsed.ec == std::errc() ? parsed.ptr : s.data();
  std::string_view rest(end, static_cast<std::size_t>(s.data() + s.size() - end));
  while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  Length length;
  length.value = value;
  if (end == s.data() || (!rest.empty() && !ParseLengthUnit(rest, &length.unit)))
    throw InvalidArgument("'" + s +
                          "' is not a length: expected a number, then optionally mm, cm, m or in");
  if (!(value > 0) || !std::isfinite(value))
    throw InvalidArgument("'" + s + "': a length must be greater than 0");
  return length;
}

double ToFileUnits(const Length& length, LengthUnit file_unit) {
  if (length.unit == LengthUnit::kUnknown) return length.value;
  if (file_unit == LengthUnit::kUnknown)
    throw InvalidArgument(
        "the file's length unit is unknown: give --units (m, cm, mm or in) to "
        "use a length in " +
        std::string(ToString(length.unit)));
  return length.value * MillimetresPer(length.unit) / MillimetresPer(file_unit);
}

}  // namespace keyfit
