// What the keyfit subcommands share: exit codes, options, progress.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <iosfwd>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "convert/formats.h"
#include "convert/report.h"
#include "convert/tolerances.h"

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

void AddToleranceOptions(CLI::App* app, ToleranceArgs* args);
// --frame-time SECONDS and --fps F: the sampling of a CSV without a time column, or of an AMC
// (which stores none; CMU's is 120 fps, the default).
void AddFrameTimeOption(CLI::App* app, double* frame_time_s);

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
