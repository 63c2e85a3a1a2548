// What a fit or a verification reports of one file (or one glTF animation): its measures and
// what was decided on the way; printed as the summary line and notes, written as the report JSON
// (docs/report.md) and the HTML page (convert/html_report.h).
#pragma once

#include <cstddef>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "fit/measure.h"
#include "fit/samples.h"

namespace keyfit {

struct FileReport {
  std::string input, output;
  std::string animation;  // a glTF's animation, by name ("" for every other input)
  FitReport report;
  std::string length_unit;  // "m", "cm", "mm", "in"; "" when unknown
  double mm_per_unit = 0;   // 0 when unknown
  std::string unit_reason;  // given, or inferred and why
  std::string position_note;
  bool euler_filter = false;
  std::vector<std::pair<std::string, std::size_t>> filtered;  // joint, frames flipped
  double joint_angle_bound_deg = 0, world_bound = 0;          // 0: none (world: file units)
  double leaf_angle_bound_deg = 0;  // the joints no distance sees (no child), with a world bound
  std::string input_note;           // what reading had to assume
  std::string output_note;          // what the output holds, when it says more than the keys (glTF)
  std::string measured_at;          // the times measured, when not just the source's samples (glTF)
  std::size_t output_bytes = 0, dense_bytes = 0;  // glTF: animation bytes, and dense float32's
  std::vector<int> joint_nodes;  // a glTF refit: each joint's node index in the file (-1: none)
  // What the fit did (fit/fitter.h's FitStats): channel groups fitted, of them those that ended
  // on the last resort (a key on every sample), and (bounds a viewer sees) the rounds.
  std::size_t groups_fitted = 0, last_resorts = 0;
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

// The --report JSON (format in docs/report.md).
std::string FormatReportJson(const std::vector<FileReport>& files, const std::string& command);

// The name a report goes by: the input, and a glTF animation's name in brackets.
std::string ReportName(const FileReport& file);

}  // namespace keyfit
