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

// How far over its tolerance a window may still be after round `iter` (from 0) of reweighting and
// go on. Lawson's rounds bring a window's worst residual down slowly and not always steadily; one
// still 1.5 times over after the second round, or 1.2 times after the fourth, very seldom comes
// within tolerance later. Measured on the shared BVH clips (2026-12-18): with this schedule and
// 16 rounds, 0.45% fewer keys than 1.5 from the second round on and 8 rounds, in the same time
// (the rounds saved on hopeless windows pay for the further rounds of close ones).
double GiveUpRatio(int iter) {
  constexpr double kRatio[] = {kNoLimit, 1.5, 1.3, 1.2, 1.15, 1.1, 1.05, 1.05, 1.03, 1.02};
  constexpr int kCount = sizeof kRatio / sizeof kRatio[0];
  return iter < kCount ? kRatio[iter] : 1.01;
}

constexpr int kMaxUnknowns = 3 * kMaxWindowKeys;

// Solves A x = b for a symmetric positive definite N x N matrix by LDL^T (no square roots, one
// division a column: the chain of dependent operations that bounds a small solve), with loops the
// compiler unrolls; x replaces b, and L D replaces A below its diagonal. False when A is not
// positive definite.
template <int N>
bool LdltSolve(double* KEYFIT_RESTRICT a, double* KEYFIT_RESTRICT b) {
  auto A = [a](int i, int j) -> double& { return a[i * N + j]; };
  double L[N][N], inv_d[N];
  for (int j = 0; j < N; ++j) {
    // A(j, k), k < j, holds W = L D; L[j][k] = W[j][k] / D[k].
    double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= A(j, k) * L[j][k];
    if (!(d > 0)) return false;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < N; ++i) {
      double w = A(i, j);
      for (int k = 0; k < j; ++k) w -= A(i, k) * L[j][k];
      A(i, j) = w;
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

// Solves the symmetric positive definite m x m system A x = b, of which only the lower triangle
// of A (row-major, m x m) is read: LdltSolve for the sizes windows have most, else Eigen's LLT. x
// replaces b; A is spent. False when A is not positive definite.
bool SolveSymmetric(int m, double* A, double* b) {
  switch (m) {
    case 4:
      return LdltSolve<4>(A, b);
    case 5:
      return LdltSolve<5>(A, b);
    case 6:
      return LdltSolve<6>(A, b);
    case 9:
      return LdltSolve<9>(A, b);
    default:
      break;
  }
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::LLT<Matrix> llt(Eigen::Map<const Matrix>(A, m, m));  // reads the lower triangle
  if (llt.info() != Eigen::Success) return false;
  Eigen::Map<Eigen::VectorXd> x(b, m);
  x = llt.solve(x).eval();
  return true;
}

// The rows of samples (t, y)[0, n) in a span that starts at t0 and lasts dt: f(t_r) = a . (v_s,
// out_s, v_s+1, in_s+1), stored column by column (a0 to a3), and the right-hand side b, the sample
// less what the fixed controls contribute (fixed[p] where col[p] < 0, in the order of p).
KEYFIT_CLONES_AVX2 void BuildRows(const double* KEYFIT_RESTRICT t, const double* KEYFIT_RESTRICT y,
                                  std::size_t n, double t0, double dt, const int* col,
                                  const double* fixed, double* KEYFIT_RESTRICT a0,
                                  double* KEYFIT_RESTRICT a1, double* KEYFIT_RESTRICT a2,
                                  double* KEYFIT_RESTRICT a3, double* KEYFIT_RESTRICT b) {
  for (std::size_t r = 0; r < n; ++r) {
    const auto a = HermiteRow((t[r] - t0) / dt, dt);
    a0[r] = a[0], a1[r] = a[1], a2[r] = a[2], a3[r] = a[3];
    b[r] = y[r];
  }
  double* const a_of[4] = {a0, a1, a2, a3};
  for (int p = 0; p < 4; ++p) {
    if (col[p] >= 0) continue;
    const double* KEYFIT_RESTRICT ap = a_of[p];
    const double f = fixed[p];
    for (std::size_t r = 0; r < n; ++r) b[r] -= ap[r] * f;
  }
}

// Four doubles, for four rows at once: GCC's and Clang's vector extensions (two SSE2 or NEON
// registers, or one AVX2 register in the AVX2 clone), or a struct doing the same arithmetic in the
// same order: every build gives the same sums.
#if KEYFIT_VECTOR_PAIR
typedef double Quad __attribute__((vector_size(32)));
#else
struct Quad {
  double v[4];  // no initializer: trivial, for memcpy; Quad q{} is zeros
  double operator[](int i) const { return v[i]; }
  Quad operator*(const Quad& o) const {
    return {{v[0] * o.v[0], v[1] * o.v[1], v[2] * o.v[2], v[3] * o.v[3]}};
  }
  Quad operator+(const Quad& o) const {
    return {{v[0] + o.v[0], v[1] + o.v[1], v[2] + o.v[2], v[3] + o.v[3]}};
  }
  Quad operator-(const Quad& o) const {
    return {{v[0] - o.v[0], v[1] - o.v[1], v[2] - o.v[2], v[3] - o.v[3]}};
  }
  Quad& operator+=(const Quad& o) { return *this = *this + o; }
};
#endif
#define KEYFIT_LOAD_QUAD(q, p) std::memcpy(&(q), (p), sizeof(Quad))
inline double Total(const Quad& q) { return (q[0] + q[1]) + (q[2] + q[3]); }

// Over rows [begin, end): out[0..9] = the upper triangle of sum w a a^T, row by row, out[10..13]
// = sum w a b, where a = (c0, c1, c2, c3)[i], b = r[i], w = wt[i] (1 without wt). Four rows at a
// time, then the rest one by one.
KEYFIT_CLONES_AVX2 void SumSpan(const double* KEYFIT_RESTRICT c0, const double* KEYFIT_RESTRICT c1,
                                const double* KEYFIT_RESTRICT c2, const double* KEYFIT_RESTRICT c3,
                                const double* KEYFIT_RESTRICT r, const double* KEYFIT_RESTRICT wt,
                                std::size_t begin, std::size_t end, double* out) {
  Quad M00{}, M01{}, M02{}, M03{}, M11{}, M12{}, M13{}, M22{}, M23{}, M33{};
  Quad G0{}, G1{}, G2{}, G3{};
  std::size_t i = begin;
  for (; i + 3 < end; i += 4) {
    Quad b, x0, x1, x2, x3;
    KEYFIT_LOAD_QUAD(b, r + i);
    KEYFIT_LOAD_QUAD(x0, c0 + i);
    KEYFIT_LOAD_QUAD(x1, c1 + i);
    KEYFIT_LOAD_QUAD(x2, c2 + i);
    KEYFIT_LOAD_QUAD(x3, c3 + i);
    Quad w0 = x0, w1 = x1, w2 = x2, w3 = x3;
    if (wt) {
      Quad w;
      KEYFIT_LOAD_QUAD(w, wt + i);
      w0 = w * x0, w1 = w * x1, w2 = w * x2, w3 = w * x3;
    }
    M00 += w0 * x0, M01 += w0 * x1, M02 += w0 * x2, M03 += w0 * x3;
    M11 += w1 * x1, M12 += w1 * x2, M13 += w1 * x3;
    M22 += w2 * x2, M23 += w2 * x3;
    M33 += w3 * x3;
    G0 += w0 * b, G1 += w1 * b, G2 += w2 * b, G3 += w3 * b;
  }
  double m[14] = {Total(M00), Total(M01), Total(M02), Total(M03), Total(M11),
                  Total(M12), Total(M13), Total(M22), Total(M23), Total(M33),
                  Total(G0),  Total(G1),  Total(G2),  Total(G3)};
  for (; i < end; ++i) {
    const double w = wt ? wt[i] : 1.0;
    const double a0 = w * c0[i], a1 = w * c1[i], a2 = w * c2[i], a3 = w * c3[i];
    m[0] += a0 * c0[i], m[1] += a0 * c1[i], m[2] += a0 * c2[i], m[3] += a0 * c3[i];
    m[4] += a1 * c1[i], m[5] += a1 * c2[i], m[6] += a1 * c3[i];
    m[7] += a2 * c2[i], m[8] += a2 * c3[i];
    m[9] += a3 * c3[i];
    m[10] += a0 * r[i], m[11] += a1 * r[i], m[12] += a2 * r[i], m[13] += a3 * r[i];
  }
  std::memcpy(out, m, sizeof m);
}

// SumSpan for a span of which only the controls of one key are unknown, p and p + 1 (0 and 1,
// or 2 and 3): the five sums they need (out[] where SumSpan puts them; the rest are not set),
// each in the same order as SumSpan, so with the same bits.
KEYFIT_CLONES_AVX2 void SumSpanPair(const double* KEYFIT_RESTRICT ca,
                                    const double* KEYFIT_RESTRICT cb,
                                    const double* KEYFIT_RESTRICT r,
                                    const double* KEYFIT_RESTRICT wt, std::size_t begin,
                                    std::size_t end, int p, double* out) {
  Quad Maa{}, Mab{}, Mbb{}, Ga{}, Gb{};
  std::size_t i = begin;
  for (; i + 3 < end; i += 4) {
    Quad b, xa, xb;
    KEYFIT_LOAD_QUAD(b, r + i);
    KEYFIT_LOAD_QUAD(xa, ca + i);
    KEYFIT_LOAD_QUAD(xb, cb + i);
    Quad wa = xa, wb = xb;
    if (wt) {
      Quad w;
      KEYFIT_LOAD_QUAD(w, wt + i);
      wa = w * xa, wb = w * xb;
    }
    Maa += wa * xa, Mab += wa * xb, Mbb += wb * xb;
    Ga += wa * b, Gb += wb * b;
  }
  double m[5] = {Total(Maa), Total(Mab), Total(Mbb), Total(Ga), Total(Gb)};
  for (; i < end; ++i) {
    const double w = wt ? wt[i] : 1.0;
    const double a = w * ca[i], b = w * cb[i];
    m[0] += a * ca[i], m[1] += a * cb[i], m[2] += b * cb[i];
    m[3] += a * r[i], m[4] += b * r[i];
  }
  // Where (p, p), (p, p + 1), (p + 1, p + 1), then the two right-hand sides, are in SumSpan's out.
  const int at[2][5] = {{0, 1, 4, 10, 11}, {7, 8, 9, 12, 13}};
  for (int k = 0; k < 5; ++k) out[at[p / 2][k]] = m[k];
}

// Lane by lane: |q|, the larger of two, and whether a lane is NaN.
#if KEYFIT_VECTOR_PAIR
typedef long long QuadBits __attribute__((vector_size(32)));
constexpr long long kMagnitudeBits = 0x7fffffffffffffffLL;  // all but the sign
#define KEYFIT_QUAD_ABS(q) ((Quad)((QuadBits)(q)&magnitude))
#define KEYFIT_QUAD_MAX(a, b) ((a) > (b) ? (a) : (b))
#define KEYFIT_QUAD_NAN(q) ((q) != (q))
// Lane by lane (std::sqrt, correctly rounded); one vector square root where errno is not set.
// (By pointer: a Quad returned by value would be passed differently in the AVX2 clone.)
inline void QuadSqrt(const Quad& q, Quad* s) {
  for (int l = 0; l < 4; ++l) (*s)[l] = std::sqrt(q[l]);
}
#define KEYFIT_SPLAT(v) \
  Quad { (v), (v), (v), (v) }
#define KEYFIT_QUAD4(a, b, c, d) \
  Quad { (a), (b), (c), (d) }
#else
struct QuadBits {
  bool v[4];
  bool operator[](int i) const { return v[i]; }
  QuadBits& operator|=(const QuadBits& o) {
    for (int i = 0; i < 4; ++i) v[i] = v[i] || o.v[i];
    return *this;
  }
};
inline Quad QuadAbs(const Quad& q) {
  return {{std::fabs(q[0]), std::fabs(q[1]), std::fabs(q[2]), std::fabs(q[3])}};
}
inline Quad QuadMax(const Quad& a, const Quad& b) {
  Quad m;
  for (int i = 0; i < 4; ++i) m.v[i] = a[i] > b[i] ? a[i] : b[i];
  return m;
}
inline QuadBits QuadNan(const Quad& q) {
  return {{q[0] != q[0], q[1] != q[1], q[2] != q[2], q[3] != q[3]}};
}
#define KEYFIT_QUAD_ABS(q) QuadAbs(q)
#define KEYFIT_QUAD_MAX(a, b) QuadMax(a, b)
#define KEYFIT_QUAD_NAN(q) QuadNan(q)
inline void QuadSqrt(const Quad& q, Quad* s) {
  for (int l = 0; l < 4; ++l) s->v[l] = std::sqrt(q[l]);
}
#define KEYFIT_SPLAT(v)    \
  Quad {                   \
    { (v), (v), (v), (v) } \
  }
#define KEYFIT_QUAD4(a, b, c, d) \
  Quad {                         \
    { (a), (b), (c), (d) }       \
  }
#endif

// Lawson's step for four rows whose residuals' lengths are `a`: each row's weight becomes `k`
// times itself (1 when unit) times its length, stored at wt and into *next; *worst and *nan take
// the largest length and whether one is NaN, lane by lane.
inline __attribute__((always_inline)) void Reweigh(const Quad& a, const Quad& k, bool unit,
                                                   double* KEYFIT_RESTRICT wt, Quad* next,
                                                   Quad* worst, QuadBits* nan) {
  Quad w = k;
  if (!unit) {
    KEYFIT_LOAD_QUAD(w, wt);
    w = w * k;
  }
  *next = w * a;
  std::memcpy(wt, next, sizeof *next);
  *worst = KEYFIT_QUAD_MAX(a, *worst);
  *nan |= KEYFIT_QUAD_NAN(a);
}

// The largest lane of `worst` (0 if none is larger), and whether a lane of `nan` is set.
inline __attribute__((always_inline)) void Lanes(const Quad& worst, const QuadBits& nan,
                                                 double* most, bool* any_nan) {
  *most = 0;
  *any_nan = false;
  for (int l = 0; l < 4; ++l) {
    *most = worst[l] > *most ? worst[l] : *most;
    *any_nan = *any_nan || nan[l];
  }
}

// Lawson's pass over the residuals of a span, e = a . x - b with only some columns of a multiplied
// in, as SpanRows::free says (`cols` 4: all four; 0: columns 0 and 1; 2: columns 2 and 3; the
// others' controls are fixed, their terms zero, left out): each row's weight becomes `scale` times
// itself (1 without wt) times |e|, their sum goes to *weight; returns the largest |e| (NaN if one
// is). Four rows at a time, then the rest one by one; every build in the same order, so with the
// same bits.
KEYFIT_CLONES_AVX2 double SpanPass(const double* KEYFIT_RESTRICT c0,
                                   const double* KEYFIT_RESTRICT c1,
                                   const double* KEYFIT_RESTRICT c2,
                                   const double* KEYFIT_RESTRICT c3,
                                   const double* KEYFIT_RESTRICT r, const double* xs, int cols,
                                   std::size_t begin, std::size_t end, double* KEYFIT_RESTRICT wt,
                                   bool unit, double scale, double* weight) {
  const Quad x0 = KEYFIT_SPLAT(xs[0]), x1 = KEYFIT_SPLAT(xs[1]), x2 = KEYFIT_SPLAT(xs[2]),
             x3 = KEYFIT_SPLAT(xs[3]), k = KEYFIT_SPLAT(scale);
  const bool left = cols != 2, right = cols != 0;  // columns 0, 1 and 2, 3 in
#if KEYFIT_VECTOR_PAIR
  const QuadBits magnitude = {kMagnitudeBits, kMagnitudeBits, kMagnitudeBits, kMagnitudeBits};
#endif
  Quad worst{}, total{};
  QuadBits nan{};
  std::size_t i = begin;
  for (; i + 3 < end; i += 4) {
    Quad b, a0, a1, a2, a3, e{};
    KEYFIT_LOAD_QUAD(b, r + i);
    if (left) {
      KEYFIT_LOAD_QUAD(a0, c0 + i);
      KEYFIT_LOAD_QUAD(a1, c1 + i);
      e = a0 * x0 + a1 * x1;
    }
    if (right) {
      KEYFIT_LOAD_QUAD(a2, c2 + i);
      KEYFIT_LOAD_QUAD(a3, c3 + i);
      e = left ? e + a2 * x2 + a3 * x3 : a2 * x2 + a3 * x3;
    }
    const Quad a = KEYFIT_QUAD_ABS(e - b);
    Quad next;
    Reweigh(a, k, unit, wt + i, &next, &worst, &nan);
    total += next;
  }
  double most, sum = Total(total);
  bool any_nan;
  Lanes(worst, nan, &most, &any_nan);
  for (; i < end; ++i) {
    double e = 0;
    if (left) e = c0[i] * xs[0] + c1[i] * xs[1];
    if (right) e = left ? e + c2[i] * xs[2] + c3[i] * xs[3] : c2[i] * xs[2] + c3[i] * xs[3];
    const double a = std::fabs(e - r[i]);
    const double w = (unit ? 1.0 : wt[i]) * scale;
    sum += (wt[i] = w * a);
    most = a > most ? a : most;
    any_nan = any_nan || a != a;
  }
  *weight += sum;
  return any_nan ? std::numeric_limits<double>::quiet_NaN() : most;
}

// SolveVector's pass over rows [begin, end) of a span for N components (1 to kMaxVector): row r's
// residual is the length of its components' residuals e_g = a . xs[g] - b_g (b_g = r + g *
// stride; a fixed control's xs is 0, its term in b), each row's weight becomes `scale` times itself
// (1 when unit) times that length, their sum goes to *weight; returns the largest length (NaN if
// one is). Four rows at a time (their four square roots one instruction where the CPU has it),
// then the rest one by one; each row's length, and the sum, the same in every build as one row at
// a time.
template <std::size_t N>
inline __attribute__((always_inline)) double VectorSpanPassN(
    const double* KEYFIT_RESTRICT c0, const double* KEYFIT_RESTRICT c1,
    const double* KEYFIT_RESTRICT c2, const double* KEYFIT_RESTRICT c3,
    const double* KEYFIT_RESTRICT r, std::size_t stride, const double (*xs)[4], std::size_t begin,
    std::size_t end, double* KEYFIT_RESTRICT wt, bool unit, double scale, double* weight) {
  Quad x[N][4];
  for (std::size_t g = 0; g < N; ++g)
    for (int p = 0; p < 4; ++p) x[g][p] = KEYFIT_SPLAT(xs[g][p]);
  const Quad k = KEYFIT_SPLAT(scale);
  Quad worst{};
  QuadBits nan{};
  double sum = 0;
  std::size_t i = begin;
  for (; i + 3 < end; i += 4) {
    Quad a0, a1, a2, a3, sq{};
    KEYFIT_LOAD_QUAD(a0, c0 + i);
    KEYFIT_LOAD_QUAD(a1, c1 + i);
    KEYFIT_LOAD_QUAD(a2, c2 + i);
    KEYFIT_LOAD_QUAD(a3, c3 + i);
    for (std::size_t g = 0; g < N; ++g) {
      Quad b;
      KEYFIT_LOAD_QUAD(b, r + g * stride + i);
      const Quad e = a0 * x[g][0] + a1 * x[g][1] + a2 * x[g][2] + a3 * x[g][3] - b;
      sq += e * e;
    }
    Quad a, next;
    QuadSqrt(sq, &a);
    Reweigh(a, k, unit, wt + i, &next, &worst, &nan);
    sum = (((sum + next[0]) + next[1]) + next[2]) + next[3];  // in the rows' order
  }
  double most;
  bool any_nan;
  Lanes(worst, nan, &most, &any_nan);
  for (; i < end; ++i) {
    double sq = 0;
    for (std::size_t g = 0; g < N; ++g) {
      const double e = c0[i] * xs[g][0] + c1[i] * xs[g][1] + c2[i] * xs[g][2] + c3[i] * xs[g][3] -
                       r[g * stride + i];
      sq += e * e;
    }
    const double a = std::sqrt(sq);
    const double w = (unit ? 1.0 : wt[i]) * scale;
    sum += (wt[i] = w * a);
    most = a > most ? a : most;
    any_nan = any_nan || a != a;
  }
  *weight += sum;
  return any_nan ? std::numeric_limits<double>::quiet_NaN() : most;
}

KEYFIT_CLONES_AVX2 double VectorSpanPass(const double* c0, const double* c1, const double* c2,
                                         const double* c3, const double* r, std::size_t stride,
                                         const double (*xs)[4], std::size_t n, std::size_t begin,
                                         std::size_t end, double* wt, bool unit, double scale,
                                         double* weight) {
  switch (n) {
    case 4:
      return VectorSpanPassN<4>(c0, c1, c2, c3, r, stride, xs, begin, end, wt, unit, scale, weight);
    case 3:
      return VectorSpanPassN<3>(c0, c1, c2, c3, r, stride, xs, begin, end, wt, unit, scale, weight);
    case 2:
      return VectorSpanPassN<2>(c0, c1, c2, c3, r, stride, xs, begin, end, wt, unit, scale, weight);
    default:
      return VectorSpanPassN<1>(c0, c1, c2, c3, r, stride, xs, begin, end, wt, unit, scale, weight);
  }
}
// NormalRhs's sums over rows [begin, end) for N components (1 to kMaxVector - 1): out[g][p] =
// sum over the rows of a_p w b_g (w = wt, or 1 without it; b_g = r + g * stride), each sum in
// the rows' order, the four of a component in the lanes of one Quad.
template <std::size_t N>
inline __attribute__((always_inline)) void RhsSumsN(
    const double* KEYFIT_RESTRICT c0, const double* KEYFIT_RESTRICT c1,
    const double* KEYFIT_RESTRICT c2, const double* KEYFIT_RESTRICT c3,
    const double* KEYFIT_RESTRICT r, std::size_t stride, const double* KEYFIT_RESTRICT wt,
    std::size_t begin, std::size_t end, double (*out)[4]) {
  Quad s[N];
  for (std::size_t g = 0; g < N; ++g) s[g] = KEYFIT_SPLAT(0.0);
  for (std::size_t i = begin; i < end; ++i) {
    const Quad a = KEYFIT_QUAD4(c0[i], c1[i], c2[i], c3[i]);
    for (std::size_t g = 0; g < N; ++g) {
      const double bg = r[g * stride + i];
      const double wb = wt ? wt[i] * bg : bg;
      s[g] += a * KEYFIT_SPLAT(wb);
    }
  }
  for (std::size_t g = 0; g < N; ++g) std::memcpy(out[g], &s[g], sizeof s[g]);
}

KEYFIT_CLONES_AVX2 void RhsSums(const double* c0, const double* c1, const double* c2,
                                const double* c3, const double* r, std::size_t stride,
                                const double* wt, std::size_t n, std::size_t begin, std::size_t end,
                                double (*out)[4]) {
  switch (n) {
    case 3:
      return RhsSumsN<3>(c0, c1, c2, c3, r, stride, wt, begin, end, out);
    case 2:
      return RhsSumsN<2>(c0, c1, c2, c3, r, stride, wt, begin, end, out);
    default:
      return RhsSumsN<1>(c0, c1, c2, c3, r, stride, wt, begin, end, out);
  }
}

#undef KEYFIT_LOAD_QUAD
#undef KEYFIT_QUAD_ABS
#undef KEYFIT_QUAD_MAX
#undef KEYFIT_QUAD_NAN
#undef KEYFIT_SPLAT
#undef KEYFIT_QUAD4

}  // namespace

int WindowSolver::Layout(const double* t, std::size_t i0, std::size_t i1, const WindowKey* keys,
                         int K, bool fixed_first, bool fixed_last, bool broken, double reg,
                         double h, std::size_t channels) {
  const int per_key = broken ? 3 : 2;
  const int first_free = fixed_first ? 1 : 0;
  const int last_free = fixed_last ? K - 2 : K - 1;
  n_ = per_key * (last_free - first_free + 1);
  // which: 0 value, 1 in slope, 2 out slope.
  auto unknown = [&](int key, int which) {  // of a free key
    return per_key * (key - first_free) + (broken ? which : std::min(which, 1));
  };
  auto col = [&](int key, int which) {
    return key < first_free || key > last_free ? -1 : unknown(key, which);
  };
  // The buffers only grow (what a resize would clear and refill is written over).
  rows_ = 0;
  spans_.clear();
  if (i0 <= i1) {
    ForEachSpan(
        t, i0, i1, static_cast<std::size_t>(K), [&](std::size_t k) { return keys[k].time; },
        [&](std::size_t span, std::size_t begin, std::size_t end) {
          const int s = static_cast<int>(span);
          const std::size_t row0 = rows_, count = end - begin;
          rows_ += count;
          spans_.push_back({row0,
                            row0 + count,
                            {col(s, 0), col(s, 2), col(s + 1, 0), col(s + 1, 1)},
                            4,
                            s,
                            begin});
          const int* c = spans_.back().col;
          if (c[0] < 0 && c[1] < 0 && c[2] >= 0 && c[3] >= 0) spans_.back().free = 2;
          if (c[0] >= 0 && c[1] >= 0 && c[2] < 0 && c[3] < 0) spans_.back().free = 0;
        });
  }
  if (rhs_.size() < rows_ * channels) {
    const std::size_t size = std::max(rows_ * channels, 2 * rhs_.size());
    for (auto& column : coef_) column.resize(size);
    for (auto* v : {&rhs_, &weight_}) v->resize(size);
  }
  // The unknowns no sample sees (a key's in slope with no span before it, its out slope with none
  // after it, with broken tangents) have only the penalty: they are their priors. The others are
  // solved for, numbered 0 .. m - 1 in order, and the spans' columns say those numbers.
  double penalty[kMaxUnknowns];
  for (int k = first_free; k <= last_free; ++k)
    for (int which = 0; which < 3; ++which) {
      const int u = unknown(k, which);
      key_of_[u] = k;
      which_of_[u] = which;
      penalty[u] = which == 0 ? reg : reg * h * h;
    }
  for (int u = 0; u < n_; ++u) index_[u] = -1;
  for (const SpanRows& sp : spans_)
    for (int c : sp.col)
      if (c >= 0) index_[c] = 0;
  int m = 0;
  for (int u = 0; u < n_; ++u)
    if (index_[u] == 0) index_[u] = m++;
  for (SpanRows& sp : spans_)
    for (int& c : sp.col)
      if (c >= 0) c = index_[c];
  for (int u = 0; u < n_; ++u)
    if (index_[u] >= 0) solved_penalty_[index_[u]] = penalty[u];
  return m;
}

void WindowSolver::Rows(const double* t, const double* y, const WindowKey* keys) {
  for (const SpanRows& sp : spans_) {
    const int s = sp.key;
    const double fixed[4] = {keys[s].v, keys[s].out, keys[s + 1].v, keys[s + 1].in};
    const std::size_t row0 = sp.begin, count = sp.end - sp.begin;
    BuildRows(t + sp.sample, y + sp.sample, count, keys[s].time, keys[s + 1].time - keys[s].time,
              sp.col, fixed, coef_[0].data() + row0, coef_[1].data() + row0, coef_[2].data() + row0,
              coef_[3].data() + row0, rhs_.data() + row0);
  }
}

double WindowSolver::Prior(const WindowKey* keys, int u) const {
  return which_of_[u] == 0 ? keys[key_of_[u]].prior_v : keys[key_of_[u]].prior_m;
}

void WindowSolver::Store(const double* x, int K, bool fixed_first, bool fixed_last, bool broken,
                         WindowKey* keys) const {
  const int per_key = broken ? 3 : 2;
  const int first_free = fixed_first ? 1 : 0;
  const int last_free = fixed_last ? K - 2 : K - 1;
  auto value = [&](int u) { return index_[u] >= 0 ? x[index_[u]] : Prior(keys, u); };
  for (int k = first_free; k <= last_free; ++k) {
    const int base = per_key * (k - first_free);
    keys[k].v = value(base);
    keys[k].in = value(base + 1);
    keys[k].out = value(base + (broken ? 2 : 1));
  }
}

void WindowSolver::Normal(int m, double scale, bool unit, double* A, double* x) const {
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j <= i; ++j) A[i * m + j] = 0;
    A[i * m + i] = solved_penalty_[i] / scale;
    x[i] = solved_penalty_[i] / scale * x[i];
  }
  for (const SpanRows& sp : spans_) {
    // Sum w a a^T and w a rhs over the span's rows (a dense 4x4), then scatter. The first
    // round's weights are all 1: the same sums without the multiplies by them.
    double sums[14];
    const double* wt = unit ? nullptr : weight_.data();
    const std::size_t b = sp.begin, e = sp.end;
    if (sp.free == 4) {
      SumSpan(coef_[0].data(), coef_[1].data(), coef_[2].data(), coef_[3].data(), rhs_.data(), wt,
              b, e, sums);
    } else {
      // A span next to a fixed key (its first or last): half the columns, a third of the sums.
      SumSpanPair(coef_[sp.free].data(), coef_[sp.free + 1].data(), rhs_.data(), wt, b, e, sp.free,
                  sums);
    }
    // Where entry (p, q) of the symmetric 4x4 is in `sums` (its upper triangle, row by row).
    constexpr int kUpper[4][4] = {{0, 1, 2, 3}, {1, 4, 5, 6}, {2, 5, 7, 8}, {3, 6, 8, 9}};
    for (int p = 0; p < 4; ++p) {
      const int cp = sp.col[p];
      if (cp < 0) continue;
      x[cp] += sums[10 + p];
      for (int q = 0; q < 4; ++q) {
        const int cq = sp.col[q];
        if (cq >= 0 && cq <= cp) A[cp * m + cq] += sums[kUpper[p][q]];
      }
    }
  }
}

