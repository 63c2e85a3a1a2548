#include "fit/between_frames.h"

#include <cmath>
#include <limits>
#include <string>

#include "fit/error.h"
#include "fit/euler_filter.h"

namespace keyfit {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A joint whose rotation is slerped: three rotation channels about three distinct axes, which
// hold any rotation.
bool Slerped(const JointBinding& b) {
  return b.rotations == 3 && b.axis[0] != b.axis[1] && b.axis[1] != b.axis[2] &&
         b.axis[0] != b.axis[2];
}

// The rotation of a joint's three angles (degrees, listed order): their product, without the
// joint's axis frame or pre- and post-rotation (which a slerp carries through unchanged).
Eigen::Quaterniond RotationOf(const JointBinding& b, const double* triple) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (std::size_t r = 0; r < 3; ++r)
    q = q * Eigen::Quaterniond(
                Eigen::AngleAxisd(triple[r] * (kPi / 180), Eigen::Vector3d::Unit(b.axis[r])));
  return q;
}

// The same of its channels in one frame's values.
Eigen::Quaterniond Rotation(const JointBinding& b, const double* v) {
  const double triple[3] = {v[b.rotation[0]], v[b.rotation[1]], v[b.rotation[2]]};
  return RotationOf(b, triple);
}

// q as the joint's three angles (listed order), the equivalent triple nearest `near`.
void Triple(const JointBinding& b, const Eigen::Quaterniond& q, const double* near, double* best) {
  const Eigen::Vector3d e =
      q.toRotationMatrix().eulerAngles(b.axis[0], b.axis[1], b.axis[2]) * (180 / kPi);
  const double cur[3] = {e[0], e[1], e[2]};
  NearestEquivalent(b, cur, near, best);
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
        if (!gap && !from) Triple(jb, Rotation(jb, a).slerp(u, Rotation(jb, b)), near, best);
        if (!gap && from) NearestEquivalent(jb, cur, near, best);
        for (int r = 0; r < 3; ++r)
          v[jb.rotation[static_cast<std::size_t>(r)]] = gap ? nan : best[r];
      }
    }
  }
  return out;
}

std::vector<double> SlerpedBetweenKeys(const Clip& keys, const Rig& rig, const Samples& at) {
  const std::size_t C = at.channels(), F = at.frames();
  if (keys.size() != C)
    throw InvalidArgument("the keys have " + std::to_string(keys.size()) + " channels, not " +
                          std::to_string(C));
  std::vector<double> v(F * C);
  for (std::size_t f = 0; f < F; ++f)
    for (std::size_t c = 0; c < C; ++c) v[f * C + c] = keys.channels[c].Evaluate(at.times_s[f]);
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const JointBinding& b = rig.binding(j);
    if (!Slerped(b)) continue;
    const std::vector<Keyframe>* k[3];
    for (int r = 0; r < 3; ++r)
      k[r] =
          &keys.channels[static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])].keys();
    const std::size_t n = k[0]->size();
    bool shared = n >= 2;
    for (int r = 1; r < 3 && shared; ++r) {
      shared = k[r]->size() == n;
      for (std::size_t i = 0; i < n && shared; ++i) shared = (*k[r])[i].time_s == (*k[0])[i].time_s;
    }
    if (!shared) continue;  // no one key before and after: as the curves are
    std::size_t span = 0;
    for (std::size_t f = 0; f < F; ++f) {
      const double t = at.times_s[f];
      if (t <= (*k[0]).front().time_s || t >= (*k[0]).back().time_s) continue;
      while (span + 2 < n && (*k[0])[span + 1].time_s <= t) ++span;
      while (span > 0 && (*k[0])[span].time_s > t) --span;
      const double t0 = (*k[0])[span].time_s, t1 = (*k[0])[span + 1].time_s;
      double a[3], z[3], best[3];
      for (int r = 0; r < 3; ++r) {
        a[r] = (*k[r])[span].value;
        z[r] = (*k[r])[span + 1].ArrivingValue();
      }
      const Eigen::Quaterniond q = RotationOf(b, a).slerp((t - t0) / (t1 - t0), RotationOf(b, z));
      double near[3];
      for (int r = 0; r < 3; ++r)
        near[r] = v[f * C + static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])];
      Triple(b, q, near, best);
      for (int r = 0; r < 3; ++r)
        v[f * C + static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])] = best[r];
    }
  }
  return v;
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
