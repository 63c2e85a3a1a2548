// keyfit batch: the options parsed into a BatchRequest (convert/batch.h), progress and the
// outcome printed.
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <string>

#include "cli/commands.h"
#include "convert/options.h"
#include "io/error.h"

namespace keyfit::cli {

CLI::App* RegisterBatch(CLI::App& app, BatchArgs* args) {
  BatchRequest& r = args->request;
  CLI::App* cmd = app.add_subcommand(
      "batch",
      "Fit a dataset: every motion file under the inputs into a mirrored tree, with a manifest "
      "that makes the run resumable, shards for a cluster, and a summary");
  args->cmd = cmd;
  cmd->add_option("INPUT", r.inputs,
                  "Files and directories (searched recursively for BVH, CSV, C3D, AMC, FBX, glTF)");
  cmd->add_option("-o,--output", r.output,
                  "OUT_DIR: the outputs at the inputs' relative paths, manifest.jsonl, "
                  "summary.csv, summary.html");
  cmd->add_option("--format", args->format,
                  "keys: NAME.keys.json; glb or gltf: glTF 2.0 (a skeleton's unit must be known)")
      ->check(CLI::IsMember({"keys", "glb", "gltf"}).description(""))
      ->type_name("keys|glb|gltf")
      ->capture_default_str();
  cmd->add_option("--include", r.include,
                  "Only the relative paths matching this glob (* and ?; repeatable)")
      ->type_name("GLOB");
  cmd->add_option("--exclude", r.exclude, "Not the relative paths matching this glob (repeatable)")
      ->type_name("GLOB");
  AddFrameTimeOption(cmd, &r.fit.frame_time_s);
  AddToleranceOptions(cmd, &r.fit.tolerance);
  AddFitModeOptions(cmd, &r.fit, &args->no_polish);
  cmd->add_option("--options", r.options_file,
                  "A saved profile: a JSON object of fit options by name ({\"world-tolerance\": "
                  "\"1mm\"}) and \"paths\": {GLOB: {options}}; the command line wins")
      ->type_name("FILE.json");
  cmd->add_option("--set", args->set,
                  "GLOB:OPTION=VALUE: a fit option for the relative paths matching the glob "
                  "(repeatable; the last match wins)")
      ->type_name("GLOB:OPTION=VALUE");
  cmd->add_option("--jobs", r.jobs, "Clips fitted at once; 0: one per core")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_flag("--html", r.html,
                "Also write each clip's HTML report to OUT_DIR/reports/ (keyframe files); the "
                "summary links the worst clips to theirs");
  cmd->add_option("--shard", args->shard,
                  "I/N: only the I-th of N parts of the inputs (a stable hash of each relative "
                  "path), into manifest.I.jsonl; for job arrays (Slurm, Kubernetes, GNU parallel)")
      ->type_name("I/N");
  auto* resume = cmd->add_flag("--resume", args->resume,
                               "Skip the clips done before with the same input, settings and "
                               "keyfit version (the default when the manifest exists)");
  auto* refresh = cmd->add_flag("--refresh", args->refresh, "Fit every clip again");
  cmd->add_flag("--retry-failed", args->retry_failed, "Fit again only the clips that failed")
      ->excludes(resume)
      ->excludes(refresh);
  refresh->excludes(resume);
  cmd->add_option("--merge", args->merge,
                  "OUT_DIR: join the shards' manifests into manifest.jsonl and the summaries, and "
                  "say which inputs no shard did (no INPUT)")
      ->type_name("OUT_DIR");
  AddQuietFlag(cmd, &args->quiet);
  return cmd;
}

namespace {

// A JSON value as the command's word for it.
std::string Word(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();
}

// --options FILE.json: each option the command line did not give, and the per-path options
// (before those of --set, which come later and so win).
void ApplyProfile(BatchArgs& args) {
  BatchRequest& r = args.request;
  std::ifstream in(r.options_file);
  if (!in) throw UsageError("--options " + r.options_file + ": cannot open it");
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json doc = nlohmann::json::parse(text.str(), nullptr, false);
  if (!doc.is_object())
    throw UsageError("--options " + r.options_file + ": not a JSON object of options");
  std::vector<std::pair<std::string, std::string>> paths;
  for (const auto& [name, value] : doc.items()) {
    if (name == "paths") {
      if (!value.is_object())
        throw UsageError("--options " + r.options_file + ": \"paths\" must be an object");
      for (const auto& [glob, options] : value.items()) {
        if (!options.is_object())
          throw UsageError("--options " + r.options_file + ": paths." + glob +
                           " must be an object of options");
        for (const auto& [o, v] : options.items()) paths.emplace_back(glob, o + "=" + Word(v));
      }
      continue;
    }
    if (name == "polish" && !args.no_polish) {  // --no-polish on the command line wins
      SetFitOption(&r.fit, name, Word(value));
      continue;
    }
    CLI::Option* given = nullptr;
    try {
      given = args.cmd->get_option("--" + name);
    } catch (const CLI::OptionNotFound&) {
    }
    if (given && given->count() > 0) continue;
    try {
      if (value.is_array()) {
        for (const nlohmann::json& item : value) SetFitOption(&r.fit, name, Word(item));
      } else {
        SetFitOption(&r.fit, name, Word(value));
      }
    } catch (const UsageError& e) {
      throw UsageError("--options " + r.options_file + ": " + e.what());
    }
  }
  r.per_path.insert(r.per_path.begin(), paths.begin(), paths.end());
}

}  // namespace

int RunBatch(BatchArgs& args, std::ostream& out, std::ostream& err) {
  BatchRequest& r = args.request;
  Progress progress(err, StderrIsTerminal() && !args.quiet);
  try {
    if (!args.merge.empty()) {
      if (!r.inputs.empty() || !r.output.empty())
        throw UsageError("--merge OUT_DIR takes no INPUT and no -o");
      const BatchOutcome o = MergeBatch(args.merge);
      for (const std::string& n : o.notes) err << "  note: " << n << "\n";
      if (!args.quiet) out << args.merge << ": " << o.message << "\n";
      return static_cast<int>(o.status);
    }
    if (r.inputs.empty()) throw UsageError("give the inputs (files or directories)");
    if (!r.options_file.empty()) ApplyProfile(args);
    // --set GLOB:OPTION=VALUE (after the profile's paths, so they win).
    for (const std::string& text : args.set) {
      const std::size_t eq = text.find('=');
      const std::size_t colon = eq == std::string::npos ? std::string::npos : text.rfind(':', eq);
      if (colon == std::string::npos)
        throw UsageError("--set " + text + ": give GLOB:OPTION=VALUE");
      r.per_path.emplace_back(text.substr(0, colon), text.substr(colon + 1));
    }
    r.fit.polish = r.fit.polish && !args.no_polish;
    r.format = args.format == "glb"    ? BatchFormat::kGlb
               : args.format == "gltf" ? BatchFormat::kGltf
                                       : BatchFormat::kKeys;
    r.redo = args.refresh        ? BatchRedo::kRefresh
             : args.retry_failed ? BatchRedo::kRetryFailed
                                 : BatchRedo::kResume;
    if (!args.shard.empty()) ParseShard(args.shard, &r.shard, &r.shards);
    r.progress = [&](std::size_t done, std::size_t failed, std::size_t total, double eta) {
      progress.Update(fmt::format("{} clips, {} failed{}", total, failed,
                                  eta >= 0 ? fmt::format(", {:.0f} s left", eta) : ""),
                      done, total);
    };
    const BatchOutcome o = keyfit::RunBatch(r);
    progress.Clear();
    for (const std::string& n : o.notes) err << "  note: " << n << "\n";
    for (const ClipRecord& c : o.clips)
      if (c.status == "failed" || c.status == "outside") err << c.message << "\n";
    if (!args.quiet) out << r.output << ": " << o.message << "\n";
    return static_cast<int>(o.status);
  } catch (const UsageError& e) {
    progress.Clear();
    err << "keyfit batch: " << e.what() << "\n";
    return kExitUsage;
  } catch (const ParseError& e) {
    progress.Clear();
    err << "keyfit batch: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const IoError& e) {
    progress.Clear();
    err << "keyfit batch: " << e.what() << "\n";
    return kExitWriteFailed;
  }
}

}  // namespace keyfit::cli
