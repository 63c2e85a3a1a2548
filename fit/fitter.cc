// The keyfit fitter.
//
// For each group of channels that share key times (one channel, or the channels of a joint) and
// with a tolerance per channel, every sample must end within tolerance: |f(t_i) - y_i| <= tol.
//
//  1. Prepare. Angle channels are unwrapped (360-degree turns between samples removed). Value
//     discontinuities (a step between two samples larger than 10 tolerances and 5 times the steps
//     on either side: a cut or a teleport) split the channel into segments joined by a jump key.
//     A group whose every channel stays inside a band of +-tolerance becomes a single flat key.
//  2. Start each segment with a key on its first sample, its value and slope from the data.
//  3. Place keys greedily, forward: from the last key, find the furthest sample the next key can
//     sit on (galloping from the previous span's length, then bisection) such that least squares,
//     pushed towards minimax by Lawson's iteratively reweighted least squares, brings every
//     sample since the key before the last within tolerance. The previous key's value and slopes
//     move with the new key's; keys before it stay. A light penalty pulls free keys towards the
//     data's value and slope at them: it decides what few samples cannot. A key on the very next
//     sample always fits, so this always ends. (detail/segment_fitter.cc, detail/window_solver.cc)
//  4. Remove keys: drop each interior key whose two neighbours, re-optimized the same way with
//     the keys beyond them fixed, keep every sample of their spans within tolerance.
//  5. Optimize jointly: every value and slope of each channel of the segment together, with
//     Ceres (least squares, Levenberg-Marquardt on span residual blocks with analytic Jacobians,
//     a span of more than four samples as the four rows of its QR factor).
//     The errors are linear in the parameters, so the largest error is convex along the line
//     from the keys of steps 3-4 to Ceres' optimum: keep the furthest point of that line that is
//     within tolerance. (detail/ceres_polish.cc)
// With TangentMode::kLinear, steps 2-5 are instead a greedy placement of keys on samples joined by
// straight lines (FitLinear).
// Missing samples (NaN: gaps): a group with gaps is fitted on the samples it has, so keys bridge
// its gaps, and its gaps are kept in the channels' infos.
//  6. Check: evaluate each finished Channel at every sample (MeasureChannel); a group with a
//     channel outside tolerance (which only rounding could cause) is fitted again with a key on
//     every sample, which reproduces the samples exactly.
// Groups are independent and fitted in parallel; the result does not depend on the order.
#include "fit/fitter.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <stdexcept>

#include "fit/detail/ceres_polish.h"
#include "fit/detail/fit_group.h"
#include "fit/detail/segment_fitter.h"
#include "fit/detail/window_solver.h"
#include "fit/error.h"
#include "fit/measure.h"

