// glTF refits (keyfit fit IN.glb -o OUT.glb) through the library's entry point (convert/fit.h),
// checked with the tests' own glTF player (tests/test_gltf.h: its own reader, Appendix C, 4x4
// forward kinematics): every animation of every test file and shared glTF, played at 120 fps and
// at points inside every source span, keeps every node and mesh corner within the bound keyfit
// reported, every morph weight within its tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "convert/fit.h"
#include "convert/verify.h"
#include "fit/error.h"
#include "fit/kinematics.h"
#include "io/fbx.h"
#include "io/gltf.h"
#include "test_gltf.h"
#include "test_util.h"

namespace keyfit {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::TestGltf;

std::string TestFile(const std::string& name) {
  return std::string(KEYFIT_TESTDATA) + "/gltf/" + name;
}

FitOutcome Refit(const std::string& in, const std::string& out,
                 const std::function<void(FitRequest*)>& more = {}) {
  FitRequest r;
  r.inputs = {in};
  r.output = out;
  r.threads = 1;
  if (more) more(&r);
  CheckFitRequest(r);
  return Fit(r, 0);
}

// The times to play animation a at: every 1/120 s over its keys, and 3 points inside every span
// of every sampler (the test's own choice of the same rule keyfit promises).
std::vector<double> PlayTimes(const TestGltf& g, int a) {
  std::set<double> t;
  double lo = 1e300, hi = -1e300;
  for (const testing::TestSampler& s : testing::TestSamplers(g, a)) {
    lo = std::min(lo, s.times.front());
    hi = std::max(hi, s.times.back());
    for (std::size_t k = 0; k + 1 < s.times.size(); ++k)
      for (int q = 1; q < 4; ++q) t.insert(s.times[k] + (s.times[k + 1] - s.times[k]) * q / 4);
  }
  for (double f = std::ceil(lo * 120); f / 120 <= hi; f += 1) t.insert(f / 120);
  return std::vector<double>(t.begin(), t.end());
}

struct Played {
  double worst_distance = 0, worst_weight = 0;
};

// Animation a of `in` against animation a of `out` (played by `player`): the worst distance of any
// node or mesh corner, and of any morph weight.
Played Compare(const TestGltf& in, const TestGltf& out, int a,
               testing::TestPlayer player = testing::TestPlayer::kSpecification) {
  Played p;
  const std::size_t N = in.json["nodes"].size();
  std::vector<std::vector<Eigen::Vector3d>> corners(N);
  for (std::size_t i = 0; i < N; ++i) corners[i] = testing::TestCorners(in, static_cast<int>(i));
  for (double t : PlayTimes(in, a)) {
    const testing::TestScenePose x = testing::TestPlay(in, a, t),
                                 y = testing::TestPlay(out, a, t, player);
    for (std::size_t i = 0; i < N; ++i) {
      std::vector<Eigen::Vector3d> points = corners[i];
      points.emplace_back(0, 0, 0);
      for (const Eigen::Vector3d& c : points) {
        const Eigen::Vector3d px = (x.world[i] * c.homogeneous()).head<3>();
        const Eigen::Vector3d py = (y.world[i] * c.homogeneous()).head<3>();
        p.worst_distance = std::max(p.worst_distance, (px - py).norm());
      }
      for (std::size_t k = 0; k < x.weights[i].size(); ++k)
        p.worst_weight = std::max(p.worst_weight, std::fabs(x.weights[i][k] - y.weights[i][k]));
    }
  }
  return p;
}

// Every animation refitted is within what its report says, played by the test's own player (as
// the specification plays the file, or as three.js does).
void ExpectRefitWithinItsBounds(const std::string& in,
                                const std::function<void(FitRequest*)>& more = {},
                                testing::TestPlayer player = testing::TestPlayer::kSpecification) {
  SCOPED_TRACE(in);
  const TempDir dir;
  const FitOutcome o = Refit(in, dir.Path("out.glb"), more);
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  const TestGltf a = testing::ReadTestGltf(in), b = testing::ReadTestGltf(dir.Path("out.glb"));
  ASSERT_EQ(a.json["animations"].size(), b.json["animations"].size());
  std::size_t refitted = 0;
  for (std::size_t i = 0; i < a.json["animations"].size(); ++i) {
    const std::string name = a.json["animations"][i].value("name", "");
    const FileReport* report = nullptr;
    for (const FileReport& f : o.files)
      if (f.animation == name) report = &f;
    ASSERT_TRUE(report) << "animation '" << name << "' has no report";
    ++refitted;
    const Played p = Compare(a, b, static_cast<int>(i), player);
    SCOPED_TRACE(name);
    EXPECT_GT(report->world_bound, 0);
    EXPECT_LE(p.worst_distance, report->world_bound * (1 + 1e-6) + 1e-9);
    EXPECT_LE(p.worst_weight, 0.001 * (1 + 1e-6));
    // And keyfit's own report of the worst is what the player sees (to float32 noise).
    double reported = 0;
    for (const JointReport& j : report->report.joints)
      reported = std::max(reported, j.max_distance);
    // (For three.js, no farther than reported: the report is the larger of its distance and
    // the specification's.)
    if (player == testing::TestPlayer::kThreeJs) {
      EXPECT_LE(p.worst_distance, reported + 1e-6 * (1 + reported));
    } else {
      EXPECT_NEAR(p.worst_distance, reported, 1e-6 * (1 + reported));
    }
  }
  EXPECT_EQ(refitted, o.files.size());
  // No accessor of the output is unused.
  std::set<std::size_t> used;
  for (const nlohmann::json& m : b.json.value("meshes", nlohmann::json::array()))
    for (const nlohmann::json& p : m["primitives"]) {
      for (auto& [k, v] : p["attributes"].items()) used.insert(v.get<std::size_t>());
      if (p.contains("indices")) used.insert(p["indices"].get<std::size_t>());
      for (const nlohmann::json& t : p.value("targets", nlohmann::json::array()))
        for (auto& [k, v] : t.items()) used.insert(v.get<std::size_t>());
    }
  for (const nlohmann::json& s : b.json.value("skins", nlohmann::json::array()))
    if (s.contains("inverseBindMatrices")) used.insert(s["inverseBindMatrices"].get<std::size_t>());
  for (const nlohmann::json& an : b.json["animations"])
    for (const nlohmann::json& s : an["samplers"]) {
      used.insert(s["input"].get<std::size_t>());
      used.insert(s["output"].get<std::size_t>());
    }
  EXPECT_EQ(used.size(), b.json["accessors"].size());
}

TEST(GltfRefitTest, EveryTestFileIsWithinItsBoundsAsAPlayerSeesIt) {
  for (const char* name :
       {"soldier_mixamo.gltf", "soldier_cm.gltf", "scales.gltf", "matrix_nodes.gltf", "step.gltf",
        "cubic.gltf", "linear25.gltf", "two_animations.gltf", "morph.gltf", "draco_mesh.gltf"})
    ExpectRefitWithinItsBounds(TestFile(name));
}

// The shared glTFs, under ../shared/mocap/gltf.
const char* const kSharedGltfs[] = {
    "blio_03_animated_cube/03_animated_cube.gltf", "blio_03_all_animations/03_all_animations.gltf",
    "blio_03_skinned_cylinder/03_skinned_cylinder.gltf",
    "blio_01_morphed_cube/01_morphed_cube.gltf", "robot_expressive.glb"};

TEST(GltfRefitTest, EverySharedGltfIsWithinItsBoundsAsAPlayerSeesIt) {
  KEYFIT_NEEDS_MOCAP();
  const std::string m = testing::MocapDir() + "/gltf/";
  for (const char* name : kSharedGltfs) ExpectRefitWithinItsBounds(m + name);
}

// --compress meshopt: rotations through the filters are unit only to 1e-5 (int16) or less (float
// mantissas of few bits), and three.js poses a key value as it is (from the last key on, before
// the first, at and between LINEAR keys). Played as three.js plays them, every shared glTF's
// refits are within the bound, and the report says three.js's worst (it did not for CUBICSPLINE
// rotations: the skinned cylinder was 2.78 mm off at its last frame where 1.94 mm was reported).
TEST(GltfRefitTest, EverySharedGltfCompressedIsWithinItsBoundsAsThreeJsPlaysIt) {
  KEYFIT_NEEDS_MOCAP();
  const std::string m = testing::MocapDir() + "/gltf/";
  for (const char* name : kSharedGltfs)
    for (bool linear : {false, true})
      ExpectRefitWithinItsBounds(
          m + name,
          [&](FitRequest* r) {
            r->meshopt = true;
            r->linear = linear;
          },
          testing::TestPlayer::kThreeJs);
}

// --quantize writes LINEAR morph weights normalized too (the specification allows them as it
// does rotations): int16 at the default tolerance, whose int8 steps (up to 1/254) would leave it;
// int8 where a loose one still holds them as fitted; every weight within its tolerance as a
// player plays them.
TEST(GltfRefitTest, QuantizedMorphWeightsAreNormalizedWhereTheirToleranceHolds) {
  const TempDir dir;
  const TestGltf in = testing::ReadTestGltf(TestFile("morph.gltf"));
  for (const double tolerance : {0.001, 0.1}) {
    SCOPED_TRACE(tolerance);
    const FitOutcome o = Refit(TestFile("morph.gltf"), dir.Path("q.glb"), [&](FitRequest* r) {
      r->quantize = true;
      r->linear = true;
      r->tolerance.weight_tolerance = tolerance;
    });
    ASSERT_EQ(o.status, Status::kOk) << o.message;
    const TestGltf out = testing::ReadTestGltf(dir.Path("q.glb"));
    for (std::size_t a = 0; a < in.json["animations"].size(); ++a) {
      const auto types = testing::OutputTypes(out, a, "weights");
      ASSERT_EQ(types.size(), 1u);
      EXPECT_EQ(types.begin()->first.first, tolerance < 0.004 ? 5122 : 5120);
      EXPECT_TRUE(types.begin()->first.second);  // normalized
      const Played p = Compare(in, out, static_cast<int>(a));
      EXPECT_LE(p.worst_weight, tolerance * (1 + 1e-6));
      EXPECT_GT(p.worst_weight, tolerance / 20);  // a fit, not the source
    }
  }
  // RoundToFloat holds a normalized weight to -1 to 1, and to files written uncompressed.
  GltfTrack w;
  w.path = GltfPath::kWeights;
  w.width = 2;
  w.interpolation = GltfInterpolation::kLinear;
  w.times = {0, 1};
  w.values = {0, 0.5, 1, 0.25};
  w.quantized = true;
  EXPECT_TRUE(NormalizedHolds(w));
  std::vector<GltfTrack> tracks{w};
  RoundToFloat(&tracks, {});
  EXPECT_EQ(tracks[0].values[3], std::round(0.25 * 32767) / 32767);
  tracks = {w};
  tracks[0].values[2] = 1.5;
  EXPECT_FALSE(NormalizedHolds(tracks[0]));
  EXPECT_THROW(RoundToFloat(&tracks, {}), InvalidArgument);
  tracks = {w};
  tracks[0].meshopt = true;
  EXPECT_THROW(RoundToFloat(&tracks, {}), InvalidArgument);
}

// The source is a curve: a CUBICSPLINE source a second between keys, rewritten as LINEAR, needs
// keys between the source's (reported "worst 0" when only its keys were measured).
TEST(GltfRefitTest, BetweenSourceKeysIsMeasuredToo) {
  const TempDir dir;
  const FitOutcome o =
      Refit(TestFile("cubic.gltf"), dir.Path("out.glb"), [](FitRequest* r) { r->linear = true; });
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  const TestGltf b = testing::ReadTestGltf(dir.Path("out.glb"));
  for (const testing::TestSampler& s : testing::TestSamplers(b, 0)) {
    EXPECT_EQ(s.interpolation, "LINEAR");
    EXPECT_GT(s.times.size(), 8u);  // the source has 4 keys
  }
  EXPECT_LE(Compare(testing::ReadTestGltf(TestFile("cubic.gltf")), b, 0).worst_distance,
            o.files[0].world_bound * (1 + 1e-6));
  EXPECT_NE(o.files[0].measured_at.find("3 points inside every source span"), std::string::npos);
}

TEST(GltfRefitTest, StepStaysStep) {
  const TempDir dir;
  const FitOutcome o = Refit(TestFile("step.gltf"), dir.Path("out.glb"));
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  const TestGltf a = testing::ReadTestGltf(TestFile("step.gltf"));
  const TestGltf b = testing::ReadTestGltf(dir.Path("out.glb"));
  int steps = 0;
  for (const testing::TestSampler& s : testing::TestSamplers(b, 0))
    if (s.node == 0) {
      EXPECT_EQ(s.interpolation, "STEP") << s.path;
      ++steps;
    }
  EXPECT_EQ(steps, 2);
  EXPECT_EQ(Compare(a, b, 0).worst_distance > 0, true);  // the LINEAR child is a fit
}

// glTF is metres: a rig in centimetres under an unscaled root keeps its lengths (97.94, not
// 0.9794), and the file keyfit once wrote (keys in metres, rest in centimetres) fails verify.
TEST(GltfRefitTest, LengthsStayAsTheFileHasThemAndAWrongUnitFailsVerify) {
  const TempDir dir;
  const FitOutcome o = Refit(TestFile("soldier_cm.gltf"), dir.Path("out.glb"));
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  EXPECT_EQ(o.files[0].length_unit, "m");
  const TestGltf a = testing::ReadTestGltf(TestFile("soldier_cm.gltf"));
  const TestGltf b = testing::ReadTestGltf(dir.Path("out.glb"));
  for (double t : {0.0, 0.5, 1.0, 2.0}) {
    const double ya = testing::TestPlay(a, 0, t).local[2](1, 3);
    const double yb = testing::TestPlay(b, 0, t).local[2](1, 3);
    EXPECT_NEAR(yb, ya, 0.25) << t;  // Hips' height, ~97.94 in the file's own lengths
    EXPECT_GT(yb, 90);
  }
  VerifyRequest v;
  v.source = TestFile("soldier_cm.gltf");
  v.keys = dir.Path("out.glb");
  EXPECT_EQ(Verify(v).status, Status::kOk);
  v.keys = TestFile("soldier_cm_wrong_unit.gltf");
  const VerifyOutcome wrong = Verify(v);
  EXPECT_EQ(wrong.status, Status::kOutsideTolerance);
  ASSERT_EQ(wrong.files.size(), 1u);
  double worst = 0;
  for (const JointReport& j : wrong.files[0].report.joints) worst = std::max(worst, j.max_distance);
  EXPECT_GT(worst, 50);  // the body moves tens of metres
}

TEST(GltfRefitTest, OneAnimationByNameTheOthersPassThroughByteForByte) {
  const TempDir dir;
  const FitOutcome o = Refit(TestFile("two_animations.gltf"), dir.Path("out.gltf"),
                             [](FitRequest* r) { r->animation = "Nod"; });
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  ASSERT_EQ(o.files.size(), 1u);
  EXPECT_EQ(o.files[0].animation, "Nod");
  const TestGltf a = testing::ReadTestGltf(TestFile("two_animations.gltf"));
  const TestGltf b = testing::ReadTestGltf(dir.Path("out.gltf"));
  for (int i : {0, 2}) {
    const auto sa = testing::TestSamplers(a, i), sb = testing::TestSamplers(b, i);
    ASSERT_EQ(sa.size(), sb.size());
    for (std::size_t k = 0; k < sa.size(); ++k) {
      EXPECT_EQ(sa[k].times, sb[k].times);
      EXPECT_EQ(sa[k].values, sb[k].values);
    }
  }
  EXPECT_TRUE(fs::exists(dir.Path("out.bin")));
  const FitOutcome none = Refit(TestFile("two_animations.gltf"), dir.Path("x.glb"),
                                [](FitRequest* r) { r->animation = "Run"; });
  EXPECT_EQ(none.status, Status::kUsage);
  EXPECT_NE(none.message.find("has no animation of that name (its animations: 'Wave', 'Nod', "
                              "'Grow')"),
            std::string::npos)
      << none.message;
}

TEST(GltfRefitTest, AValidFileWithWhatKeyfitCannotCarryIsUnsupportedNotMalformed) {
  const TempDir dir;
  const FitOutcome o = Refit(TestFile("unknown_required.gltf"), dir.Path("out.glb"));
  EXPECT_EQ(o.status, Status::kUnsupported);
  EXPECT_EQ(o.message, TestFile("unknown_required.gltf") +
                           ": extensionsRequired: unsupported: the extension "
                           "EXT_keyfit_test_unknown (keyfit cannot tell what it changes)");
  EXPECT_FALSE(fs::exists(dir.Path("out.glb")));
}

// A Draco mesh passes through untouched: the extension, its buffer view's bytes.
TEST(GltfRefitTest, ADracoMeshPassesThroughByteForByte) {
  const TempDir dir;
  const FitOutcome o = Refit(TestFile("draco_mesh.gltf"), dir.Path("out.glb"));
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  const TestGltf a = testing::ReadTestGltf(TestFile("draco_mesh.gltf"));
  const TestGltf b = testing::ReadTestGltf(dir.Path("out.glb"));
  auto draco = [](const TestGltf& g) {
    const nlohmann::json& e =
        g.json["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
    const nlohmann::json& v = g.json["bufferViews"][e["bufferView"].get<std::size_t>()];
    return g.buffers[v.value("buffer", 0)].substr(v.value("byteOffset", 0), v["byteLength"]);
  };
  EXPECT_EQ(draco(a), draco(b));
  EXPECT_EQ(b.json["extensionsRequired"], a.json["extensionsRequired"]);
}

std::string Base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned b0 = static_cast<unsigned char>(bytes[i]);
    const unsigned b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const unsigned b2 = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    out += k[b0 >> 2];
    out += k[((b0 & 3) << 4) | (b1 >> 4)];
    out += i + 1 < bytes.size() ? k[((b1 & 15) << 2) | (b2 >> 6)] : '=';
    out += i + 2 < bytes.size() ? k[b2 & 63] : '=';
  }
  return out;
}

