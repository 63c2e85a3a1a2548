#include "fit/lower_bound.h"

#include <glpk.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "fit/fitter.h"

namespace keyfit {
namespace {

// Whether one cubic passes within tol of every sample of the run.
bool Feasible(const double* t, const double* y, std::size_t n, double tol) {
  if (n <= 4) return true;
  const double t0 = t[0], span = t[n - 1] - t[0];
  Eigen::MatrixXd a(static_cast<Eigen::Index>(n), 4);
  Eigen::VectorXd b(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const double u = (t[i] - t0) / span;
    const Eigen::Index r = static_cast<Eigen::Index>(i);
    a(r, 0) = u * u * u, a(r, 1) = u * u, a(r, 2) = u, a(r, 3) = 1;
    b(r) = y[i];
  }
  const Eigen::Vector4d ls = a.colPivHouseholderQr().solve(b);
  if ((a * ls - b).cwiseAbs().maxCoeff() <= tol) return true;
  // The LP: rows A_i . x in [y_i - tol, y_i + tol], x free, no objective.
  glp_prob* lp = glp_create_prob();
  glp_add_cols(lp, 4);
  for (int j = 1; j <= 4; ++j) glp_set_col_bnds(lp, j, GLP_FR, 0, 0);
  glp_add_rows(lp, static_cast<int>(n));
  std::vector<int> ia(1), ja(1);
  std::vector<double> ar(1);
  for (std::size_t i = 0; i < n; ++i) {
    const int row = static_cast<int>(i) + 1;
    glp_set_row_bnds(lp, row, GLP_DB, y[i] - tol, y[i] + tol);
    for (int j = 0; j < 4; ++j) {
      ia.push_back(row);
      ja.push_back(j + 1);
      ar.push_back(a(static_cast<Eigen::Index>(i), j));
    }
  }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  parm.presolve = GLP_ON;
  const int ret = glp_simplex(lp, &parm);
  const bool feasible =
      ret == 0 && (glp_get_status(lp) == GLP_OPT || glp_get_status(lp) == GLP_FEAS);
  glp_delete_prob(lp);
  return feasible;
}

}  // namespace

std::size_t LowerBoundSpans(const double* t, const double* y, std::size_t n, double tol,
                            BoundSpans spans) {
  std::size_t groups = 0;
  for (std::size_t s = 0; s < n;) {
    // Gallop: the largest e with [s, e] feasible (four samples always are), then bisect.
    std::size_t lo = std::min(s + 3, n - 1), hi = lo, step = 4;
    while (hi < n - 1) {
      const std::size_t cand = std::min(lo + step, n - 1);
      if (Feasible(t + s, y + s, cand - s + 1, tol)) {
        lo = hi = cand;
        step *= 2;
      } else {
        hi = cand;
        break;
      }
    }
    if (hi > lo) {
      std::size_t good = lo, bad = hi;
      while (bad - good > 1) {
        const std::size_t mid = (good + bad) / 2;
        (Feasible(t + s, y + s, mid - s + 1, tol) ? good : bad) = mid;
      }
      lo = good;
    }
    ++groups;
    if (spans == BoundSpans::kSharingEnds && lo + 1 < n) {
      s = lo;  // the next span starts on this one's last sample
      continue;
    }
    s = lo + 1;
  }
  return groups;
}

std::size_t LowerBoundSpans(const Samples& samples, std::size_t c, double tol, BoundSpans spans) {
  std::vector<double> y, t;  // the samples the channel has (a missing one, NaN, bounds nothing)
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    if (std::isnan(samples.at(f, c))) continue;
    y.push_back(samples.at(f, c));
    t.push_back(samples.times_s[f]);
  }
  if (samples.infos[c].is_angle()) y = UnwrapDegrees(y);
  if (y.empty()) return 0;
  const auto [lo, hi] = std::minmax_element(y.begin(), y.end());
  if (*hi - *lo <= 2 * tol) return 1;
  return LowerBoundSpans(t.data(), y.data(), y.size(), tol, spans);
}

}  // namespace keyfit
