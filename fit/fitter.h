// The fitter: sampled channels to as few Hermite keys as keep every sample within tolerance.
#pragma once

#ifndef KEYFIT_HAVE_CERES
#define KEYFIT_HAVE_CERES 1  // as keyfit_fit is built (a PUBLIC definition of the target)
#endif

#include <atomic>
#include <cstddef>
#include <functional>
#include <vector>

#include "fit/samples.h"
#include "fit/tolerance.h"
#include "runtime/clip.h"

namespace keyfit {

enum class KeyMode {
  kPerChannel,  // each channel gets its own key times
  kPerJoint,    // all channels of a joint share key times (glTF samplers, pose keys)
};

enum class TangentMode {
  kBroken,  // in and out slopes of a key fitted apart: a curve continuous in value (C0)
  kSmooth,  // one slope per key: continuous in value and slope (C1), about 1.5x the keys
  kLinear,  // straight lines between keys on samples (glTF's LINEAR): many more keys
};

// What a fit did, accumulated over every FitClip given it (the rounds of fit/skeletal_fit.h's
// fits too): safe to share between threads.
struct FitStats {
  std::atomic<std::size_t> groups{0};  // channel groups fitted
  // Of them, those whose fit missed the check (step 6) and ended on the last resort, a key on
  // every sample: always within tolerance, re-checked, never expected on real data.
  std::atomic<std::size_t> last_resorts{0};
};

struct FitOptions {
  ToleranceOptions tolerance;  // degrees for angles, file units for the rest
  KeyMode keys = KeyMode::kPerChannel;
  TangentMode tangents = TangentMode::kBroken;
  int threads = 0;  // channel groups fitted in parallel, >= 0; 0: all cores
  // Step 5, the joint Ceres pass (off: a little faster, the same keys with other tangents). A
  // keyfit built without Ceres (KEYFIT_WITH_CERES=OFF) has no step 5: off, and Validate refuses it.
  bool polish = KEYFIT_HAVE_CERES;
  bool remove_keys = true;  // step 4 (off: more keys)
  // When not empty, one tolerance per channel of the samples, in the channel's unit, in place of
  // `tolerance` (what the joint and world bounds of fit/skeletal_fit.h set).
  std::vector<double> channel_tolerances;
  // When not empty, one entry per channel of the samples: -1, or the id of the vector the channel
  // is a component of (the four of a joint's quaternion). A vector's components are fitted
  // together (one group: KeyMode::kPerJoint, one joint) and bounded together: at every sample
  // the length of the vector of their errors is within the smallest of their tolerances.
  std::vector<int> vectors;
  // Step 3 tries keys on every key_stride-th sample (0, key_stride, 2 key_stride, ...) and the
  // last, rather than on every sample, where one can be: for samples that are frames with points
  // inside each frame span (key_stride - 1 of them), keys go on frames and the points inside are
  // only held within tolerance, which takes fewer window solves. A key still falls between them
  // where no frame after the last key can take the next (the samples before the next frame are
  // tried then), and a group with gaps tries every sample. >= 1; 1: every sample.
  std::size_t key_stride = 1;
  // Called after each group is fitted with (groups done, groups in all); from worker threads.
  std::function<void(std::size_t, std::size_t)> progress;
  // When set, receives what the fit did (FitStats); it must outlive the fit.
  FitStats* stats = nullptr;

  // The tolerance of channel c of samples with these options.
  double ToleranceFor(const Samples& samples, std::size_t c) const noexcept {
    return channel_tolerances.empty() ? tolerance.For(samples.infos[c]) : channel_tolerances[c];
  }
  // Throws InvalidArgument: a tolerance that is not a positive finite number, threads < 0,
  // key_stride 0,
  // channel_tolerances neither empty nor one per channel (checked by FitClip).
  void Validate() const;
};

// Fits every channel of `samples`. The result's channels are in the samples' order, with the
// same metadata; angle channels are unwrapped, so they equal the samples modulo 360 degrees.
// Every sample is within tolerance as MeasureChannel computes it, and every vector's error length
// within its tolerance (checked before returning: a group that misses is fitted again with a key
// on every sample, which is checked too, and counted in options.stats; a vector whose components
// miss different samples is fitted component by component, each within the vector's tolerance).
// The result does not depend on `threads`. Throws InvalidArgument for options that fail
// FitOptions::Validate, samples that fail Samples::Validate (naming the frame and channel), and
// vectors that are not one id per channel, share no key times or have more than 4 channels.
Clip FitClip(const Samples& samples, const FitOptions& options);

// Fits again the channels of `clip` (FitClip's of `samples`) that `redo` marks (a flag per
// channel), each to its entry of `tolerances` (one per channel), and leaves the others as they
// are. With KeyMode::kPerJoint every channel of a joint with a marked one is fitted again with it,
// at its own tolerance, as the joint's channels share their key times. Returns the channels
// fitted again, in order.
std::vector<std::size_t> RefitChannels(const Samples& samples, const FitOptions& options,
                                       const std::vector<double>& tolerances,
                                       const std::vector<bool>& redo, Clip* clip);

// Step 5 alone (the joint least-squares pass) on every channel of `clip`, which FitClip or
// RefitChannels fitted with options.polish false, each at its entry of `tolerances`: the
// channels FitClip with polish gives at those tolerances, without placing their keys again (a
// channel the pass would take outside its tolerance stays as it was). Samples with gaps are
// fitted again, with polish. Nothing with options.polish false.
void PolishChannels(const Samples& samples, const FitOptions& options,
                    const std::vector<double>& tolerances, Clip* clip);

// Removes 360-degree turns between consecutive samples: a step larger than 180 degrees in
// magnitude is replaced by the equivalent step of at most 180 (a step of exactly +-180 stays).
std::vector<double> UnwrapDegrees(const std::vector<double>& degrees);

}  // namespace keyfit
