// The fitter of one segment of a group of channels: steps 2 to 5 of fit/fitter.cc. Private to
// fit/.
#pragma once

#include <cstddef>

#include "fit/detail/segment.h"

namespace keyfit::detail {

struct SegmentFitOptions {
  bool broken_tangents = true;   // in and out slopes free apart (C0); false: one slope (C1)
  int lawson_iterations = 16;    // reweighting rounds towards minimax before a window is refused
  int lookback = 1;              // keys behind the new one that move with it while placing (1-4)
  double regularization = 0.01;  // pull of a free key towards the data's value and slope there
  bool remove_keys = true;       // step 4
  bool polish = true;            // step 5: the joint Ceres pass over the whole segment
  bool dense = false;            // the last resort: a key on every sample, nothing else
  int polish_iterations = 1;     // least squares: one Gauss-Newton step solves it
  // Step 3 tries keys on samples i with i % key_stride == 0 (indices into the group's samples) and
  // on the last; the trivial step puts one on the next sample. FitOptions::key_stride.
  std::size_t key_stride = 1;
};

// Fits samples [first, last] with keys at t0 (= t[first]) and t1 (>= t[last]). Every window the
// steps accept is within tol as the window solver computes it; the caller checks the finished
// channel (step 6) and falls back to `dense` when rounding broke that.
SegmentKeys FitSegment(const GroupSamples& samples, std::size_t first, std::size_t last, double t0,
                       double t1, const SegmentFitOptions& options);

}  // namespace keyfit::detail