bool WindowSolver::Solve(const double* t, const double* y, std::size_t i0, std::size_t i1,
                         WindowKey* keys, int K, bool fixed_first, bool fixed_last, bool broken,
                         double reg, double h, double tol, int iterations) {
  const int m = Layout(t, i0, i1, keys, K, fixed_first, fixed_last, broken, reg, h, 1);
  Rows(t, y, keys);
  if (n_ <= 0) {
    double weight;
    return Residuals(nullptr, true, 1, kNoLimit, &weight) <= tol;
  }
  double solved_prior[kMaxUnknowns];
  for (int u = 0; u < n_; ++u)
    if (index_[u] >= 0) solved_prior[index_[u]] = Prior(keys, u);
  // Round iter's weights are `scale` times those stored (all 1 in the first round): scaled to
  // sum to the row count without a pass over the rows to do it; the same as the penalty divided
  // by `scale` with the sums as they are.
  double scale = 1;
  double A[kMaxUnknowns * kMaxUnknowns], x[kMaxUnknowns];
  for (int iter = 0; iter < iterations; ++iter) {
    // The lower triangle of the normal matrix (all SolveSymmetric reads), and the right-hand side.
    std::copy(solved_prior, solved_prior + m, x);
    Normal(m, scale, iter == 0, A, x);
    // The penalty makes the matrix positive definite.
    if (!SolveSymmetric(m, A, x)) return false;
    // A window still GiveUpRatio(iter) times over its tolerance does not come within it in the
    // rounds left: the residuals stop at the first sample that says so.
    double weight = 0;
    const double worst = Residuals(x, iter == 0, scale, GiveUpRatio(iter) * tol, &weight);
    if (worst <= tol) {
      Store(x, K, fixed_first, fixed_last, broken, keys);
      return true;
    }
    if (!std::isfinite(worst) || worst > GiveUpRatio(iter) * tol) return false;
    // Lawson: w_i <- w_i |r_i| / sum_j w_j |r_j| (times the row count, to keep the scale);
    // Residuals left w_i |r_i| in the weights and their sum.
    if (!(weight > 0)) return false;
    scale = static_cast<double>(rows_) / weight;
  }
  return false;
}

