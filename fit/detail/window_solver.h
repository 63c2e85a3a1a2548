// The window solver: least squares, pushed towards minimax by Lawson's iteratively reweighted
// least squares, of a few Hermite keys over the samples of their spans. Steps 3 and 4 of the
// fitter (fit/fitter.cc) are built on it. Private to fit/.
#pragma once

#include <cstddef>
#include <vector>

namespace keyfit::detail {

inline constexpr int kMaxWindowKeys = 6;
inline constexpr std::size_t kMaxVector = 4;  // SolveVector's components, at most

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

  // Solve for a vector of G <= kMaxVector channels (the components of a quaternion) over the same
  // samples and key times: y[g] and keys[g] per component, the fixed and free keys alike for all of
  // them. Each sample's residual is the length of the vector of its components' residuals: Lawson's
  // weights, shared by the components, push the largest length towards its minimum, and the
  // window is within when every sample's length is within `tol`.
  bool SolveVector(const double* t, const double* const* y, std::size_t G, std::size_t i0,
                   std::size_t i1, WindowKey* const* keys, int K, bool fixed_first, bool fixed_last,
                   bool broken, double reg, double h, double tol, int iterations);

 private:
  // The rows of one span share its unknowns: col[p] is the unknown of control p, -1 when fixed.
  struct SpanRows {
    std::size_t begin, end;
    int col[4];
    int free;  // 4 when all four may be unknown; 0 or 2 when only col[free], col[free + 1] may be
    int key;   // the span's first key
    std::size_t sample;  // its first sample
  };
  // The spans of the window (spans_, rows_) and its unknowns: which are solved for (index_, -1
  // for those no sample sees) with their penalties, for `channels` channels' rows; returns how
  // many are solved for.
  int Layout(const double* t, std::size_t i0, std::size_t i1, const WindowKey* keys, int K,
             bool fixed_first, bool fixed_last, bool broken, double reg, double h,
             std::size_t channels);
  // The rows of one channel's samples y (its keys for the fixed controls).
  void Rows(const double* t, const double* y, const WindowKey* keys);
  // The prior of unknown u for the keys of one channel.
  double Prior(const WindowKey* keys, int u) const;
  // The lower triangle of the normal matrix into A (m x m) and the right-hand side into x, which
  // holds the priors of the solved unknowns on entry (unit: all weights 1).
  void Normal(int m, double scale, bool unit, double* A, double* x) const;
  // Normal's right-hand side alone for components 1 to G - 1 of SolveVector (x + (g - 1) * stride
  // for component g, its rows at g * rows_; the rows' columns and weights component 0's).
  void NormalRhs(int m, double scale, bool unit, std::size_t G, double* x,
                 std::size_t stride) const;
  // Solves A x_g = b_g for G right-hand sides (x + g * stride, replaced by the solutions) with one
  // factorization of A (m x m, its lower triangle read; spent). False unless positive definite.
  static bool FactorSolve(int m, double* A, double* x, std::size_t G, std::size_t stride);
  // The free keys from the solved unknowns x (the others at their priors).
  void Store(const double* x, int K, bool fixed_first, bool fixed_last, bool broken,
             WindowKey* keys) const;
  // The largest |residual| of the unknowns x (nullptr when there are none), stopping after the
  // first span with one above `limit` (or NaN, which it returns). On the way, each weight becomes
  // itself (or 1, with unit_weights) times `scale` times its row's |residual|, and *weight (when it
  // does not stop) their sum, for Lawson's next round.
  double Residuals(const double* x, bool unit_weights, double scale, double limit, double* weight);

  std::vector<double> coef_[4], rhs_;  // the rows, column by column
  std::vector<SpanRows> spans_;
  std::vector<double> weight_;
  std::vector<double> vector_x_;  // SolveVector's unknowns, component by component
  std::size_t rows_ = 0;
  int n_ = 0;  // the free keys' unknowns, seen or not
  int index_[kMaxWindowKeys * 3], key_of_[kMaxWindowKeys * 3], which_of_[kMaxWindowKeys * 3];
  double solved_penalty_[kMaxWindowKeys * 3];
};

}  // namespace keyfit::detail
