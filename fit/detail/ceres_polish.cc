#include "fit/detail/ceres_polish.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "runtime/hermite.h"

namespace keyfit::detail {
namespace {

// Householder QR in place of an n x `cols` matrix (n >= 5, cols >= 5) stored column by column, as
// far as its first four columns: afterwards its top four rows are those of the upper triangle R of
// Q R = the matrix (what is below them is left undefined). Each column from the fifth on sees the
// same reflections, in the same order, whatever the others are.
void HouseholderTriangulate(std::size_t n, std::size_t cols, double* m) {
  for (std::size_t j = 0; j < 4; ++j) {
    double* v = m + j * n;
    double norm2 = 0;
    for (std::size_t i = j; i < n; ++i) norm2 += v[i] * v[i];
    if (norm2 == 0) continue;
    // The reflector that sends column j below row j - 1 to (alpha, 0, ..., 0): I - 2 u u^T / |u|^2
    // with u = v - alpha e_j, alpha = -sign(v_j) |v| so that v_j - alpha does not cancel.
    const double norm = std::sqrt(norm2);
    const double alpha = v[j] > 0 ? -norm : norm;
    const double vj = v[j];
    v[j] = vj - alpha;
    const double u2 = norm2 - vj * vj + v[j] * v[j];
    for (std::size_t k = j + 1; k < cols; ++k) {
      double* col = m + k * n;
      double dot = 0;
      for (std::size_t i = j; i < n; ++i) dot += v[i] * col[i];
      const double f = 2 * dot / u2;
      for (std::size_t i = j; i < n; ++i) col[i] -= f * v[i];
    }
    v[j] = alpha;
  }
}

// The residuals of the samples of one span: r_i = (f(t_i) - y_i) / tol. The span reads two
// parameter blocks, one per key: (value, slope), or (value, in slope, out slope) with broken
// tangents, of which it uses the left key's out slope and the right key's in slope. Linear in
// them; the Jacobian is analytic.
// One row of a span's least squares: the Hermite controls' coefficients and the sample.
struct Row {
  std::array<double, 4> a;
  double y;
};

// The rows of each span with samples of [first, last] under the K keys at key_times, for G
// right-hand sides y[g] over the same times: rows[s][g] for span s (empty where it holds no
// sample). A span of up to four samples keeps their rows; a longer one's sum of squares
// |A x - y|^2 is |R x - c|^2 plus a constant, where Q [R c; 0 rho] = [A y]: four rows instead of
// one a sample, the same least squares for Ceres with far fewer rows to evaluate and multiply.
// One triangulation of A serves every y.
std::vector<std::vector<std::vector<Row>>> SpanRowsOf(const double* t,
                                                      const std::vector<const double*>& y,
                                                      std::size_t first, std::size_t last,
                                                      const std::vector<double>& key_times) {
  const std::size_t G = y.size(), K = key_times.size();
  std::vector<std::vector<std::vector<Row>>> rows(K > 0 ? K - 1 : 0,
                                                  std::vector<std::vector<Row>>(G));
  std::vector<double> m;
  ForEachSpan(
      t, first, last, K, [&](std::size_t k) { return key_times[k]; },
      [&](std::size_t s, std::size_t begin, std::size_t end) {
        const double t0 = key_times[s], dt = key_times[s + 1] - t0;
        const std::size_t n = end - begin;
        if (n <= 4) {
          for (std::size_t g = 0; g < G; ++g)
            for (std::size_t i = begin; i < end; ++i)
              rows[s][g].push_back({HermiteRow((t[i] - t0) / dt, dt), y[g][i]});
          return;
        }
        m.assign((4 + G) * n, 0.0);  // [A y_0 .. y_G-1], column by column
        for (std::size_t i = 0; i < n; ++i) {
          const auto a = HermiteRow((t[begin + i] - t0) / dt, dt);
          for (std::size_t j = 0; j < 4; ++j) m[j * n + i] = a[j];
          for (std::size_t g = 0; g < G; ++g) m[(4 + g) * n + i] = y[g][begin + i];
        }
        HouseholderTriangulate(n, 4 + G, m.data());
        for (std::size_t g = 0; g < G; ++g)
          for (std::size_t j = 0; j < 4; ++j) {
            Row row{{0, 0, 0, 0}, m[(4 + g) * n + j]};
            for (std::size_t k = j; k < 4; ++k) row.a[k] = m[k * n + j];
            rows[s][g].push_back(row);
          }
      });
  return rows;
}

// The residuals of one span's rows: r_i = (a_i . x - y_i) / tol. The span reads two parameter
// blocks, one per key: (value, slope), or (value, in slope, out slope) with broken tangents, of
// which it uses the left key's out slope and the right key's in slope. Linear in them; the
// Jacobian is analytic.
class SpanCost : public ceres::CostFunction {
 public:
  SpanCost(std::vector<Row> rows, double tol, int block_size)
      : rows_(std::move(rows)),
        inv_tol_(1.0 / tol),
        block_size_(block_size),
        out_(block_size == 3 ? 2 : 1) {
    set_num_residuals(static_cast<int>(rows_.size()));
    mutable_parameter_block_sizes()->push_back(block_size);
    mutable_parameter_block_sizes()->push_back(block_size);
  }

  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const double x[4] = {params[0][0], params[0][out_], params[1][0], params[1][1]};
    // Where each of the four controls sits: (block, index in block).
    const int where[4][2] = {{0, 0}, {0, out_}, {1, 0}, {1, 1}};
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      const Row& r = rows_[i];
      residuals[i] =
          (r.a[0] * x[0] + r.a[1] * x[1] + r.a[2] * x[2] + r.a[3] * x[3] - r.y) * inv_tol_;
      if (jacobians) {
        const double d = inv_tol_;  // d r / d f
        for (int b = 0; b < 2; ++b)
          if (jacobians[b])
            for (int k = 0; k < block_size_; ++k) jacobians[b][block_size_ * i + k] = 0;
        for (int p = 0; p < 4; ++p) {
          double* jac = jacobians[where[p][0]];
          if (jac) jac[block_size_ * i + where[p][1]] = d * r.a[p];
        }
      }
    }
    return true;
  }

