#include "convert/tolerances.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "fit/error.h"
#include "fit/measure.h"
#include "io/asf.h"
#include "io/bvh.h"
#include "io/error.h"

namespace keyfit {
namespace {

// The largest range of any non-angle channel over the samples it has (a missing one, NaN, is
// passed over, the first too): the motion's extent where there is no skeleton.
double MotionExtent(const Samples& s) {
  double extent = 0;
  for (std::size_t c = 0; c < s.channels(); ++c) {
    if (s.infos[c].is_angle()) continue;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t f = 0; f < s.frames(); ++f)
      if (!std::isnan(s.at(f, c))) lo = std::min(lo, s.at(f, c)), hi = std::max(hi, s.at(f, c));
    if (lo <= hi) extent = std::max(extent, hi - lo);
  }
  return extent;
}

}  // namespace

double LengthOption(const std::string& option, const std::string& text, LengthUnit unit) {
  try {
    return ToFileUnits(ParseLength(text), unit);
  } catch (const InvalidArgument& e) {
    throw UsageError(option + ": " + e.what());
  }
}

void CheckToleranceArgs(const ToleranceArgs& args) {
  for (const auto& [option, text] :
       {std::pair<const char*, const std::string&>{"--position-tolerance", args.position},
        {"--world-tolerance", args.world}}) {
    try {
      if (!text.empty()) ParseLength(text);
    } catch (const InvalidArgument& e) {
      throw UsageError(std::string(option) + ": " + e.what());
    }
  }
  try {
    for (const std::string& o : args.overrides) ParseToleranceOverride(o);
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--tolerance: ") + e.what());
  }
}

FileReport DescribeFile(const std::string& input, const std::string& output,
                        const PreparedFile& file) {
  FileReport f;
  f.input = input;
  f.output = output;
  if (file.unit != LengthUnit::kUnknown) f.length_unit = std::string(ToString(file.unit));
  f.mm_per_unit = file.mm_per_unit();
  f.unit_reason = file.unit_reason;
  f.position_note = file.position_note;
  f.euler_filter = file.euler_filter;
  for (const auto& j : file.filter.joints) f.filtered.emplace_back(j.name, j.flipped_frames);
  f.joint_angle_bound_deg = file.bounds.joint_angle_deg;
  f.world_bound = file.bounds.world_distance;
  return f;
}

FitReport MeasureAll(const Clip& clip, const PreparedFile& file,
                     const std::vector<double>& tolerances) {
  FitReport report = MeasureFit(clip, file.samples, tolerances);
  if (file.rig)
    report.joints = MeasureJoints(clip, file.samples, *file.rig, file.bounds.joint_angle_deg,
                                  file.bounds.world_distance);
  return report;
}

Clip Float32Keys(const Clip& clip, const std::string& input) {
  Clip out = clip;
  const auto f = [](double x) { return static_cast<double>(static_cast<float>(x)); };
  for (std::size_t c = 0; c < out.channels.size(); ++c) {
    Channel& channel = out.channels[c];
    std::vector<Keyframe> keys = channel.keys();
    for (Keyframe& k : keys) {
      k.value = f(k.value);
      k.in_slope_per_s = f(k.in_slope_per_s);
      k.out_slope_per_s = f(k.out_slope_per_s);
      k.in_value = f(k.in_value);
    }
    if (!channel.SetKeys(std::move(keys)))  // the times are as they were: only a value can fail
      throw UnsupportedError(input + ": unsupported with --float32: channel " + out.infos[c].name +
                             " has a value or slope beyond float32's range");
  }
  return out;
}

