// --float32 (convert/fit.h): a keyframe file whose keys a float32 store will hold (a Blender
// action) keeps room for float32's rounding. Checked by evaluating the written keys as such a store
// does, with the test's own evaluator: every number of a key a float, the Hermite cubic in float
// arithmetic.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "convert/fit.h"
#include "io/keyfile.h"
#include "test_util.h"

namespace keyfit {
namespace {

// A channel of large values (about 4,100 units: a float's step there is 4.9e-4) and a small one,
// 600 frames at 120 fps, as a CSV.
double Big(double t) {
  return 4096 + 50 * std::sin(2 * M_PI * 0.7 * t) + 20 * std::sin(2 * M_PI * 1.9 * t + 1);
}
double Small(double t) { return 3 * std::sin(2 * M_PI * 0.5 * t); }
constexpr int kFrames = 600;
constexpr double kTolerance = 0.004;

std::string Csv() {
  std::string text = "time,a.Xposition,b.Xposition\n";
  char line[128];
  for (int i = 0; i < kFrames; ++i) {
    const double t = i / 120.0;
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g\n", t, Big(t), Small(t));
    text += line;
  }
  return text;
}

// The channel's value at t with every number of its keys a float and the cubic in floats.
double EvaluateInFloat32(const Channel& channel, double t) {
  const std::vector<Keyframe>& keys = channel.keys();
  std::size_t k = 0;
  while (k + 2 < keys.size() && keys[k + 1].time_s <= t) ++k;
  const Keyframe& a = keys[k];
  const Keyframe& b = keys[k + 1];
  const float t0 = static_cast<float>(a.time_s), t1 = static_cast<float>(b.time_s);
  const float h = t1 - t0, u = (static_cast<float>(t) - t0) / h, u2 = u * u, u3 = u2 * u;
  const float v0 = static_cast<float>(a.value), m0 = static_cast<float>(a.out_slope_per_s);
  const float v1 = static_cast<float>(b.ArrivingValue()), m1 = static_cast<float>(b.in_slope_per_s);
  const float v = (2 * u3 - 3 * u2 + 1) * v0 + (u3 - 2 * u2 + u) * h * m0 +
                  (-2 * u3 + 3 * u2) * v1 + (u3 - u2) * h * m1;
  return static_cast<double>(v);
}

// The largest error of channel c over the frames, evaluated in float32.
double WorstInFloat32(const Clip& clip, std::size_t c) {
  double worst = 0;
  for (int i = 0; i < kFrames; ++i) {
    const double t = i / 120.0;
    const double want = c == 0 ? Big(t) : Small(t);
    worst = std::max(worst, std::fabs(EvaluateInFloat32(clip.channels[c], t) - want));
  }
  return worst;
}

FitOutcome FitCsv(const testing::TempDir& dir, const std::string& output, bool float32,
                  const std::string& world = "") {
  FitRequest r;
  r.inputs = {dir.Path("big.csv")};
  r.output = dir.Path(output);
  r.tolerance.position = std::to_string(kTolerance);
  r.tolerance.world = world;
  r.float32 = float32;
  r.threads = 1;
  try {
    CheckFitRequest(r);
  } catch (const UsageError& e) {
    FitOutcome o;
    o.status = Status::kUsage;
    o.message = e.what();
    return o;
  }
  return Fit(r, 0);
}

TEST(Float32Test, KeysHeldAsFloat32StayWithinTheTolerance) {
  const testing::TempDir dir;
  testing::WriteText(dir.Path("big.csv"), Csv());
  const FitOutcome plain = FitCsv(dir, "plain.keys.json", false);
  const FitOutcome room = FitCsv(dir, "room.keys.json", true);
  ASSERT_EQ(plain.status, Status::kOk) << plain.message;
  ASSERT_EQ(room.status, Status::kOk) << room.message;
  const Clip a = ReadKeyFile(dir.Path("plain.keys.json")).clip;
  const Clip b = ReadKeyFile(dir.Path("room.keys.json")).clip;
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  // Fitted right up to the tolerance, the large channel's keys held as float32 miss it...
  EXPECT_GT(WorstInFloat32(a, 0), kTolerance);
  // ...and with --float32 they do not, nor does the small channel.
  EXPECT_LE(WorstInFloat32(b, 0), kTolerance);
  EXPECT_LE(WorstInFloat32(b, 1), kTolerance);
  // The room costs keys only where it is needed, and the report measures the rounded keys.
  EXPECT_GT(b.channels[0].size(), a.channels[0].size());
  ASSERT_EQ(room.files.size(), 1u);
  const FitReport& report = room.files[0].report;
  EXPECT_TRUE(report.within());
  EXPECT_EQ(report.channels[0].tolerance, kTolerance);  // the promise is the user's tolerance
  EXPECT_LT(report.channels[0].max_error, kTolerance);
}

TEST(Float32Test, RefusedWhereItDoesNotApply) {
  const testing::TempDir dir;
  testing::WriteText(dir.Path("big.csv"), Csv());
  for (const std::string out : {"x.glb", "x.gltf", "x.fbx"}) {
    const FitOutcome o = FitCsv(dir, out, true);
    EXPECT_EQ(o.status, Status::kUsage) << out;
    EXPECT_NE(o.message.find("--float32"), std::string::npos) << o.message;
  }
  // A world bound is measured through the skeleton in double: write glTF or FBX for float32.
  FitRequest r;
  r.inputs = {std::string(KEYFIT_TESTDATA) + "/walk.bvh"};
  r.output = dir.Path("walk.keys.json");
  r.tolerance.world = "1mm";
  r.float32 = true;
  const FitOutcome o = Fit(r, 0);
  EXPECT_EQ(o.status, Status::kUsage);
  EXPECT_NE(o.message.find("--float32"), std::string::npos) << o.message;
  EXPECT_FALSE(std::filesystem::exists(r.output));
}

// A root that jumps 1,000 units in one frame 500 s into a clip: a float32 key time there is a step
// of 3e-5 s, which at that speed moves it about 0.15 units, more than its 0.1. The glTF is not
// written, and the message says why and what to do; FBX's key times are exact and meet it.
TEST(Float32Test, AGltfWhoseKeyTimesCannotHoldAChannelSaysSo) {
  const testing::TempDir dir;
  std::string bvh =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n  End Site\n  {\n    OFFSET 0 -10 0\n  }\n}\n"
      "MOTION\nFrames: 5200\nFrame Time: 0.1\n";
  char line[160];
  for (int f = 0; f < 5200; ++f) {
    const double t = f * 0.1;
    std::snprintf(line, sizeof line, "%.6f 0 0 0 %.4f 0\n",
                  10 * std::sin(t) + (f >= 5000 ? 1000 : 0), 10 * std::sin(0.5 * t));
    bvh += line;
  }
  testing::WriteText(dir.Path("jump.bvh"), bvh);
  FitRequest r;
  r.inputs = {dir.Path("jump.bvh")};
  r.tolerance.units = "cm";
  for (const char* out : {"jump.glb", "jump.fbx"}) {
    SCOPED_TRACE(out);
    r.output = dir.Path(out);
    CheckFitRequest(r);
    const FitOutcome o = Fit(r, 0);
    if (std::string(out) == "jump.fbx") {
      EXPECT_EQ(o.status, Status::kOk) << o.message;
      continue;
    }
    EXPECT_EQ(o.status, Status::kOutsideTolerance) << o.message;
    EXPECT_NE(o.message.find("not written"), std::string::npos) << o.message;
    EXPECT_NE(o.message.find("channel Hips.Xposition is too fast, too late in the clip, for "
                             "glTF's float32 key times"),
              std::string::npos)
        << o.message;
    EXPECT_FALSE(std::filesystem::exists(r.output));
  }
}

}  // namespace
}  // namespace keyfit
