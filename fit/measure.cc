#include "fit/measure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "fit/error.h"

namespace keyfit {

std::size_t FitReport::TotalSamples() const noexcept {
  std::size_t n = 0;
  for (const ChannelReport& c : channels) n += c.samples;
  return n;
}

std::size_t FitReport::TotalKeys() const noexcept {
  std::size_t n = 0;
  for (const ChannelReport& c : channels) n += c.keys;
  return n;
}

double FitReport::KeysPerSecond() const noexcept {
  return duration_s > 0 ? static_cast<double>(TotalKeys()) / duration_s : 0.0;
}

bool FitReport::within() const noexcept { return ChannelsOutside() == 0; }

std::size_t FitReport::ChannelsOutside() const noexcept {
  return static_cast<std::size_t>(
      std::count_if(channels.begin(), channels.end(), [](const auto& c) { return !c.within(); }));
}

std::vector<std::size_t> FitReport::WorstFirst() const {
  std::vector<std::size_t> order(channels.size());
  std::iota(order.begin(), order.end(), 0);
  auto ratio = [&](std::size_t i) { return channels[i].max_error / channels[i].tolerance; };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return ratio(a) > ratio(b); });
  return order;
}

double RotationDifferenceDeg(double fitted, double sample) noexcept {
  return std::remainder(fitted - sample, 360.0);
}

ChannelReport MeasureChannel(const Channel& channel, const Samples& samples, std::size_t c,
                             double tolerance) {
  const ChannelInfo& info = samples.infos[c];
  ChannelReport r;
  r.name = info.name;
  r.samples = samples.frames();
  r.keys = channel.size();
  r.tolerance = tolerance;
  r.rotation = info.is_angle();
  ChannelCursor cursor;
  double sum_sq = 0;
  for (std::size_t f = 0; f < samples.frames(); ++f) {
    const double t = samples.times_s[f];
    const double fitted = channel.Evaluate(t, cursor);
    const double sample = samples.at(f, c);
    const double e =
        std::fabs(r.rotation ? RotationDifferenceDeg(fitted, sample) : fitted - sample);
    if (!(e <= r.max_error)) {  // NaN counts as the worst
      r.max_error = std::isnan(e) ? std::numeric_limits<double>::infinity() : e;
      r.max_error_time_s = t;
    }
    sum_sq += e * e;
  }
  r.rms_error = samples.frames() ? std::sqrt(sum_sq / static_cast<double>(samples.frames())) : 0;
  return r;
}

FitReport MeasureFit(const Clip& clip, const Samples& samples, const ToleranceOptions& tolerances) {
  std::unordered_map<std::string, std::size_t> by_name;
  for (std::size_t c = 0; c < clip.size(); ++c) by_name.emplace(clip.infos[c].name, c);
  FitReport report;
  report.frames = samples.frames();
  report.duration_s = samples.frames() > 1 ? samples.times_s.back() - samples.times_s.front() : 0.0;
  report.channels.reserve(samples.channels());
  for (std::size_t s = 0; s < samples.channels(); ++s) {
    const ChannelInfo& info = samples.infos[s];
    const auto it = by_name.find(info.name);
    if (it == by_name.end())
      throw InvalidArgument("the keyframes have no channel '" + info.name + "'");
    report.channels.push_back(
        MeasureChannel(clip.channels[it->second], samples, s, tolerances.For(info)));
  }
  return report;
}

}  // namespace keyfit
