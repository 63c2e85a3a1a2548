// The fitter's numerical core: least-squares / minimax solves over a window of a few spans, and
// the greedy key placement built on them. Private to fit/.
#pragma once

#include <cstddef>
#include <vector>

namespace keyfit::detail {

// Samples of a group of channels that share key times, over one segment (no value jump inside).
struct GroupSamples {
  const double* t = nullptr;     // sample times, strictly increasing
  std::vector<const double*> y;  // per channel (rotations already unwrapped)
  std::vector<double> tol;       // per channel, the bound every sample must meet
  std::size_t channels() const noexcept { return y.size(); }
};

// Keys of one segment: shared times, then per channel a value and in/out slopes (per second).
struct SegmentKeys {
  std::vector<double> time;
  std::vector<std::vector<double>> value, in_slope, out_slope;  // [channel][key]
};

struct SegmentFitOptions {
  bool broken_tangents = true;   // in and out slopes free apart (C0); false: one slope (C1)
  int lawson_iterations = 8;     // reweighting rounds towards minimax before a window is refused
  int lookback = 1;              // keys behind the new one that move with it while placing (1-4)
  double regularization = 0.01;  // pull of a free key towards the data's value and slope there
  bool remove_keys = true;       // step 4
  bool polish = true;            // step 5: the joint Ceres pass over the whole segment
  bool dense = false;            // the last resort: a key on every sample, nothing else
  int polish_iterations = 1;     // least squares: one Gauss-Newton step solves it
};

// Fits samples [first, last] with keys at t0 (= t[first]) and t1 (>= t[last]); see fitter.cc for
// the steps. Every sample is within tol of the returned keys (as HermiteBasis evaluates them).
SegmentKeys FitSegment(const GroupSamples& samples, std::size_t first, std::size_t last, double t0,
                       double t1, const SegmentFitOptions& options);

// f(t_i) - y_i over samples [first, last] of channel c, as the Hermite basis gives it.
void SegmentErrors(const GroupSamples& samples, std::size_t c, std::size_t first, std::size_t last,
                   const SegmentKeys& keys, std::vector<double>* errors);
// The largest |error| / tol over samples [first, last] of channel c, as the Hermite basis gives it.
double SegmentMaxRatio(const GroupSamples& samples, std::size_t c, std::size_t first,
                       std::size_t last, const SegmentKeys& keys);

// Closed-form least squares (Eigen, normal equations) of every key's value and slope (one slope
// per key) for fixed key times: minimizes sum_i (f(t_i) - y_i)^2 over samples [first, last].
void SolveLeastSquaresClosedForm(const double* t, const double* y, std::size_t first,
                                 std::size_t last, const std::vector<double>& key_times,
                                 std::vector<double>* value, std::vector<double>* slope);

}  // namespace keyfit::detail
