#include "fit/between_frames.h"

#include <cmath>
#include <limits>
#include <string>

#include "fit/error.h"
#include "fit/euler_filter.h"

namespace keyfit {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A joint whose rotation is slerped between frames: three rotation channels about three distinct
// axes, which hold any rotation.
bool Slerped(const JointBinding& b) {
  return b.rotations == 3 && b.axis[0] != b.axis[1] && b.axis[1] != b.axis[2] &&
         b.axis[0] != b.axis[2];
}

// The rotation of a joint's three channels in one frame's values: the listed order's product.
Eigen::Quaterniond Rotation(const JointBinding& b, const double* v) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int r = 0; r < 3; ++r) {
    const std::size_t k = static_cast<std::size_t>(r);
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(v[b.rotation[k]] * (kPi / 180),
                                                 Eigen::Vector3d::Unit(b.axis[k])));
  }
  return q;
}

}  // namespace

Samples BetweenFrames(const Rig& rig, const Samples& frames, std::size_t inside,
                      const Samples* curves) {
  const std::size_t F = frames.frames(), C = frames.channels(), step = inside + 1;
  if (inside == 0 || F < 2) return frames;
  const std::size_t n = (F - 1) * step + 1;
  if (curves) {
    if (curves->frames() < n || curves->channels() != C)
      throw InvalidArgument("the source between its frames has " +
                            std::to_string(curves->frames()) + " samples of " +
                            std::to_string(curves->channels()) + " channels, not " +
                            std::to_string(n) + " of " + std::to_string(C));
    for (std::size_t f = 0; f < F; ++f)
      if (!(std::fabs(curves->times_s[f * step] - frames.times_s[f]) <= kSameTimeS))
        throw InvalidArgument("the source between its frames has sample " +
                              std::to_string(f * step) + " at " +
                              std::to_string(curves->times_s[f * step]) + " s, not frame " +
                              std::to_string(f) + "'s " + std::to_string(frames.times_s[f]) + " s");
  }
  Samples out;
  out.infos = frames.infos;
  out.frame_time_s = frames.frame_time_s / static_cast<double>(step);
  out.times_s.resize(n);
  out.values.resize(n * C);
  // Which channels are a slerped joint's: they are written joint by joint.
  std::vector<char> slerped(C, 0);
  for (std::size_t j = 0; j < rig.joints(); ++j)
    if (Slerped(rig.binding(j)))
      for (int c : rig.binding(j).rotation) slerped[static_cast<std::size_t>(c)] = 1;
  for (std::size_t f = 0; f < F; ++f) {
    out.times_s[f * step] = frames.times_s[f];
    std::copy_n(frames.values.begin() + static_cast<long>(f * C), C,
                out.values.begin() + static_cast<long>(f * step * C));
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t f = 0; f + 1 < F; ++f) {
    const double t0 = frames.times_s[f], t1 = frames.times_s[f + 1];
    const double* a = frames.values.data() + f * C;
    const double* b = a + C;
    for (std::size_t k = 1; k <= inside; ++k) {
      const double u = static_cast<double>(k) / static_cast<double>(step);
      const std::size_t i = f * step + k;
      out.times_s[i] = curves ? curves->times_s[i] : t0 + u * (t1 - t0);
      double* v = out.values.data() + i * C;
      const double* from = curves ? curves->values.data() + i * C : nullptr;
      for (std::size_t c = 0; c < C; ++c)
        if (!slerped[c]) v[c] = from ? from[c] : a[c] + u * (b[c] - a[c]);  // NaN from a gap
      for (std::size_t j = 0; j < rig.joints(); ++j) {
        const JointBinding& jb = rig.binding(j);
        if (!Slerped(jb)) continue;
        double near[3], cur[3], best[3];
        bool gap = false;
        for (int r = 0; r < 3; ++r) {
          const std::size_t c = static_cast<std::size_t>(jb.rotation[static_cast<std::size_t>(r)]);
          near[r] = a[c] + u * (b[c] - a[c]);
          gap = gap || std::isnan(near[r]) || (from && std::isnan(from[c]));
          if (from) cur[r] = from[c];
        }
        if (!gap && !from) {
          const Eigen::Quaterniond q = Rotation(jb, a).slerp(u, Rotation(jb, b));
          const Eigen::Vector3d e =
              q.toRotationMatrix().eulerAngles(jb.axis[0], jb.axis[1], jb.axis[2]) * (180 / kPi);
          for (int r = 0; r < 3; ++r) cur[r] = e[r];
        }
        if (!gap) NearestEquivalent(jb, cur, near, best);
        for (int r = 0; r < 3; ++r)
          v[jb.rotation[static_cast<std::size_t>(r)]] = gap ? nan : best[r];
      }
    }
  }
  return out;
}

void CountFrames(const Samples& measured, std::size_t inside, FitReport* report) {
  if (inside == 0) return;
  const std::size_t step = inside + 1;
  report->frames = (measured.frames() + inside) / step;
  for (std::size_t c = 0; c < report->channels.size() && c < measured.channels(); ++c) {
    ChannelReport& r = report->channels[c];
    r.samples = r.missing = 0;
    for (std::size_t f = 0; f < measured.frames(); f += step)
      ++(std::isnan(measured.at(f, c)) ? r.missing : r.samples);
  }
}

}  // namespace keyfit
