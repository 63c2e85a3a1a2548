// Keys of one segment in basis form (times, values, slopes per second, before they become a
// Channel) and their evaluation through the Hermite rows. Private to fit/.
#pragma once

#include <cstddef>
#include <vector>

namespace keyfit::detail {

// Samples of a group of channels that share key times, over one segment (no value jump inside).
struct GroupSamples {
  const double* t = nullptr;     // sample times, strictly increasing
  std::vector<const double*> y;  // per channel (rotations already unwrapped)
  std::vector<double> tol;       // per channel, the bound every sample must meet
  // The channels (indices into y) that are one vector (a quaternion's components), or none: at
  // every sample, the length of the vector of their errors is within vector_tol (each of their
  // own tolerances is then at least that).
  std::vector<std::size_t> vector;
  double vector_tol = 0;
  std::size_t channels() const noexcept { return y.size(); }
  bool in_vector(std::size_t c) const noexcept {
    for (std::size_t v : vector)
      if (v == c) return true;
    return false;
  }
};

// Keys of one segment: shared times, then per channel a value and in/out slopes (per second).
struct SegmentKeys {
  std::vector<double> time;
  std::vector<std::vector<double>> value, in_slope, out_slope;  // [channel][key]
};

// The span walk, written once: calls f(span, begin, end) for each span of the K keys whose times
// key_time(0) .. key_time(K - 1) are given, with the samples [begin, end) of [first, last] that it
// holds, in order. A sample belongs to span s when t < key_time(s + 1); every sample from the last
// key's span on belongs to the last span. Spans that hold no sample are skipped. Needs K >= 2.
template <class KeyTime, class F>
void ForEachSpan(const double* t, std::size_t first, std::size_t last, std::size_t K,
                 KeyTime key_time, F f) {
  std::size_t i = first;
  for (std::size_t s = 0; s + 1 < K && i <= last; ++s) {
    std::size_t end = i;
    if (s + 2 == K) {
      end = last + 1;
    } else {
      const double t1 = key_time(s + 1);
      while (end <= last && t[end] < t1) ++end;
    }
    if (end > i) f(s, i, end);
    i = end;
  }
}

// f(t_i) - y_i over samples [first, last] of channel c, as the Hermite rows give it.
void SegmentErrors(const GroupSamples& samples, std::size_t c, std::size_t first, std::size_t last,
                   const SegmentKeys& keys, std::vector<double>* errors);
// The largest length of the vector's errors / vector_tol over samples [first, last] (inf for NaN;
// 0 without a vector).
double SegmentVectorMaxRatio(const GroupSamples& samples, std::size_t first, std::size_t last,
                             const SegmentKeys& keys);
// The largest |error| / tol over samples [first, last] of channel c (inf for NaN).
double SegmentMaxRatio(const GroupSamples& samples, std::size_t c, std::size_t first,
                       std::size_t last, const SegmentKeys& keys);

}  // namespace keyfit::detail