// A skinned triangle with a material, its joint animated (rotation, LINEAR) and a scale channel of
// 1s: everything but the rotation channel must come out of a refit as it went in.
std::string SkinnedTriangleGltf() {
  const std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<std::uint16_t> indices = {0, 1, 2, 0};  // one padding index
  const std::vector<float> times = {0, 0.5, 1, 1.5};
  std::vector<float> rotations, scales;
  for (int k = 0; k < 4; ++k) {
    const double half = k * 0.2;
    rotations.insert(rotations.end(), {0, static_cast<float>(std::sin(half)), 0,
                                       static_cast<float>(std::cos(half))});
    scales.insert(scales.end(), {1, 1, 1});
  }
  const std::vector<float> ibm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::string bin;
  std::vector<std::pair<std::size_t, std::size_t>> views;  // offset, length
  auto add = [&](const void* data, std::size_t bytes) {
    views.push_back({bin.size(), bytes});
    bin.append(static_cast<const char*>(data), bytes);
    while (bin.size() % 4) bin += '\0';
  };
  add(positions.data(), positions.size() * 4);
  add(indices.data(), 6);
  add(ibm.data(), ibm.size() * 4);
  add(times.data(), times.size() * 4);
  add(rotations.data(), rotations.size() * 4);
  add(scales.data(), scales.size() * 4);
  std::string v;
  for (const auto& [o, l] : views)
    v += (v.empty() ? "" : ", ") + std::string("{\"buffer\": 0, \"byteOffset\": ") +
         std::to_string(o) + ", \"byteLength\": " + std::to_string(l) + "}";
  return "{\"asset\": {\"version\": \"2.0\"}, \"scene\": 0, \"scenes\": [{\"nodes\": [0, 2]}],"
         "\"nodes\": [{\"name\": \"Root\", \"children\": [1]}, {\"name\": \"Arm\", "
         "\"translation\": [0, 1, 0]}, {\"name\": \"Body\", \"mesh\": 0, \"skin\": 0}],"
         "\"meshes\": [{\"name\": \"Triangle\", \"primitives\": [{\"attributes\": "
         "{\"POSITION\": 0}, \"indices\": 1, \"material\": 0}]}],"
         "\"materials\": [{\"name\": \"Red\", \"pbrMetallicRoughness\": {\"baseColorFactor\": "
         "[1, 0, 0, 1]}}],"
         "\"skins\": [{\"joints\": [0, 1], \"inverseBindMatrices\": 2}],"
         "\"buffers\": [{\"byteLength\": " +
         std::to_string(bin.size()) + ", \"uri\": \"data:application/octet-stream;base64," +
         Base64(bin) +
         "\"}],"
         "\"bufferViews\": [" +
         v +
         "],"
         "\"accessors\": ["
         "{\"bufferView\": 0, \"componentType\": 5126, \"count\": 3, \"type\": \"VEC3\", "
         "\"min\": [0, 0, 0], \"max\": [1, 1, 0]},"
         "{\"bufferView\": 1, \"componentType\": 5123, \"count\": 3, \"type\": \"SCALAR\"},"
         "{\"bufferView\": 2, \"componentType\": 5126, \"count\": 1, \"type\": \"MAT4\"},"
         "{\"bufferView\": 3, \"componentType\": 5126, \"count\": 4, \"type\": \"SCALAR\", "
         "\"min\": [0], \"max\": [1.5]},"
         "{\"bufferView\": 4, \"componentType\": 5126, \"count\": 4, \"type\": \"VEC4\"},"
         "{\"bufferView\": 5, \"componentType\": 5126, \"count\": 4, \"type\": \"VEC3\"}],"
         "\"animations\": [{\"samplers\": [{\"input\": 3, \"output\": 4}, {\"input\": 3, "
         "\"output\": 5}], \"channels\": [{\"sampler\": 0, \"target\": {\"node\": 1, "
         "\"path\": \"rotation\"}}, {\"sampler\": 1, \"target\": {\"node\": 1, \"path\": "
         "\"scale\"}}]}]}";
}

