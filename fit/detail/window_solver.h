// The window solver: least squares, pushed towards minimax by Lawson's iteratively reweighted
// least squares, of a few Hermite keys over the samples of their spans. Steps 3 and 4 of the
// fitter (fit/fitter.cc) are built on it. Private to fit/.
#pragma once

#include <cstddef>
#include <vector>

namespace keyfit::detail {

inline constexpr int kMaxWindowKeys = 6;

// A key inside a window: value and slopes (per second), and the data's value and slope at it.
struct WindowKey {
  double time, v, in, out;
  double prior_v, prior_m;
};

// Solves for the free keys of a window of K keys (2 <= K <= kMaxWindowKeys) over samples
// [i0, i1], of which the first and/or last key may be held fixed. Free keys are lightly pulled
// towards the data's value and slope at them (weight `reg` per key, slopes times `h` seconds):
// that decides what few samples cannot, such as the two equal slopes of a span whose only sample
// is its middle, which otherwise drift without bound. With `broken`, a key's in and out slopes
// are free apart; otherwise they are one. Up to `iterations` rounds of reweighting; gives up early
// on a window still far over (1.5 times after the second round, less after each further one).
// Returns true, with the free keys updated, when every sample is within `tol`; false (keys
// unchanged) otherwise. Reusing one solver allocates nothing once its buffers have grown.
class WindowSolver {
 public:
  bool Solve(const double* t, const double* y, std::size_t i0, std::size_t i1, WindowKey* keys,
             int K, bool fixed_first, bool fixed_last, bool broken, double reg, double h,
             double tol, int iterations);

 private:
  // The rows of one span share its unknowns: col[p] is the unknown of control p, -1 when fixed.
  struct SpanRows {
    std::size_t begin, end;
    int col[4];
    int free;  // 4 when all four may be unknown; 0 or 2 when only col[free], col[free + 1] may be
  };
  // The largest |residual| of the unknowns x (nullptr when there are none), stopping after the
  // first span with one above `limit` (or NaN, which it returns). On the way, each weight becomes
  // itself (or 1, with unit_weights) times `scale` times its row's |residual|, and *weight (when it
  // does not stop) their sum, for Lawson's next round.
  double Residuals(const double* x, bool unit_weights, double scale, double limit, double* weight);

  std::vector<double> coef_[4], rhs_;  // the rows, column by column
  std::vector<SpanRows> spans_;
  std::vector<double> weight_;
};

}  // namespace keyfit::detail
