// Length units: what a file's lengths are in, inferred from its skeleton when it does not say,
// and lengths written with a unit ("1mm", "0.5cm").
#pragma once

#include <string>
#include <string_view>

#include "fit/skeleton.h"

namespace keyfit {

enum class LengthUnit { kUnknown, kMetre, kCentimetre, kMillimetre, kInch };

std::string_view ToString(LengthUnit unit) noexcept;  // "m", "cm", "mm", "in"; "unknown"
bool ParseLengthUnit(std::string_view text, LengthUnit* unit) noexcept;  // m, cm, mm, in
double MillimetresPer(LengthUnit unit) noexcept;  // 1000, 10, 1, 25.4; 0 when unknown

// The largest extent, along any axis, of the skeleton's joints and End Sites in its rest pose
// (OFFSETs alone, no rotation): a standing human's height (or arm span in a T-pose).
double RestExtent(const Skeleton& skeleton);

struct UnitGuess {
  LengthUnit unit = LengthUnit::kUnknown;
  double extent = 0;   // RestExtent, file units
  std::string reason;  // e.g. "a human of 8 joints or more whose rest pose is 170 units tall"
};
// Reads the unit off a skeleton that is clearly human: at least 8 joints, and a rest extent of a
// person 1.2 to 2.3 m tall in exactly one of metres, centimetres, millimetres or inches.
UnitGuess InferLengthUnit(const Skeleton& skeleton);

// A length as a user writes it: a number greater than 0, then optionally mm, cm, m or in (no unit:
// the file's units). Throws InvalidArgument for anything else.
struct Length {
  double value = 0;
  LengthUnit unit = LengthUnit::kUnknown;  // kUnknown: file units
};
Length ParseLength(std::string_view text);
// The length in a file's units. Throws InvalidArgument when the length has a unit and the file's
// is unknown.
double ToFileUnits(const Length& length, LengthUnit file_unit);

}  // namespace keyfit
