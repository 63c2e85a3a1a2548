// A file of sampled DOF data as read: its path and format, the samples (the fitter's input,
// fit/samples.h) and, where the format has one, the skeleton.
#pragma once

#include <string>
#include <vector>

#include "fit/samples.h"
#include "fit/skeleton.h"

namespace keyfit {

enum class SampleFormat { kBvh, kCsv, kAmc, kGltf, kC3d };

struct SampledFile {
  std::string path;  // where it was read from
  SampleFormat format = SampleFormat::kBvh;
  Samples samples;
  Skeleton skeleton;               // BVH only
  std::string length_unit;         // "mm" etc. when the file says (C3D's POINT:UNITS); "" else
  std::vector<std::string> notes;  // what reading repaired or skipped (C3D)
};

// Reads a BVH (".bvh", any case), C3D (".c3d") or CSV (anything else) file. frame_time_s is used
// for a CSV with no time column (0: none given). Throws ParseError / IoError naming the path.
SampledFile ReadSampled(const std::string& path, double frame_time_s = 0);
bool IsBvhPath(const std::string& path);
// Whether `path` ends in `extension` (".bvh"), ignoring case.
bool HasExtension(const std::string& path, const std::string& extension);

}  // namespace keyfit
