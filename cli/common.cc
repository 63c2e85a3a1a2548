#include "cli/common.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>

#include "fit/error.h"

namespace keyfit::cli {

const CLI::Validator kGreaterThanZero(
    [](std::string& text) -> std::string {
      double value = 0;
      if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is not a number";
      if (!(value > 0) || !std::isfinite(value)) return "must be greater than 0, got " + text;
      return "";
    },
    "> 0");

ToleranceOptions ToleranceArgs::ToOptions() const {
  ToleranceOptions t = options;
  try {
    for (const std::string& o : overrides) t.overrides.push_back(ParseToleranceOverride(o));
    t.Validate();
  } catch (const InvalidArgument& e) {
    throw UsageError(std::string("--tolerance: ") + e.what());
  }
  return t;
}

void AddToleranceOptions(CLI::App* app, ToleranceArgs* args) {
  app->add_option("--rotation-tolerance", args->options.rotation_deg,
                  "Largest error allowed on rotation channels, degrees")
      ->check(kGreaterThanZero)
      ->capture_default_str();
  app->add_option("--position-tolerance", args->options.position,
                  "Largest error allowed on other (position) channels, file units")
      ->check(kGreaterThanZero)
      ->capture_default_str();
  app->add_option("--tolerance", args->overrides,
                  "PATTERN=VALUE: tolerance for channels whose name matches the glob (* and ?), "
                  "in the channel's unit; repeatable, the last match wins")
      ->type_name("PATTERN=VALUE");
}

void AddFrameTimeOption(CLI::App* app, double* frame_time_s) {
  app->add_option("--frame-time", *frame_time_s,
                  "Seconds between rows, for a CSV without a time column")
      ->check(kGreaterThanZero);
}

namespace {

std::string Unit(const ChannelReport& c) { return c.rotation ? "deg" : "units"; }

}  // namespace

void PrintSummary(std::ostream& out, const std::string& name, const FitReport& r, double seconds) {
  const std::size_t samples = r.TotalSamples();
  const std::size_t keys = r.TotalKeys();
  const std::vector<std::size_t> worst = r.WorstFirst();
  std::string worst_text = "no channels";
  if (!worst.empty()) {
    const ChannelReport& w = r.channels[worst.front()];
    worst_text = fmt::format("worst {:.4g}/{:g} {} ({} at {:.4g} s)", w.max_error, w.tolerance,
                             Unit(w), w.name, w.max_error_time_s);
  }
  out << fmt::format(
      "{}: {} channels, {} frames, {} keys ({:.1f}% of samples), {}, {}{}\n", name,
      r.channels.size(), r.frames, keys,
      samples ? 100.0 * static_cast<double>(keys) / static_cast<double>(samples) : 0.0, worst_text,
      r.within() ? "within tolerance"
                 : fmt::format("{} channels OUTSIDE tolerance", r.ChannelsOutside()),
      seconds >= 0 ? fmt::format(", {:.3f} s", seconds) : std::string());
}

void PrintWorstChannels(std::ostream& out, const FitReport& r, std::size_t count) {
  const std::vector<std::size_t> order = r.WorstFirst();
  if (order.empty()) return;
  out << fmt::format("  {:<36} {:>6} {:>11} {:>11} {:>9} {:>9}\n", "worst channels", "keys",
                     "max error", "rms error", "tolerance", "at (s)");
  for (std::size_t i = 0; i < order.size() && i < count; ++i) {
    const ChannelReport& c = r.channels[order[i]];
    out << fmt::format("  {:<36} {:>6} {:>11.4g} {:>11.4g} {:>9g} {:>9.4g}{}\n", c.name, c.keys,
                       c.max_error, c.rms_error, c.tolerance, c.max_error_time_s,
                       c.within() ? "" : "  OUTSIDE");
  }
}

std::string FormatReportJson(const std::vector<FileReport>& files, const std::string& command) {
  using nlohmann::json;
  json doc;
  doc["format"] = "keyfit-report";
  doc["version"] = 1;
  doc["command"] = command;
  json list = json::array();
  bool all_within = true;
  for (const FileReport& f : files) {
    const FitReport& r = f.report;
    json channels = json::array();
    for (const ChannelReport& c : r.channels) {
      channels.push_back({{"name", c.name},
                          {"unit", Unit(c)},
                          {"samples", c.samples},
                          {"keys", c.keys},
                          {"max_error", c.max_error},
                          {"max_error_time_s", c.max_error_time_s},
                          {"rms_error", c.rms_error},
                          {"tolerance", c.tolerance},
                          {"within", c.within()}});
    }
    json totals = {{"channels", r.channels.size()},
                   {"frames", r.frames},
                   {"duration_s", r.duration_s},
                   {"samples", r.TotalSamples()},
                   {"keys", r.TotalKeys()},
                   {"keys_per_second", r.KeysPerSecond()},
                   {"sample_bytes_float32", r.SampleBytes()},
                   {"key_bytes_float32", r.KeyBytes()},
                   {"channels_outside", r.ChannelsOutside()},
                   {"within", r.within()}};
    if (command == "fit") totals["fit_seconds"] = r.fit_seconds;
    json file = {{"input", f.input}};
    if (!f.output.empty()) file["output"] = f.output;
    file["totals"] = std::move(totals);
    file["channels"] = std::move(channels);
    list.push_back(std::move(file));
    all_within = all_within && r.within();
  }
  doc["within"] = all_within;
  doc["files"] = std::move(list);
  return doc.dump(1) + "\n";
}

bool StderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(std::ostream& err, bool enabled) : err_(err), enabled_(enabled) {}

Progress::~Progress() { Clear(); }

void Progress::Update(const std::string& label, std::size_t done, std::size_t total) {
  if (!enabled_ || total == 0) return;
  std::lock_guard<std::mutex> lock(mutex_);
  constexpr std::size_t kWidth = 30;
  const std::size_t filled = done * kWidth / total;
  err_ << "\r\033[K" << label << " [" << std::string(filled, '#')
       << std::string(kWidth - filled, ' ') << "] " << done << "/" << total << std::flush;
  drawn_ = true;
}

void Progress::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (drawn_) err_ << "\r\033[K" << std::flush;
  drawn_ = false;
}

}  // namespace keyfit::cli
