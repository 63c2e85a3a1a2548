#include "fit/euler_filter.h"

#include <cmath>

namespace keyfit {
namespace {

// x shifted by the multiple of 360 that brings it nearest to `near`.
double Nearest(double x, double near) { return x + 360.0 * std::round((near - x) / 360.0); }

}  // namespace

EulerFilterReport ApplyEulerFilter(const Rig& rig, Samples* samples) {
  EulerFilterReport report;
  const std::size_t n = samples->channels(), frames = samples->frames();
  double* v = samples->values.data();
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const JointBinding& b = rig.binding(j);
    if (b.rotations == 0) continue;
    const bool distinct = b.rotations == 3 && b.axis[0] != b.axis[1] && b.axis[1] != b.axis[2] &&
                          b.axis[0] != b.axis[2];
    std::size_t flips = 0;
    for (std::size_t f = 1; f < frames; ++f) {
      double prev[3], cur[3];
      for (int r = 0; r < b.rotations; ++r) {
        prev[r] =
            v[(f - 1) * n + static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])];
        cur[r] = v[f * n + static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])];
      }
      double best[3], cost = 0;
      for (int r = 0; r < b.rotations; ++r) {
        best[r] = Nearest(cur[r], prev[r]);
        cost += std::fabs(best[r] - prev[r]);
      }
      if (distinct) {
        const double flip[3] = {Nearest(cur[0] + 180, prev[0]), Nearest(180 - cur[1], prev[1]),
                                Nearest(cur[2] + 180, prev[2])};
        double flip_cost = 0;
        for (int r = 0; r < 3; ++r) flip_cost += std::fabs(flip[r] - prev[r]);
        if (flip_cost < cost) {
          for (int r = 0; r < 3; ++r) best[r] = flip[r];
          ++flips;
        }
      }
      for (int r = 0; r < b.rotations; ++r)
        v[f * n + static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])] = best[r];
    }
    if (flips) report.joints.push_back({rig.skeleton().joints[j].name, flips});
  }
  return report;
}

}  // namespace keyfit
