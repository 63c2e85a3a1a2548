#include "cli/common.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>

#include "convert/options.h"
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

const char kExitCodesHelp[] =
    "Exit codes: 0 done (every sample within tolerance); 1 outside tolerance; 2 usage error;\n"
    "3 an input unreadable or malformed; 4 an output not written, or an internal error;\n"
    "5 a valid input that uses something keyfit cannot carry, or that holds nothing to fit\n"
    "(\"unsupported: ...\").";

void AddQuietFlag(CLI::App* app, bool* quiet) {
  app->add_flag("-q,--quiet", *quiet, "Print only errors (and, for verify, what is outside)");
}

std::ostream& NullStream() {
  static std::ostream null(nullptr);  // no buffer: every write fails silently
  return null;
}

void AddToleranceOptions(CLI::App* app, ToleranceArgs* args) {
  app->add_option_function<double>(
         "--rotation-tolerance",
         [args](double v) {
           args->options.rotation_deg = v;
           args->rotation_given = true;
         },
         "Largest error allowed on rotation channels, degrees (with --rotation-error joint: on "
         "each joint's rotation)")
      ->check(kGreaterThanZero)
      ->type_name("DEG")
      ->default_str("0.5");
  app->add_option("--position-tolerance", args->position,
                  "Largest error allowed on other (position) channels: a length (1mm, 0.5cm, "
                  "0.002m, 0.1in) or plain file units; default 1mm in the file's unit, or 0.06% "
                  "of the skeleton's (or motion's) extent when the unit is unknown")
      ->type_name("LENGTH");
  AddChoice(app, "--rotation-error", &args->rotation_error, RotationErrorChoices(),
            "channel: --rotation-tolerance bounds each Euler channel; joint: the "
            "angle of each joint's rotation against the source's");
  app->add_option("--world-tolerance", args->world,
                  "Largest distance allowed between a fitted and a source joint or End Site in "
                  "world space, at every frame: a length (1mm, 0.5cm, 0.002m) or file units")
      ->type_name("LENGTH");
  app->add_option("--units", args->units,
                  "The file's length unit (m, cm, mm, in); default: inferred from a human "
                  "skeleton's height")
      ->check(CLI::IsMember({"m", "cm", "mm", "in"}).description(""))
      ->type_name("m|cm|mm|in");
  app->add_option("--skeleton", args->skeleton,
                  "The ASF of an AMC input, or a BVH (or ASF) whose skeleton a CSV's channels "
                  "drive (matched by name), for joint and world errors")
      ->type_name("FILE.bvh|FILE.asf");
  app->add_option("--take", args->take,
                  "An FBX input's take (animation stack) by name (default: fit every take, each to "
                  "OUT.TAKE.*; verify: the only or active one); keyfit info lists them")
      ->type_name("NAME");
  app->add_option("--scale", args->scale,
                  "glTF output of a skeleton: metres per file unit, for a file whose unit is "
                  "unknown (instead of --units)")
      ->check(kGreaterThanZero)
      ->type_name("M");
  app->add_option("--weight-tolerance", args->weight_tolerance,
                  "A glTF refit: largest error allowed on morph target weights")
      ->check(kGreaterThanZero)
      ->type_name("W")
      ->capture_default_str();
  app->add_option("--tolerance", args->overrides,
                  "PATTERN=VALUE: tolerance for channels whose name matches the glob (* and ?), "
                  "in the channel's unit; repeatable, the last match wins")
      ->type_name("PATTERN=VALUE");
}

void AddFrameTimeOption(CLI::App* app, double* frame_time_s) {
  auto* seconds = app->add_option("--frame-time", *frame_time_s,
                                  "Seconds between rows of a CSV without a time column, or between "
                                  "frames of an AMC (default 1/120)")
                      ->check(kGreaterThanZero);
  app->add_option_function<double>(
         "--fps", [frame_time_s](double fps) { *frame_time_s = 1.0 / fps; },
         "Frames per second, in place of --frame-time (an AMC stores none: 120 by default)")
      ->check(kGreaterThanZero)
      ->excludes(seconds);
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
