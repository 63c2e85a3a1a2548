// The keyfit subcommands. Each has a plain options struct, a function that registers it on the
// app, and a function that runs it and returns the exit code (see cli/common.h).
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "cli/common.h"
#include "fit/fitter.h"

namespace keyfit::cli {

struct FitArgs {
  std::vector<std::string> inputs;
  std::string output;
  double frame_time_s = 0;  // for a CSV without a time column
  ToleranceArgs tolerance;
  KeyMode keys = KeyMode::kPerChannel;
  TangentMode tangents = TangentMode::kBroken;
  int threads = 0;
  std::string report;
  bool quiet = false;
  bool no_polish = false;
  bool euler_filter = true;
  bool embed = false;     // .gltf output: the buffer inside it, not in a .bin
  bool linear = false;    // --interpolation linear: straight lines between keys (glTF LINEAR)
  bool quantize = false;  // glTF: LINEAR rotations as normalized int16
  bool z_up = false;      // glTF: --up z, the source is Z-up
  bool bound = false;     // --bound: each channel's lower bound of spans
  std::string html;       // --html FILE.html
};
CLI::App* RegisterFit(CLI::App& app, FitArgs* args);
int RunFit(const FitArgs& args, std::ostream& out, std::ostream& err);

struct BakeArgs {
  std::string input;
  std::string output;
  double frame_time_s = 0;
  double fps = 0;
  std::optional<double> start_s, end_s;
  bool quiet = false;
};
CLI::App* RegisterBake(CLI::App& app, BakeArgs* args);
int RunBake(const BakeArgs& args, std::ostream& out, std::ostream& err);

struct VerifyArgs {
  std::string input;
  std::string keys;
  double frame_time_s = 0;
  ToleranceArgs tolerance;
  std::string report;
  bool quiet = false;
  bool bound = false;
  std::string html;  // --html FILE.html
};
CLI::App* RegisterVerify(CLI::App& app, VerifyArgs* args);
// keyfit report KEYS SOURCE -o FILE.html: verify's measures, as the HTML report only.
CLI::App* RegisterReport(CLI::App& app, VerifyArgs* args);
int RunVerify(const VerifyArgs& args, std::ostream& out, std::ostream& err);

struct InfoArgs {
  std::string input;
  double frame_time_s = 0;
  std::string skeleton;  // the ASF of an AMC
  bool quiet = false;     // print nothing: the exit code says whether the file reads
};
CLI::App* RegisterInfo(CLI::App& app, InfoArgs* args);
int RunInfo(const InfoArgs& args, std::ostream& out, std::ostream& err);

}  // namespace keyfit::cli
