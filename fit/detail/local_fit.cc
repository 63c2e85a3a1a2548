#include "fit/detail/local_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "fit/detail/ceres_polish.h"
#include "fit/hermite.h"

namespace keyfit::detail {
namespace {

constexpr int kMaxWindowKeys = 6;
constexpr int kMaxUnknowns = 3 * kMaxWindowKeys;
using SmallMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxUnknowns, kMaxUnknowns>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxUnknowns, 1>;

// Solves A x = b for a symmetric positive definite N x N matrix by Cholesky, in place, with
// loops the compiler unrolls; false when A is not positive definite.
template <int N>
bool CholeskySolve(double (&A)[N][N], double (&b)[N]) {
  for (int j = 0; j < N; ++j) {
    double d = A[j][j];
    for (int k = 0; k < j; ++k) d -= A[j][k] * A[j][k];
    if (!(d > 0)) return false;
    const double l = std::sqrt(d), inv = 1.0 / l;
    A[j][j] = l;
    for (int i = j + 1; i < N; ++i) {
      double s = A[i][j];
      for (int k = 0; k < j; ++k) s -= A[i][k] * A[j][k];
      A[i][j] = s * inv;
    }
  }
  for (int i = 0; i < N; ++i) {  // L y = b
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= A[i][k] * b[k];
    b[i] = s / A[i][i];
  }
  for (int i = N - 1; i >= 0; --i) {  // L^T x = y
    double s = b[i];
    for (int k = i + 1; k < N; ++k) s -= A[k][i] * b[k];
    b[i] = s / A[i][i];
  }
  return true;
}

// A key inside a window: value and slopes (per second), and the data's value and slope at it.
struct WindowKey {
  double time, v, in, out;
  double prior_v, prior_m;
};

// Two doubles, for accumulating two rows at once (GCC and Clang vector extensions; SSE2 on
// any x86-64).
typedef double Pair __attribute__((vector_size(16)));
inline Pair LoadPair(const double* p) {
  Pair v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// The rows of one span share its unknowns: col[p] is the unknown of control p, -1 when fixed.
struct SpanRows {
  std::size_t begin, end;
  int col[4];
};

// Least squares, then Lawson's iteratively reweighted least squares towards the minimax
// solution, over a window of keys of which the first and/or last may be held fixed. Free keys
// are lightly pulled towards the data's value and slope at them (weight `reg` per key, slopes
// times `h` seconds): that decides what few samples cannot, such as the two equal slopes of a
// span whose only sample is its middle, which otherwise drift without bound.
class WindowSolver {
 public:
  bool Solve(const double* t, const double* y, std::size_t i0, std::size_t i1, WindowKey* keys,
             int K, bool fixed_first, bool fixed_last, bool broken, double reg, double h,
             double tol, int iterations) {
    const int per_key = broken ? 3 : 2;
    const int first_free = fixed_first ? 1 : 0;
    const int last_free = fixed_last ? K - 2 : K - 1;
    const int n = per_key * (last_free - first_free + 1);
    // which: 0 value, 1 in slope, 2 out slope.
    auto unknown = [&](int key, int which) {  // of a free key
      return per_key * (key - first_free) + (broken ? which : std::min(which, 1));
    };
    auto col = [&](int key, int which) {
      return key < first_free || key > last_free ? -1 : unknown(key, which);
    };
    for (auto& column : coef_) column.clear();
    rhs_.clear();
    spans_.clear();
    int s = -1;
    for (std::size_t i = i0; i <= i1 && i0 <= i1; ++i) {
      int span = s < 0 ? 0 : s;
      while (span + 2 < K && t[i] >= keys[span + 1].time) ++span;
      if (span != s) {
        if (!spans_.empty()) spans_.back().end = rhs_.size();
        spans_.push_back({rhs_.size(),
                          rhs_.size(),
                          {col(span, 0), col(span, 2), col(span + 1, 0), col(span + 1, 1)}});
        s = span;
      }
      const double dt = keys[s + 1].time - keys[s].time;
      const HermiteWeights hw = HermiteBasis((t[i] - keys[s].time) / dt);
      // This sample's row: f(t_i) = a . (v_s, out_s, v_s+1, in_s+1); the right-hand side is the
      // sample less what fixed keys contribute. Stored column by column.
      const double a[4] = {hw.h00, hw.h10 * dt, hw.h01, hw.h11 * dt};
      const double fixed[4] = {keys[s].v, keys[s].out, keys[s + 1].v, keys[s + 1].in};
      const int* c = spans_.back().col;
      double rhs = y[i];
      for (int p = 0; p < 4; ++p) {
        coef_[p].push_back(a[p]);
        if (c[p] < 0) rhs -= a[p] * fixed[p];
      }
      rhs_.push_back(rhs);
    }
    if (!spans_.empty()) spans_.back().end = rhs_.size();
    const std::size_t rows = rhs_.size();
    if (n <= 0) return MaxResidual(nullptr) <= tol;
    SmallVector prior(n), penalty(n);
    for (int k = first_free; k <= last_free; ++k) {
      for (int which = 0; which < 3; ++which) {
        prior[unknown(k, which)] = which == 0 ? keys[k].prior_v : keys[k].prior_m;
        penalty[unknown(k, which)] = which == 0 ? reg : reg * h * h;
      }
    }
    weight_.assign(rows, 1.0);
    SmallMatrix normal(n, n);
    SmallVector rhs(n), x(n);
    for (int iter = 0; iter < iterations; ++iter) {
      normal.setZero();
      rhs.setZero();
      for (const SpanRows& sp : spans_) {
        // Sum w a a^T and w a rhs over the span's rows, two rows at a time: a dense 4x4 in
        // registers, then scattered.
        const double* c0 = coef_[0].data();
        const double* c1 = coef_[1].data();
        const double* c2 = coef_[2].data();
        const double* c3 = coef_[3].data();
        const double* r = rhs_.data();
        const double* wt = weight_.data();
        Pair M00{}, M01{}, M02{}, M03{}, M11{}, M12{}, M13{}, M22{}, M23{}, M33{};
        Pair G0{}, G1{}, G2{}, G3{};
        std::size_t i = sp.begin;
        for (; i + 1 < sp.end; i += 2) {
          const Pair w = LoadPair(wt + i), b = LoadPair(r + i);
          const Pair x0 = LoadPair(c0 + i), x1 = LoadPair(c1 + i), x2 = LoadPair(c2 + i),
                     x3 = LoadPair(c3 + i);
          const Pair w0 = w * x0, w1 = w * x1, w2 = w * x2, w3 = w * x3;
          M00 += w0 * x0, M01 += w0 * x1, M02 += w0 * x2, M03 += w0 * x3;
          M11 += w1 * x1, M12 += w1 * x2, M13 += w1 * x3;
          M22 += w2 * x2, M23 += w2 * x3;
          M33 += w3 * x3;
          G0 += w0 * b, G1 += w1 * b, G2 += w2 * b, G3 += w3 * b;
        }
        double m00 = M00[0] + M00[1], m01 = M01[0] + M01[1], m02 = M02[0] + M02[1],
               m03 = M03[0] + M03[1], m11 = M11[0] + M11[1], m12 = M12[0] + M12[1],
               m13 = M13[0] + M13[1], m22 = M22[0] + M22[1], m23 = M23[0] + M23[1],
               m33 = M33[0] + M33[1], g0 = G0[0] + G0[1], g1 = G1[0] + G1[1], g2 = G2[0] + G2[1],
               g3 = G3[0] + G3[1];
        if (i < sp.end) {  // an odd row out
          const double w = wt[i];
          const double a0 = w * c0[i], a1 = w * c1[i], a2 = w * c2[i], a3 = w * c3[i];
          m00 += a0 * c0[i], m01 += a0 * c1[i], m02 += a0 * c2[i], m03 += a0 * c3[i];
          m11 += a1 * c1[i], m12 += a1 * c2[i], m13 += a1 * c3[i];
          m22 += a2 * c2[i], m23 += a2 * c3[i];
          m33 += a3 * c3[i];
          g0 += a0 * r[i], g1 += a1 * r[i], g2 += a2 * r[i], g3 += a3 * r[i];
        }
        const double m[4][4] = {
            {m00, m01, m02, m03}, {m01, m11, m12, m13}, {m02, m12, m22, m23}, {m03, m13, m23, m33}};
        const double g[4] = {g0, g1, g2, g3};
        for (int p = 0; p < 4; ++p) {
          const int cp = sp.col[p];
          if (cp < 0) continue;
          rhs[cp] += g[p];
          for (int q = 0; q < 4; ++q) {
            const int cq = sp.col[q];
            if (cq >= 0) normal(cp, cq) += m[p][q];
          }
        }
      }
      normal.diagonal() += penalty;
      rhs += penalty.cwiseProduct(prior);
      // The penalty makes the matrix positive definite: Cholesky, unrolled for the usual 6x6
      // (two free keys with broken tangents, three with one slope each).
      bool solved = false;
      if (n == 6) {
        double A[6][6], b[6];
        for (int i = 0; i < 6; ++i) {
          b[i] = rhs[i];
          for (int j = 0; j < 6; ++j) A[i][j] = normal(i, j);
        }
        solved = CholeskySolve(A, b);
        if (solved)
          for (int i = 0; i < 6; ++i) x[i] = b[i];
      }
      if (!solved) x = normal.llt().solve(rhs);
      const double worst = MaxResidual(x.data());
      if (worst <= tol) {
        for (int k = first_free; k <= last_free; ++k) {
          keys[k].v = x[unknown(k, 0)];
          keys[k].in = x[unknown(k, 1)];
          keys[k].out = x[unknown(k, 2)];
        }
        return true;
      }
      // A window still 1.5 times over after one reweighting does not come within tolerance in
      // the rounds left (measured on the mocap clips: 0.1% more keys than never giving up, half
      // the time).
      if (!std::isfinite(worst) || (iter >= 1 && worst > 1.5 * tol)) return false;
      // Lawson: w_i <- w_i |r_i| / sum_j w_j |r_j| (times the row count, to keep the scale).
      double sum = 0;
      for (std::size_t i = 0; i < rows; ++i) sum += (weight_[i] *= std::fabs(residual_[i]));
      if (!(sum > 0)) return false;
      const double scale = static_cast<double>(rows) / sum;
      for (double& w : weight_) w = std::max(w * scale, 1e-30);
    }
    return false;
  }

 private:
  // x: the unknowns (nullptr when there are none).
  double MaxResidual(const double* x) {
    residual_.resize(rhs_.size());
    double worst = 0;
    const double* c0 = coef_[0].data();
    const double* c1 = coef_[1].data();
    const double* c2 = coef_[2].data();
    const double* c3 = coef_[3].data();
    for (const SpanRows& sp : spans_) {
      double xs[4];
      for (int p = 0; p < 4; ++p) xs[p] = sp.col[p] >= 0 ? x[sp.col[p]] : 0.0;
      for (std::size_t i = sp.begin; i < sp.end; ++i) {
        const double e = c0[i] * xs[0] + c1[i] * xs[1] + c2[i] * xs[2] + c3[i] * xs[3] - rhs_[i];
        residual_[i] = e;
        worst = std::max(worst, std::fabs(e));
      }
    }
    return worst;
  }

  std::vector<double> coef_[4], rhs_;  // the rows, column by column
  std::vector<SpanRows> spans_;
  std::vector<double> weight_, residual_;
};

double FiniteDifferenceSlope(const double* t, const double* y, std::size_t i, std::size_t first,
                             std::size_t last) {
  if (first == last) return 0;
  const std::size_t a = i > first ? i - 1 : i;
  const std::size_t b = i < last ? i + 1 : i;
  return (y[b] - y[a]) / (t[b] - t[a]);
}

// The greedy fitter of one segment for a group of channels.
class SegmentFitter {
 public:
  SegmentFitter(const GroupSamples& s, std::size_t first, std::size_t last, double t0, double t1,
                const SegmentFitOptions& o)
      : s_(s),
        first_(first),
        last_(last),
        t0_(t0),
        t1_(t1),
        o_(o),
        G_(s.channels()),
        h_(last > first ? (s.t[last] - s.t[first]) / static_cast<double>(last - first) : 1.0),
        lookback_(std::clamp(o.lookback, 1, kMaxWindowKeys - 2)) {
    Reset();
  }

  SegmentKeys Run() {
    if (o_.dense) {
      KeyOnEverySample();
      return std::move(keys_);
    }
    AddKey(t0_, first_);
    for (std::size_t c = 0; c < G_; ++c) SetKey(c, 0, s_.y[c][first_], Fd(c, first_));
    PlaceForward();
    if (o_.remove_keys) RemoveKeys();
    if (o_.polish) Polish();
    if (!WithinTolerance()) KeyOnEverySample();
    return std::move(keys_);
  }

 private:
  void Reset() {
    keys_ = SegmentKeys();
    keys_.value.resize(G_);
    keys_.in_slope.resize(G_);
    keys_.out_slope.resize(G_);
    sample_.clear();
  }

  double Fd(std::size_t c, std::size_t i) const {
    return FiniteDifferenceSlope(s_.t, s_.y[c], i, first_, last_);
  }

  void AddKey(double time, std::size_t sample) {
    keys_.time.push_back(time);
    sample_.push_back(sample);
    for (std::size_t c = 0; c < G_; ++c) {
      keys_.value[c].push_back(0);
      keys_.in_slope[c].push_back(0);
      keys_.out_slope[c].push_back(0);
    }
  }

  void SetKey(std::size_t c, std::size_t k, double v, double slope) {
    keys_.value[c][k] = v;
    keys_.in_slope[c][k] = keys_.out_slope[c][k] = slope;
  }

  void EraseKey(std::size_t k) {
    const auto at = [k](auto& v) { v.erase(v.begin() + static_cast<long>(k)); };
    at(keys_.time);
    at(sample_);
    for (std::size_t c = 0; c < G_; ++c) {
      at(keys_.value[c]);
      at(keys_.in_slope[c]);
      at(keys_.out_slope[c]);
    }
  }

  // Key k of channel c as a window key.
  WindowKey Window(std::size_t c, std::size_t k) const {
    const std::size_t i = std::min(sample_[k], last_);
    return {keys_.time[k],         keys_.value[c][k], keys_.in_slope[c][k],
            keys_.out_slope[c][k], s_.y[c][i],        Fd(c, i)};
  }

  void Store(std::size_t c, std::size_t k, const WindowKey& w) {
    keys_.value[c][k] = w.v;
    keys_.in_slope[c][k] = w.in;
    keys_.out_slope[c][k] = w.out;
  }

  bool SolveWindow(std::size_t c, std::size_t i0, std::size_t i1, WindowKey* w, int K,
                   bool fixed_first, bool fixed_last) {
    return solver_.Solve(s_.t, s_.y[c], i0, i1, w, K, fixed_first, fixed_last, o_.broken_tangents,
                         o_.regularization, h_, s_.tol[c], o_.lawson_iterations);
  }

  double KeyTime(std::size_t sample) const { return sample == last_ ? t1_ : s_.t[sample]; }

  // Step 3, as a forward sweep: from the last key, the furthest sample that the next key can be
  // put on while every sample since the last fixed key stays within tolerance (galloping, then
  // bisection). The `lookback` keys before the new one move with it; keys before them stay.
  void PlaceForward() {
    std::size_t guess = 8;
    std::vector<WindowKey> best, trial;
    while (keys_.time.back() < t1_) {
      const std::size_t j = keys_.time.size() - 1;
      const std::size_t cur = sample_[j];
      if (cur >= last_) {  // only the end key at t1 > t[last] is left: no samples in its span
        AddKey(t1_, last_ + 1);
        for (std::size_t c = 0; c < G_; ++c) {
          const double slope = keys_.out_slope[c][j];
          SetKey(c, j + 1, keys_.value[c][j] + slope * (t1_ - keys_.time[j]), slope);
        }
        break;
      }
      const std::size_t back = std::min<std::size_t>(lookback_, j + 1);
      const std::size_t stride = back + 1;
      // The trivial step: a key on the next sample, through it; always within tolerance.
      std::size_t lo = cur + 1;
      best.resize(G_ * stride);
      for (std::size_t c = 0; c < G_; ++c) {
        for (std::size_t q = 0; q < back; ++q) best[c * stride + q] = Window(c, j + 1 - back + q);
        const double slope = Fd(c, lo);
        best[c * stride + back] = {s_.t[lo], s_.y[c][lo], slope, slope, s_.y[c][lo], slope};
      }
      bool on_sample = true;  // the trivial step puts its key on the sample, even the last one
      if (TryExtend(j, back, lo, &trial)) best.swap(trial), on_sample = false;
      std::size_t hi = last_ + 1;  // first candidate known to fail (last_ + 1: none yet)
      std::size_t step = guess;
      while (lo < last_) {
        const std::size_t c = std::min(cur + step, last_);
        step *= 2;
        if (c <= lo) continue;
        if (!TryExtend(j, back, c, &trial)) {
          hi = c;
          break;
        }
        lo = c;
        best.swap(trial);
        on_sample = false;
      }
      while (hi <= last_ && hi - lo > 1) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (TryExtend(j, back, mid, &trial)) {
          lo = mid;
          best.swap(trial);
          on_sample = false;
        } else {
          hi = mid;
        }
      }
      const double key_time = on_sample ? s_.t[lo] : KeyTime(lo);
      AddKey(key_time, key_time > s_.t[lo] ? last_ + 1 : lo);
      for (std::size_t c = 0; c < G_; ++c)
        for (std::size_t q = 0; q <= back; ++q) Store(c, j + 1 - back + q, best[c * stride + q]);
      guess = std::max<std::size_t>(2, lo - cur);
    }
  }

  // Keys j - back + 1 .. j and a new key on sample c free, the key before them (if any) fixed.
  bool TryExtend(std::size_t j, std::size_t back, std::size_t c, std::vector<WindowKey>* out) {
    const std::size_t lo_key = j + 1 - back;
    const bool has_prev = lo_key > 0;
    const std::size_t from = has_prev ? lo_key - 1 : lo_key;
    const std::size_t stride = back + 1;
    out->resize(G_ * stride);
    WindowKey w[kMaxWindowKeys];
    for (std::size_t ch = 0; ch < G_; ++ch) {
      int K = 0;
      for (std::size_t q = from; q <= j; ++q) w[K++] = Window(ch, q);
      const double slope = Fd(ch, c);
      w[K++] = {KeyTime(c), s_.y[ch][c], slope, slope, s_.y[ch][c], slope};
      if (!SolveWindow(ch, sample_[from], c, w, K, has_prev, false)) return false;
      std::copy(w + (has_prev ? 1 : 0), w + K, out->begin() + static_cast<long>(ch * stride));
    }
    return true;
  }

  // Step 4: drop a key when its neighbours, re-optimized with the keys beyond them fixed, keep
  // every sample of the window within tolerance.
  void RemoveKeys() {
    std::vector<WindowKey> sol(G_ * 2);
    std::size_t j = 1;
    while (j + 1 < keys_.time.size()) {
      const bool has_left = j >= 2, has_right = j + 2 < keys_.time.size();
      std::size_t ids[4];
      int K = 0;
      if (has_left) ids[K++] = j - 2;
      ids[K++] = j - 1;
      ids[K++] = j + 1;
      if (has_right) ids[K++] = j + 2;
      const std::size_t i0 = sample_[ids[0]];
      const std::size_t i1 = std::min(sample_[ids[K - 1]], last_);
      bool ok = true;
      for (std::size_t ch = 0; ch < G_ && ok; ++ch) {
        WindowKey w[4];
        for (int k = 0; k < K; ++k) w[k] = Window(ch, ids[k]);
        ok = SolveWindow(ch, i0, i1, w, K, has_left, has_right);
        sol[2 * ch] = w[has_left ? 1 : 0];
        sol[2 * ch + 1] = w[has_left ? 2 : 1];
      }
      if (!ok) {
        ++j;
        continue;
      }
      for (std::size_t ch = 0; ch < G_; ++ch) {
        Store(ch, j - 1, sol[2 * ch]);
        Store(ch, j + 1, sol[2 * ch + 1]);
      }
      EraseKey(j);
    }
  }

  // Step 5: every key's value and slopes of each channel jointly, with Ceres, by least squares.
  // The errors are linear in the parameters,
  // so the largest error is convex along the line from the current keys (within tolerance) to
  // Ceres' optimum: keep the furthest point of that line that is within tolerance.
  void Polish() {
    if (keys_.time.size() < 2) return;
    GroupSamples single;
    single.t = s_.t;
    for (std::size_t c = 0; c < G_; ++c) {
      CeresFitProblem p;
      p.t = s_.t;
      p.y = s_.y[c];
      p.first = first_;
      p.last = last_;
      p.key_times = keys_.time;
      p.tol = s_.tol[c];
      p.broken_tangents = o_.broken_tangents;
      p.max_iterations = o_.polish_iterations;
      SegmentKeys start, end, trial;
      start.time = end.time = trial.time = keys_.time;
      start.value = {keys_.value[c]};
      start.in_slope = {keys_.in_slope[c]};
      start.out_slope = {keys_.out_slope[c]};
      end = start;
      trial = start;
      if (!OptimizeWithCeres(p, &end.value[0], &end.in_slope[0], &end.out_slope[0])) continue;
      single.y = {s_.y[c]};
      single.tol = {s_.tol[c]};
      // Each error is linear along the line: e_i(alpha) = e0_i + alpha (e1_i - e0_i), so the
      // furthest alpha in [0, 1] with every |e_i| <= tol is a minimum over the samples.
      SegmentErrors(single, 0, first_, last_, start, &e0_);
      SegmentErrors(single, 0, first_, last_, end, &e1_);
      const double tol = s_.tol[c];
      double alpha = 1.0;
      for (std::size_t i = 0; i < e0_.size(); ++i) {
        const double d = e1_[i] - e0_[i];
        if (d > 0) alpha = std::min(alpha, (tol - e0_[i]) / d);
        if (d < 0) alpha = std::min(alpha, (-tol - e0_[i]) / d);
      }
      alpha = std::max(0.0, alpha * (1 - 1e-9));  // a hair inside, against rounding
      if (!(alpha > 0)) continue;
      for (std::size_t k = 0; k < keys_.time.size(); ++k) {
        auto mix = [&](const std::vector<std::vector<double>>& a,
                       const std::vector<std::vector<double>>& b) {
          return a[0][k] + alpha * (b[0][k] - a[0][k]);
        };
        trial.value[0][k] = mix(start.value, end.value);
        trial.in_slope[0][k] = mix(start.in_slope, end.in_slope);
        trial.out_slope[0][k] = mix(start.out_slope, end.out_slope);
      }
      if (!(SegmentMaxRatio(single, 0, first_, last_, trial) <= 1.0)) continue;
      keys_.value[c] = trial.value[0];
      keys_.in_slope[c] = trial.in_slope[0];
      keys_.out_slope[c] = trial.out_slope[0];
    }
  }

  bool WithinTolerance() const {
    for (std::size_t c = 0; c < G_; ++c)
      if (!(SegmentMaxRatio(s_, c, first_, last_, keys_) <= 1.0)) return false;
    return true;
  }

  // The promise's last resort: a key on every sample reproduces the data exactly.
  void KeyOnEverySample() {
    Reset();
    for (std::size_t i = first_; i <= last_; ++i) AddKey(s_.t[i], i);
    if (t1_ > s_.t[last_]) AddKey(t1_, last_ + 1);
    for (std::size_t c = 0; c < G_; ++c) {
      for (std::size_t i = first_; i <= last_; ++i) SetKey(c, i - first_, s_.y[c][i], Fd(c, i));
      if (t1_ > s_.t[last_]) SetKey(c, keys_.time.size() - 1, s_.y[c][last_], 0);
    }
  }

  const GroupSamples& s_;
  const std::size_t first_, last_;
  const double t0_, t1_;
  const SegmentFitOptions& o_;
  const std::size_t G_;
  const double h_;  // the mean sample interval, seconds
  const std::size_t lookback_;
  SegmentKeys keys_;
  std::vector<std::size_t> sample_;  // per key: its sample, or last_ + 1 for a key after them
  std::vector<double> e0_, e1_;      // per-sample errors, for the line search of step 5
  WindowSolver solver_;
};

}  // namespace

SegmentKeys FitSegment(const GroupSamples& samples, std::size_t first, std::size_t last, double t0,
                       double t1, const SegmentFitOptions& options) {
  return SegmentFitter(samples, first, last, t0, t1, options).Run();
}

void SegmentErrors(const GroupSamples& samples, std::size_t c, std::size_t first, std::size_t last,
                   const SegmentKeys& keys, std::vector<double>* errors) {
  const std::vector<double>& kt = keys.time;
  const std::vector<double>& v = keys.value[c];
  const std::vector<double>& in = keys.in_slope[c];
  const std::vector<double>& out = keys.out_slope[c];
  const double* t = samples.t;
  const double* y = samples.y[c];
  errors->resize(last + 1 - first);
  std::size_t s = 0;
  for (std::size_t i = first; i <= last; ++i) {
    double f;
    if (kt.size() == 1) {
      f = v[0];
    } else {
      while (s + 2 < kt.size() && t[i] >= kt[s + 1]) ++s;
      const double dt = kt[s + 1] - kt[s];
      const HermiteWeights h = HermiteBasis((t[i] - kt[s]) / dt);
      f = h.h00 * v[s] + h.h10 * dt * out[s] + h.h01 * v[s + 1] + h.h11 * dt * in[s + 1];
    }
    (*errors)[i - first] = f - y[i];
  }
}

double SegmentMaxRatio(const GroupSamples& samples, std::size_t c, std::size_t first,
                       std::size_t last, const SegmentKeys& keys) {
  std::vector<double> errors;
  SegmentErrors(samples, c, first, last, keys, &errors);
  double worst = 0;
  for (double e : errors) {
    const double r = std::fabs(e) / samples.tol[c];
    if (!(r <= worst)) worst = std::isnan(r) ? INFINITY : r;
  }
  return worst;
}

void SolveLeastSquaresClosedForm(const double* t, const double* y, std::size_t first,
                                 std::size_t last, const std::vector<double>& kt,
                                 std::vector<double>* value, std::vector<double>* slope) {
  const std::size_t K = kt.size();
  const Eigen::Index n = static_cast<Eigen::Index>(2 * K);
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  std::size_t s = 0;
  for (std::size_t i = first; i <= last; ++i) {
    while (s + 2 < K && t[i] >= kt[s + 1]) ++s;
    const double dt = kt[s + 1] - kt[s];
    const HermiteWeights h = HermiteBasis((t[i] - kt[s]) / dt);
    const double a[4] = {h.h00, h.h10 * dt, h.h01, h.h11 * dt};
    const Eigen::Index base = static_cast<Eigen::Index>(2 * s);
    for (int p = 0; p < 4; ++p) {
      rhs[base + p] += a[p] * y[i];
      for (int q = 0; q < 4; ++q) normal(base + p, base + q) += a[p] * a[q];
    }
  }
  const Eigen::VectorXd x = normal.ldlt().solve(rhs);
  value->resize(K);
  slope->resize(K);
  for (std::size_t k = 0; k < K; ++k) {
    (*value)[k] = x[static_cast<Eigen::Index>(2 * k)];
    (*slope)[k] = x[static_cast<Eigen::Index>(2 * k + 1)];
  }
}

}  // namespace keyfit::detail
