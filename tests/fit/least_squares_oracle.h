// Test-side least-squares solutions of a channel's key values and slopes for fixed key times,
// to check the fitter's Ceres pass against.
#pragma once

#include <cstddef>
#include <vector>

namespace keyfit::testing {

// Closed form (Eigen, normal equations of the Hermite rows), one slope per key: minimizes
// sum_i (f(t_i) - y_i)^2 over samples [first, last].
void SolveLeastSquaresClosedForm(const double* t, const double* y, std::size_t first,
                                 std::size_t last, const std::vector<double>& key_times,
                                 std::vector<double>* value, std::vector<double>* slope);

// Independent of the Hermite rows: f is linear in the keys' values and slopes, so the column of
// each unknown is what Channel::Evaluate gives at the samples for keys with that unknown 1 and
// every other 0. Dense least squares (QR) over those columns. With `broken`, in and out slopes
// are unknowns apart, except the first key's in slope and the last key's out slope, which no
// sample sees and which are returned as 0; otherwise in = out.
void SolveLeastSquaresByEvaluation(const double* t, const double* y, std::size_t first,
                                   std::size_t last, const std::vector<double>& key_times,
                                   bool broken, std::vector<double>* value,
                                   std::vector<double>* in_slope, std::vector<double>* out_slope);

}  // namespace keyfit::testing