 private:
  std::vector<Row> rows_;
  double inv_tol_;
  int block_size_;
  int out_;  // index of the out slope in a block
};

// OptimizeWithCeres over the rows of each span (SpanRowsOf's, of one right-hand side; spans
// without rows are left out), of K keys.
bool OptimizeRows(std::vector<std::vector<Row>> span_rows, std::size_t K, double tol,
                  bool broken_tangents, int max_iterations, std::vector<double>* value,
                  std::vector<double>* in_slope, std::vector<double>* out_slope) {
  if (K < 2 || value->size() != K || in_slope->size() != K || out_slope->size() != K) return false;
  if (span_rows.size() + 1 != K) return false;
  // Parameters live in one contiguous array that outlives the Problem, a block per key.
  const std::size_t B = broken_tangents ? 3 : 2;
  std::vector<double> x(B * K);
  for (std::size_t k = 0; k < K; ++k) {
    x[B * k] = (*value)[k];
    x[B * k + 1] = (*in_slope)[k];
    if (B == 3) x[B * k + 2] = (*out_slope)[k];
  }

  ceres::Problem::Options problem_options;
  problem_options.disable_all_safety_checks = true;  // the blocks are built right here
  ceres::Problem problem(problem_options);
  for (std::size_t s = 0; s + 1 < K; ++s)
    if (!span_rows[s].empty())
      problem.AddResidualBlock(new SpanCost(std::move(span_rows[s]), tol, static_cast<int>(B)),
                               nullptr, &x[B * s], &x[B * (s + 1)]);
  // A key whose spans hold no samples is in no residual block, so Ceres leaves it as it is.
  if (problem.NumResidualBlocks() == 0) return false;
  // With broken tangents no sample sees the first key's in slope or the last key's out slope:
  // hold them, so that the normal equations are definite.
  if (B == 3) {
    if (problem.HasParameterBlock(&x[0]))
      problem.SetManifold(&x[0], new ceres::SubsetManifold(3, {1}));
    if (problem.HasParameterBlock(&x[B * (K - 1)]))
      problem.SetManifold(&x[B * (K - 1)], new ceres::SubsetManifold(3, {2}));
  }

  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.max_num_iterations = max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  // Least squares is linear: with a trust region this large the first step is Gauss-Newton's,
  // which solves it.
  options.initial_trust_region_radius = 1e14;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  // Dense normal equations cost samples x parameters^2 to form; the block-sparse ones only
  // 6^2 per sample. Measured in instructions (callgrind): sparse from 13 parameters up, with
  // Eigen's sparse Cholesky, is the cheapest on the mocap clips.
  const bool eigen = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE);
  const bool suite = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
  if (B * K <= 12 || (!eigen && !suite)) {
    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  } else {
    options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    options.sparse_linear_algebra_library_type = eigen ? ceres::EIGEN_SPARSE : ceres::SUITE_SPARSE;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return false;
  for (double v : x)
    if (!std::isfinite(v)) return false;
  for (std::size_t k = 0; k < K; ++k) {
    (*value)[k] = x[B * k];
    (*in_slope)[k] = x[B * k + 1];
    (*out_slope)[k] = x[B * k + (B == 3 ? 2 : 1)];
  }
  return true;
}

}  // namespace

