// Parsing speed. bytes_per_second is over the whole file, nearly all of it MOTION rows.
#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "io/bvh.h"
#include "io/text.h"

namespace keyfit {
namespace {

// 1 root with 6 channels and 31 joints with 3: 99 channels, 10000 frames of mocap-like numbers.
std::string SyntheticBvh() {
  std::string text =
      "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition "
      "Zposition Zrotation Xrotation Yrotation\n";
  for (int j = 0; j < 31; ++j)
    text += "\tJOINT j" + std::to_string(j) +
            "\n\t{\n\t\tOFFSET 1.5 -2.25 3\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
            "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n\t}\n";
  text += "}\nMOTION\nFrames: 10000\nFrame Time: 0.0083333\n";
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-180, 180);
  for (int f = 0; f < 10000; ++f) {
    for (int c = 0; c < 99; ++c) {
      if (c) text += ' ';
      detail::AppendFixed6(text, u(rng));
    }
    text += '\n';
  }
  return text;
}

void BM_BvhParse(benchmark::State& state) {
  const std::string text = SyntheticBvh();
  for (auto _ : state) {
    SampledFile s = ParseBvh(text, "synthetic.bvh");
    benchmark::DoNotOptimize(s.samples.values.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_BvhParse)->Unit(benchmark::kMillisecond);

void BM_BvhWrite(benchmark::State& state) {
  const SampledFile file = ParseBvh(SyntheticBvh(), "synthetic.bvh");
  const Samples& s = file.samples;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string out = FormatBvh(file.skeleton, s.frame_time_s, s.values.data(), s.frames());
    bytes += out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_BvhWrite)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace keyfit