TEST(GltfRefitTest, ARefitReplacesOnlyTheAnimationAndPassesEverythingElseThrough) {
  const TempDir dir;
  testing::WriteText(dir.Path("in.gltf"), SkinnedTriangleGltf());
  const FitOutcome o = Refit(dir.Path("in.gltf"), dir.Path("out.glb"), [](FitRequest* r) {
    r->tolerance.options.rotation_deg = 0.01;
    r->tolerance.rotation_given = true;
  });
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  const TestGltf in = testing::ReadTestGltf(dir.Path("in.gltf"));
  const TestGltf out = testing::ReadTestGltf(dir.Path("out.glb"));
  // Scene, nodes, mesh, material, skin: as they were.
  EXPECT_EQ(out.json["nodes"], in.json["nodes"]);
  EXPECT_EQ(out.json["scenes"], in.json["scenes"]);
  EXPECT_EQ(out.json["materials"], in.json["materials"]);
  EXPECT_EQ(out.json["skins"][0]["joints"], in.json["skins"][0]["joints"]);
  // The mesh's data, through whatever accessors it now has.
  auto data = [](const TestGltf& g, const nlohmann::json& index) {
    return testing::TestAccessor(g, index.get<int>());
  };
  const nlohmann::json& pi = in.json["meshes"][0]["primitives"][0];
  const nlohmann::json& po = out.json["meshes"][0]["primitives"][0];
  EXPECT_EQ(data(out, po["attributes"]["POSITION"]), data(in, pi["attributes"]["POSITION"]));
  EXPECT_EQ(data(out, po["indices"]), data(in, pi["indices"]));
  EXPECT_EQ(data(out, out.json["skins"][0]["inverseBindMatrices"]),
            data(in, in.json["skins"][0]["inverseBindMatrices"]));
  EXPECT_EQ(po["material"], 0);
  // The animation: on node Arm (index 1), the scale still 1, the rotation within 0.01 degrees.
  const auto samplers = testing::TestSamplers(out, 0);
  ASSERT_EQ(samplers.size(), 2u);
  for (const testing::TestSampler& s : samplers) {
    EXPECT_EQ(s.node, 1);
    for (double t = 0; t <= 1.5; t += 1.0 / 120) {
      const std::vector<double> got = testing::TestEvaluate(s, t);
      if (s.path == "scale") {
        for (double x : got) EXPECT_NEAR(x, 1, 1e-7);
      } else {
        const testing::TestScenePose want = testing::TestPlay(in, 0, t);
        const Eigen::Quaterniond q(Eigen::Matrix3d(want.local[1].topLeftCorner<3, 3>()));
        const Eigen::Quaterniond g(got[3], got[0], got[1], got[2]);
        EXPECT_LT(q.angularDistance(g) * 180 / 3.14159265358979, 0.01 + 1e-6) << t;
      }
    }
  }
}

