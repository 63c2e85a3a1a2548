#include "fit/euler_filter.h"

#include <cmath>

namespace keyfit {
namespace {

// x shifted by the multiple of 360 that brings it nearest to `near`.
double Nearest(double x, double near) { return x + 360.0 * std::round((near - x) / 360.0); }

// The channel of a joint's rotation r.
std::size_t RotationChannel(const JointBinding& b, int r) {
  return static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)]);
}

}  // namespace

bool NearestEquivalent(const JointBinding& b, const double* cur, const double* near, double* best) {
  const bool distinct = b.rotations == 3 && b.axis[0] != b.axis[1] && b.axis[1] != b.axis[2] &&
                        b.axis[0] != b.axis[2];
  double cost = 0;
  for (int r = 0; r < b.rotations; ++r) {
    best[r] = Nearest(cur[r], near[r]);
    cost += std::fabs(best[r] - near[r]);
  }
  if (!distinct) return false;
  const double flip[3] = {Nearest(cur[0] + 180, near[0]), Nearest(180 - cur[1], near[1]),
                          Nearest(cur[2] + 180, near[2])};
  double flip_cost = 0;
  for (int r = 0; r < 3; ++r) flip_cost += std::fabs(flip[r] - near[r]);
  if (!(flip_cost < cost)) return false;
  for (int r = 0; r < 3; ++r) best[r] = flip[r];
  return true;
}

EulerFilterReport ApplyEulerFilter(const Rig& rig, Samples* samples) {
  EulerFilterReport report;
  const std::size_t n = samples->channels(), frames = samples->frames();
  double* v = samples->values.data();
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const JointBinding& b = rig.binding(j);
    if (b.rotations == 0) continue;
    std::size_t flips = 0;
    for (std::size_t f = 1; f < frames; ++f) {
      double prev[3], cur[3], best[3];
      for (int r = 0; r < b.rotations; ++r) {
        prev[r] = v[(f - 1) * n + RotationChannel(b, r)];
        cur[r] = v[f * n + RotationChannel(b, r)];
      }
      flips += NearestEquivalent(b, cur, prev, best);
      for (int r = 0; r < b.rotations; ++r) v[f * n + RotationChannel(b, r)] = best[r];
    }
    if (flips) report.joints.push_back({rig.skeleton().joints[j].name, flips});
  }
  return report;
}

void AlignEulerTo(const Rig& rig, const Samples& reference, std::vector<double>* values) {
  const std::size_t n = reference.channels();
  double* v = values->data();
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const JointBinding& b = rig.binding(j);
    if (b.rotations == 0) continue;
    for (std::size_t f = 0; f < reference.frames(); ++f) {
      double near[3], cur[3], best[3];
      for (int r = 0; r < b.rotations; ++r) {
        near[r] = reference.values[f * n + RotationChannel(b, r)];
        cur[r] = v[f * n + RotationChannel(b, r)];
      }
      if (!std::isfinite(near[0]) || !std::isfinite(cur[0])) continue;
      NearestEquivalent(b, cur, near, best);
      for (int r = 0; r < b.rotations; ++r) v[f * n + RotationChannel(b, r)] = best[r];
    }
  }
}

}  // namespace keyfit
