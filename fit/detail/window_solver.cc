#include "fit/detail/window_solver.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "fit/detail/segment.h"
#include "runtime/detail/portable.h"
#include "runtime/hermite.h"

namespace keyfit::detail {
namespace {

constexpr double kNoLimit = std::numeric_limits<double>::infinity();

constexpr int kMaxUnknowns = 3 * kMaxWindowKeys;
using SmallMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxUnknowns, kMaxUnknowns>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxUnknowns, 1>;

// Solves A x = b for a symmetric positive definite N x N matrix by LDL^T (no square roots, one
// division a column: the chain of dependent operations that bounds a small solve), in place,
// with loops the compiler unrolls; false when A is not positive definite. A's lower triangle is
// overwritten with L D (below the diagonal) and D.
template <int N>
bool LdltSolve(double (&A)[N][N], double (&b)[N]) {
  double L[N][N], inv_d[N];
  for (int j = 0; j < N; ++j) {
    // A[j][k], k < j, holds W = L D; L[j][k] = W[j][k] / D[k].
    double d = A[j][j];
    for (int k = 0; k < j; ++k) d -= A[j][k] * L[j][k];
    if (!(d > 0)) return false;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < N; ++i) {
      double w = A[i][j];
      for (int k = 0; k < j; ++k) w -= A[i][k] * L[j][k];
      A[i][j] = w;
      L[i][j] = w * inv_d[j];
    }
  }
  for (int i = 0; i < N; ++i) {  // L z = b (unit diagonal)
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= L[i][k] * b[k];
    b[i] = s;
  }
  for (int i = 0; i < N; ++i) b[i] *= inv_d[i];  // D y = z
  for (int i = N - 1; i >= 0; --i) {             // L^T x = y
    double s = b[i];
    for (int k = i + 1; k < N; ++k) s -= L[k][i] * b[k];
    b[i] = s;
  }
  return true;
}

// LdltSolve for the sizes windows have most (2 or 3 free keys of 2 or 3 unknowns); false for
// another size, or a matrix that is not positive definite.
template <int N>
bool SolveSmall(const SmallMatrix& normal, const SmallVector& rhs, SmallVector* x) {
  double A[N][N], b[N];
  for (int i = 0; i < N; ++i) {
    b[i] = rhs[i];
    for (int j = 0; j < N; ++j) A[i][j] = normal(i, j);
  }
  if (!LdltSolve(A, b)) return false;
  for (int i = 0; i < N; ++i) (*x)[i] = b[i];
  return true;
}

// Two doubles, for accumulating two rows at once: GCC's and Clang's vector extensions (SSE2 on
// any x86-64, NEON on aarch64), or a struct doing the same arithmetic in the same order.
#if KEYFIT_VECTOR_PAIR
typedef double Pair __attribute__((vector_size(16)));
#else
struct Pair {
  double v[2] = {0, 0};
  double operator[](int i) const { return v[i]; }
  Pair operator*(const Pair& o) const { return {{v[0] * o.v[0], v[1] * o.v[1]}}; }
  Pair& operator+=(const Pair& o) {
    v[0] += o.v[0], v[1] += o.v[1];
    return *this;
  }
};
#endif
inline Pair LoadPair(const double* p) {
  Pair v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

bool WindowSolver::Solve(const double* t, const double* y, std::size_t i0, std::size_t i1,
                         WindowKey* keys, int K, bool fixed_first, bool fixed_last, bool broken,
                         double reg, double h, double tol, int iterations) {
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
  if (i0 <= i1) {
    ForEachSpan(
        t, i0, i1, static_cast<std::size_t>(K), [&](std::size_t k) { return keys[k].time; },
        [&](std::size_t span, std::size_t begin, std::size_t end) {
          const int s = static_cast<int>(span);
          const std::size_t row0 = rhs_.size(), count = end - begin;
          spans_.push_back(
              {row0, row0 + count, {col(s, 0), col(s, 2), col(s + 1, 0), col(s + 1, 1)}});
          const int* c = spans_.back().col;
          const double dt = keys[s + 1].time - keys[s].time;
          const double fixed[4] = {keys[s].v, keys[s].out, keys[s + 1].v, keys[s + 1].in};
          for (auto& column : coef_) column.resize(row0 + count);
          rhs_.resize(row0 + count);
          double* KEYFIT_RESTRICT a0 = coef_[0].data() + row0;
          double* KEYFIT_RESTRICT a1 = coef_[1].data() + row0;
          double* KEYFIT_RESTRICT a2 = coef_[2].data() + row0;
          double* KEYFIT_RESTRICT a3 = coef_[3].data() + row0;
          double* KEYFIT_RESTRICT b = rhs_.data() + row0;
          for (std::size_t r = 0; r < count; ++r) {
            // This sample's row: f(t_i) = a . (v_s, out_s, v_s+1, in_s+1); the right-hand side
            // is the sample less what fixed keys contribute. Stored column by column.
            const std::size_t i = begin + r;
            const auto a = HermiteRow((t[i] - keys[s].time) / dt, dt);
            a0[r] = a[0], a1[r] = a[1], a2[r] = a[2], a3[r] = a[3];
            double rhs = y[i];
            for (int p = 0; p < 4; ++p)
              if (c[p] < 0) rhs -= a[p] * fixed[p];
            b[r] = rhs;
          }
        });
  }
  const std::size_t rows = rhs_.size();
  if (n <= 0) {
    double sum;
    weight_.resize(rows);
    return Residuals(nullptr, true, kNoLimit, &sum) <= tol;
  }
  SmallVector prior(n), penalty(n);
  for (int k = first_free; k <= last_free; ++k) {
    for (int which = 0; which < 3; ++which) {
      prior[unknown(k, which)] = which == 0 ? keys[k].prior_v : keys[k].prior_m;
      penalty[unknown(k, which)] = which == 0 ? reg : reg * h * h;
    }
  }
  weight_.resize(rows);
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
      // The first round's weights are all 1: the same sums without the multiplies by them.
      if (iter == 0) {
        for (; i + 1 < sp.end; i += 2) {
          const Pair b = LoadPair(r + i);
          const Pair x0 = LoadPair(c0 + i), x1 = LoadPair(c1 + i), x2 = LoadPair(c2 + i),
                     x3 = LoadPair(c3 + i);
          M00 += x0 * x0, M01 += x0 * x1, M02 += x0 * x2, M03 += x0 * x3;
          M11 += x1 * x1, M12 += x1 * x2, M13 += x1 * x3;
          M22 += x2 * x2, M23 += x2 * x3;
          M33 += x3 * x3;
          G0 += x0 * b, G1 += x1 * b, G2 += x2 * b, G3 += x3 * b;
        }
      } else {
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
      }
      double m00 = M00[0] + M00[1], m01 = M01[0] + M01[1], m02 = M02[0] + M02[1],
             m03 = M03[0] + M03[1], m11 = M11[0] + M11[1], m12 = M12[0] + M12[1],
             m13 = M13[0] + M13[1], m22 = M22[0] + M22[1], m23 = M23[0] + M23[1],
             m33 = M33[0] + M33[1], g0 = G0[0] + G0[1], g1 = G1[0] + G1[1], g2 = G2[0] + G2[1],
             g3 = G3[0] + G3[1];
      if (i < sp.end) {  // an odd row out
        const double w = iter == 0 ? 1.0 : wt[i];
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
    // The penalty makes the matrix positive definite: LDL^T, unrolled for the usual sizes.
    bool solved = n == 6 ? SolveSmall<6>(normal, rhs, &x)
                  : n == 4 ? SolveSmall<4>(normal, rhs, &x)
                  : n == 9 ? SolveSmall<9>(normal, rhs, &x)
                           : false;
    if (!solved) x = normal.llt().solve(rhs);
    // From the second round on, a window 1.5 times over does not come within tolerance in the
    // rounds left (measured on the mocap clips: 0.1% more keys than never giving up, half the
    // time): the residuals stop at the first sample that says so.
    double sum = 0;
    const double worst = Residuals(x.data(), iter == 0, iter >= 1 ? 1.5 * tol : kNoLimit, &sum);
    if (worst <= tol) {
      for (int k = first_free; k <= last_free; ++k) {
        keys[k].v = x[unknown(k, 0)];
        keys[k].in = x[unknown(k, 1)];
        keys[k].out = x[unknown(k, 2)];
      }
      return true;
    }
    if (!std::isfinite(worst) || (iter >= 1 && worst > 1.5 * tol)) return false;
    // Lawson: w_i <- w_i |r_i| / sum_j w_j |r_j| (times the row count, to keep the scale);
    // Residuals left w_i |r_i| in the weights and their sum.
    if (!(sum > 0)) return false;
    const double scale = static_cast<double>(rows) / sum;
    for (double& w : weight_) w = std::max(w * scale, 1e-30);
  }
  return false;
}

double WindowSolver::Residuals(const double* x, bool unit_weights, double limit, double* sum) {
  double worst = 0, total = 0;
  const double* c0 = coef_[0].data();
  const double* c1 = coef_[1].data();
  const double* c2 = coef_[2].data();
  const double* c3 = coef_[3].data();
  const double* b = rhs_.data();
  double* w = weight_.data();
  for (const SpanRows& sp : spans_) {
    double xs[4];
    for (int p = 0; p < 4; ++p) xs[p] = sp.col[p] >= 0 ? x[sp.col[p]] : 0.0;
    for (std::size_t i = sp.begin; i < sp.end; ++i) {
      const double e = c0[i] * xs[0] + c1[i] * xs[1] + c2[i] * xs[2] + c3[i] * xs[3] - b[i];
      const double a = std::fabs(e);
      // Not std::max, which passes a NaN over: a NaN residual makes the worst NaN, and ends it.
      if (!(a <= worst)) {
        worst = a;
        if (!(a <= limit)) return a;
      }
      total += (w[i] = (unit_weights ? 1.0 : w[i]) * a);
    }
  }
  *sum = total;
  return worst;
}

}  // namespace keyfit::detail
