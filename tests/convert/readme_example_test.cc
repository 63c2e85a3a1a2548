// The library example of README.md ("The library"), compiled and run here so the README stays
// true to the code: the same lines, between the markers, one indent less. Keep the two in step.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "convert/fit.h"
#include "test_util.h"

namespace {

TEST(ReadmeExampleTest, FitsAFileAsTheCommandDoes) {
  const keyfit::testing::TempDir dir;
  const std::filesystem::path was = std::filesystem::current_path();
  std::filesystem::copy_file(std::string(KEYFIT_TESTDATA) + "/walk.bvh", dir.Path("walk.bvh"));
  std::filesystem::current_path(dir.Path(""));
  // --- from README.md ---
  keyfit::FitRequest request;  // the options of keyfit fit, same defaults
  request.inputs = {"walk.bvh"};
  request.output = "walk.glb";
  request.tolerance.world = "1mm";   // every joint and End Site within 1 mm
  keyfit::CheckFitRequest(request);  // throws keyfit::UsageError
  const keyfit::FitOutcome outcome = keyfit::Fit(request, 0);
  if (outcome.status != keyfit::Status::kOk) std::cerr << outcome.message << "\n";
  for (const keyfit::FileReport& f : outcome.files) std::cout << f.report.TotalKeys() << " keys\n";
  // --- end ---
  std::filesystem::current_path(was);
  EXPECT_EQ(outcome.status, keyfit::Status::kOk) << outcome.message;
  ASSERT_EQ(outcome.files.size(), 1u);
  EXPECT_TRUE(outcome.files[0].report.within());
  EXPECT_EQ(outcome.files[0].world_bound, 0.1);  // 1 mm in the walk's centimetres
  EXPECT_TRUE(std::filesystem::exists(dir.Path("walk.glb")));
}

TEST(ReadmeExampleTest, TheReadmeShowsThisCode) {
  auto read = [](const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string source = read(__FILE__);
  const std::string readme = read(std::string(KEYFIT_TESTDATA) + "/../README.md");
  const std::string from = "// --- from README.md ---\n", to = "  // --- end ---";
  const std::size_t begin = source.find(from), end = source.find(to);
  ASSERT_NE(begin, std::string::npos);
  std::stringstream body(source.substr(begin + from.size(), end - begin - from.size()));
  std::string snippet, line;
  while (std::getline(body, line))
    snippet += (line.rfind("  ", 0) == 0 ? line.substr(2) : line) + "\n";
  EXPECT_NE(readme.find(snippet), std::string::npos) << "README.md does not show:\n" << snippet;
}

}  // namespace
