// Replays fuzzing inputs through the harnesses of fuzz_targets.cc, in the ordinary (and the
// sanitizer) builds: the seeds, the corpus kept in tests/fuzz/corpus and every crash once found
// (tests/fuzz/regressions). usage: keyfit_fuzz_replay bvh|csv|asf|amc|keyfile|gltf|c3d
// FILE_OR_DIR...
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace keyfit::fuzz {
void Bvh(const std::uint8_t* data, std::size_t size);
void Csv(const std::uint8_t* data, std::size_t size);
void KeyFileReader(const std::uint8_t* data, std::size_t size);
void Asf(const std::uint8_t* data, std::size_t size);
void Amc(const std::uint8_t* data, std::size_t size);
void Gltf(const std::uint8_t* data, std::size_t size);
void C3d(const std::uint8_t* data, std::size_t size);
void Fbx(const std::uint8_t* data, std::size_t size);
}  // namespace keyfit::fuzz

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s bvh|csv|asf|amc|keyfile|gltf|c3d|fbx FILE_OR_DIR...\n",
                 argv[0]);
    return 2;
  }
  const std::string reader = argv[1];
  void (*run)(const std::uint8_t*, std::size_t) = reader == "bvh"    ? keyfit::fuzz::Bvh
                                                  : reader == "csv"  ? keyfit::fuzz::Csv
                                                  : reader == "asf"  ? keyfit::fuzz::Asf
                                                  : reader == "amc"  ? keyfit::fuzz::Amc
                                                  : reader == "gltf" ? keyfit::fuzz::Gltf
                                                  : reader == "c3d"  ? keyfit::fuzz::C3d
                                                  : reader == "fbx"  ? keyfit::fuzz::Fbx
                                                                     : keyfit::fuzz::KeyFileReader;
  std::vector<fs::path> files;
  for (int i = 2; i < argc; ++i) {
    if (fs::is_directory(argv[i])) {
      for (const auto& e : fs::recursive_directory_iterator(argv[i]))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::exists(argv[i])) {
      files.push_back(argv[i]);
    }
  }
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("%zu passed, 0 failed\n", files.size());  // a crash never gets here
  return files.empty() ? 1 : 0;
}