bool WindowSolver::SolveVector(const double* t, const double* const* y, std::size_t G,
                               std::size_t i0, std::size_t i1, WindowKey* const* keys, int K,
                               bool fixed_first, bool fixed_last, bool broken, double reg, double h,
                               double tol, int iterations) {
  if (G == 0 || G > kMaxVector) return false;  // FitClip refuses such vectors before
  const int m = Layout(t, i0, i1, keys[0], K, fixed_first, fixed_last, broken, reg, h, G);
  // One set of rows (the same times and key times for every component); component g's
  // right-hand side at rows g * rows_ on, less what its own fixed controls contribute.
  Rows(t, y[0], keys[0]);
  for (std::size_t g = 1; g < G; ++g) {
    for (const SpanRows& sp : spans_) {
      const WindowKey* k = keys[g];
      const double fixed[4] = {k[sp.key].v, k[sp.key].out, k[sp.key + 1].v, k[sp.key + 1].in};
      double* KEYFIT_RESTRICT b = rhs_.data() + g * rows_;
      const double* KEYFIT_RESTRICT yg = y[g] + sp.sample - sp.begin;
      for (std::size_t r = sp.begin; r < sp.end; ++r) b[r] = yg[r];
      for (int p = 0; p < 4; ++p) {
        if (sp.col[p] >= 0) continue;
        const double* KEYFIT_RESTRICT a = coef_[static_cast<std::size_t>(p)].data();
        for (std::size_t r = sp.begin; r < sp.end; ++r) b[r] -= a[r] * fixed[p];
      }
    }
  }
  const std::size_t stride = static_cast<std::size_t>(std::max(m, 1));
  std::vector<double>& x = vector_x_;
  x.assign(G * stride, 0.0);
  double scale = 1;
  double A[kMaxUnknowns * kMaxUnknowns];
  for (int iter = 0; iter < iterations; ++iter) {
    if (m > 0) {
      // The normal matrix, the same for every component, and each one's right-hand side.
      for (std::size_t g = 0; g < G; ++g) {
        double* xg = x.data() + g * stride;
        for (int u = 0; u < n_; ++u)
          if (index_[u] >= 0) xg[index_[u]] = Prior(keys[g], u);
      }
      Normal(m, scale, iter == 0, A, x.data());
      NormalRhs(m, scale, iter == 0, G, x.data() + stride, stride);
      if (!FactorSolve(m, A, x.data(), G, stride)) return false;
    }
    // The residual of a row is the length of the vector of its components' residuals.
    double worst = 0, total = 0;
    const double limit = GiveUpRatio(iter) * tol;
    bool stop = false;
    for (const SpanRows& sp : spans_) {
      double xs[kMaxVector][4];
      for (std::size_t g = 0; g < G; ++g)
        for (int p = 0; p < 4; ++p)
          xs[g][p] = sp.col[p] >= 0 ? x[g * stride + static_cast<std::size_t>(sp.col[p])] : 0.0;
      const double most = VectorSpanPass(coef_[0].data(), coef_[1].data(), coef_[2].data(),
                                         coef_[3].data(), rhs_.data(), rows_, xs, G, sp.begin,
                                         sp.end, weight_.data(), iter == 0, scale, &total);
      if (!(most <= worst)) {
        worst = most;
        if (!(most <= limit)) {
          stop = true;
          break;
        }
      }
    }
    if (!stop && worst <= tol) {
      for (std::size_t g = 0; g < G; ++g)
        Store(x.data() + g * stride, K, fixed_first, fixed_last, broken, keys[g]);
      return true;
    }
    if (m == 0 || !std::isfinite(worst) || worst > limit) return false;
    if (!(total > 0)) return false;
    scale = static_cast<double>(rows_) / total;
  }
  return false;
}

