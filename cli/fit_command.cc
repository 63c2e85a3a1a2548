#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <ostream>
#include <string>

#include "cli/commands.h"
#include "cli/gltf_output.h"
#include "cli/html_report.h"
#include "cli/tolerances.h"
#include "fit/error.h"
#include "fit/skeletal_fit.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/gltf.h"
#include "io/gltf_fit.h"
#include "io/keyfile.h"
#include "io/sampled.h"

namespace keyfit::cli {
namespace {

namespace fs = std::filesystem;

struct OutsideTolerance : std::runtime_error {
  explicit OutsideTolerance(FitReport r)
      : std::runtime_error("outside tolerance"), report(std::move(r)) {}
  FitReport report;
};

std::string KeyFileName(const std::string& input) {
  return fs::path(input).stem().string() + ".keys.json";
}

// "15 CUBICSPLINE, 2 LINEAR": the tracks' interpolations.
std::string Describe(const GltfAnimation& a) {
  std::size_t cubic = 0, linear = 0;
  for (const GltfTrack& t : a.tracks)
    (t.interpolation == GltfInterpolation::kCubicSpline ? cubic : linear) += 1;
  std::string s;
  if (cubic) s = fmt::format("{} CUBICSPLINE", cubic);
  if (linear) s += fmt::format("{}{} LINEAR", s.empty() ? "" : ", ", linear);
  return s.empty() ? "none" : s;
}

// Fits a prepared file in glTF's curve space and writes it; fills fr. The fit is measured as the
// file holds it (float32, Appendix C); should the check of the written bytes still find a measure
// over its bound, the fit is repeated with bounds 2% tighter (at most three times).
// The tolerances less room for float32 (half a float's step at each channel's largest value,
// at most half the tolerance), so that a bake back to a float format (C3D) stays within them.
std::vector<double> WithFloat32Room(const Samples& samples, std::vector<double> tolerances) {
  for (std::size_t c = 0; c < tolerances.size(); ++c) {
    double largest = 0;
    for (std::size_t f = 0; f < samples.frames(); ++f)
      largest = std::max(largest, std::fabs(samples.at(f, c)));  // a NaN (missing) is passed over
    tolerances[c] = std::max(0.5 * tolerances[c], tolerances[c] - largest * 0x1p-24 * 1.01);
  }
  return tolerances;
}

// `original`: a glTF input as read (written back with only its animation replaced), else empty.
void FitToGltf(const PreparedFile& prepared, const ToleranceArgs& targs, const FitArgs& args,
               const FitOptions& fit, const std::string& input, const std::string& output,
               const GltfAnimation& original, FileReport* fr) {
  const GltfPrepared g = PrepareGltf(prepared, targs);
  const std::vector<double> promised = PromisedTolerances(g, prepared);
  GltfWriteOptions write;
  write.binary = HasExtension(output, ".glb");
  write.embedded = args.embed;
  for (int attempt = 0;; ++attempt) {
    const double margin = 1.0 - 0.02 * attempt;
    GltfFitOptions o;
    o.fit = fit;
    o.fit.tolerance.position *= margin;
    o.bounds = g.bounds;
    o.bounds.joint_angle_deg *= margin;
    o.bounds.world_distance *= margin;
    o.caps = g.caps;
    for (double& c : o.caps) c *= margin;
    o.interpolation = args.linear ? GltfInterpolation::kLinear : GltfInterpolation::kCubicSpline;
    o.metres_per_unit = g.metres_per_unit;
    if (original.original) o.original = &original;
    o.quantize = args.quantize;
    GltfAnimation animation = FitGltf(g.motion, o);
    GltfSourceInfo& src = animation.source;
    src.file = fs::path(input).filename().string();
    src.frame_time_s = g.motion.samples.frame_time_s;
    src.frame_count = g.motion.samples.frames();
    src.start_time_s = g.motion.samples.times_s.empty() ? 0 : g.motion.samples.times_s.front();
    if (!original.original) animation.z_up = args.z_up;
    if (prepared.unit != LengthUnit::kUnknown)
      src.length_unit = std::string(ToString(prepared.unit));
    try {
      WriteGltf(output, &animation, write, args.inputs, [&](const GltfAnimation& back) {
        fr->report = MeasureGltf(back, g.motion, promised, g.bounds);
        if (!fr->report.within()) throw OutsideTolerance(fr->report);
      });
    } catch (const OutsideTolerance&) {
      if (attempt < 3) continue;
      throw;
    }
    fr->joint_angle_bound_deg = g.bounds.joint_angle_deg;
    fr->world_bound = g.bounds.world_distance;
    fr->output_bytes = animation.animation_bytes;
    fr->dense_bytes = DenseGltfBytes(animation, g.motion.samples.frames());
    if (!animation.note.empty())
      fr->input_note += (fr->input_note.empty() ? "" : "; ") + animation.note;
    fr->output_note =
        fmt::format("glTF: {} tracks ({}), {} keys, animation {} bytes against {} dense ({:.1f}%)",
                    animation.tracks.size(), Describe(animation), animation.KeyCount(),
                    fr->output_bytes, fr->dense_bytes,
                    100.0 * static_cast<double>(fr->output_bytes) /
                        static_cast<double>(std::max<std::size_t>(fr->dense_bytes, 1)));
    return;
  }
}

}  // namespace

CLI::App* RegisterFit(CLI::App& app, FitArgs* args) {
  CLI::App* cmd = app.add_subcommand(
      "fit", "Fit keyframe channels to sampled data (BVH or CSV) within tolerance");
  cmd->add_option("INPUT", args->inputs,
                  "Files to fit: BVH, CSV, C3D, glTF (.glb, .gltf), or an ASF then its AMCs")
      ->required();
  cmd->add_option("-o,--output", args->output,
                  "The keyframe file (one input; .gltf or .glb writes glTF 2.0), or a directory "
                  "for NAME.keys.json (several)")
      ->required();
  AddFrameTimeOption(cmd, &args->frame_time_s);
  AddToleranceOptions(cmd, &args->tolerance);
  AddChoice<KeyMode>(cmd, "--keys", &args->keys,
                     {{"per-channel", KeyMode::kPerChannel}, {"per-joint", KeyMode::kPerJoint}},
                     "per-channel: each channel its own key times; per-joint: the channels of a "
                     "joint share key times");
  AddChoice<TangentMode>(cmd, "--tangents", &args->tangents,
                         {{"broken", TangentMode::kBroken}, {"smooth", TangentMode::kSmooth}},
                         "broken: in and out slopes fitted apart (continuous value); smooth: one "
                         "slope per key (continuous slope too, more keys)");
  AddChoice<bool>(cmd, "--interpolation", &args->linear, {{"cubic", false}, {"linear", true}},
                  "cubic: Hermite spans (glTF CUBICSPLINE); linear: straight lines between keys "
                  "(glTF LINEAR, slerp for rotations), for engines that want them; more keys");
  cmd->add_option("--threads", args->threads, "Channels fitted in parallel; 0: all cores")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--report", args->report, "Also write the error report as JSON to this file");
  AddChoice<bool>(cmd, "--euler-filter", &args->euler_filter, {{"on", true}, {"off", false}},
                  "on: before fitting, replace each joint's Euler triple by the equivalent one "
                  "nearest the previous frame's (needs a skeleton); off: fit the values as they "
                  "are");
  AddChoice<bool>(cmd, "--up", &args->z_up, {{"y", false}, {"z", true}},
                  "glTF: the source's up axis; z (some biomechanics exports) puts the skeleton "
                  "under a node that turns it to glTF's Y-up");
  cmd->add_option("--html", args->html,
                  "Also write the report as one self-contained HTML page with a plot per channel "
                  "(keyframe-file fits; with several inputs, a directory for NAME.html)");
  cmd->add_flag("--bound", args->bound,
                "Also compute each channel's lower bound: the fewest spans any piecewise cubic "
                "within its tolerance needs (keyframe-file fits; costs more than the fit)");
  cmd->add_flag("--quantize", args->quantize,
                "glTF: rotations of LINEAR tracks as normalized int16 (half their bytes), the "
                "rounding held within the tolerance with everything else");
  cmd->add_flag("--embed", args->embed,
                "A .gltf output holds its buffer as a data: URI (default: a .bin beside it)");
  AddQuietFlag(cmd, &args->quiet);
  cmd->add_flag("--no-polish", args->no_polish,
                "Skip the joint least-squares pass (step 5): a little faster, same keys");
  return cmd;
}

int RunFit(const FitArgs& given, std::ostream& out, std::ostream& err) {
  FitOptions options;
  std::vector<std::string> outputs;
  // An ASF among the inputs is the skeleton of the AMCs after it.
  FitArgs args = given;
  std::vector<std::string> asf_of;
  {
    std::string asf = IsAsfPath(given.tolerance.skeleton) ? given.tolerance.skeleton : "";
    args.inputs.clear();
    for (const std::string& in : given.inputs) {
      if (IsAsfPath(in)) {
        asf = in;
        continue;
      }
      args.inputs.push_back(in);
      asf_of.push_back(asf);
    }
    if (args.inputs.empty()) {
      err << "keyfit fit: an ASF alone has no motion: give its AMC after it\n";
      return kExitUsage;
    }
  }
  try {
    CheckToleranceArgs(args.tolerance);
    if (args.inputs.size() == 1 && !fs::is_directory(args.output)) {
      outputs.push_back(args.output);
    } else {
      std::error_code ec;
      if (fs::exists(args.output, ec) && !fs::is_directory(args.output, ec))
        throw UsageError("-o " + args.output +
                         ": with several inputs, the output must be a directory");
      std::map<std::string, std::string> seen;
      for (const std::string& in : args.inputs) {
        const std::string name = KeyFileName(in);
        const auto [it, fresh] = seen.emplace(name, in);
        if (!fresh)
          throw UsageError(in + " and " + it->second + " would both be written to " + name);
        outputs.push_back((fs::path(args.output) / name).string());
      }
    }
  } catch (const UsageError& e) {
    err << "keyfit fit: " << e.what() << "\n";
    return kExitUsage;
  }
  options.keys = args.keys;
  options.tangents = args.linear ? TangentMode::kLinear : args.tangents;
  options.threads = args.threads;
  options.polish = !args.no_polish;

  if (outputs.size() > 1 || fs::is_directory(args.output)) {
    std::error_code ec;
    fs::create_directories(args.output, ec);
    if (ec) {
      err << "keyfit fit: " << args.output << ": cannot create the directory: " << ec.message()
          << "\n";
      return kExitWriteFailed;
    }
  }

  Progress progress(err, StderrIsTerminal() && !args.quiet);
  std::vector<FileReport> reports;
  int code = kExitOk;
  for (std::size_t i = 0; i < args.inputs.size(); ++i) {
    const std::string& input = args.inputs[i];
    const std::string label = args.inputs.size() > 1
                                  ? fmt::format("[{}/{}] {}", i + 1, args.inputs.size(), input)
                                  : input;
    const auto start = std::chrono::steady_clock::now();
    SampledFile file;
    GltfAnimation gltf_input;
    std::string input_note;
    PreparedFile prepared;
    Clip clip;
    std::vector<double> tolerances;  // per channel, what the fit promises
    try {
      // A glTF input is read once: its samples, and the file to write back.
      file = IsGltfPath(input) ? ReadGltfSamples(input, args.frame_time_s, &gltf_input)
                               : ReadInput(input, args.frame_time_s, asf_of[i], &input_note);
      prepared = PrepareFile(args.tolerance, file, args.euler_filter);
      options.tolerance = prepared.tolerance;
      options.progress = [&](std::size_t done, std::size_t total) {
        progress.Update(label, done, total);
      };
      if (file.format == SampleFormat::kGltf && !IsGltfPath(outputs[i]))
        throw UsageError("a glTF input is fitted to glTF: give -o OUT.glb or OUT.gltf");
      if (IsGltfPath(outputs[i]) && (args.bound || !args.html.empty()))
        throw UsageError(std::string(args.bound ? "--bound" : "--html") +
                         " is for keyframe-file fits (a glTF's channels are quaternions)");
      if (IsGltfPath(outputs[i])) {
        FileReport fr = DescribeFile(input, outputs[i], prepared);
        fr.input_note = input_note;
        try {
          FitToGltf(prepared, args.tolerance, args, options, input, outputs[i], gltf_input, &fr);
        } catch (const OutsideTolerance& e) {
          progress.Clear();
          err << outputs[i] << ": not written: the fit is outside tolerance\n";
          PrintWorstChannels(err, e.report, 5);
          code = std::max<int>(code, kExitOutsideTolerance);
          continue;
        } catch (const IoError& e) {
          progress.Clear();
          err << e.what() << "\n";
          code = std::max<int>(code, kExitWriteFailed);
          continue;
        }
        progress.Clear();
        fr.report.fit_seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (!args.quiet) {
          PrintSummary(out, input, fr, fr.report.fit_seconds);
          PrintNotes(out, fr);
          PrintWorstChannels(out, fr.report, 5);
        }
        reports.push_back(std::move(fr));
        continue;
      }
      if (prepared.bounds.any()) {
        SkeletalFit fit =
            FitSkeletal(prepared.samples, *prepared.rig, options, prepared.bounds, prepared.caps);
        clip = std::move(fit.clip);
        tolerances = std::move(fit.channel_tolerances);
      } else {
        for (const ChannelInfo& info : prepared.samples.infos)
          tolerances.push_back(prepared.tolerance.For(info));
        FitOptions o = options;
        if (file.format == SampleFormat::kC3d)  // a bake back to C3D stays within tolerance too
          o.channel_tolerances = WithFloat32Room(prepared.samples, tolerances);
        clip = FitClip(prepared.samples, o);
      }
    } catch (const UsageError& e) {
      progress.Clear();
      err << "keyfit fit: " << input << ": " << e.what() << "\n";
      code = std::max<int>(code, kExitUsage);
      continue;
    } catch (const InvalidArgument& e) {  // the library names the frame and channel
      progress.Clear();
      err << input << ": " << e.what() << "\n";
      code = std::max<int>(code, kExitBadInput);
      continue;
    } catch (const Error& e) {  // ParseError, IoError: they name the file
      progress.Clear();
      err << e.what() << "\n";
      code = std::max<int>(code, kExitBadInput);
      continue;
    }
    progress.Clear();
    KeyFile keys{DescribeSource(file), std::move(clip)};
    keys.source.skeleton = prepared.skeleton;
    if (prepared.unit != LengthUnit::kUnknown)
      keys.source.length_unit = std::string(ToString(prepared.unit));
    keys.source.euler_filter = prepared.euler_filter;
    for (const auto& j : prepared.filter.joints)
      keys.source.euler_filtered_joints.push_back(j.name);
    FileReport fr = DescribeFile(input, outputs[i], prepared);
    fr.input_note = input_note;
    Clip written;
    try {
      // The promise is checked on the file as written, read back, before it replaces OUT.
      WriteKeyFile(outputs[i], keys, args.inputs, [&](const std::string& temporary) {
        KeyFile back = ReadKeyFile(temporary);
        fr.report = MeasureAll(back.clip, prepared, tolerances);
        written = std::move(back.clip);
        if (!fr.report.within()) throw OutsideTolerance(fr.report);
      });
    } catch (const OutsideTolerance& e) {
      err << outputs[i] << ": not written: the fit is outside tolerance\n";
      PrintWorstChannels(err, e.report, 5);
      code = std::max<int>(code, kExitOutsideTolerance);
      continue;
    } catch (const IoError& e) {
      err << e.what() << "\n";
      code = std::max<int>(code, kExitWriteFailed);
      continue;
    } catch (const ParseError& e) {
      err << e.what() << "\n";
      code = std::max<int>(code, kExitWriteFailed);
      continue;
    }
    fr.report.fit_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (args.bound) AddLowerBounds(&fr.report, prepared.samples);
    if (!args.html.empty()) {
      const std::string html =
          args.inputs.size() == 1 && !fs::is_directory(args.html)
              ? args.html
              : (fs::path(args.html) / (fs::path(input).stem().string() + ".html")).string();
      try {
        if (html != args.html) fs::create_directories(args.html);
        WriteFileAtomically(html, FormatHtmlReport(fr, prepared.samples, written, "fit"),
                            args.inputs);
      } catch (const IoError& e) {
        err << e.what() << "\n";
        code = std::max<int>(code, kExitWriteFailed);
      }
    }
    if (!args.quiet) {
      PrintSummary(out, input, fr, fr.report.fit_seconds);
      PrintNotes(out, fr);
      PrintWorstChannels(out, fr.report, 5);
    }
    reports.push_back(std::move(fr));
  }
  if (!args.report.empty()) {
    try {
      WriteFileAtomically(args.report, FormatReportJson(reports, "fit"), args.inputs);
    } catch (const IoError& e) {
      err << e.what() << "\n";
      code = std::max<int>(code, kExitWriteFailed);
    }
  }
  return code;
}

}  // namespace keyfit::cli
