#include "least_squares_oracle.h"

#include <Eigen/Dense>

#include "runtime/channel.h"
#include "runtime/hermite.h"

namespace keyfit::testing {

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

void SolveLeastSquaresByEvaluation(const double* t, const double* y, std::size_t first,
                                   std::size_t last, const std::vector<double>& kt, bool broken,
                                   std::vector<double>* value, std::vector<double>* in_slope,
                                   std::vector<double>* out_slope) {
  const std::size_t K = kt.size();
  // Unknowns: which (0 value, 1 in, 2 out, 3 both slopes) of which key.
  struct Unknown {
    std::size_t key;
    int which;
  };
  std::vector<Unknown> unknowns;
  for (std::size_t k = 0; k < K; ++k) {
    unknowns.push_back({k, 0});
    if (!broken) {
      unknowns.push_back({k, 3});
    } else {
      if (k > 0) unknowns.push_back({k, 1});
      if (k + 1 < K) unknowns.push_back({k, 2});
    }
  }
  const Eigen::Index rows = static_cast<Eigen::Index>(last + 1 - first);
  Eigen::MatrixXd A(rows, static_cast<Eigen::Index>(unknowns.size()));
  for (std::size_t j = 0; j < unknowns.size(); ++j) {
    std::vector<Keyframe> keys(K);
    for (std::size_t k = 0; k < K; ++k) {
      keys[k].time_s = kt[k];
      keys[k].in_rule = keys[k].out_rule = TangentRule::kFixed;
    }
    Keyframe& key = keys[unknowns[j].key];
    const int which = unknowns[j].which;
    if (which == 0) key.value = 1;
    if (which == 1 || which == 3) key.in_slope_per_s = 1;
    if (which == 2 || which == 3) key.out_slope_per_s = 1;
    const Channel unit(keys);
    for (std::size_t i = first; i <= last; ++i)
      A(static_cast<Eigen::Index>(i - first), static_cast<Eigen::Index>(j)) = unit.Evaluate(t[i]);
  }
  Eigen::VectorXd b(rows);
  for (std::size_t i = first; i <= last; ++i) b[static_cast<Eigen::Index>(i - first)] = y[i];
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  value->assign(K, 0);
  in_slope->assign(K, 0);
  out_slope->assign(K, 0);
  for (std::size_t j = 0; j < unknowns.size(); ++j) {
    const double v = x[static_cast<Eigen::Index>(j)];
    const std::size_t k = unknowns[j].key;
    if (unknowns[j].which == 0) (*value)[k] = v;
    if (unknowns[j].which == 1 || unknowns[j].which == 3) (*in_slope)[k] = v;
    if (unknowns[j].which == 2 || unknowns[j].which == 3) (*out_slope)[k] = v;
  }
}

}  // namespace keyfit::testing