namespace keyfit {
namespace {

// Internal bound: a hair under the promise, so rounding between the solver's basis form and the
// channel's power form cannot cross it, less room for the BVH writer's rounding to 6 decimals
// (up to 5e-7), so that a baked BVH is within tolerance too (for tolerances above 5e-5).
double InternalTolerance(double tol) { return tol * (1 - 1e-9) - std::min(5e-7, 0.01 * tol); }

struct Group {
  std::vector<std::size_t> channels;
};

std::vector<Group> MakeGroups(const Samples& samples, KeyMode mode) {
  std::vector<Group> groups;
  if (mode == KeyMode::kPerChannel) {
    for (std::size_t c = 0; c < samples.channels(); ++c) groups.push_back({{c}});
    return groups;
  }
  std::map<std::string, std::size_t> by_joint;
  for (std::size_t c = 0; c < samples.channels(); ++c) {
    const std::string& joint = samples.infos[c].joint;
    if (joint.empty()) {
      groups.push_back({{c}});
      continue;
    }
    const auto [it, inserted] = by_joint.emplace(joint, groups.size());
    if (inserted) groups.push_back({});
    groups[it->second].channels.push_back(c);
  }
  return groups;
}

// A jump between two samples: a step of more than 10 tolerances (no curve within tolerance
// could be blamed for it) and more than 5 times the steps on either side (motion that fast
// around it is motion, not a cut).
constexpr double kJumpOverTolerance = 10;
constexpr double kJumpOverNeighbours = 5;

// Indices i where a jump lies between sample i - 1 and i.
std::vector<std::size_t> FindJumps(const std::vector<std::vector<double>>& y,
                                   const std::vector<double>& tol) {
  std::vector<std::size_t> jumps;
  const std::size_t n = y.empty() ? 0 : y[0].size();
  for (std::size_t i = 1; i < n; ++i) {
    for (std::size_t c = 0; c < y.size(); ++c) {
      const double step = std::fabs(y[c][i] - y[c][i - 1]);
      const double before = i >= 2 ? std::fabs(y[c][i - 1] - y[c][i - 2]) : 0.0;
      const double after = i + 1 < n ? std::fabs(y[c][i + 1] - y[c][i]) : 0.0;
      if (step > kJumpOverTolerance * tol[c] &&
          step > kJumpOverNeighbours * std::max(before, after)) {
        jumps.push_back(i);
        break;
      }
    }
  }
  return jumps;
}

// Whether the straight lines from sample i to sample j of every channel pass within tolerance of
// every sample between them (the vector's errors within its tolerance together).
bool LinesFit(const std::vector<std::vector<double>>& y, const std::vector<double>& tol,
              const std::vector<std::size_t>& vector, double vector_tol, const double* t,
              std::size_t i, std::size_t j) {
  // Each channel's slope, once (a group is a joint's channels: a few).
  constexpr std::size_t kSmall = 16;
  double small[kSmall];
  std::vector<double> large;
  double* slope = small;
  if (y.size() > kSmall) {
    large.resize(y.size());
    slope = large.data();
  }
  for (std::size_t g = 0; g < y.size(); ++g) {
    slope[g] = (y[g][j] - y[g][i]) / (t[j] - t[i]);
    for (std::size_t m = i + 1; m < j; ++m)
      if (!(std::fabs(y[g][i] + slope[g] * (t[m] - t[i]) - y[g][m]) <= tol[g])) return false;
  }
  for (std::size_t m = i + 1; m < j && !vector.empty(); ++m) {
    double sq = 0;
    for (std::size_t g : vector) {
      const double e = y[g][i] + slope[g] * (t[m] - t[i]) - y[g][m];
      sq += e * e;
    }
    if (!(std::sqrt(sq) <= vector_tol)) return false;
  }
  return true;
}

// TangentMode::kLinear: keys on samples, each placed as far from the last as the lines allow
// (galloping, then bisection; every accepted span is checked whole). With force_dense, a key on
// every sample.
std::vector<Channel> FitLinear(const std::vector<std::vector<double>>& y,
                               const std::vector<double>& tol,
                               const std::vector<std::size_t>& vector, double vector_tol,
                               const double* t, std::size_t n, bool force_dense) {
  auto lines_fit = [&](std::size_t i, std::size_t j) {
    return LinesFit(y, tol, vector, vector_tol, t, i, j);
  };
  std::vector<std::size_t> at{0};
  for (std::size_t i = 0; i + 1 < n;) {
    std::size_t good = i + 1;
    if (!force_dense) {
      std::size_t step = 1, bad = n;
      while (good + step < n && lines_fit(i, good + step)) good += step, step *= 2;
      if (good + step < n) bad = good + step;
      while (bad - good > 1) {
        const std::size_t mid = good + (bad - good) / 2;
        (lines_fit(i, mid) ? good : bad) = mid;
      }
    }
    at.push_back(good);
    i = good;
  }
  std::vector<Channel> out;
  for (std::size_t g = 0; g < y.size(); ++g) {
    std::vector<Keyframe> keys;
    for (std::size_t i : at) {
      Keyframe k;
      k.time_s = t[i];
      k.value = y[g][i];
      k.in_rule = k.out_rule = TangentRule::kLinear;
      keys.push_back(k);
    }
    out.emplace_back(std::move(keys));
  }
  return out;
}

// The members of a group that are components of a vector (FitOptions::vectors), as indices into
// `channels`; none without one. Throws where a group holds parts of two vectors.
std::vector<std::size_t> VectorOf(const std::vector<std::size_t>& channels,
                                  const FitOptions& options) {
  std::vector<std::size_t> members;
  if (options.vectors.empty()) return members;
  int id = -1;
  for (std::size_t g = 0; g < channels.size(); ++g) {
    const int v = options.vectors[channels[g]];
    if (v < 0) continue;
    if (id >= 0 && v != id)
      throw InvalidArgument("vectors: channels of two vectors share key times");
    id = v;
    members.push_back(g);
  }
  return members;
}

// The smallest tolerance of a group's vector members.
double VectorTolerance(const Samples& samples, const std::vector<std::size_t>& channels,
                       const std::vector<std::size_t>& members, const FitOptions& options) {
  double tol = std::numeric_limits<double>::infinity();
  for (std::size_t g : members) tol = std::min(tol, options.ToleranceFor(samples, channels[g]));
  return tol;
}

// Whether fitted channels `fitted` (one per member of `channels`) keep the group's vector within
// its tolerance at every sample (true without one).
bool VectorWithin(const Samples& samples, const std::vector<std::size_t>& channels,
                  const std::vector<Channel>& fitted, const FitOptions& options) {
  const std::vector<std::size_t> members = VectorOf(channels, options);
  if (members.empty()) return true;
  const double tol = VectorTolerance(samples, channels, members, options);
  std::vector<ChannelCursor> cursors(members.size());
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    double sq = 0;
    bool seen = true;
    for (std::size_t m = 0; m < members.size(); ++m) {
      const std::size_t g = members[m];
      const double sample = samples.at(f, channels[g]);
      if (std::isnan(sample)) seen = false;
      const double e = fitted[g].Evaluate(samples.times_s[f], cursors[m]) - sample;
      sq += e * e;
    }
    if (seen && !(std::sqrt(sq) <= tol)) return false;
  }
  return true;
}

// A group's samples as its fit sees them: each channel's values (angles unwrapped) and the
// tolerance it is fitted to inside its own, and its vector (FitOptions::vectors) with its.
void GroupValues(const Samples& samples, const std::vector<std::size_t>& channels,
                 const FitOptions& options, std::vector<std::vector<double>>* y,
                 std::vector<double>* tol, std::vector<std::size_t>* vector, double* vector_tol) {
  y->resize(channels.size());
  tol->resize(channels.size());
  for (std::size_t g = 0; g < channels.size(); ++g) {
    const std::size_t c = channels[g];
    (*y)[g] = samples.ChannelValues(c);
    if (samples.infos[c].is_angle()) (*y)[g] = UnwrapDegrees((*y)[g]);
    (*tol)[g] = InternalTolerance(options.ToleranceFor(samples, c));
  }
  *vector = VectorOf(channels, options);
  *vector_tol = vector->empty()
                    ? 0.0
                    : InternalTolerance(VectorTolerance(samples, channels, *vector, options));
}

// Throws unless options.vectors is empty or one per channel, each vector's channels in one group.
void CheckVectors(const Samples& samples, const FitOptions& options) {
  if (options.vectors.empty()) return;
  if (options.vectors.size() != samples.channels())
    throw InvalidArgument(std::to_string(options.vectors.size()) + " vector ids for " +
                          std::to_string(samples.channels()) + " channels");
  std::map<int, std::size_t> group_of, size;
  const std::vector<Group> groups = MakeGroups(samples, options.keys);
  for (std::size_t gi = 0; gi < groups.size(); ++gi)
    for (std::size_t c : groups[gi].channels) {
      const int v = options.vectors[c];
      if (v < 0) continue;
      const auto [it, inserted] = group_of.emplace(v, gi);
      if (!inserted && it->second != gi)
        throw InvalidArgument("vector " + std::to_string(v) +
                              ": its channels must share key times (--keys per-joint, one joint)");
      if (++size[v] > detail::kMaxVector)
        throw InvalidArgument("vector " + std::to_string(v) + ": more than " +
                              std::to_string(detail::kMaxVector) + " channels");
    }
}

// Fits one group; returns one Channel per member.
std::vector<Channel> FitGroup(const Samples& samples, const std::vector<std::size_t>& channels,
                              const FitOptions& options, bool force_dense) {
  const std::size_t n = samples.frames();
  const std::size_t G = channels.size();
  std::vector<std::vector<double>> y;
  std::vector<double> tol;
  std::vector<std::size_t> vector;
  double vector_tol;
  GroupValues(samples, channels, options, &y, &tol, &vector, &vector_tol);
  const double* t = samples.times_s.data();

  // A single flat key when every channel stays inside +-tol of the middle of its range (and the
  // vector's errors from those middles within its tolerance).
  bool flat = !force_dense;
  for (std::size_t g = 0; g < G && flat; ++g) {
    const auto [lo, hi] = std::minmax_element(y[g].begin(), y[g].end());
    flat = *hi - *lo <= 2 * tol[g];
  }
  if (flat && !vector.empty()) {
    std::vector<double> middle;
    for (std::size_t g : vector) {
      const auto [lo, hi] = std::minmax_element(y[g].begin(), y[g].end());
      middle.push_back(0.5 * (*lo + *hi));
    }
    for (std::size_t i = 0; i < n && flat; ++i) {
      double sq = 0;
      for (std::size_t v = 0; v < vector.size(); ++v) {
        const double e = middle[v] - y[vector[v]][i];
        sq += e * e;
      }
      flat = std::sqrt(sq) <= vector_tol;
    }
  }
  std::vector<Channel> out;
  if (flat || n == 1) {
    for (std::size_t g = 0; g < G; ++g) {
      const auto [lo, hi] = std::minmax_element(y[g].begin(), y[g].end());
      Keyframe key;
      key.time_s = t[0];
      key.value = 0.5 * (*lo + *hi);
      key.in_rule = key.out_rule = TangentRule::kFixed;
      out.emplace_back(std::vector<Keyframe>{key});
    }
    return out;
  }

  if (options.tangents == TangentMode::kLinear)
    return FitLinear(y, tol, vector, vector_tol, t, n, force_dense);
  detail::GroupSamples gs;
  gs.t = t;
  gs.tol = tol;
  gs.vector = vector;
  gs.vector_tol = vector_tol;
  for (const auto& v : y) gs.y.push_back(v.data());
  detail::SegmentFitOptions so;
  so.polish = options.polish;
  so.remove_keys = options.remove_keys;
  so.key_stride = options.key_stride;
  so.broken_tangents = options.tangents == TangentMode::kBroken;
  if (!so.broken_tangents) {
    // Tuned on the mocap clips: one slope per key needs more freedom to keep spans long.
    so.lookback = 2;
    so.regularization = 1.0;
  }

  std::vector<std::size_t> bounds = force_dense ? std::vector<std::size_t>{} : FindJumps(y, tol);
  bounds.insert(bounds.begin(), 0);
  bounds.push_back(n);
  std::vector<std::vector<Keyframe>> keys(G);
  for (std::size_t s = 0; s + 1 < bounds.size(); ++s) {
    const std::size_t first = bounds[s], last = bounds[s + 1] - 1;
    const bool jump_after = bounds[s + 1] < n;
    const double t1 = jump_after ? t[last + 1] : t[last];
    so.dense = force_dense;
    const detail::SegmentKeys seg = detail::FitSegment(gs, first, last, t[first], t1, so);
    for (std::size_t g = 0; g < G; ++g) {
      for (std::size_t k = 0; k < seg.time.size(); ++k) {
        Keyframe key;
        key.time_s = seg.time[k];
        key.value = seg.value[g][k];
        key.in_slope_per_s = seg.in_slope[g][k];
        key.out_slope_per_s = seg.out_slope[g][k];
        key.in_rule = key.out_rule = TangentRule::kFixed;
        if (k == 0 && !keys[g].empty()) {
          // The segment's first key is the previous segment's last: a jump key.
          Keyframe& jump = keys[g].back();
          jump.has_jump = true;
          jump.in_value = jump.value;
          jump.value = key.value;
          jump.out_slope_per_s = key.out_slope_per_s;
          continue;
        }
        keys[g].push_back(key);
      }
    }
  }
  for (std::size_t g = 0; g < G; ++g) out.emplace_back(std::move(keys[g]));
  return out;
}

#if KEYFIT_HAVE_CERES
// Step 5 alone on a group FitGroup fitted with options.polish false (`keys`, one list per member,
// as FitGroup made them): each segment's keys as FitSegment had them before its polish, polished
// as it would have, so that they are what FitGroup gives with polish. False, the keys left as
// they are, where the group is not one FitSegment fitted and polished (straight lines, one key,
// a key on every sample) or its keys do not fall on its segments' ends.
bool PolishGroup(const Samples& samples, const std::vector<std::size_t>& channels,
                 const FitOptions& options, std::vector<std::vector<Keyframe>>* keys) {
  const std::size_t n = samples.frames(), G = channels.size();
  if (options.tangents == TangentMode::kLinear || G == 0) return false;
  for (const std::vector<Keyframe>& k : *keys)
    if (k.size() < 2 || k.size() >= n || k.size() != (*keys)[0].size()) return false;
  std::vector<std::vector<double>> y;
  std::vector<double> tol;
  detail::GroupSamples gs;
  GroupValues(samples, channels, options, &y, &tol, &gs.vector, &gs.vector_tol);
  const double* t = samples.times_s.data();
  gs.t = t;
  gs.tol = tol;
  for (const auto& v : y) gs.y.push_back(v.data());
  std::vector<std::size_t> bounds = FindJumps(y, tol);
  bounds.insert(bounds.begin(), 0);
  bounds.push_back(n);
  const bool broken = options.tangents == TangentMode::kBroken;
  const std::vector<Keyframe>& at = (*keys)[0];  // the members share their key times
  std::vector<std::vector<Keyframe>> out = *keys;
  std::size_t from = 0;  // the segment's first key: the last one's (its jump key) after the first
  for (std::size_t s = 0; s + 1 < bounds.size(); ++s) {
    const std::size_t first = bounds[s], last = bounds[s + 1] - 1;
    const bool jump_after = bounds[s + 1] < n;
    const double t1 = jump_after ? t[last + 1] : t[last];
    std::size_t to = from;
    while (to + 1 < at.size() && at[to + 1].time_s <= t1) ++to;
    if (at[from].time_s != t[first] || at[to].time_s != t1) return false;
    if (to == from) continue;  // a last segment of one sample: one key, no span to polish
    // A jump key holds the arriving curve's end (in value, in slope) and the departing one's
    // start (value, out slope); with one slope a key, FitSegment's in and out slopes are equal.
    detail::SegmentKeys seg;
    seg.value.resize(G);
    seg.in_slope.resize(G);
    seg.out_slope.resize(G);
    for (std::size_t k = from; k <= to; ++k) seg.time.push_back(at[k].time_s);
    for (std::size_t g = 0; g < G; ++g)
      for (std::size_t k = from; k <= to; ++k) {
        const Keyframe& key = (*keys)[g][k];
        const bool arriving = k == to && jump_after, departing = k == from && s > 0;
        double in = key.in_slope_per_s, o = key.out_slope_per_s;
        if (departing && !broken) in = o;
        if (arriving && !broken) o = in;
        seg.value[g].push_back(arriving && key.has_jump ? key.in_value : key.value);
        seg.in_slope[g].push_back(in);
        seg.out_slope[g].push_back(o);
      }
    detail::PolishSegment(gs, first, last, broken, detail::SegmentFitOptions{}.polish_iterations,
                          &seg);
    for (std::size_t g = 0; g < G; ++g)
      for (std::size_t k = from; k <= to; ++k) {
        Keyframe& key = out[g][k];
        const std::size_t i = k - from;
        if (k == to && jump_after) {
          (key.has_jump ? key.in_value : key.value) = seg.value[g][i];
          key.in_slope_per_s = seg.in_slope[g][i];
        } else if (k == from && s > 0) {
          key.value = seg.value[g][i];
          key.out_slope_per_s = seg.out_slope[g][i];
        } else {
          key.value = seg.value[g][i];
          key.in_slope_per_s = seg.in_slope[g][i];
          key.out_slope_per_s = seg.out_slope[g][i];
        }
      }
    from = to;
  }
  if (from + 1 != at.size()) return false;
  *keys = std::move(out);
  return true;
}
#endif

// Channels of one group must miss the same samples (the x, y, z of a marker do): a group whose
// channels' gaps differ is split into one group per channel, but for a vector's components
// (FitOptions::vectors) that miss the same samples, which stay one group. (A vector whose own
// components' gaps differ is fitted component by component, each within the vector's tolerance:
// the length is then not bounded, the components are.)
std::vector<Group> SplitByGaps(const Samples& samples, std::vector<Group> groups,
                               const FitOptions& options) {
  auto same_gaps = [&](const std::vector<std::size_t>& channels) {
    for (std::size_t f = 0; f < samples.frames(); ++f)
      for (std::size_t c : channels)
        if (std::isnan(samples.at(f, c)) != std::isnan(samples.at(f, channels[0]))) return false;
    return true;
  };
  std::vector<Group> out;
  for (Group& g : groups) {
    if (same_gaps(g.channels)) {
      out.push_back(std::move(g));
      continue;
    }
    Group vector;
    for (std::size_t m : VectorOf(g.channels, options)) vector.channels.push_back(g.channels[m]);
    const bool together = !vector.channels.empty() && same_gaps(vector.channels);
    for (std::size_t c : g.channels)
      if (!together || options.vectors[c] < 0) out.push_back({{c}});
    if (together) out.push_back(std::move(vector));
  }
  return out;
}

// A group with gaps, fitted on the frames it has (their times are then not uniform): keys may
// bridge a gap. A group never seen gets one key of value 0 (the whole clip is its gap).
std::vector<Channel> FitSeen(const Samples& samples, const std::vector<std::size_t>& channels,
                             const FitOptions& options) {
  Samples seen;
  FitOptions sub = options;
  sub.progress = nullptr;
  sub.channel_tolerances.clear();
  sub.vectors.clear();
  sub.key_stride = 1;  // the frames it has are not every key_stride-th of them
  for (std::size_t c : channels) {
    seen.infos.push_back(samples.infos[c]);
    sub.channel_tolerances.push_back(options.ToleranceFor(samples, c));
    if (!options.vectors.empty()) sub.vectors.push_back(options.vectors[c]);
  }
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    if (std::isnan(samples.at(f, channels[0]))) continue;
    seen.times_s.push_back(samples.times_s[f]);
    for (std::size_t c : channels) seen.values.push_back(samples.at(f, c));
  }
  if (seen.frames() == 0) {
    Keyframe key;
    key.time_s = samples.times_s[0];
    return std::vector<Channel>(channels.size(), Channel({key}));
  }
  std::vector<std::size_t> all(channels.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = k;
  const detail::ChannelCheck within = [&](std::size_t c, const Channel& channel) {
    return MeasureChannel(channel, seen, c, sub.channel_tolerances[c]).within();
  };
  return detail::FitGroupChecked(seen, all, sub, within);
}

}  // namespace