void WindowSolver::NormalRhs(int m, double scale, bool unit, std::size_t G, double* x,
                             std::size_t stride) const {
  if (G < 2) return;
  const std::size_t n = G - 1;
  for (std::size_t g = 0; g < n; ++g)
    for (int i = 0; i < m; ++i) x[g * stride + i] = solved_penalty_[i] / scale * x[g * stride + i];
  for (const SpanRows& sp : spans_) {
    // Each component's four sums, in one pass over the rows (a fixed control's is not used).
    double sums[kMaxVector - 1][4];
    RhsSums(coef_[0].data(), coef_[1].data(), coef_[2].data(), coef_[3].data(), rhs_.data() + rows_,
            rows_, unit ? nullptr : weight_.data(), n, sp.begin, sp.end, sums);
    for (std::size_t g = 0; g < n; ++g)
      for (int p = 0; p < 4; ++p)
        if (sp.col[p] >= 0) x[g * stride + static_cast<std::size_t>(sp.col[p])] += sums[g][p];
  }
}

namespace {

// LDL^T of the N x N lower triangle of A (as LdltSolve), then each of G right-hand sides (x + g *
// stride) through it. N at compile time for the sizes windows have most (the loops unrolled).
template <int N>
bool FactorSolveN(int m, double* KEYFIT_RESTRICT A, double* KEYFIT_RESTRICT x, std::size_t G,
                  std::size_t stride) {
  const int n = N > 0 ? N : m;
  double L[kMaxUnknowns][kMaxUnknowns], inv_d[kMaxUnknowns];
  for (int j = 0; j < n; ++j) {
    double d = A[j * n + j];
    for (int k = 0; k < j; ++k) d -= A[j * n + k] * L[j][k];
    if (!(d > 0)) return false;
    inv_d[j] = 1.0 / d;
    for (int i = j + 1; i < n; ++i) {
      double w = A[i * n + j];
      for (int k = 0; k < j; ++k) w -= A[i * n + k] * L[j][k];
      A[i * n + j] = w;
      L[i][j] = w * inv_d[j];
    }
  }
  for (std::size_t g = 0; g < G; ++g) {
    double* b = x + g * stride;
    for (int i = 0; i < n; ++i) {
      double s = b[i];
      for (int k = 0; k < i; ++k) s -= L[i][k] * b[k];
      b[i] = s;
    }
    for (int i = 0; i < n; ++i) b[i] *= inv_d[i];
    for (int i = n - 1; i >= 0; --i) {
      double s = b[i];
      for (int k = i + 1; k < n; ++k) s -= L[k][i] * b[k];
      b[i] = s;
    }
  }
  return true;
}

}  // namespace