// A glTF into FBX (keyfit fit IN.gltf -o OUT.fbx): read back by keyfit's FBX reader, every
// node's world position at every frame of the FBX within the world bound the report gives of
// the source as the tests' own player plays it; verify of the source against the FBX agrees;
// a scale that changes and an animation of morph weights alone are unsupported, nothing written.
TEST(GltfToFbxTest, TheNodesWorldPositionsStayWithinTheBoundAndVerifyAgrees) {
  const TempDir dir;
  const std::string in = TestFile("soldier_mixamo.gltf");
  const FitOutcome o = Refit(in, dir.Path("s.fbx"));
  ASSERT_EQ(o.status, Status::kOk) << o.message;
  ASSERT_EQ(o.files.size(), 1u);
  const double bound = o.files[0].world_bound;
  EXPECT_GT(bound, 0);  // a glTF refit's default: 0.1% of what the animation moves
  const SampledFile back = ReadFbx(dir.Path("s.fbx"));
  const Rig rig(back.skeleton, back.samples.infos);
  PoseScratch scratch(rig);
  std::vector<Eigen::Quaterniond> q(rig.joints());
  std::vector<Eigen::Vector3d> p(rig.joints());
  const TestGltf g = testing::ReadTestGltf(in);
  std::map<std::string, std::size_t> node;
  for (std::size_t i = 0; i < g.json["nodes"].size(); ++i)
    node[g.json["nodes"][i].value("name", "")] = i;
  double worst = 0, moved = 0;
  std::size_t compared = 0;
  for (std::size_t f = 0; f < back.samples.frames(); ++f) {
    rig.Pose(&back.samples.values[f * back.samples.channels()], scratch, q.data(), p.data());
    const testing::TestScenePose want = testing::TestPlay(g, 0, back.samples.times_s[f]);
    const testing::TestScenePose rest = testing::TestPlay(g, -1, 0);
    for (std::size_t j = 0; j < rig.joints(); ++j) {
      const auto it = node.find(back.skeleton.joints[j].name);
      if (it == node.end() || back.skeleton.joints[j].end_site) continue;
      const Eigen::Vector3d w = want.world[it->second].topRightCorner<3, 1>();
      worst = std::max(worst, (p[j] - w).norm());
      moved = std::max(moved, (w - rest.world[it->second].topRightCorner<3, 1>()).norm());
      ++compared;
    }
  }
  EXPECT_GT(compared, 100u);
  EXPECT_GT(moved, 10 * bound);  // the clip moves (a test of something)
  EXPECT_LE(worst, bound * (1 + 1e-4));
  VerifyRequest v;
  v.source = in;
  v.keys = dir.Path("s.fbx");
  const VerifyOutcome vo = Verify(v);
  EXPECT_EQ(vo.status, Status::kOk) << vo.message;
  for (const char* name : {"scales.gltf", "morph.gltf"}) {
    const FitOutcome bad = Refit(TestFile(name), dir.Path("bad.fbx"));
    EXPECT_EQ(bad.status, Status::kUnsupported) << name;
    EXPECT_NE(bad.message.find("unsupported in FBX output"), std::string::npos) << bad.message;
    EXPECT_FALSE(fs::exists(dir.Path("bad.fbx")));
  }
}

}  // namespace
}  // namespace keyfit