std::vector<double> UnwrapDegrees(const std::vector<double>& degrees) {
  std::vector<double> out(degrees.size());
  double shift = 0;
  for (std::size_t i = 0; i < degrees.size(); ++i) {
    if (i > 0) {
      const double step = degrees[i] - degrees[i - 1];
      if (std::fabs(step) > 180.0) shift -= 360.0 * std::round(step / 360.0);
    }
    out[i] = degrees[i] + shift;
  }
  return out;
}

void FitOptions::Validate() const {
  tolerance.Validate();
  if (threads < 0) throw InvalidArgument("threads must be 0 (all cores) or more");
  if (key_stride < 1) throw InvalidArgument("key_stride must be 1 (every sample) or more");
  if (polish && !KEYFIT_HAVE_CERES)
    throw InvalidArgument(
        "polish (step 5) needs Ceres: this keyfit was built without it "
        "(KEYFIT_WITH_CERES=OFF)");
  for (std::size_t c = 0; c < channel_tolerances.size(); ++c)
    if (!(channel_tolerances[c] > 0) || !std::isfinite(channel_tolerances[c]))
      throw InvalidArgument("the tolerance of channel " + std::to_string(c) +
                            " must be a number greater than 0");
}

namespace detail {

std::vector<Channel> FitGroupChecked(const Samples& samples,
                                     const std::vector<std::size_t>& channels,
                                     const FitOptions& options, const ChannelCheck& within) {
  if (options.stats) ++options.stats->groups;
  std::vector<Channel> fitted = FitGroup(samples, channels, options, false);
  bool ok = true;
  for (std::size_t k = 0; k < channels.size() && ok; ++k) ok = within(channels[k], fitted[k]);
  if (ok && VectorWithin(samples, channels, fitted, options)) return fitted;
  // The last resort, a key on every sample, checked as the fit was: it reproduces every sample.
  if (options.stats) ++options.stats->last_resorts;
  fitted = FitGroup(samples, channels, options, true);
  for (std::size_t k = 0; k < channels.size(); ++k)
    if (!within(channels[k], fitted[k]))
      throw InvalidArgument("channel '" + samples.infos[channels[k]].name +
                            "': even a key on every sample misses its tolerance (a keyfit bug: "
                            "please report it with the file)");
  return fitted;
}

}  // namespace detail

