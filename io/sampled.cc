#include "io/sampled.h"

#include <algorithm>
#include <cctype>

#include "io/bvh.h"
#include "io/c3d.h"
#include "io/csv.h"

namespace keyfit {

bool HasExtension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  std::string tail = path.substr(path.size() - extension.size());
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return tail == extension;
}

bool IsBvhPath(const std::string& path) { return HasExtension(path, ".bvh"); }

SampledFile ReadSampled(const std::string& path, double frame_time_s) {
  if (IsBvhPath(path)) return ReadBvh(path);
  if (HasExtension(path, ".c3d")) return ReadC3d(path);
  return ReadCsv(path, frame_time_s);
}

}  // namespace keyfit
