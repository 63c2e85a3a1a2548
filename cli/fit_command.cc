// keyfit fit: the options parsed into a FitRequest (convert/fit.h), the outcomes printed.
#include <fmt/format.h>

#include <ostream>
#include <string>

#include "cli/commands.h"
#include "convert/fit.h"
#include "convert/options.h"
#include "io/atomic_file.h"
#include "io/error.h"

namespace keyfit::cli {

void AddFitModeOptions(CLI::App* cmd, FitRequest* request, bool* no_polish) {
  FitRequest& r = *request;
  AddChoice(cmd, "--keys", &r.keys, KeyModeChoices(),
            "per-channel: each channel its own key times; per-joint: the channels of a "
            "joint share key times");
  AddChoice(cmd, "--tangents", &r.tangents, TangentModeChoices(),
            "broken: in and out slopes fitted apart (continuous value); smooth: one "
            "slope per key (continuous slope too, more keys)");
  AddChoice(cmd, "--interpolation", &r.linear, InterpolationChoices(),
            "cubic: Hermite spans (glTF CUBICSPLINE); linear: straight lines between keys "
            "(glTF LINEAR, slerp for rotations), for engines that want them; more keys");
  AddChoice(cmd, "--euler-filter", &r.euler_filter, OnOffChoices(),
            "on: before fitting, replace each joint's Euler triple by the equivalent one "
            "nearest the previous frame's (needs a skeleton); off: fit the values as they "
            "are");
  AddChoice(cmd, "--up", &r.z_up, UpChoices(),
            "glTF output of a skeleton: the source's up axis; z (some biomechanics "
            "exports) puts the skeleton under a node that turns it to glTF's Y-up");
  cmd->add_option("--animation", r.animation,
                  "A glTF input: refit only the animation of this name (default: every one; the "
                  "others pass through)")
      ->type_name("NAME");
  cmd->add_flag("--float32", r.float32,
                "Keyframe files whose keys will be held as float32 (a Blender action): each "
                "channel keeps room for float32's rounding within its tolerance, and the report "
                "measures the keys rounded to float32");
  cmd->add_flag("--quantize", r.quantize,
                "glTF: rotations as normalized int16 (half their bytes): every LINEAR track's, "
                "and each CUBICSPLINE track's whose tangents are within -1 to 1 per second; "
                "morph weights within -1 to 1 too; int8 (a quarter) where the file still meets "
                "the bounds (rotations: under --world-tolerance, as three.js plays them); the "
                "rounding held within the tolerance with everything else");
  AddChoice(cmd, "--compress", &r.meshopt, CompressChoices(),
            "glTF: meshopt writes the animation data with EXT_meshopt_compression "
            "(meshoptimizer's codec and filters, the filters' rounding held within the "
            "tolerance; three.js and engines with a meshopt decoder read it, Blender 3.4 does "
            "not); none (default)");
  cmd->add_flag("--embed", r.embed,
                "A .gltf output holds its buffer as a data: URI (default: a .bin beside it)");
  cmd->add_flag("--no-polish", *no_polish,
                "Skip the joint least-squares pass (step 5): a little faster, same keys");
}

CLI::App* RegisterFit(CLI::App& app, FitArgs* args) {
  FitRequest& r = args->request;
  CLI::App* cmd = app.add_subcommand(
      "fit",
      "Fit keyframe channels to sampled data (BVH, CSV, ASF/AMC, C3D, FBX, glTF) within tolerance");
  cmd->add_option("INPUT", r.inputs,
                  "Files to fit: BVH, CSV, C3D, FBX, glTF (.glb, .gltf), or an ASF then its AMCs")
      ->required();
  cmd->add_option("-o,--output", r.output,
                  "The keyframe file (one input; .gltf or .glb writes glTF 2.0, .fbx FBX), or a "
                  "directory "
                  "for NAME.keys.json (several)")
      ->required();
  AddFrameTimeOption(cmd, &r.frame_time_s);
  AddToleranceOptions(cmd, &r.tolerance);
  AddFitModeOptions(cmd, &r, &args->no_polish);
  cmd->add_option("--threads", r.threads, "Channels fitted in parallel; 0: all cores")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--report", args->report, "Also write the error report as JSON to this file");
  cmd->add_option("--html", r.html,
                  "Also write the report as one self-contained HTML page with a plot per channel "
                  "(keyframe-file fits; with several inputs, a directory for NAME.html)");
  cmd->add_flag("--bound", r.bound,
                "Also compute each channel's lower bound: the fewest spans any piecewise cubic "
                "within its tolerance needs (keyframe-file fits; costs more than the fit)");
  AddQuietFlag(cmd, &args->quiet);
  return cmd;
}

int RunFit(const FitArgs& args, std::ostream& out, std::ostream& err) {
  FitRequest request = args.request;
  request.polish = !args.no_polish;
  try {
    CheckFitRequest(request);
  } catch (const UsageError& e) {
    err << "keyfit fit: " << e.what() << "\n";
    return kExitUsage;
  }
  const std::vector<std::string> inputs = FitInputs(request);
  Progress progress(err, StderrIsTerminal() && !args.quiet);
  std::vector<FitOutcome> outcomes;
  int code = kExitOk;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const std::string label =
        inputs.size() > 1 ? fmt::format("[{}/{}] {}", i + 1, inputs.size(), inputs[i]) : inputs[i];
    request.progress = [&](std::size_t done, std::size_t total) {
      progress.Update(label, done, total);
    };
    FitOutcome o = Fit(request, i);
    progress.Clear();
    code = std::max(code, static_cast<int>(o.status));
    switch (o.status) {
      case Status::kOk:
        if (!args.quiet)
          for (const FileReport& f : o.files) {
            PrintSummary(out, ReportName(f), f, f.report.fit_seconds);
            PrintNotes(out, f);
            PrintWorstChannels(out, f.report, 5);
          }
        if (!args.quiet)
          for (const std::string& n : o.notes) out << "  note: " << n << "\n";
        break;
      case Status::kOutsideTolerance:
        err << o.message << "\n";
        PrintWorstChannels(err, o.files.front().report, 5);
        break;
      case Status::kUsage:
        err << "keyfit fit: " << o.message << "\n";
        break;
      default:
        err << o.message << "\n";
    }
    outcomes.push_back(std::move(o));
  }
  if (!args.report.empty()) {
    try {
      WriteFileAtomically(args.report, FormatFitReport(outcomes), request.inputs);
    } catch (const IoError& e) {
      err << e.what() << "\n";
      code = std::max<int>(code, kExitWriteFailed);
    }
  }
  return code;
}

}  // namespace keyfit::cli
