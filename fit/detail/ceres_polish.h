// The joint optimization of one channel's key values and slopes with Ceres.
#pragma once

#include <cstddef>
#include <vector>

namespace keyfit::detail {

struct CeresFitProblem {
  const double* t = nullptr;        // sample times
  const double* y = nullptr;        // samples
  std::size_t first = 0, last = 0;  // the samples used, inclusive
  std::vector<double> key_times;    // fixed; key 0 at or before t[first], the last at or after
  double tol = 1;                   // residuals are error / tol
  bool broken_tangents = false;     // in and out slopes apart (else one slope per key)
  int max_iterations = 50;
};

// Optimizes value[k], in_slope[k] and out_slope[k] (per second) of every key jointly, from their
// current values; with one slope per key, in_slope is used and out_slope set equal to it.
// Returns false when Ceres reports no usable solution (the inputs are then left unchanged).
bool OptimizeWithCeres(const CeresFitProblem& problem, std::vector<double>* value,
                       std::vector<double>* in_slope, std::vector<double>* out_slope);

}  // namespace keyfit::detail
