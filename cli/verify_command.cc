#include <ostream>

#include "cli/commands.h"
#include "fit/error.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/keyfile.h"
#include "io/sampled.h"

namespace keyfit::cli {

CLI::App* RegisterVerify(CLI::App& app, VerifyArgs* args) {
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Evaluate a keyframe file at every sample of INPUT and compare with the tolerance. Exit 0: "
      "every sample within tolerance; 1: some outside; 2: usage; 3: unreadable or malformed input");
  cmd->add_option("INPUT", args->input, "The sampled source (BVH or CSV)")->required();
  cmd->add_option("KEYS", args->keys, "The keyframe file (.json)")->required();
  AddFrameTimeOption(cmd, &args->frame_time_s);
  AddToleranceOptions(cmd, &args->tolerance);
  cmd->add_option("--report", args->report, "Also write the error report as JSON to this file");
  cmd->add_flag("-q,--quiet", args->quiet, "Print only errors and channels outside tolerance");
  return cmd;
}

int RunVerify(const VerifyArgs& args, std::ostream& out, std::ostream& err) {
  ToleranceOptions tolerance;
  try {
    tolerance = args.tolerance.ToOptions();
  } catch (const UsageError& e) {
    err << "keyfit verify: " << e.what() << "\n";
    return kExitUsage;
  }
  FileReport fr{args.input, "", {}};
  try {
    const SampledFile samples = ReadSampled(args.input, args.frame_time_s);
    const KeyFile keys = ReadKeyFile(args.keys);
    fr.report = MeasureFit(keys.clip, samples.samples, tolerance);
  } catch (const InvalidArgument& e) {  // a channel the keyframes lack
    err << args.keys << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const Error& e) {  // ParseError, IoError: they name the file
    err << e.what() << "\n";
    return kExitBadInput;
  }
  const bool within = fr.report.within();
  if (!args.quiet || !within) {
    PrintSummary(within ? out : err, args.keys, fr.report, -1.0);
    PrintWorstChannels(within ? out : err, fr.report, 5);
  }
  if (!args.report.empty()) {
    try {
      WriteFileAtomically(args.report, FormatReportJson({fr}, "verify"), {args.input, args.keys});
    } catch (const IoError& e) {
      err << e.what() << "\n";
      return kExitWriteFailed;
    }
  }
  return within ? kExitOk : kExitOutsideTolerance;
}

}  // namespace keyfit::cli