bool OptimizeWithCeres(const CeresFitProblem& p, std::vector<double>* value,
                       std::vector<double>* in_slope, std::vector<double>* out_slope) {
  const std::size_t K = p.key_times.size();
  if (K < 2) return false;
  std::vector<std::vector<Row>> rows;
  for (auto& span : SpanRowsOf(p.t, {p.y}, p.first, p.last, p.key_times))
    rows.push_back(std::move(span[0]));
  return OptimizeRows(std::move(rows), K, p.tol, p.broken_tangents, p.max_iterations, value,
                      in_slope, out_slope);
}

namespace {

// Channel c's least-squares problem over samples [first, last] with these key times.
CeresFitProblem ProblemOf(const GroupSamples& samples, std::size_t c, std::size_t first,
                          std::size_t last, const std::vector<double>& key_times, double tol,
                          bool broken_tangents, int iterations) {
  CeresFitProblem p;
  p.t = samples.t;
  p.y = samples.y[c];
  p.first = first;
  p.last = last;
  p.key_times = key_times;
  p.tol = tol;
  p.broken_tangents = broken_tangents;
  p.max_iterations = iterations;
  return p;
}

// PolishSegment for the vector's channels: each one's least-squares optimum, and one line search
// for them all that keeps the length of their errors' vector within vector_tol at every sample.
// Along the line e_i(alpha) = e0_i + alpha d_i, |e_i|^2 is a quadratic in alpha, so the furthest
// alpha is again a minimum over the samples.
void PolishVector(const GroupSamples& samples, std::size_t first, std::size_t last,
                  bool broken_tangents, int iterations, SegmentKeys* keys) {
  const std::size_t V = samples.vector.size(), n = last + 1 - first;
  SegmentKeys end = *keys;
  // The components' rows: the same times and key times, one triangulation of each span.
  std::vector<const double*> y;
  for (std::size_t c : samples.vector) y.push_back(samples.y[c]);
  auto rows = SpanRowsOf(samples.t, y, first, last, keys->time);
  for (std::size_t v = 0; v < V; ++v) {
    const std::size_t c = samples.vector[v];
    std::vector<std::vector<Row>> own;
    for (auto& span : rows) own.push_back(std::move(span[v]));
    if (!OptimizeRows(std::move(own), keys->time.size(), samples.vector_tol, broken_tangents,
                      iterations, &end.value[c], &end.in_slope[c], &end.out_slope[c]))
      return;
  }
  std::vector<double> a(n, 0.0), b(n, 0.0), e0_sq(n, 0.0), e0, e1;
  for (std::size_t c : samples.vector) {
    SegmentErrors(samples, c, first, last, *keys, &e0);
    SegmentErrors(samples, c, first, last, end, &e1);
    for (std::size_t i = 0; i < n; ++i) {
      const double d = e1[i] - e0[i];
      a[i] += d * d, b[i] += e0[i] * d, e0_sq[i] += e0[i] * e0[i];
    }
  }
  const double tol_sq = samples.vector_tol * samples.vector_tol;
  double alpha = 1.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(a[i] > 0)) continue;
    // The larger root of a alpha^2 + 2 b alpha + (|e0|^2 - tol^2) = 0 (the smaller is <= 0).
    const double c = e0_sq[i] - tol_sq;
    const double disc = b[i] * b[i] - a[i] * c;
    alpha = std::min(alpha, disc > 0 ? (-b[i] + std::sqrt(disc)) / a[i] : 0.0);
  }
  alpha = std::max(0.0, alpha * (1 - 1e-9));  // a hair inside, against rounding
  if (!(alpha > 0)) return;
  SegmentKeys trial = *keys;
  for (std::size_t c : samples.vector)
    for (std::size_t k = 0; k < keys->time.size(); ++k) {
      auto mix = [&](const std::vector<std::vector<double>>& from,
                     const std::vector<std::vector<double>>& to) {
        return from[c][k] + alpha * (to[c][k] - from[c][k]);
      };
      trial.value[c][k] = mix(keys->value, end.value);
      trial.in_slope[c][k] = mix(keys->in_slope, end.in_slope);
      trial.out_slope[c][k] = mix(keys->out_slope, end.out_slope);
    }
  if (!(SegmentVectorMaxRatio(samples, first, last, trial) <= 1.0)) return;
  for (std::size_t v = 0; v < V; ++v) {
    const std::size_t c = samples.vector[v];
    keys->value[c] = std::move(trial.value[c]);
    keys->in_slope[c] = std::move(trial.in_slope[c]);
    keys->out_slope[c] = std::move(trial.out_slope[c]);
  }
}

}  // namespace

