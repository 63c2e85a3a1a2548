// How far from optimal a fit is: the fewest spans any piecewise cubic needs to keep every sample
// within a tolerance, even one with no continuity at all between its spans. Every Hermite channel
// whose spans cover the samples is such a piecewise cubic, so its spans are at least this bound.
//
// Whether one run of samples fits a single cubic is a linear program in the cubic's 4
// coefficients (|a u^3 + b u^2 + c u + d - y_i| <= tol for every sample, u the time scaled to
// [0, 1]), solved with GLPK's simplex after a least-squares shortcut; since a sub-run of a feasible
// run is feasible, the greedy maximal extension (galloping, then bisection) gives the exact
// minimum. The same method as ../shared/tools/lower_bound.py.
#pragma once

#include <cstddef>

#include "fit/samples.h"

namespace keyfit {

// How the bound's spans meet. kApart: each sample in one span (any piecewise cubic, the bound
// above). kSharingEnds: a span's last sample is the next one's first, as for a continuous curve
// whose keys sit on samples (keyfit's, between jumps): the key's sample is within tolerance on
// both spans, so each span's cubic keeps both its end samples; a bound for such curves only.
enum class BoundSpans { kApart, kSharingEnds };

// The fewest spans for samples (t[i], y[i]), i < n, each within tol. n >= 1, t increasing.
std::size_t LowerBoundSpans(const double* t, const double* y, std::size_t n, double tol,
                            BoundSpans spans = BoundSpans::kApart);

// The same for channel c of `samples` (an angle unwrapped first; missing samples left out), 1
// when every sample lies in a band of 2 tol (one flat key), 0 when it has none.
std::size_t LowerBoundSpans(const Samples& samples, std::size_t c, double tol,
                            BoundSpans spans = BoundSpans::kApart);

}  // namespace keyfit
