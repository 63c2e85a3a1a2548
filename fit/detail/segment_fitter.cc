// Steps 2 to 4 of the fitter (see fit/fitter.cc) over one segment, then step 5 (ceres_polish.cc).
#include "fit/detail/segment_fitter.h"

#include <algorithm>
#include <cmath>

#if KEYFIT_HAVE_CERES
#include "fit/detail/ceres_polish.h"
#endif
#include "fit/detail/window_solver.h"

namespace keyfit::detail {
namespace {

constexpr std::size_t kFirstGallop = 8;  // PlaceForward's first step, in samples

double FiniteDifferenceSlope(const double* t, const double* y, std::size_t i, std::size_t first,
                             std::size_t last) {
  if (first == last) return 0;
  const std::size_t a = i > first ? i - 1 : i;
  const std::size_t b = i < last ? i + 1 : i;
  return (y[b] - y[a]) / (t[b] - t[a]);
}

// The greedy fitter of one segment for a group of channels.
class SegmentFitter {
 public:
  SegmentFitter(const GroupSamples& s, std::size_t first, std::size_t last, double t0, double t1,
                const SegmentFitOptions& o)
      : s_(s),
        first_(first),
        last_(last),
        t0_(t0),
        t1_(t1),
        o_(o),
        G_(s.channels()),
        h_(last > first ? (s.t[last] - s.t[first]) / static_cast<double>(last - first) : 1.0),
        lookback_(std::clamp(o.lookback, 1, kMaxWindowKeys - 2)) {
    Reset();
  }

  SegmentKeys Run() {
    if (o_.dense) {
      KeyOnEverySample();
      return std::move(keys_);
    }
    AddKey(t0_, first_);
    for (std::size_t c = 0; c < G_; ++c) SetKey(c, 0, s_.y[c][first_], Fd(c, first_));
    PlaceForward();
    if (o_.remove_keys) RemoveKeys();
#if KEYFIT_HAVE_CERES
    if (o_.polish)
      PolishSegment(s_, first_, last_, o_.broken_tangents, o_.polish_iterations, &keys_);
#endif
    return std::move(keys_);
  }

 private:
  void Reset() {
    keys_ = SegmentKeys();
    keys_.value.resize(G_);
    keys_.in_slope.resize(G_);
    keys_.out_slope.resize(G_);
    sample_.clear();
  }

  double Fd(std::size_t c, std::size_t i) const {
    return FiniteDifferenceSlope(s_.t, s_.y[c], i, first_, last_);
  }

  void AddKey(double time, std::size_t sample) {
    keys_.time.push_back(time);
    sample_.push_back(sample);
    for (std::size_t c = 0; c < G_; ++c) {
      keys_.value[c].push_back(0);
      keys_.in_slope[c].push_back(0);
      keys_.out_slope[c].push_back(0);
    }
  }

  void SetKey(std::size_t c, std::size_t k, double v, double slope) {
    keys_.value[c][k] = v;
    keys_.in_slope[c][k] = keys_.out_slope[c][k] = slope;
  }

  void EraseKey(std::size_t k) {
    const auto at = [k](auto& v) { v.erase(v.begin() + static_cast<long>(k)); };
    at(keys_.time);
    at(sample_);
    for (std::size_t c = 0; c < G_; ++c) {
      at(keys_.value[c]);
      at(keys_.in_slope[c]);
      at(keys_.out_slope[c]);
    }
  }

  // Key k of channel c as a window key.
  WindowKey Window(std::size_t c, std::size_t k) const {
    const std::size_t i = std::min(sample_[k], last_);
    return {keys_.time[k],         keys_.value[c][k], keys_.in_slope[c][k],
            keys_.out_slope[c][k], s_.y[c][i],        Fd(c, i)};
  }

  void Store(std::size_t c, std::size_t k, const WindowKey& w) {
    keys_.value[c][k] = w.v;
    keys_.in_slope[c][k] = w.in;
    keys_.out_slope[c][k] = w.out;
  }

  bool SolveWindow(std::size_t c, std::size_t i0, std::size_t i1, WindowKey* w, int K,
                   bool fixed_first, bool fixed_last) {
    return solver_.Solve(s_.t, s_.y[c], i0, i1, w, K, fixed_first, fixed_last, o_.broken_tangents,
                         o_.regularization, h_, s_.tol[c], o_.lawson_iterations);
  }

  double KeyTime(std::size_t sample) const { return sample == last_ ? t1_ : s_.t[sample]; }

  // The last sample at or before i that step 3 tries a key on (SegmentFitOptions::key_stride).
  std::size_t Candidate(std::size_t i) const {
    return i >= last_ ? last_ : i / o_.key_stride * o_.key_stride;
  }

