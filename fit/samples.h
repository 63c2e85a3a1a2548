// Sampled channels: the fitter's input. One value per channel per frame, at increasing times.
// Plain data in the manner of ozz-animation's raw types: fill it, then Validate().
#pragma once

#include <cstddef>
#include <vector>

#include "runtime/clip.h"

namespace keyfit {

// A time within this fraction of a frame of a frame's time is on that frame (FrameCount, a bake's
// first frame).
inline constexpr double kOnFrame = 1e-6;
// Two times closer than this (seconds) are one time where time lists are merged (measure times,
// a glTF's keys and a frame grid).
inline constexpr double kSameTimeS = 1e-6;

// How many frames start + k * frame_time_s lie in [start, end] (at least 1): the last counted when
// within kOnFrame of a frame of end, or within the float32 rounding of end (a time read from
// a float32 file). Throws InvalidArgument for a frame time that is not positive, an end before
// the start, or more than 100 million frames.
std::size_t FrameCount(double start_s, double end_s, double frame_time_s);

struct Samples {
  std::vector<ChannelInfo> infos;
  std::vector<double> times_s;  // one per frame
  double frame_time_s = 0;      // the uniform step, as the source gave it; 0 when not uniform
  std::vector<double> values;   // frame-major: values[frame * channels() + channel]
                                // NaN: a missing sample (a gap, e.g. a marker out of sight)

  std::size_t frames() const noexcept { return times_s.size(); }
  std::size_t channels() const noexcept { return infos.size(); }
  double at(std::size_t frame, std::size_t channel) const noexcept {
    return values[frame * infos.size() + channel];
  }
  // The samples of one channel, in frame order.
  std::vector<double> ChannelValues(std::size_t channel) const;
  // The same frames with only the given channels, in the order given (each < channels()).
  Samples Select(const std::vector<std::size_t>& which) const;
  // Whether any sample is missing (NaN); the missing samples of one channel; its runs of them.
  bool HasGaps() const noexcept;
  std::size_t Missing(std::size_t channel) const noexcept;
  std::vector<Gap> Gaps(std::size_t channel) const;

  // The rules, checked in this order; throws InvalidArgument naming the frame and channel:
  //  1. at least one frame and one channel;
  //  2. values holds frames() x channels() numbers;
  //  3. times are finite and increase strictly;
  //  4. every value is finite or NaN (missing), not infinite;
  //  5. frame_time_s is finite and not negative.
  void Validate() const;
};

}  // namespace keyfit