namespace {

// The groups fitted, each its channels in its order, on options.threads.
std::vector<std::vector<Channel>> FitGroups(const Samples& samples,
                                            const std::vector<Group>& groups, bool gaps,
                                            const FitOptions& options) {
  std::vector<std::vector<Channel>> fitted(groups.size());
  std::atomic<std::size_t> done{0};
  const detail::ChannelCheck within = [&](std::size_t c, const Channel& channel) {
    return MeasureChannel(channel, samples, c, options.ToleranceFor(samples, c)).within();
  };
  auto fit_one = [&](std::size_t gi) {
    const std::vector<std::size_t>& channels = groups[gi].channels;
    fitted[gi] = gaps && samples.Missing(channels[0]) > 0
                     ? FitSeen(samples, channels, options)
                     : detail::FitGroupChecked(samples, channels, options, within);
    if (options.progress) options.progress(++done, groups.size());
  };
  const int threads =
      options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  if (threads == 1) {
    for (std::size_t gi = 0; gi < groups.size(); ++gi) fit_one(gi);
  } else {
    tbb::task_arena arena(threads);
    arena.execute([&] { tbb::parallel_for(std::size_t{0}, groups.size(), fit_one); });
  }
  return fitted;
}

}  // namespace

Clip FitClip(const Samples& samples, const FitOptions& options) {
  options.Validate();
  samples.Validate();
  if (!options.channel_tolerances.empty() &&
      options.channel_tolerances.size() != samples.channels())
    throw InvalidArgument(std::to_string(options.channel_tolerances.size()) +
                          " channel tolerances for " + std::to_string(samples.channels()) +
                          " channels");
  CheckVectors(samples, options);

  const bool gaps = samples.HasGaps();
  const std::vector<Group> groups =
      gaps ? SplitByGaps(samples, MakeGroups(samples, options.keys), options)
           : MakeGroups(samples, options.keys);
  std::vector<std::vector<Channel>> fitted = FitGroups(samples, groups, gaps, options);
  Clip clip;
  clip.infos = samples.infos;
  if (gaps)
    for (std::size_t c = 0; c < samples.channels(); ++c) clip.infos[c].gaps = samples.Gaps(c);
  clip.channels.resize(samples.channels());
  for (std::size_t gi = 0; gi < groups.size(); ++gi)
    for (std::size_t k = 0; k < groups[gi].channels.size(); ++k)
      clip.channels[groups[gi].channels[k]] = std::move(fitted[gi][k]);
  return clip;
}

