// Per-channel tolerances: degrees for rotations, file units for everything else.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "runtime/clip.h"

namespace keyfit {

struct Samples;

struct ToleranceOverride {
  std::string pattern;  // glob over channel names: '*' any run, '?' one character
  double value = 0;     // in the channel's unit
};

struct ToleranceOptions {
  double rotation_deg = 0.5;                 // angle channels (ChannelInfo::is_angle), degrees, > 0
  double position = 0.1;                     // every other channel, file units, > 0
  std::vector<ToleranceOverride> overrides;  // the last pattern that matches wins

  double For(const ChannelInfo& info) const noexcept;
  // Throws InvalidArgument when a tolerance is not a positive finite number.
  void Validate() const;
};

// `tolerance` for channel c of `samples`, less the most float32 can move the channel (at most half
// of it): a half ulp of its largest value, and with `times` (a format that stores key times as
// float32, glTF) its fastest speed over a half ulp of its latest time; times four, for the other
// float32 numbers of its curve (tangents) and their evaluation: (largest + speed * last time) x
// 2^-22. The one float32 room, for every format that stores floats (glTF, a C3D bake). Missing
// samples (NaN) are passed over.
double LessFloat32Room(double tolerance, const Samples& samples, std::size_t c, bool times);
// That room itself, (largest + speed * last time) x 2^-22 (more than half the tolerance: the fit
// has half of it and may miss it as written).
double Float32Room(const Samples& samples, std::size_t c, bool times);

bool GlobMatch(std::string_view pattern, std::string_view name) noexcept;
// "PATTERN=VALUE", e.g. "*Hand*.?rotation=0.2"; throws InvalidArgument with the reason.
ToleranceOverride ParseToleranceOverride(const std::string& text);

}  // namespace keyfit
