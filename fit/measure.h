// The error of keyframe channels against samples, measured only through Channel::Evaluate:
// independent of how the keys were made. The one measure of record: the fitter's final check,
// the report written after a fit and `keyfit verify` all use MeasureChannel.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fit/clip.h"
#include "fit/samples.h"
#include "fit/tolerance.h"

namespace keyfit {

struct ChannelReport {
  std::string name;
  std::size_t samples = 0;
  std::size_t keys = 0;
  double max_error = 0;         // in the channel's unit (angles modulo 360 degrees); inf for NaN
  double max_error_time_s = 0;  // time of the worst sample
  double rms_error = 0;
  double tolerance = 0;
  bool rotation = false;  // an angle in degrees (ChannelInfo::is_angle)
  bool within() const noexcept { return max_error <= tolerance; }
};

struct FitReport {
  std::vector<ChannelReport> channels;  // in clip order
  std::size_t frames = 0;
  double duration_s = 0;   // of the motion: last sample time - first
  double fit_seconds = 0;  // filled by the caller that timed the fit

  std::size_t TotalSamples() const noexcept;
  std::size_t TotalKeys() const noexcept;
  std::size_t SampleBytes() const noexcept { return TotalSamples() * 4; }  // float32 samples
  std::size_t KeyBytes() const noexcept { return TotalKeys() * 16; }       // float32 t, v, in, out
  double KeysPerSecond() const noexcept;
  bool within() const noexcept;
  std::size_t ChannelsOutside() const noexcept;
  // Indices of channels, worst first (largest max_error / tolerance).
  std::vector<std::size_t> WorstFirst() const;
};

// The error of an angle sample: the difference wrapped into [-180, 180] degrees.
double RotationDifferenceDeg(double fitted, double sample) noexcept;

// Evaluates `channel` at times_s[f] for every frame f of `samples` and compares with the sample
// of channel `c`: the largest and RMS error, and when the largest happened. Fills name, samples,
// keys, the errors, `tolerance` and `rotation` (from samples.infos[c]).
ChannelReport MeasureChannel(const Channel& channel, const Samples& samples, std::size_t c,
                             double tolerance);

// Every sample channel against the clip's channel of the same name. Throws InvalidArgument naming
// a sample channel that the clip lacks.
FitReport MeasureFit(const Clip& clip, const Samples& samples, const ToleranceOptions& tolerances);

}  // namespace keyfit