  // Step 3, as a forward sweep: from the last key, the furthest sample that the next key can be
  // put on while every sample since the last fixed key stays within tolerance (galloping, then
  // bisection). The `lookback` keys before the new one move with it; keys before them stay.
  void PlaceForward() {
    // Galloping starts 8 samples on: keys of motion capture are most often tens of samples
    // apart, so a few doublings reach them, and a key that is closer costs only a bisection.
    std::size_t guess = kFirstGallop;
    std::vector<WindowKey> best, trial;
    while (keys_.time.back() < t1_) {
      const std::size_t j = keys_.time.size() - 1;
      const std::size_t cur = sample_[j];
      if (cur >= last_) {  // only the end key at t1 > t[last] is left: no samples in its span
        AddKey(t1_, last_ + 1);
        for (std::size_t c = 0; c < G_; ++c) {
          const double slope = keys_.out_slope[c][j];
          SetKey(c, j + 1, keys_.value[c][j] + slope * (t1_ - keys_.time[j]), slope);
        }
        break;
      }
      const std::size_t back = std::min<std::size_t>(lookback_, j + 1);
      const std::size_t stride = back + 1;
      // lo: the furthest sample known to take the new key; first the next sample, which always
      // does (the trivial step below), tried only when no sample further on does.
      std::size_t lo = cur + 1;
      bool have_best = false;
      bool on_sample = true;       // the trivial step puts its key on the sample, even the last one
      std::size_t hi = last_ + 1;  // first candidate known to fail (last_ + 1: none yet)
      std::size_t step = guess;
      while (lo < last_) {
        const std::size_t c = Candidate(std::min(cur + step, last_));
        step *= 2;
        if (c <= lo) continue;
        if (!TryExtend(j, back, c, &trial)) {
          hi = c;
          break;
        }
        lo = c;
        best.swap(trial);
        have_best = true, on_sample = false;
      }
      while (hi <= last_ && hi - lo > 1) {
        std::size_t mid = Candidate(lo + (hi - lo) / 2);
        if (mid <= lo) {
          // No candidate between them: done, unless none after the last key fits, when the
          // samples before the first that does not are tried, as without a stride.
          if (have_best) break;
          mid = lo + (hi - lo) / 2;
        }
        if (TryExtend(j, back, mid, &trial)) {
          lo = mid;
          best.swap(trial);
          have_best = true, on_sample = false;
        } else {
          hi = mid;
        }
      }
      if (!have_best) {
        // The trivial step: a key on the next sample, fitted if it can be, else through it
        // (always within tolerance).
        if (TryExtend(j, back, lo, &trial)) {
          best.swap(trial);
          on_sample = false;
        } else {
          best.resize(G_ * stride);
          for (std::size_t c = 0; c < G_; ++c) {
            for (std::size_t q = 0; q < back; ++q)
              best[c * stride + q] = Window(c, j + 1 - back + q);
            const double slope = Fd(c, lo);
            best[c * stride + back] = {s_.t[lo], s_.y[c][lo], slope, slope, s_.y[c][lo], slope};
          }
        }
      }
      const double key_time = on_sample ? s_.t[lo] : KeyTime(lo);
      AddKey(key_time, key_time > s_.t[lo] ? last_ + 1 : lo);
      for (std::size_t c = 0; c < G_; ++c)
        for (std::size_t q = 0; q <= back; ++q) Store(c, j + 1 - back + q, best[c * stride + q]);
      guess = std::max<std::size_t>(2, lo - cur);
    }
  }

  // Keys j - back + 1 .. j and a new key on sample c free, the key before them (if any) fixed.
  bool TryExtend(std::size_t j, std::size_t back, std::size_t c, std::vector<WindowKey>* out) {
    const std::size_t lo_key = j + 1 - back;
    const bool has_prev = lo_key > 0;
    const std::size_t from = has_prev ? lo_key - 1 : lo_key;
    const std::size_t stride = back + 1;
    out->resize(G_ * stride);
    const int K = static_cast<int>(j + 2 - from);
    auto window = [&](std::size_t ch, WindowKey* w) {
      int k = 0;
      for (std::size_t q = from; q <= j; ++q) w[k++] = Window(ch, q);
      const double slope = Fd(ch, c);
      w[k] = {KeyTime(c), s_.y[ch][c], slope, slope, s_.y[ch][c], slope};
    };
    auto keep = [&](std::size_t ch, const WindowKey* w) {
      std::copy(w + (has_prev ? 1 : 0), w + K, out->begin() + static_cast<long>(ch * stride));
    };
    for (std::size_t ch = 0; ch < G_; ++ch) {
      if (s_.in_vector(ch)) continue;
      WindowKey w[kMaxWindowKeys];
      window(ch, w);
      if (!SolveWindow(ch, sample_[from], c, w, K, has_prev, false)) return false;
      keep(ch, w);
    }
    if (s_.vector.empty()) return true;
    WindowKey* w = VectorWindows();
    for (std::size_t v = 0; v < s_.vector.size(); ++v) window(s_.vector[v], w + v * kMaxWindowKeys);
    if (!SolveVector(sample_[from], c, K, has_prev, false)) return false;
    for (std::size_t v = 0; v < s_.vector.size(); ++v) keep(s_.vector[v], w + v * kMaxWindowKeys);
    return true;
  }

