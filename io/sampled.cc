#include "io/sampled.h"

#include "io/bvh.h"
#include "io/c3d.h"
#include "io/csv.h"
#include "io/fbx.h"

namespace keyfit {

SampledFile ReadSampled(const std::string& path, double frame_time_s) {
  switch (FormatOf(path)) {
    case FileFormat::kBvh:
      return ReadBvh(path);
    case FileFormat::kC3d:
      return ReadC3d(path);
    case FileFormat::kFbx:
      return ReadFbx(path, "", frame_time_s);
    default:
      return ReadCsv(path, frame_time_s);
  }
}

}  // namespace keyfit
