// The tolerance options resolved for one file: its length unit (given or inferred), its skeleton
// (its own or --skeleton's), the Euler filter, and what each bound means in the file's units.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "convert/report.h"
#include "fit/error.h"
#include "fit/euler_filter.h"
#include "fit/kinematics.h"
#include "fit/samples.h"
#include "fit/skeletal_fit.h"
#include "fit/tolerance.h"
#include "fit/units.h"
#include "io/sampled.h"

namespace keyfit {

// A request whose options do not fit together or do not fit the file (the command's exit 2).
class UsageError : public Error {
 public:
  using Error::Error;
};

enum class RotationError { kChannel, kJoint };

// The tolerance options shared by fit and verify, as given; PrepareFile resolves them for a
// file (its unit, its skeleton).
struct ToleranceArgs {
  ToleranceOptions options;            // rotation_deg (set by --rotation-tolerance)
  bool rotation_given = false;         // --rotation-tolerance was on the command line
  std::string position;                // a length; "" for the default (1 mm)
  std::vector<std::string> overrides;  // PATTERN=VALUE
  RotationError rotation_error = RotationError::kChannel;
  std::string world;                // a length; "" for none
  std::string units;                // m, cm, mm, in; "" to infer
  std::string skeleton;             // a BVH whose skeleton a CSV's channels drive
  std::string take;                 // an FBX's take (animation stack); "": its only or active one
  double scale = 0;                 // glTF output: metres per file unit (--scale); 0: from the unit
  double weight_tolerance = 0.001;  // morph weights (glTF)
};

// The source read again at a finer frame time, where it has curves between its frames (an FBX's
// take, a glTF's animation); empty for a file of samples.
using Resample = std::function<Samples(double frame_time_s)>;

struct PreparedFile {
  Samples samples;         // the file's, Euler-filtered when euler_filter
  Skeleton skeleton;       // the file's or --skeleton's (empty: none)
  std::optional<Rig> rig;  // bound to samples.infos when there is a skeleton
  LengthUnit unit = LengthUnit::kUnknown;
  bool unit_given = false;  // --units (else inferred, or unknown)
  std::string unit_reason;  // why the unit is what it is
  bool euler_filter = false;
  EulerFilterReport filter;

  ToleranceOptions tolerance;  // per channel: rotation (deg) and position (file units)
  std::string position_note;   // how the position tolerance was chosen
  SkeletalBounds bounds;       // --rotation-error joint, --world-tolerance (file units)
  std::vector<double> caps;    // per channel, for FitSkeletal: explicit tolerances or inf
  double mm_per_unit() const noexcept { return MillimetresPer(unit); }
};

// A length option's text in a file's unit (a plain number: the file's units). Throws UsageError
// naming the option.
double LengthOption(const std::string& option, const std::string& text, LengthUnit unit);

// Checks what can be checked before any file is read (lengths, overrides); throws UsageError.
void CheckToleranceArgs(const ToleranceArgs& args);

// Resolves `args` for `file`. euler_filter: run the filter (it needs a skeleton; ignored
// without one). Throws UsageError for options that do not fit the file (a length with a unit in
// a file of unknown unit, a joint or world bound without a skeleton, a bad value), and lets
// ParseError / IoError of --skeleton's file through.
PreparedFile PrepareFile(const ToleranceArgs& args, const SampledFile& file, bool euler_filter);

// The report's description of a prepared file (units, filter, bounds); the errors are left to
// MeasureAll.
FileReport DescribeFile(const std::string& input, const std::string& output,
                        const PreparedFile& file);

// Every measure on `clip` against the prepared (filtered) samples: channels against `tolerances`
// (one per channel, infinity for none) and, with a skeleton, every joint and End Site against
// the bounds.
FitReport MeasureAll(const Clip& clip, const PreparedFile& file,
                     const std::vector<double>& tolerances);

// --float32: the keys as a float32 store holds them, for MeasureAll: every value and slope
// rounded to the nearest float. Key times are kept: the store this is for (Blender's F-Curves)
// holds them as frame numbers, exact for keys on frames (a slope's handle times are not, which
// the fit's room covers: fit/tolerance.h's LessFloat32Room with times). Throws UnsupportedError
// naming `input` and the channel for a value or slope beyond float32's range.
Clip Float32Keys(const Clip& clip, const std::string& input);

}  // namespace keyfit
