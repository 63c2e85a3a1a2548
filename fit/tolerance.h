// Per-channel tolerances: degrees for rotations, file units for everything else.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "runtime/clip.h"

namespace keyfit {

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

bool GlobMatch(std::string_view pattern, std::string_view name) noexcept;
// "PATTERN=VALUE", e.g. "*Hand*.?rotation=0.2"; throws InvalidArgument with the reason.
ToleranceOverride ParseToleranceOverride(const std::string& text);

}  // namespace keyfit
