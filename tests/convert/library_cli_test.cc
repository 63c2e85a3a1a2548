// One engine: the library's entry point (convert/fit.h) and the command (`keyfit fit`, run as a
// user runs it) write the same bytes, keys and glTF, for every clip of ../shared/mocap (BVH,
// ASF/AMC, C3D, glTF) and testdata's walk, with default and other options.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "convert/fit.h"
#include "test_util.h"

namespace keyfit {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::vector<std::string> inputs;        // an ASF then its AMC, or one file
  std::string output;                     // a file name in the test's directory
  std::vector<std::string> flags;         // for the command
  std::function<void(FitRequest*)> same;  // the same as a request
};

void ExpectSameBytes(const Case& c, const testing::TempDir& dir) {
  FitRequest r;
  r.inputs = c.inputs;
  r.output = dir.Path("library." + c.output);
  if (c.same) c.same(&r);
  CheckFitRequest(r);
  const FitOutcome o = Fit(r, 0);
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  std::string command = std::string(KEYFIT_CLI) + " fit";
  for (const std::string& in : c.inputs) command += " '" + in + "'";
  command += " -o '" + dir.Path("command." + c.output) + "' -q";
  for (const std::string& f : c.flags) command += " " + f;
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  EXPECT_EQ(testing::ReadText(dir.Path("library." + c.output)),
            testing::ReadText(dir.Path("command." + c.output)))
      << c.inputs.back() << " -> " << c.output;
}

TEST(LibraryAndCommandTest, WriteTheSameBytesForEveryClip) {
  KEYFIT_NEEDS_MOCAP();
  const testing::TempDir dir;
  const std::string m = testing::MocapDir();
  std::vector<std::string> bvhs = testing::MocapClips();
  bvhs.push_back(std::string(KEYFIT_TESTDATA) + "/walk.bvh");
  for (const std::string& clip : bvhs) {
    SCOPED_TRACE(clip);
    const std::string stem = fs::path(clip).stem().string();
    ExpectSameBytes({{clip}, stem + ".keys.json", {}, {}}, dir);
    ExpectSameBytes({{clip},
                     stem + ".fbx",
                     {"--units", "cm"},
                     [](FitRequest* r) { r->tolerance.units = "cm"; }},
                    dir);
    ExpectSameBytes({{clip},
                     stem + ".glb",
                     {"--units", "cm", "--world-tolerance", "2mm"},
                     [](FitRequest* r) {
                       r->tolerance.units = "cm";
                       r->tolerance.world = "2mm";
                     }},
                    dir);
  }
  ExpectSameBytes({{m + "/other/cmu_01.asf", m + "/other/cmu_01_01.amc"},
                   "amc.keys.json",
                   {"--rotation-error", "joint"},
                   [](FitRequest* r) { r->tolerance.rotation_error = RotationError::kJoint; }},
                  dir);
  for (const char* c3d : {"c3dorg_eb015pi_pc_int16.c3d", "c3dorg_phasespace_30hz.c3d"})
    ExpectSameBytes({{m + "/other/" + c3d}, std::string(c3d) + ".keys.json", {}, {}}, dir);
  for (const char* fbx : {"mixamo_jump.fbx", "mixamo_sitting_clap.fbx",
                          "ufbx_maya_anim_interpolation_7700_ascii.fbx"}) {
    ExpectSameBytes({{m + "/fbx/" + fbx}, std::string(fbx) + ".keys.json", {}, {}}, dir);
    ExpectSameBytes({{m + "/fbx/" + fbx}, std::string(fbx) + ".out.fbx", {}, {}}, dir);
    ExpectSameBytes({{m + "/fbx/" + fbx},
                     std::string(fbx) + ".glb",
                     {"--world-tolerance", "1mm", "--fps", "30"},
                     [](FitRequest* r) {
                       r->tolerance.world = "1mm";
                       r->frame_time_s = 1.0 / 30;
                     }},
                    dir);
  }
  for (const char* gltf : {"robot_expressive.glb", "blio_03_all_animations/03_all_animations.gltf"})
    ExpectSameBytes({{m + "/gltf/" + gltf},
                     fs::path(gltf).stem().string() + ".glb",
                     {"--interpolation", "linear"},
                     [](FitRequest* r) { r->linear = true; }},
                    dir);
}

}  // namespace
}  // namespace keyfit
