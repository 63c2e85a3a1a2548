#include "fit/detail/ceres_polish.h"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>

#include "fit/hermite.h"

namespace keyfit::detail {
namespace {

// The residuals of the samples of one span: r_i = (f(t_i) - y_i) / tol. The span reads two
// parameter blocks, one per key: (value, slope), or (value, in slope, out slope) with broken
// tangents, of which it uses the left key's out slope and the right key's in slope. Linear in
// them; the Jacobian is analytic.
class SpanCost : public ceres::CostFunction {
 public:
  SpanCost(const double* t, const double* y, std::size_t begin, std::size_t end, double t0,
           double t1, double tol, int block_size)
      : inv_tol_(1.0 / tol), block_size_(block_size), out_(block_size == 3 ? 2 : 1) {
    const double dt = t1 - t0;
    rows_.reserve(end - begin);
    for (std::size_t i = begin; i < end; ++i) {
      const HermiteWeights h = HermiteBasis((t[i] - t0) / dt);
      rows_.push_back({{h.h00, h.h10 * dt, h.h01, h.h11 * dt}, y[i]});
    }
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
  struct Row {
    double a[4];
    double y;
  };
  std::vector<Row> rows_;
  double inv_tol_;
  int block_size_;
  int out_;  // index of the out slope in a block
};

}  // namespace

bool OptimizeWithCeres(const CeresFitProblem& p, std::vector<double>* value,
                       std::vector<double>* in_slope, std::vector<double>* out_slope) {
  const std::size_t K = p.key_times.size();
  if (K < 2 || value->size() != K || in_slope->size() != K || out_slope->size() != K) return false;
  // Parameters live in one contiguous array that outlives the Problem, a block per key.
  const std::size_t B = p.broken_tangents ? 3 : 2;
  std::vector<double> x(B * K);
  for (std::size_t k = 0; k < K; ++k) {
    x[B * k] = (*value)[k];
    x[B * k + 1] = (*in_slope)[k];
    if (B == 3) x[B * k + 2] = (*out_slope)[k];
  }

  ceres::Problem::Options problem_options;
  problem_options.disable_all_safety_checks = true;  // the blocks are built right here
  ceres::Problem problem(problem_options);
  std::size_t i = p.first;
  for (std::size_t s = 0; s + 1 < K; ++s) {
    const bool last_span = s + 2 == K;
    std::size_t end = i;
    while (end <= p.last && (last_span || p.t[end] < p.key_times[s + 1])) ++end;
    if (end > i) {
      problem.AddResidualBlock(new SpanCost(p.t, p.y, i, end, p.key_times[s], p.key_times[s + 1],
                                            p.tol, static_cast<int>(B)),
                               nullptr, &x[B * s], &x[B * (s + 1)]);
    }
    i = end;
  }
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
  options.max_num_iterations = p.max_iterations;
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

}  // namespace keyfit::detail
