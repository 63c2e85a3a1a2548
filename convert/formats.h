// The formats keyfit reads and writes, found from a path: one place that maps a path to its
// reader.
#pragma once

#include <string>

#include "io/sampled.h"

namespace keyfit {

// Reads a sampled input: BVH, CSV, C3D, FBX, or an AMC with the ASF `asf` (its skeleton; "" when
// none was given, which is a UsageError for an AMC). frame_time_s: as --frame-time or --fps set it
// (0: none given). Sets *note when it had to assume something (an AMC's 120 fps). A glTF is not
// samples (io/gltf.h reads it as a scene): UsageError. An FBX: its take `take` ("" for its only or
// active one; an unknown name is a UsageError listing the takes).
SampledFile ReadInput(const std::string& path, double frame_time_s, const std::string& asf,
                      std::string* note, const std::string& take = "");

}  // namespace keyfit
