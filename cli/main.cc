// keyfit: fit sampled motion to keyframe curves within a tolerance, bake them back, verify.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <stdexcept>

#include "cli/commands.h"
#include "keyfit/version.h"

#if defined(__GLIBC__) && defined(__linux__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace {

// The heap in 2 MB pages where the kernel gives them on request (transparent huge pages in
// "madvise" mode): a fit touches tens of megabytes once, and at 4 KB a page that is thousands of
// page faults (on a virtual machine 10 us or more each; measured in docs/performance.md). glibc
// is told to grow its heap in one 64 MB step and to keep large blocks in it (not in mappings of
// their own), and the kernel to back that step with huge pages. Only address space is reserved:
// the pages come as they are touched. Nothing is changed where this is not glibc on Linux, or
// when KEYFIT_SMALL_PAGES is set.
void UseHugePages() {
#if defined(__GLIBC__) && defined(__linux__) && defined(MADV_HUGEPAGE)
  if (std::getenv("KEYFIT_SMALL_PAGES")) return;
  constexpr std::size_t kStep = std::size_t{64} << 20, kHuge = std::size_t{2} << 20;
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, static_cast<int>(kStep));
  const auto before = reinterpret_cast<std::uintptr_t>(sbrk(0));
  void* volatile block = std::malloc(kHuge);  // grows the heap by the pad (volatile: not elided)
  std::free(block);
  const auto after = reinterpret_cast<std::uintptr_t>(sbrk(0));
  const std::uintptr_t from = (before + kHuge - 1) & ~(kHuge - 1);
  if (after > from) madvise(reinterpret_cast<void*>(from), after - from, MADV_HUGEPAGE);
#endif
}

int Run(int argc, char** argv) {
  using namespace keyfit::cli;
  CLI::App app{
      "keyfit: compress motion-capture samples (BVH, CSV, ASF/AMC, C3D, FBX, glTF) into keyframe "
      "curves that stay within a tolerance, verify them, and bake them back into samples."};
  app.require_subcommand(1);
  app.footer(kExitCodesHelp);
  // A usage error is one line: what is wrong, and where to look.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "keyfit: " + std::string(e.what()) + " (see --help)\n";
  });
  app.set_version_flag("--version", "keyfit " KEYFIT_VERSION);
  FitArgs fit;
  BakeArgs bake;
  VerifyArgs verify;
  InfoArgs info;
  VerifyArgs report;
  BatchArgs batch;
  CLI::App* fit_cmd = RegisterFit(app, &fit);
  CLI::App* bake_cmd = RegisterBake(app, &bake);
  CLI::App* verify_cmd = RegisterVerify(app, &verify);
  CLI::App* info_cmd = RegisterInfo(app, &info);
  CLI::App* report_cmd = RegisterReport(app, &report);
  CLI::App* batch_cmd = RegisterBatch(app, &batch);
  for (CLI::App* cmd : {fit_cmd, bake_cmd, verify_cmd, info_cmd, report_cmd, batch_cmd})
    cmd->footer(kExitCodesHelp);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  // A fault injected by the tests of the last net below (no command lets an exception out).
  if (const char* fault = std::getenv("KEYFIT_FAULT"); fault && std::strcmp(fault, "throw") == 0)
    throw std::logic_error("fault injected (KEYFIT_FAULT=throw)");
  if (fit_cmd->parsed()) return RunFit(fit, std::cout, std::cerr);
  if (bake_cmd->parsed()) return RunBake(bake, std::cout, std::cerr);
  if (verify_cmd->parsed()) return RunVerify(verify, std::cout, std::cerr);
  if (info_cmd->parsed()) return RunInfo(info, std::cout, std::cerr);
  if (report_cmd->parsed()) return RunVerify(report, std::cout, std::cerr);
  if (batch_cmd->parsed()) return RunBatch(batch, std::cout, std::cerr);
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  UseHugePages();
  // The last net: whatever a command did not catch is reported, never an abort.
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "keyfit: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "keyfit: internal error: an unknown exception\n";
  }
  return keyfit::cli::kExitWriteFailed;
}
