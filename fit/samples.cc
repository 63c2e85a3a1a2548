#include "fit/samples.h"

#include <cmath>
#include <string>

#include "fit/error.h"

namespace keyfit {

std::size_t FrameCount(double start_s, double end_s, double frame_time_s) {
  if (!(frame_time_s > 0) || !std::isfinite(frame_time_s))
    throw InvalidArgument("the frame time must be a positive number");
  if (!(end_s >= start_s) || !std::isfinite(start_s) || !std::isfinite(end_s))
    throw InvalidArgument("the end (" + std::to_string(end_s) + " s) is before the start (" +
                          std::to_string(start_s) + " s)");
  const double frames = (end_s - start_s) / frame_time_s;
  // float32 stores a time to 2^-24 of itself: a stored end may fall short of its frame by that.
  const double slack = std::max(kOnFrame, std::ldexp(std::fabs(end_s), -22) / frame_time_s);
  const double n = std::floor(frames + slack) + 1;
  if (n > 1e8) throw InvalidArgument("more than 100 million frames at that frame time");
  return static_cast<std::size_t>(n);
}

std::vector<double> Samples::ChannelValues(std::size_t channel) const {
  std::vector<double> out(frames());
  const std::size_t n = channels();
  for (std::size_t f = 0; f < out.size(); ++f) out[f] = values[f * n + channel];
  return out;
}

Samples Samples::Select(const std::vector<std::size_t>& which) const {
  Samples out;
  out.times_s = times_s;
  out.frame_time_s = frame_time_s;
  for (std::size_t c : which) out.infos.push_back(infos[c]);
  const std::size_t n = channels(), m = which.size();
  out.values.resize(frames() * m);
  for (std::size_t f = 0; f < frames(); ++f)
    for (std::size_t k = 0; k < m; ++k) out.values[f * m + k] = values[f * n + which[k]];
  return out;
}

bool Samples::HasGaps() const noexcept {
  for (double v : values)
    if (std::isnan(v)) return true;
  return false;
}

std::size_t Samples::Missing(std::size_t channel) const noexcept {
  std::size_t missing = 0;
  for (std::size_t f = 0; f < frames(); ++f) missing += std::isnan(at(f, channel)) ? 1 : 0;
  return missing;
}

std::vector<Gap> Samples::Gaps(std::size_t channel) const {
  return GapsOf(
      frames(), [&](std::size_t f) { return std::isnan(at(f, channel)); },
      [&](std::size_t f) { return times_s[f]; });
}

void Samples::Validate() const {
  if (frames() == 0) throw InvalidArgument("no frames to fit");
  if (channels() == 0) throw InvalidArgument("no channels to fit");
  if (values.size() != frames() * channels())
    throw InvalidArgument(std::to_string(values.size()) + " values for " +
                          std::to_string(frames()) + " frames of " + std::to_string(channels()) +
                          " channels");
  for (std::size_t f = 0; f < frames(); ++f) {
    if (!std::isfinite(times_s[f]) || (f > 0 && !(times_s[f] > times_s[f - 1])))
      throw InvalidArgument("frame " + std::to_string(f) +
                            ": sample times must be finite and increase strictly");
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isinf(values[i]))
      throw InvalidArgument("frame " + std::to_string(i / channels()) + ", channel '" +
                            infos[i % channels()].name + "': the sample is infinite");
  }
  if (!std::isfinite(frame_time_s) || frame_time_s < 0)
    throw InvalidArgument("the frame time must be a finite number of seconds, 0 or more");
}

}  // namespace keyfit
