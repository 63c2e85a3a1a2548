// Channel and clip playback. Items are channel-samples.
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <cstring>
#include <random>

#include "runtime/clip.h"
#include "runtime/playback.h"

namespace keyfit {
namespace {

Channel MakeChannel(std::mt19937_64& rng, int keys, double span_s) {
  std::uniform_real_distribution<double> v(-90, 90), jitter(0.5, 1.5);
  std::vector<Keyframe> k(keys);
  double t = 0;
  for (Keyframe& key : k) {
    key.time_s = t;
    t += span_s * jitter(rng);
    key.value = v(rng);
    key.in_rule = key.out_rule = TangentRule::kSmooth;
  }
  return Channel(k);
}

void BM_ChannelEvaluateRandom(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const Channel c = MakeChannel(rng, 1000, 0.1);
  std::uniform_real_distribution<double> u(c.start_time_s(), c.end_time_s());
  std::vector<double> times(1 << 14);
  for (double& t : times) t = u(rng);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    sum += c.Evaluate(times[i]);
    i = (i + 1) & (times.size() - 1);
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ChannelEvaluateRandom);

void BM_ChannelEvaluateSequential(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const Channel c = MakeChannel(rng, 1000, 0.1);
  // Playback at 120 fps: about 12 samples a span.
  std::vector<double> times;
  for (double t = c.start_time_s(); t < c.end_time_s(); t += 1.0 / 120) times.push_back(t);
  std::size_t samples = 0;
  for (auto _ : state) {
    ChannelCursor cursor;
    double sum = 0;
    for (double t : times) sum += c.Evaluate(t, cursor);
    benchmark::DoNotOptimize(sum);
    samples += times.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_ChannelEvaluateSequential);

struct PlaybackFixture {
  Clip clip;
  std::size_t frames = 0;
  double frame_time = 1.0 / 120;
  PlaybackFixture() {
    std::mt19937_64 rng(2);
    for (int c = 0; c < 100; ++c) {
      clip.channels.push_back(MakeChannel(rng, 100, 0.1));
      clip.infos.push_back({"c" + std::to_string(c), "", Dof::kOther, "units"});
    }
    frames = static_cast<std::size_t>(9.0 / frame_time);
  }
};

void BM_ClipBakeSequential(benchmark::State& state) {
  const PlaybackFixture fx;
  PoseArray poses(fx.frames, fx.clip.size(), fx.frame_time);
  std::size_t samples = 0;
  for (auto _ : state) {
    ClipSampler sampler(fx.clip);
    for (std::size_t f = 0; f < fx.frames; ++f)
      sampler.Evaluate(poses.FrameTime(f), poses.Frame(f), poses.channels());
    benchmark::DoNotOptimize(poses.values().data());
    samples += fx.frames * fx.clip.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_ClipBakeSequential);

void BM_DensePosePlayback(benchmark::State& state) {
  const PlaybackFixture fx;
  const PoseArray poses = Bake(fx.clip, fx.frame_time, fx.frames);
  Pose pose;
  pose.values.resize(poses.channels());
  std::size_t samples = 0;
  for (auto _ : state) {
    for (std::size_t f = 0; f < poses.frames(); ++f) {
      poses.CopyFrame(f, pose.values.data(), pose.values.size());
      benchmark::DoNotOptimize(pose.values.data());
      benchmark::ClobberMemory();
    }
    samples += poses.frames() * poses.channels();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_DensePosePlayback);

// The same copy from float32 poses into a float32 pose (what an engine keeping float poses
// copies): half the bytes of BM_DensePosePlayback.
void BM_DensePosePlaybackFloat(benchmark::State& state) {
  const PlaybackFixture fx;
  const PoseArray poses = Bake(fx.clip, fx.frame_time, fx.frames);
  const std::vector<float> dense(poses.values().begin(), poses.values().end());
  std::vector<float> pose(poses.channels());
  std::size_t samples = 0;
  for (auto _ : state) {
    for (std::size_t f = 0; f < poses.frames(); ++f) {
      std::memcpy(pose.data(), dense.data() + f * pose.size(), pose.size() * sizeof(float));
      benchmark::DoNotOptimize(pose.data());
      benchmark::ClobberMemory();
    }
    samples += poses.frames() * poses.channels();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_DensePosePlaybackFloat);

// The dense copy into a PoseArray: like with like for BM_ClipBakeSequential.
void BM_DenseCopyToPoseArray(benchmark::State& state) {
  const PlaybackFixture fx;
  const PoseArray poses = Bake(fx.clip, fx.frame_time, fx.frames);
  PoseArray out(fx.frames, fx.clip.size(), fx.frame_time);
  std::size_t samples = 0;
  for (auto _ : state) {
    for (std::size_t f = 0; f < poses.frames(); ++f)
      poses.CopyFrame(f, out.Frame(f), out.channels());
    benchmark::DoNotOptimize(out.values().data());
    benchmark::ClobberMemory();
    samples += poses.frames() * poses.channels();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_DenseCopyToPoseArray);

// The playback form, each frame into one caller-owned Pose, forwards (like with like for
// BM_DensePosePlayback) or backwards.
void ClipPlayback(benchmark::State& state, bool forwards,
                  PlaybackPrecision precision = PlaybackPrecision::kExact) {
  const PlaybackFixture fx;
  const PlaybackClip form(fx.clip);
  PlaybackContext ctx(form, precision);
  if (ctx.precision() != precision) state.SkipWithError("not the precision asked for");
  Pose pose;
  pose.values.resize(fx.clip.size());
  std::size_t samples = 0;
  for (auto _ : state) {
    if (forwards) ctx.Seek(0);
    for (std::size_t i = 0; i < fx.frames; ++i) {
      const std::size_t f = forwards ? i : fx.frames - 1 - i;
      ctx.Evaluate(static_cast<double>(f) * fx.frame_time, pose.values.data(), pose.values.size());
      benchmark::DoNotOptimize(pose.values.data());
      benchmark::ClobberMemory();
    }
    samples += fx.frames * fx.clip.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
void BM_ClipPlaybackSequential(benchmark::State& state) { ClipPlayback(state, true); }
BENCHMARK(BM_ClipPlaybackSequential);
void BM_ClipPlaybackBackward(benchmark::State& state) { ClipPlayback(state, false); }
BENCHMARK(BM_ClipPlaybackBackward);
// The float32 path (PlaybackPrecision::kFloat), into the same Pose of doubles.
void BM_ClipPlaybackSequentialFloat(benchmark::State& state) {
  ClipPlayback(state, true, PlaybackPrecision::kFloat);
}
BENCHMARK(BM_ClipPlaybackSequentialFloat);

// Random times: every frame a seek (items: channel-samples).
void BM_ClipPlaybackSeek(benchmark::State& state) {
  const PlaybackFixture fx;
  const PlaybackClip form(fx.clip);
  PlaybackContext ctx(form);
  Pose pose;
  pose.values.resize(fx.clip.size());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, static_cast<double>(fx.frames) * fx.frame_time);
  std::vector<double> times(4096);
  for (double& t : times) t = u(rng);
  std::size_t samples = 0, i = 0;
  for (auto _ : state) {
    ctx.Seek(times[i++ % times.size()]);
    ctx.Evaluate(times[i % times.size()] - 1e-9, pose.values.data(), pose.values.size());
    benchmark::DoNotOptimize(pose.values.data());
    samples += fx.clip.size();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_ClipPlaybackSeek);

// A crowd: 1,000 clips of 60 channels, each with its own context, played forwards in parallel
// (TBB, all cores); items: channel-samples.
void BM_PlaybackCrowd(benchmark::State& state) {
  std::mt19937_64 rng(11);
  std::vector<PlaybackClip> forms;
  for (int i = 0; i < 1000; ++i) {
    Clip clip;
    for (int c = 0; c < 60; ++c) clip.channels.push_back(MakeChannel(rng, 100, 0.1));
    clip.infos.resize(60);
    forms.emplace_back(clip);
  }
  std::vector<PlaybackContext> contexts(forms.size());
  for (std::size_t i = 0; i < forms.size(); ++i) contexts[i].Bind(forms[i]);
  std::vector<double> poses(forms.size() * 60);
  std::size_t samples = 0;
  double t = 0;
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, forms.size(),
                      [&](std::size_t i) { contexts[i].Evaluate(t, poses.data() + 60 * i, 60); });
    benchmark::DoNotOptimize(poses.data());
    t += 1.0 / 120;
    if (t > 9) t = 0;
    samples += forms.size() * 60;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(samples));
}
BENCHMARK(BM_PlaybackCrowd)->UseRealTime();

}  // namespace
}  // namespace keyfit
