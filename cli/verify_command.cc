#include <cmath>
#include <map>
#include <ostream>

#include "cli/commands.h"
#include "cli/gltf_output.h"
#include "cli/html_report.h"
#include "cli/tolerances.h"
#include "fit/error.h"
#include "fit/euler_filter.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/gltf.h"
#include "io/keyfile.h"
#include "io/sampled.h"

namespace keyfit::cli {
namespace {

// `clip` at the source's sample times, each joint's Euler triples replaced by the equivalent ones
// nearest the source's (AlignEulerTo), as a clip with a key on every sample. Throws
// InvalidArgument naming a source channel the clip lacks.
Clip AlignedToSource(const Clip& clip, const PreparedFile& source) {
  const Samples& s = source.samples;
  std::map<std::string, std::size_t> by_name;
  for (std::size_t c = 0; c < clip.size(); ++c) by_name.emplace(clip.infos[c].name, c);
  PoseArray poses(s.times_s, s.channels());
  std::vector<double>& v = poses.values();
  for (std::size_t c = 0; c < s.channels(); ++c) {
    const auto it = by_name.find(s.infos[c].name);
    if (it == by_name.end())
      throw InvalidArgument("the keyframes have no channel '" + s.infos[c].name + "'");
    for (std::size_t f = 0; f < s.frames(); ++f)
      v[f * s.channels() + c] = clip.channels[it->second].Evaluate(s.times_s[f]);
  }
  AlignEulerTo(*source.rig, s, &v);
  return ToKeyframes(poses, s.infos);
}

}  // namespace

CLI::App* RegisterReport(CLI::App& app, VerifyArgs* args) {
  CLI::App* cmd = app.add_subcommand(
      "report", "Write the HTML report of a keyframe file against its source (as verify measures)");
  cmd->add_option("KEYS", args->keys, "The keyframe file (.json)")->required();
  cmd->add_option("SOURCE", args->input, "The sampled source (BVH, CSV, AMC)")->required();
  cmd->add_option("-o,--output", args->html, "FILE.html")->required();
  AddFrameTimeOption(cmd, &args->frame_time_s);
  AddToleranceOptions(cmd, &args->tolerance);
  cmd->add_flag("--bound", args->bound, "Also compute each channel's lower bound of spans");
  AddQuietFlag(cmd, &args->quiet);
  args->quiet = true;  // report writes the page; its summary is verify's
  return cmd;
}

CLI::App* RegisterVerify(CLI::App& app, VerifyArgs* args) {
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "Evaluate a keyframe file at every sample of INPUT and compare with the tolerance. Exit 0: "
      "every sample within tolerance; 1: some outside; 2: usage; 3: unreadable or malformed input");
  cmd->add_option("INPUT", args->input,
                  "The sampled source (BVH, CSV, C3D, AMC with --skeleton, or glTF)")
      ->required();
  cmd->add_option("KEYS", args->keys,
                  "The keyframe file (.json), a glTF keyfit wrote (.glb, .gltf), or a sampled "
                  "file (a baked .bvh, .csv or .c3d) to compare frame by frame")
      ->required();
  AddFrameTimeOption(cmd, &args->frame_time_s);
  AddToleranceOptions(cmd, &args->tolerance);
  cmd->add_option("--report", args->report, "Also write the error report as JSON to this file");
  AddQuietFlag(cmd, &args->quiet);
  cmd->add_flag(
      "--bound", args->bound,
      "Also compute each channel's lower bound of spans at its tolerance (keyframe files)");
  return cmd;
}

