// A file of sampled DOF data as read: its path and format, the samples (the fitter's input,
// fit/samples.h) and, where the format has one, the skeleton.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fit/samples.h"
#include "fit/skeleton.h"
#include "io/formats.h"

namespace keyfit {

// The formats of sampled files: those of io/formats.h's FileFormat that hold samples.
using SampleFormat = FileFormat;

// A coordinate system as FBX's GlobalSettings give it: the up, front and right ("coord") axes
// (0 X, 1 Y, 2 Z) and their signs (+1 or -1). The default is Y up, Z front, X right.
struct AxisSystem {
  int up_axis = 1, up_sign = 1, front_axis = 2, front_sign = 1, coord_axis = 0, coord_sign = 1;
  bool operator==(const AxisSystem& o) const noexcept {
    return up_axis == o.up_axis && up_sign == o.up_sign && front_axis == o.front_axis &&
           front_sign == o.front_sign && coord_axis == o.coord_axis && coord_sign == o.coord_sign;
  }
};

struct SampledFile {
  std::string path;  // where it was read from
  SampleFormat format = SampleFormat::kBvh;
  Samples samples;
  Skeleton skeleton;               // BVH only
  std::string length_unit;         // "mm" etc. when the file says (C3D's POINT:UNITS); "" else
  std::vector<std::string> notes;  // what reading repaired or skipped (C3D)
  std::string take;                // an FBX's take (animation stack) that was read
  // An FBX's axis system (its values are in it); unset for the other formats.
  std::optional<AxisSystem> axes;
  // An FBX: each channel's keys in the file (its curve's; 0 where no curve drives it). Empty for
  // the other formats, whose samples are their keys.
  std::vector<std::size_t> curve_keys;
};

// Reads a BVH, C3D, FBX (its only or active take) or CSV file, as FormatOf(path) says (a format of
// no samples is read as CSV, whose errors then say why). frame_time_s is used for a CSV with no
// time column (0: none given). Throws ParseError / IoError naming the path.
SampledFile ReadSampled(const std::string& path, double frame_time_s = 0);

}  // namespace keyfit
