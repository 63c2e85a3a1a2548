// keyfit: fit sampled motion to keyframe curves within a tolerance, bake them back, verify.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/commands.h"

int main(int argc, char** argv) {
  using namespace keyfit::cli;
  CLI::App app{
      "keyfit: compress motion-capture samples (BVH, CSV) into keyframe curves that stay within "
      "a tolerance, verify them, and bake them back into samples."};
  app.require_subcommand(1);
  // A usage error is one line: what is wrong, and where to look.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "keyfit: " + std::string(e.what()) + " (see --help)\n";
  });
  app.set_version_flag("--version", "keyfit 0.1.0");
  FitArgs fit;
  BakeArgs bake;
  VerifyArgs verify;
  InfoArgs info;
  VerifyArgs report;
  CLI::App* fit_cmd = RegisterFit(app, &fit);
  CLI::App* bake_cmd = RegisterBake(app, &bake);
  CLI::App* verify_cmd = RegisterVerify(app, &verify);
  CLI::App* info_cmd = RegisterInfo(app, &info);
  CLI::App* report_cmd = RegisterReport(app, &report);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  if (fit_cmd->parsed()) return RunFit(fit, std::cout, std::cerr);
  if (bake_cmd->parsed()) return RunBake(bake, std::cout, std::cerr);
  if (verify_cmd->parsed()) return RunVerify(verify, std::cout, std::cerr);
  if (info_cmd->parsed()) return RunInfo(info, std::cout, std::cerr);
  if (report_cmd->parsed()) return RunVerify(report, std::cout, std::cerr);
  return kExitUsage;
}