  // The vector's windows, kMaxWindowKeys keys for each of its channels in turn.
  WindowKey* VectorWindows() {
    vector_keys_.resize(s_.vector.size() * kMaxWindowKeys);
    return vector_keys_.data();
  }

  // The vector's windows (VectorWindows) solved as one.
  bool SolveVector(std::size_t i0, std::size_t i1, int K, bool fixed_first, bool fixed_last) {
    const std::size_t V = s_.vector.size();
    vector_y_.resize(V);
    vector_w_.resize(V);
    for (std::size_t v = 0; v < V; ++v) {
      vector_y_[v] = s_.y[s_.vector[v]];
      vector_w_[v] = vector_keys_.data() + v * kMaxWindowKeys;
    }
    return solver_.SolveVector(s_.t, vector_y_.data(), V, i0, i1, vector_w_.data(), K, fixed_first,
                               fixed_last, o_.broken_tangents, o_.regularization, h_, s_.vector_tol,
                               o_.lawson_iterations);
  }

  // Step 4: drop a key when its neighbours, re-optimized with the keys beyond them fixed, keep
  // every sample of the window within tolerance.
  void RemoveKeys() {
    std::vector<WindowKey> sol(G_ * 2);
    std::size_t j = 1;
    while (j + 1 < keys_.time.size()) {
      const bool has_left = j >= 2, has_right = j + 2 < keys_.time.size();
      std::size_t ids[4];
      int K = 0;
      if (has_left) ids[K++] = j - 2;
      ids[K++] = j - 1;
      ids[K++] = j + 1;
      if (has_right) ids[K++] = j + 2;
      const std::size_t i0 = sample_[ids[0]];
      const std::size_t i1 = std::min(sample_[ids[K - 1]], last_);
      bool ok = true;
      for (std::size_t ch = 0; ch < G_ && ok; ++ch) {
        if (s_.in_vector(ch)) continue;
        WindowKey w[4];
        for (int k = 0; k < K; ++k) w[k] = Window(ch, ids[k]);
        ok = SolveWindow(ch, i0, i1, w, K, has_left, has_right);
        sol[2 * ch] = w[has_left ? 1 : 0];
        sol[2 * ch + 1] = w[has_left ? 2 : 1];
      }
      if (ok && !s_.vector.empty()) {
        WindowKey* w = VectorWindows();
        for (std::size_t v = 0; v < s_.vector.size(); ++v)
          for (int k = 0; k < K; ++k) w[v * kMaxWindowKeys + k] = Window(s_.vector[v], ids[k]);
        ok = SolveVector(i0, i1, K, has_left, has_right);
        for (std::size_t v = 0; v < s_.vector.size() && ok; ++v) {
          sol[2 * s_.vector[v]] = w[v * kMaxWindowKeys + (has_left ? 1 : 0)];
          sol[2 * s_.vector[v] + 1] = w[v * kMaxWindowKeys + (has_left ? 2 : 1)];
        }
      }
      if (!ok) {
        ++j;
        continue;
      }
      for (std::size_t ch = 0; ch < G_; ++ch) {
        Store(ch, j - 1, sol[2 * ch]);
        Store(ch, j + 1, sol[2 * ch + 1]);
      }
      EraseKey(j);
    }
  }

  // The promise's last resort: a key on every sample reproduces the data exactly.
  void KeyOnEverySample() {
    Reset();
    for (std::size_t i = first_; i <= last_; ++i) AddKey(s_.t[i], i);
    if (t1_ > s_.t[last_]) AddKey(t1_, last_ + 1);
    for (std::size_t c = 0; c < G_; ++c) {
      for (std::size_t i = first_; i <= last_; ++i) SetKey(c, i - first_, s_.y[c][i], Fd(c, i));
      if (t1_ > s_.t[last_]) SetKey(c, keys_.time.size() - 1, s_.y[c][last_], 0);
    }
  }

  const GroupSamples& s_;
  const std::size_t first_, last_;
  const double t0_, t1_;
  const SegmentFitOptions& o_;
  const std::size_t G_;
  const double h_;  // the mean sample interval, seconds
  const std::size_t lookback_;
  SegmentKeys keys_;
  std::vector<std::size_t> sample_;  // per key: its sample, or last_ + 1 for a key after them
  WindowSolver solver_;
  std::vector<WindowKey> vector_keys_;  // SolveVector's windows, and their pointers and samples
  std::vector<WindowKey*> vector_w_;
  std::vector<const double*> vector_y_;
};

}  // namespace

SegmentKeys FitSegment(const GroupSamples& samples, std::size_t first, std::size_t last, double t0,
                       double t1, const SegmentFitOptions& options) {
  return SegmentFitter(samples, first, last, t0, t1, options).Run();
}

}  // namespace keyfit::detail