std::vector<std::size_t> RefitChannels(const Samples& samples, const FitOptions& options,
                                       const std::vector<double>& tolerances,
                                       const std::vector<bool>& redo, Clip* clip) {
  const std::size_t C = samples.channels();
  if (tolerances.size() != C || redo.size() != C || clip->size() != C)
    throw InvalidArgument("RefitChannels: one tolerance, flag and channel per sample channel");
  // The channels to fit, and (--keys per-joint) every channel of a joint with one of them: whole
  // groups, fitted in place on `samples` (FitClip's groups, only those).
  std::vector<bool> listed(C, false);
  std::vector<std::size_t> list;
  for (std::size_t c = 0; c < C; ++c) {
    bool take = redo[c];
    if (!take && options.keys == KeyMode::kPerJoint && !samples.infos[c].joint.empty())
      for (std::size_t d = 0; d < C && !take; ++d)
        take = redo[d] && samples.infos[d].joint == samples.infos[c].joint;
    if (take) list.push_back(c), listed[c] = true;
  }
  if (list.empty()) return list;
  FitOptions o = options;
  o.channel_tolerances.resize(C);
  for (std::size_t c = 0; c < C; ++c)  // those not listed are not fitted: any valid tolerance
    o.channel_tolerances[c] = listed[c] ? tolerances[c] : o.tolerance.For(samples.infos[c]);
  o.Validate();
  samples.Validate();
  CheckVectors(samples, o);
  const bool gaps = samples.HasGaps();
  std::vector<Group> groups;
  for (Group& g : MakeGroups(samples, o.keys))
    if (listed[g.channels.front()]) groups.push_back(std::move(g));
  if (gaps) groups = SplitByGaps(samples, std::move(groups), o);
  std::vector<std::vector<Channel>> fitted = FitGroups(samples, groups, gaps, o);
  for (std::size_t gi = 0; gi < groups.size(); ++gi)
    for (std::size_t k = 0; k < groups[gi].channels.size(); ++k) {
      const std::size_t c = groups[gi].channels[k];
      clip->channels[c] = std::move(fitted[gi][k]);
      clip->infos[c] = samples.infos[c];
      if (gaps) clip->infos[c].gaps = samples.Gaps(c);
    }
  return list;
}

