// libFuzzer harnesses for every reader: any bytes give data or keyfit's error (ParseError, which
// names the place), never a crash, a hang, another exception or a huge allocation. One binary per
// reader is built from this file with -DKEYFIT_FUZZ_<READER> (make fuzz, with clang's libFuzzer);
// tests/fuzz/replay.cc runs the same function over the corpus in every ctest build.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "io/bvh.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/keyfile.h"

namespace {

std::string_view Text(const std::uint8_t* data, std::size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace

namespace keyfit::fuzz {

void Bvh(const std::uint8_t* data, std::size_t size) {
  try {
    const SampledFile f = ParseBvh(Text(data, size), "fuzz.bvh");
    // What the parser promises: frames x channels values, one time a frame.
    if (f.samples.values.size() != f.samples.frames() * f.samples.channels()) __builtin_trap();
  } catch (const ParseError&) {
  }
}

void Csv(const std::uint8_t* data, std::size_t size) {
  // The first byte chooses whether a frame time is given (for files without a time column).
  const double frame_time = size > 0 && (data[0] & 1) ? 0.1 : 0.0;
  try {
    const SampledFile f = ParseCsv(Text(data, size), "fuzz.csv", frame_time);
    if (f.samples.values.size() != f.samples.frames() * f.samples.channels()) __builtin_trap();
  } catch (const ParseError&) {
  }
}

void KeyFileReader(const std::uint8_t* data, std::size_t size) {
  try {
    const KeyFile f = ParseKeyFile(Text(data, size), "fuzz.keys.json");
    for (const Channel& c : f.clip.channels) (void)c.Evaluate(0.5);
  } catch (const ParseError&) {
  }
}

}  // namespace keyfit::fuzz

#if defined(KEYFIT_FUZZ_BVH) || defined(KEYFIT_FUZZ_CSV) || defined(KEYFIT_FUZZ_KEYFILE)
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
#if defined(KEYFIT_FUZZ_BVH)
  keyfit::fuzz::Bvh(data, size);
#elif defined(KEYFIT_FUZZ_CSV)
  keyfit::fuzz::Csv(data, size);
#else
  keyfit::fuzz::KeyFileReader(data, size);
#endif
  return 0;
}
#endif