int RunVerify(const VerifyArgs& args, std::ostream& out, std::ostream& err) {
  try {
    CheckToleranceArgs(args.tolerance);
  } catch (const UsageError& e) {
    err << "keyfit verify: " << e.what() << "\n";
    return kExitUsage;
  }
  FileReport fr;
  try {
    std::string input_note;
    SampledFile source =
        ReadInput(args.input, args.frame_time_s,
                  IsAsfPath(args.tolerance.skeleton) ? args.tolerance.skeleton : "", &input_note);
    KeyFile keys;
    bool sampled = false;  // KEYS is a sampled file
    if (IsGltfPath(args.keys) && !args.html.empty())
      throw UsageError("--html is for keyframe files (a glTF's channels are quaternions)");
    if (IsGltfPath(args.keys)) {
      // A glTF: evaluated per Appendix C at every source frame, in its own curve space.
      const GltfAnimation gltf = ReadGltf(args.keys);
      ToleranceArgs tolerance = args.tolerance;
      if (tolerance.units.empty()) tolerance.units = gltf.source.length_unit;
      const PreparedFile prepared = PrepareFile(tolerance, source, false);
      const GltfPrepared g = PrepareGltf(prepared, tolerance);
      if (std::abs(g.metres_per_unit - gltf.source.metres_per_unit) > 1e-9 * g.metres_per_unit)
        throw UsageError(args.keys + " holds lengths at " +
                         std::to_string(gltf.source.metres_per_unit) + " m per source unit, " +
                         args.input + " is in " + std::to_string(g.metres_per_unit) +
                         " m units: give --units");
      fr = DescribeFile(args.input, "", prepared);
      fr.input_note = input_note;
      fr.joint_angle_bound_deg = g.bounds.joint_angle_deg;
      fr.report = MeasureGltf(gltf, g.motion, PromisedTolerances(g, prepared), g.bounds);
    } else if (IsKeyFilePath(args.keys)) {
      keys = ReadKeyFile(args.keys);
    } else {
      // A sampled file (a baked BVH or CSV, another export of the motion): its frames, each
      // joint's triples made continuous and joined linearly, against the source as it is, with
      // rotations compared as rotations (AlignedToSource): the same motion written with other
      // Euler triples is the same motion.
      const SampledFile other =
          ReadInput(args.keys, args.frame_time_s,
                    IsAsfPath(args.tolerance.skeleton) ? args.tolerance.skeleton : "", nullptr);
      Samples frames = other.samples;
      if (!other.skeleton.empty()) ApplyEulerFilter(Rig(other.skeleton, frames.infos), &frames);
      PoseArray poses(frames.times_s, frames.channels());
      poses.values() = frames.values;
      keys.clip = ToKeyframes(poses, frames.infos);
      keys.source.skeleton = other.skeleton;
      keys.source.euler_filter = false;
      sampled = true;
    }
    if (!IsGltfPath(args.keys)) {
      // What the fit knew: the skeleton a CSV was fitted with, the unit it was given, whether the
      // Euler filter ran (then the channels are compared with the filtered source).
      ToleranceArgs tolerance = args.tolerance;
      if (source.skeleton.empty() && tolerance.skeleton.empty())
        source.skeleton = keys.source.skeleton;
      if (tolerance.units.empty()) tolerance.units = keys.source.length_unit;
      const PreparedFile prepared = PrepareFile(tolerance, source, keys.source.euler_filter);
      std::vector<double> tolerances;
      for (std::size_t c = 0; c < prepared.samples.channels(); ++c)
        tolerances.push_back(prepared.bounds.any()
                                 ? prepared.caps[c]
                                 : prepared.tolerance.For(prepared.samples.infos[c]));
      if (sampled && prepared.rig) keys.clip = AlignedToSource(keys.clip, prepared);
      fr = DescribeFile(args.input, "", prepared);
      fr.input_note = input_note;
      fr.report = MeasureAll(keys.clip, prepared, tolerances);
      if (args.bound) AddLowerBounds(&fr.report, prepared.samples);
      if (!args.html.empty())
        WriteFileAtomically(args.html, FormatHtmlReport(fr, prepared.samples, keys.clip, "verify"),
                            {args.input, args.keys});
    }
  } catch (const UsageError& e) {
    err << "keyfit verify: " << e.what() << "\n";
    return kExitUsage;
  } catch (const InvalidArgument& e) {  // a channel the keyframes lack
    err << args.keys << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const Error& e) {  // ParseError, IoError: they name the file
    err << e.what() << "\n";
    return kExitBadInput;
  }
  const bool within = fr.report.within();
  if (!args.quiet || !within) {
    PrintSummary(within ? out : err, args.keys, fr, -1.0);
    PrintNotes(within ? out : err, fr);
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
