// keyfit verify and keyfit report: the options parsed into a VerifyRequest (convert/verify.h),
// the outcome printed.
#include <ostream>

#include "cli/commands.h"
#include "io/atomic_file.h"
#include "io/error.h"

namespace keyfit::cli {

CLI::App* RegisterReport(CLI::App& app, VerifyArgs* args) {
  VerifyRequest& r = args->request;
  CLI::App* cmd = app.add_subcommand(
      "report", "Write the HTML report of a keyframe file against its source (as verify measures)");
  cmd->add_option("KEYS", r.keys, "The keyframe file (.json)")->required();
  cmd->add_option("SOURCE", r.source, "The sampled source (BVH, CSV, C3D, AMC)")->required();
  cmd->add_option("-o,--output", r.html, "FILE.html")->required();
  AddFrameTimeOption(cmd, &r.frame_time_s);
  AddToleranceOptions(cmd, &r.tolerance);
  cmd->add_flag("--bound", r.bound, "Also compute each channel's lower bound of spans");
  AddQuietFlag(cmd, &args->quiet);
  args->quiet = true;  // report writes the page; its summary is verify's
  return cmd;
}

CLI::App* RegisterVerify(CLI::App& app, VerifyArgs* args) {
  VerifyRequest& r = args->request;
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Evaluate keys (a keyframe file, a glTF, a bake) at every sample of INPUT and compare with "
      "the tolerance");
  cmd->add_option("INPUT", r.source,
                  "The source (BVH, CSV, C3D, FBX, AMC with --skeleton, or glTF)")
      ->required();
  cmd->add_option("KEYS", r.keys,
                  "The keyframe file (.json), a glTF (.glb, .gltf; against a glTF source, any "
                  "glTF of the same scene), or a sampled file (a baked .bvh, .csv or .c3d) to "
                  "compare frame by frame")
      ->required();
  AddFrameTimeOption(cmd, &r.frame_time_s);
  AddToleranceOptions(cmd, &r.tolerance);
  cmd->add_option("--animation", r.animation,
                  "A glTF against a glTF: only the animation of this name (default: every one)")
      ->type_name("NAME");
  cmd->add_option("--report", args->report, "Also write the error report as JSON to this file");
  AddQuietFlag(cmd, &args->quiet);
  cmd->add_flag(
      "--bound", r.bound,
      "Also compute each channel's lower bound of spans at its tolerance (keyframe files)");
  return cmd;
}

int RunVerify(const VerifyArgs& args, std::ostream& out, std::ostream& err) {
  const VerifyOutcome o = Verify(args.request);
  if (o.status != Status::kOk && o.status != Status::kOutsideTolerance) {
    const char* command = args.request.html.empty() ? "keyfit verify: " : "keyfit report: ";
    err << (o.status == Status::kUsage ? command : "") << o.message << "\n";
    return static_cast<int>(o.status);
  }
  for (const FileReport& f : o.files) {
    const bool within = f.report.within();
    if (args.quiet && within) continue;
    std::ostream& to = within ? out : err;
    PrintSummary(
        to, f.animation.empty() ? args.request.keys : args.request.keys + " [" + f.animation + "]",
        f, -1.0);
    PrintNotes(to, f);
    PrintWorstChannels(to, f.report, 5);
  }
  if (!args.report.empty()) {
    try {
      WriteFileAtomically(args.report, FormatReportJson(o.files, "verify"),
                          {args.request.source, args.request.keys});
    } catch (const IoError& e) {
      err << e.what() << "\n";
      return kExitWriteFailed;
    }
  }
  return static_cast<int>(o.status);
}

}  // namespace keyfit::cli