void PolishChannels(const Samples& samples, const FitOptions& options,
                    const std::vector<double>& tolerances, Clip* clip) {
  const std::size_t C = samples.channels();
  if (tolerances.size() != C || clip->size() != C)
    throw InvalidArgument("PolishChannels: one tolerance and channel per sample channel");
  CheckVectors(samples, options);
  if (!options.polish) return;
  FitOptions o = options;
  o.channel_tolerances = tolerances;
  o.Validate();
  if (samples.HasGaps()) {  // FitSeen's groups: fitted again, with the pass
    RefitChannels(samples, o, tolerances, std::vector<bool>(C, true), clip);
    return;
  }
#if KEYFIT_HAVE_CERES
  const std::vector<Group> groups = MakeGroups(samples, o.keys);
  auto polish = [&](std::size_t gi) {
    const std::vector<std::size_t>& channels = groups[gi].channels;
    std::vector<std::vector<Keyframe>> keys;
    for (std::size_t c : channels) keys.push_back(clip->channels[c].keys());
    if (!PolishGroup(samples, channels, o, &keys)) return;
    // Kept channel by channel where it is within tolerance (it is but for rounding); a vector's
    // channels all or none, where the vector is within its tolerance too.
    const std::vector<std::size_t> vector = VectorOf(channels, o);
    std::vector<Channel> polished;
    std::vector<bool> within(channels.size());
    for (std::size_t g = 0; g < channels.size(); ++g) {
      const std::size_t c = channels[g];
      polished.emplace_back(std::move(keys[g]), clip->channels[c].pre(), clip->channels[c].post());
      within[g] = MeasureChannel(polished[g], samples, c, tolerances[c]).within();
    }
    if (!vector.empty()) {
      bool all = VectorWithin(samples, channels, polished, o);
      for (std::size_t g : vector) all = all && within[g];
      for (std::size_t g : vector) within[g] = all;
    }
    for (std::size_t g = 0; g < channels.size(); ++g)
      if (within[g]) clip->channels[channels[g]] = std::move(polished[g]);
  };
  const int threads = o.threads > 0 ? o.threads : tbb::this_task_arena::max_concurrency();
  if (threads == 1) {
    for (std::size_t gi = 0; gi < groups.size(); ++gi) polish(gi);
  } else {
    tbb::task_arena arena(threads);
    arena.execute([&] { tbb::parallel_for(std::size_t{0}, groups.size(), polish); });
  }
#endif
}

}  // namespace keyfit