bool WindowSolver::FactorSolve(int m, double* A, double* x, std::size_t G, std::size_t stride) {
  switch (m) {
    case 4:
      return FactorSolveN<4>(m, A, x, G, stride);
    case 5:
      return FactorSolveN<5>(m, A, x, G, stride);
    case 6:
      return FactorSolveN<6>(m, A, x, G, stride);
    default:
      return FactorSolveN<0>(m, A, x, G, stride);
  }
}

double WindowSolver::Residuals(const double* x, bool unit_weights, double scale, double limit,
                               double* weight) {
  double worst = 0, total = 0;
  for (const SpanRows& sp : spans_) {
    double xs[4];
    for (int p = 0; p < 4; ++p) xs[p] = sp.col[p] >= 0 ? x[sp.col[p]] : 0.0;
    const double most =
        SpanPass(coef_[0].data(), coef_[1].data(), coef_[2].data(), coef_[3].data(), rhs_.data(),
                 xs, sp.free, sp.begin, sp.end, weight_.data(), unit_weights, scale, &total);
    // Not std::max, which passes a NaN over: a NaN residual makes the worst NaN, and ends it.
    if (!(most <= worst)) {
      worst = most;
      if (!(most <= limit)) return most;
    }
  }
  *weight = total;
  return worst;
}

}  // namespace keyfit::detail
