// What the keyfit subcommands share: exit codes, tolerance options, reports, progress.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <iosfwd>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "fit/measure.h"
#include "fit/tolerance.h"
#include "io/sampled.h"

namespace keyfit::cli {

// Documented in docs/command-line.md ("Exit codes") and in every --help (kExitCodesHelp).
enum ExitCode : int {
  kExitOk = 0,
  kExitOutsideTolerance = 1,  // verify (or a fit check) found a sample outside tolerance
  kExitUsage = 2,             // bad command line
  kExitBadInput = 3,          // an input that cannot be read or is malformed
  kExitWriteFailed = 4,       // an output that cannot be written, or an internal error
  kExitUnsupported = 5,       // a valid input that uses something keyfit cannot carry
};
// The table above as --help prints it.
extern const char kExitCodesHelp[];
// -q, --quiet: every subcommand takes it (print only errors).
void AddQuietFlag(CLI::App* app, bool* quiet);
// A stream that discards what is written to it (what -q silences).
std::ostream& NullStream();

// A usage error found after parsing (an inconsistent combination of options).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A CLI11 check for a number that must be greater than 0 (and finite), saying so.
extern const CLI::Validator kGreaterThanZero;

// An option that takes one of the names of `choices` (CLI11's checked transformer), shown in the
// help as name|name=default.
template <class T>
CLI::Option* AddChoice(CLI::App* app, const std::string& name, T* value,
                       const std::vector<std::pair<std::string, T>>& choices,
                       const std::string& help) {
  std::map<std::string, T> map(choices.begin(), choices.end());
  std::string names, fallback;
  for (const auto& [text, v] : choices) {
    names += (names.empty() ? "" : "|") + text;
    if (v == *value) fallback = text;
  }
  return app->add_option(name, *value, help)
      ->transform(CLI::CheckedTransformer(map).description(""))
      ->type_name(names)
      ->default_str(fallback);
}

enum class RotationError { kChannel, kJoint };

// The tolerance options shared by fit and verify, as given; cli/tolerances.h resolves them for a
// file (its unit, its skeleton).
struct ToleranceArgs {
  ToleranceOptions options;            // rotation_deg (set by --rotation-tolerance)
  bool rotation_given = false;         // --rotation-tolerance was on the command line
  std::string position;                // a length; "" for the default (1 mm)
  std::vector<std::string> overrides;  // PATTERN=VALUE
  RotationError rotation_error = RotationError::kChannel;
  std::string world;     // a length; "" for none
  std::string units;     // m, cm, mm, in; "" to infer
  std::string skeleton;  // a BVH whose skeleton a CSV's channels drive
};
void AddToleranceOptions(CLI::App* app, ToleranceArgs* args);
// --frame-time SECONDS and --fps F: the sampling of a CSV without a time column, or of an AMC
// (which stores none; CMU's is 120 fps, the default).
void AddFrameTimeOption(CLI::App* app, double* frame_time_s);

// Reads a sampled input: BVH, CSV, or an AMC with the ASF `asf` (its skeleton; "" when none was
// given, which is a UsageError for an AMC). frame_time_s: as AddFrameTimeOption sets it (0: none
// given). Sets *note when it had to assume something (an AMC's 120 fps).
SampledFile ReadInput(const std::string& path, double frame_time_s, const std::string& asf,
                      std::string* note);
bool IsAsfPath(const std::string& path);

struct FileReport {
  std::string input, output;
  FitReport report;
  std::string length_unit;  // "m", "cm", "mm", "in"; "" when unknown
  double mm_per_unit = 0;   // 0 when unknown
  std::string unit_reason;  // given, or inferred and why
  std::string position_note;
  bool euler_filter = false;
  std::vector<std::pair<std::string, std::size_t>> filtered;  // joint, frames flipped
  double joint_angle_bound_deg = 0, world_bound = 0;          // 0: none (world: file units)
  std::string input_note;                                     // what reading had to assume
  std::string output_note;  // what the output holds, when it says more than the keys (glTF)
  std::size_t output_bytes = 0, dense_bytes = 0;  // glTF: animation bytes, and dense float32's
};

// One line per file: channels, frames, keys, worst channel error against tolerance, and with a
// skeleton the worst joint angle and world distance; time (if >= 0).
void PrintSummary(std::ostream& out, const std::string& name, const FileReport& file,
                  double seconds);
// Notes a reader of the summary needs: an unknown length unit (and what the position tolerance
// became), the Euler filter's flips. Nothing when there is nothing to say.
void PrintNotes(std::ostream& out, const FileReport& file);
// Fills each channel's lower bound of spans at its tolerance (fit/lower_bound.h) for channel c of
// `samples` (the report's channels in the samples' order), and the time it took.
void AddLowerBounds(FitReport* report, const Samples& samples);
// The `count` worst channels, worst first (by error / tolerance); with lower bounds, their spans
// and bound.
void PrintWorstChannels(std::ostream& out, const FitReport& report, std::size_t count);

// The --report JSON (format in README.md, "The report file").
std::string FormatReportJson(const std::vector<FileReport>& files, const std::string& command);

// A progress bar on stderr, drawn only when stderr is a terminal; safe from worker threads.
class Progress {
 public:
  Progress(std::ostream& err, bool enabled);
  ~Progress();
  void Update(const std::string& label, std::size_t done, std::size_t total);
  void Clear();

 private:
  std::ostream& err_;
  bool enabled_;
  bool drawn_ = false;
  std::mutex mutex_;
};
bool StderrIsTerminal();

}  // namespace keyfit::cli
