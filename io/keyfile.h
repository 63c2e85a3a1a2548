// The keyframe file: versioned JSON that holds fitted channels and where they came from.
// The format is documented in docs/formats.md ("The keyframe file").
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "fit/skeleton.h"
#include "io/sampled.h"
#include "runtime/clip.h"

namespace keyfit {

inline constexpr int kKeyFileVersion = 1;

struct SourceInfo {
  std::string file;                          // the source's file name, as given
  SampleFormat format = SampleFormat::kBvh;  // what it was
  double frame_time_s = 0;                   // 0 when the sample times were not uniform
  std::size_t frame_count = 0;
  double start_time_s = 0;
  std::vector<double> times_s;  // only when the sample times were not uniform
  Skeleton skeleton;            // BVH sources only
  std::string length_unit;      // "m", "cm", "mm", "in" when known (given or inferred), else ""
  // The Euler filter ran on the source before fitting (its channels are then compared with the
  // filtered source), and the joints where it replaced triples.
  bool euler_filter = false;
  std::vector<std::string> euler_filtered_joints;
};

struct KeyFile {
  SourceInfo source;
  Clip clip;
};

// Source metadata of sampled data, for a keyframe file fitted from it.
SourceInfo DescribeSource(const SampledFile& file);

std::string FormatKeyFile(const KeyFile& file);
// Atomic (temporary file, then rename); refuses to replace any of `inputs`.
// `check` runs on the complete temporary file before it replaces `path` (see WriteFileAtomically).
void WriteKeyFile(const std::string& path, const KeyFile& file,
                  const std::vector<std::string>& inputs = {},
                  const std::function<void(const std::string& temporary)>& check = {});

// Throws ParseError: "path:line:column: ..." for invalid JSON (a number beyond double range too),
// "path: channels[2].keys[5]: ..." for content errors; nothing else from the JSON library escapes.
// Unknown members are ignored; a version above kKeyFileVersion is rejected.
KeyFile ReadKeyFile(const std::string& path);
KeyFile ParseKeyFile(std::string_view text, const std::string& path);

}  // namespace keyfit