void PolishSegment(const GroupSamples& samples, std::size_t first, std::size_t last,
                   bool broken_tangents, int iterations, SegmentKeys* keys) {
  if (keys->time.size() < 2) return;
  std::vector<double> e0, e1;  // per-sample errors at both ends of the line
  GroupSamples single;
  single.t = samples.t;
  for (std::size_t c = 0; c < samples.channels(); ++c) {
    if (samples.in_vector(c)) continue;
    const CeresFitProblem p =
        ProblemOf(samples, c, first, last, keys->time, samples.tol[c], broken_tangents, iterations);
    SegmentKeys start;
    start.time = keys->time;
    start.value = {keys->value[c]};
    start.in_slope = {keys->in_slope[c]};
    start.out_slope = {keys->out_slope[c]};
    SegmentKeys end = start;
    if (!OptimizeWithCeres(p, &end.value[0], &end.in_slope[0], &end.out_slope[0])) continue;
    single.y = {samples.y[c]};
    single.tol = {samples.tol[c]};
    // Each error is linear along the line: e_i(alpha) = e0_i + alpha (e1_i - e0_i), so the
    // furthest alpha in [0, 1] with every |e_i| <= tol is a minimum over the samples.
    SegmentErrors(single, 0, first, last, start, &e0);
    SegmentErrors(single, 0, first, last, end, &e1);
    const double tol = samples.tol[c];
    double alpha = 1.0;
    for (std::size_t i = 0; i < e0.size(); ++i) {
      const double d = e1[i] - e0[i];
      if (d > 0) alpha = std::min(alpha, (tol - e0[i]) / d);
      if (d < 0) alpha = std::min(alpha, (-tol - e0[i]) / d);
    }
    alpha = std::max(0.0, alpha * (1 - 1e-9));  // a hair inside, against rounding
    if (!(alpha > 0)) continue;
    SegmentKeys trial = start;
    for (std::size_t k = 0; k < keys->time.size(); ++k) {
      auto mix = [&](const std::vector<std::vector<double>>& a,
                     const std::vector<std::vector<double>>& b) {
        return a[0][k] + alpha * (b[0][k] - a[0][k]);
      };
      trial.value[0][k] = mix(start.value, end.value);
      trial.in_slope[0][k] = mix(start.in_slope, end.in_slope);
      trial.out_slope[0][k] = mix(start.out_slope, end.out_slope);
    }
    if (!(SegmentMaxRatio(single, 0, first, last, trial) <= 1.0)) continue;
    keys->value[c] = std::move(trial.value[0]);
    keys->in_slope[c] = std::move(trial.in_slope[0]);
    keys->out_slope[c] = std::move(trial.out_slope[0]);
  }
  if (!samples.vector.empty())
    PolishVector(samples, first, last, broken_tangents, iterations, keys);
}

}  // namespace keyfit::detail
