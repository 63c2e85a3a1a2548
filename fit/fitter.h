// The fitter: sampled channels to as few Hermite keys as keep every sample within tolerance.
#pragma once

#include <cstddef>
#include <functional>

#include "fit/clip.h"
#include "fit/tolerance.h"

namespace keyfit {

struct SampledClip;

enum class KeyMode {
  kPerChannel,  // each channel gets its own key times
  kPerJoint,    // all channels of a joint share key times (glTF samplers, pose keys)
};

enum class TangentMode {
  kBroken,  // in and out slopes of a key fitted apart: a curve continuous in value (C0)
  kSmooth,  // one slope per key: continuous in value and slope (C1), about 1.5x the keys
};

struct FitOptions {
  ToleranceOptions tolerance;  // degrees for rotations, file units for positions
  KeyMode keys = KeyMode::kPerChannel;
  TangentMode tangents = TangentMode::kBroken;
  int threads = 0;          // channel groups fitted in parallel; 0: all cores
  bool polish = true;       // step 5, the joint Ceres pass (off: a little faster)
  bool remove_keys = true;  // step 4
  // Called after each group is fitted with (groups done, groups in all); from worker threads.
  std::function<void(std::size_t, std::size_t)> progress;
};

// Fits every channel of `samples`. The result's channels are in the samples' order, with the
// same metadata; rotation channels are unwrapped, so they equal the samples modulo 360 degrees.
// Every sample is within tolerance as Channel::Evaluate computes it (checked before returning).
// The result does not depend on `threads`. Throws std::invalid_argument, naming the frame and
// channel, for unusable input: no frames, invalid tolerances, sample times that do not increase,
// samples that are not finite, or values that do not match frames x channels.
Clip FitClip(const SampledClip& samples, const FitOptions& options);

// Removes 360-degree jumps between consecutive samples (|step| > 180 degrees).
std::vector<double> UnwrapDegrees(const std::vector<double>& degrees);

}  // namespace keyfit
