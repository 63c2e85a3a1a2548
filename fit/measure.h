// The error of keyframe channels against samples, measured only through Channel::Evaluate:
// independent of how the keys were made. Used after writing a fit and by `keyfit verify`.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "fit/clip.h"
#include "fit/tolerance.h"

namespace keyfit {

struct SampledClip;

struct ChannelReport {
  std::string name;
  std::size_t samples = 0;
  std::size_t keys = 0;
  double max_error = 0;         // in the channel's unit (rotations modulo 360 degrees)
  double max_error_time_s = 0;  // time of the worst sample
  double rms_error = 0;
  double tolerance = 0;
  bool rotation = false;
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

// The error of a rotation sample: the difference wrapped into [-180, 180] degrees.
double RotationDifferenceDeg(double fitted, double sample) noexcept;

// Evaluates every channel of `clip` at every sample time and compares. Channels are matched by
// name; throws std::invalid_argument naming a sample channel that the clip lacks.
FitReport MeasureFit(const Clip& clip, const SampledClip& samples,
                     const ToleranceOptions& tolerances);

}  // namespace keyfit
