#include "io/sampled.h"

#include "io/bvh.h"
#include "io/c3d.h"
#include "io/csv.h"

namespace keyfit {

SampledFile ReadSampled(const std::string& path, double frame_time_s) {
  switch (FormatOf(path)) {
    case FileFormat::kBvh:
      return ReadBvh(path);
    case FileFormat::kC3d:
      return ReadC3d(path);
    default:
      return ReadCsv(path, frame_time_s);
  }
}

}  // namespace keyfit
