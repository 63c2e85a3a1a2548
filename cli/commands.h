// The keyfit subcommands. Each has a plain options struct, a function that registers it on the
// app, and a function that runs it and returns the exit code (see cli/common.h).
#pragma once

#include <CLI/CLI.hpp>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "cli/common.h"
#include "convert/bake.h"
#include "convert/batch.h"
#include "convert/fit.h"
#include "convert/info.h"
#include "convert/verify.h"
#include "fit/fitter.h"

namespace keyfit::cli {

struct FitArgs {
  FitRequest request;  // what the library fits (convert/fit.h)
  std::string report;  // --report FILE.json
  bool quiet = false;
  bool no_polish = false;
};
CLI::App* RegisterFit(CLI::App& app, FitArgs* args);
// The options that say how to fit, shared by fit and batch: --keys, --tangents,
// --interpolation, --euler-filter, --up, --animation, --quantize, --embed, --no-polish.
void AddFitModeOptions(CLI::App* cmd, FitRequest* request, bool* no_polish);
int RunFit(const FitArgs& args, std::ostream& out, std::ostream& err);

struct BakeArgs {
  BakeRequest request;  // what the library bakes (convert/bake.h)
  bool quiet = false;
};
CLI::App* RegisterBake(CLI::App& app, BakeArgs* args);
int RunBake(const BakeArgs& args, std::ostream& out, std::ostream& err);

struct VerifyArgs {
  VerifyRequest request;  // what the library verifies (convert/verify.h)
  std::string report;     // --report FILE.json
  bool quiet = false;
};
CLI::App* RegisterVerify(CLI::App& app, VerifyArgs* args);
// keyfit report KEYS SOURCE -o FILE.html: verify's measures, as the HTML report only.
CLI::App* RegisterReport(CLI::App& app, VerifyArgs* args);
int RunVerify(const VerifyArgs& args, std::ostream& out, std::ostream& err);

struct InfoArgs {
  InfoRequest request;  // what the library describes (convert/info.h)
  bool quiet = false;   // print nothing: the exit code says whether the file reads
};
CLI::App* RegisterInfo(CLI::App& app, InfoArgs* args);
int RunInfo(const InfoArgs& args, std::ostream& out, std::ostream& err);

struct BatchArgs {
  BatchRequest request;  // what the library runs (convert/batch.h)
  std::string format = "keys";
  std::string shard;             // I/N
  std::string merge;             // OUT_DIR to merge
  std::vector<std::string> set;  // --set GLOB:OPTION=VALUE
  bool refresh = false, retry_failed = false, resume = false;
  bool quiet = false;
  bool no_polish = false;
  CLI::App* cmd = nullptr;  // to tell which options the command line gave (--options)
};
CLI::App* RegisterBatch(CLI::App& app, BatchArgs* args);
int RunBatch(BatchArgs& args, std::ostream& out, std::ostream& err);

}  // namespace keyfit::cli
