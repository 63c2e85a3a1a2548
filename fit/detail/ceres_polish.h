// Step 5 of the fitter, whole in this file: the joint least-squares optimization of a segment's
// key values and slopes with Ceres, then the line search that keeps the result within tolerance.
// Private to fit/.
#pragma once

#include <cstddef>
#include <vector>

#include "fit/detail/segment.h"

namespace keyfit::detail {

// One channel's least-squares problem, with the defaults the fitter runs it with.
struct CeresFitProblem {
  const double* t = nullptr;        // sample times
  const double* y = nullptr;        // samples
  std::size_t first = 0, last = 0;  // the samples used, inclusive
  std::vector<double> key_times;    // fixed; key 0 at or before t[first], the last at or after
  double tol = 1;                   // residuals are error / tol
  bool broken_tangents = true;      // in and out slopes apart (else one slope per key)
  int max_iterations = 1;           // least squares: one Gauss-Newton step solves it
};

// Optimizes value[k], in_slope[k] and out_slope[k] (per second) of every key jointly, from their
// current values, minimizing sum ((f(t_i) - y_i) / tol)^2. With one slope per key, in_slope is
// used and out_slope set equal to it; with broken tangents the first key's in slope and the last
// key's out slope, which no sample sees, are held. Returns false when Ceres reports no usable
// solution (the inputs are then left unchanged).
bool OptimizeWithCeres(const CeresFitProblem& problem, std::vector<double>* value,
                       std::vector<double>* in_slope, std::vector<double>* out_slope);

// Step 5 on a segment's keys, channel by channel: the least-squares optimum of OptimizeWithCeres,
// moved back towards the current keys (which are within tolerance) just as far as keeps every
// sample of [first, last] within tol. The errors are linear in the parameters, so the largest
// error is convex along that line and the furthest point within tolerance is found exactly.
void PolishSegment(const GroupSamples& samples, std::size_t first, std::size_t last,
                   bool broken_tangents, int iterations, SegmentKeys* keys);

}  // namespace keyfit::detail