PreparedFile PrepareFile(const ToleranceArgs& args, const SampledFile& file, bool euler_filter) {
  PreparedFile p;
  p.samples = file.samples;
  p.skeleton = file.skeleton;
  if (!args.skeleton.empty() && file.format != SampleFormat::kAmc)
    p.skeleton = HasExtension(args.skeleton, ".asf") ? ReadAsf(args.skeleton).skeleton
                                                     : ReadBvh(args.skeleton).skeleton;
  if (!p.skeleton.empty() && p.samples.HasGaps())
    throw UsageError(file.path + ": missing samples (empty cells) in a motion with a skeleton: " +
                     "joints are measured at every frame, so every sample is needed");
  if (!p.skeleton.empty()) {
    try {
      p.rig.emplace(p.skeleton, p.samples.infos);
    } catch (const InvalidArgument& e) {
      // The file's own skeleton: the caller names the file.
      throw UsageError(args.skeleton.empty() ? std::string(e.what())
                                             : "--skeleton " + args.skeleton + ": " + e.what());
    }
  }

  // The length unit: given, or read off a human skeleton.
  if (!args.units.empty()) {
    ParseLengthUnit(args.units, &p.unit);
    p.unit_given = true;
    p.unit_reason = "given (--units " + args.units + ")";
  } else if (!file.length_unit.empty()) {
    ParseLengthUnit(file.length_unit, &p.unit);
    p.unit_reason = "from the file (" + file.length_unit + ")";
  } else if (!p.skeleton.empty()) {
    const UnitGuess g = InferLengthUnit(p.skeleton);
    p.unit = g.unit;
    p.unit_reason = (g.unit == LengthUnit::kUnknown ? "unknown: " : "inferred: ") + g.reason;
  } else {
    p.unit_reason = "unknown: no skeleton to infer it from (give --units)";
  }

  // Tolerances per channel. Position: the given length, else 1 mm, else 0.06% of the extent.
  p.tolerance = args.options;
  if (!args.position.empty()) {
    p.tolerance.position = LengthOption("--position-tolerance", args.position, p.unit);
    p.position_note = "given";
  } else if (p.unit != LengthUnit::kUnknown) {
    p.tolerance.position = 1.0 / p.mm_per_unit();
    p.position_note = fmt::format("1 mm = {:g} {}", p.tolerance.position, ToString(p.unit));
  } else {
    const double extent = p.skeleton.empty() ? MotionExtent(p.samples) : RestExtent(p.skeleton);
    if (extent > 0) {
      p.tolerance.position = 0.0006 * extent;
      p.position_note =
          fmt::format("0.06% of the {} extent {:.4g}: {:.4g} units (unit unknown)",
                      p.skeleton.empty() ? "motion's" : "skeleton's", extent, p.tolerance.position);
    } else {
      p.position_note = fmt::format("{:g} units (unit unknown, no extent)", p.tolerance.position);
    }
  }
  try {
    for (const std::string& o : args.overrides)
      p.tolerance.overrides.push_back(ParseToleranceOverride(o));
    p.tolerance.Validate();
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--tolerance: ") + e.what());
  }

  // Bounds a viewer sees.
  if (!args.world.empty())
    p.bounds.world_distance = LengthOption("--world-tolerance", args.world, p.unit);
  if (args.rotation_error == RotationError::kJoint)
    p.bounds.joint_angle_deg = p.tolerance.rotation_deg;
  if (p.bounds.any() && !p.rig)
    throw UsageError(
        std::string(args.world.empty() ? "--rotation-error joint" : "--world-tolerance") +
        " needs a skeleton: " + file.path + " has none (give one with --skeleton FILE.bvh)");
  if (p.bounds.any()) {
    // Explicit per-channel tolerances stay in force as caps; the defaults give way to the bounds.
    const double inf = std::numeric_limits<double>::infinity();
    p.caps.assign(p.samples.channels(), inf);
    for (std::size_t c = 0; c < p.samples.channels(); ++c) {
      const ChannelInfo& info = p.samples.infos[c];
      if (info.is_angle() && args.rotation_given && args.rotation_error == RotationError::kChannel)
        p.caps[c] = p.tolerance.rotation_deg;
      if (!info.is_angle() && !args.position.empty()) p.caps[c] = p.tolerance.position;
      for (const ToleranceOverride& o : p.tolerance.overrides)
        if (GlobMatch(o.pattern, info.name)) p.caps[c] = o.value;
    }
  }

  if (euler_filter && p.rig) {
    p.euler_filter = true;
    p.filter = ApplyEulerFilter(*p.rig, &p.samples);
  }
  return p;
}

}  // namespace keyfit
