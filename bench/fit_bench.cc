// Fitting speed, one thread. Items are channel-samples fitted.
//   BM_FitClip/<clip>: the whole process on a real clip: parse, fit, write the keyframe file,
//     read it back and measure every sample (what `keyfit fit --threads 1` does). The clips are
//     read from ../shared/mocap; the walk from testdata/ is always there.
//   BM_FitClipNoPolish/<clip>: the same with `--no-polish` (step 5 skipped).
//   BM_FitSynthetic/N: fitting alone on 8 smooth noisy channels of N frames (the scale test).
//   BM_FitGltf/<clip>: the glTF path: parse, fit in glTF's curve space at 0.5 degrees a joint,
//     write the .glb in memory's stead (serialize, parse back), measure every frame; items are the
//     source's channel-samples (as for BM_FitClip).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "convert/gltf_fit.h"
#include "fit/fitter.h"
#include "fit/measure.h"
#include "io/bvh.h"
#include "io/keyfile.h"
#include "io/text.h"

namespace keyfit {
namespace {

void FitWholeProcess(benchmark::State& state, const std::string& path, bool polish) {
  const std::string text = detail::ReadFile(path);
  FitOptions options;
  options.threads = 1;
  options.polish = polish;
  std::size_t samples = 0, keys = 0, spans = 0;
  for (auto _ : state) {
    const SampledFile s = ParseBvh(text, path);
    const KeyFile file{DescribeSource(s), FitClip(s.samples, options)};
    const std::string json = FormatKeyFile(file);
    const KeyFile back = ParseKeyFile(json, "back.json");
    const FitReport report = MeasureFit(back.clip, s.samples, options.tolerance);
    if (!report.within()) state.SkipWithError("outside tolerance");
    samples += report.TotalSamples();
    keys = report.TotalKeys();
    spans = 0;
    for (const Channel& c : back.clip.channels) spans += c.size() > 1 ? c.size() - 1 : 1;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["keys"] = static_cast<double>(keys);
  state.counters["spans"] = static_cast<double>(spans);
}

void FitGltfWholeProcess(benchmark::State& state, const std::string& path) {
  const std::string text = detail::ReadFile(path);
  const std::string out = (std::filesystem::temp_directory_path() / "keyfit_bench.glb").string();
  std::size_t samples = 0, keys = 0;
  for (auto _ : state) {
    const SampledFile s = ParseBvh(text, path);
    const Rig rig(s.skeleton, s.samples.infos);
    const GltfMotion motion =
        ToGltfMotion(rig, s.samples, 1.0, PointsInsideFrames(s.samples.frame_time_s));
    GltfFitOptions o;
    o.fit.threads = 1;
    o.bounds.joint_angle_deg = 0.5;
    GltfScene scene;
    scene.nodes = motion.scene.nodes;
    scene.animations.emplace_back();
    scene.animations[0].tracks = FitGltf(motion, o, nullptr);
    bool within = true;
    WriteGltf(out, &scene, GltfWriteOptions{}, {}, [&](const GltfScene& back) {
      const FitReport r =
          MeasureGltf(back.animations[0], back, motion,
                      std::vector<double>(motion.samples.channels(), 1e300), o.bounds);
      within = r.within();
    });
    if (!within) state.SkipWithError("outside tolerance");
    samples += s.samples.values.size();
    keys = scene.KeyCount();
  }
  std::filesystem::remove(out);
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["gltf_keys"] = static_cast<double>(keys);
}

void BM_FitSynthetic(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.05);
  Samples s;
  s.frame_time_s = 1.0 / 120;
  const int channels = 8;
  for (int c = 0; c < channels; ++c)
    s.infos.push_back({"j.c" + std::to_string(c) + "rotation", "j", Dof::kOther, "deg"});
  s.times_s.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.times_s[i] = static_cast<double>(i) / 120;
  s.values.resize(n * channels);
  for (int c = 0; c < channels; ++c) {
    double a[4], f[4], p[4];
    for (int w = 0; w < 4; ++w) a[w] = 40 * u(rng), f[w] = 0.2 + 1.8 * u(rng), p[w] = 6.28 * u(rng);
    for (std::size_t i = 0; i < n; ++i) {
      double y = noise(rng);
      for (int w = 0; w < 4; ++w) y += a[w] * std::sin(6.283185 * f[w] * s.times_s[i] + p[w]);
      s.values[i * channels + c] = y;
    }
  }
  FitOptions options;
  options.threads = 1;
  std::size_t samples = 0, keys = 0;
  for (auto _ : state) {
    const Clip clip = FitClip(s, options);
    samples += n * channels;
    keys = clip.KeyCount();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
  state.counters["keys"] = static_cast<double>(keys);
}
BENCHMARK(BM_FitSynthetic)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

// Registers one benchmark per clip at start-up.
const bool kRegistered = [] {
  std::vector<std::string> clips = {std::string(KEYFIT_TESTDATA) + "/walk.bvh"};
  std::error_code ec;
  std::vector<std::string> mocap;
  for (const auto& e : std::filesystem::directory_iterator(KEYFIT_MOCAP, ec))
    if (e.path().extension() == ".bvh") mocap.push_back(e.path().string());
  std::sort(mocap.begin(), mocap.end());
  clips.insert(clips.end(), mocap.begin(), mocap.end());
  for (const std::string& path : clips) {
    const std::string stem = std::filesystem::path(path).stem().string();
    benchmark::RegisterBenchmark(("BM_FitClip/" + stem).c_str(), [path](benchmark::State& st) {
      FitWholeProcess(st, path, true);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_FitGltf/" + stem).c_str(), [path](benchmark::State& st) {
      FitGltfWholeProcess(st, path);
    })->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_FitClipNoPolish/" + stem).c_str(), [path](
                                                                             benchmark::State& st) {
      FitWholeProcess(st, path, false);
    })->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace keyfit
