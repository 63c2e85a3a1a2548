#include "fit/detail/segment.h"

#include <cmath>
#include <limits>

#include "runtime/hermite.h"

namespace keyfit::detail {

void SegmentErrors(const GroupSamples& samples, std::size_t c, std::size_t first, std::size_t last,
                   const SegmentKeys& keys, std::vector<double>* errors) {
  const std::vector<double>& kt = keys.time;
  const std::vector<double>& v = keys.value[c];
  const std::vector<double>& in = keys.in_slope[c];
  const std::vector<double>& out = keys.out_slope[c];
  const double* t = samples.t;
  const double* y = samples.y[c];
  errors->resize(last + 1 - first);
  if (kt.size() == 1) {
    for (std::size_t i = first; i <= last; ++i) (*errors)[i - first] = v[0] - y[i];
    return;
  }
  ForEachSpan(
      t, first, last, kt.size(), [&](std::size_t k) { return kt[k]; },
      [&](std::size_t s, std::size_t begin, std::size_t end) {
        const double dt = kt[s + 1] - kt[s];
        for (std::size_t i = begin; i < end; ++i) {
          const auto a = HermiteRow((t[i] - kt[s]) / dt, dt);
          const double f = a[0] * v[s] + a[1] * out[s] + a[2] * v[s + 1] + a[3] * in[s + 1];
          (*errors)[i - first] = f - y[i];
        }
      });
}

double SegmentMaxRatio(const GroupSamples& samples, std::size_t c, std::size_t first,
                       std::size_t last, const SegmentKeys& keys) {
  std::vector<double> errors;
  SegmentErrors(samples, c, first, last, keys, &errors);
  double worst = 0;
  for (double e : errors) {
    const double r = std::fabs(e) / samples.tol[c];
    if (!(r <= worst)) worst = std::isnan(r) ? std::numeric_limits<double>::infinity() : r;
  }
  return worst;
}

double SegmentVectorMaxRatio(const GroupSamples& samples, std::size_t first, std::size_t last,
                             const SegmentKeys& keys) {
  if (samples.vector.empty()) return 0;
  std::vector<double> sq(last + 1 - first, 0.0), errors;
  for (std::size_t c : samples.vector) {
    SegmentErrors(samples, c, first, last, keys, &errors);
    for (std::size_t i = 0; i < errors.size(); ++i) sq[i] += errors[i] * errors[i];
  }
  double worst = 0;
  for (double e : sq) {
    const double r = std::sqrt(e) / samples.vector_tol;
    if (!(r <= worst)) worst = std::isnan(r) ? std::numeric_limits<double>::infinity() : r;
  }
  return worst;
}

}  // namespace keyfit::detail
