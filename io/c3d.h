// C3D: marker trajectories (3D points per frame) as biomechanics labs exchange them. Read: the
// three processor types (Intel, DEC, SGI/MIPS), int16 points with a scale or float points, the
// residual word (negative: missing), the POINT parameters; analog data is skipped. Written:
// float, Intel, points only.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "io/sampled.h"

namespace keyfit {

enum class C3dProcessor { kIntel = 84, kDec = 85, kSgi = 86 };

struct C3dFile {
  C3dProcessor processor = C3dProcessor::kIntel;
  bool float_points = false;        // else int16 scaled by |POINT:SCALE|
  double scale = 1;                 // POINT:SCALE (negative: float points)
  std::vector<std::string> labels;  // POINT:LABELS (LABELS2...), one per point, made unique
  std::string units;                // POINT:UNITS as written (usually "mm"); "" when absent
  double rate_hz = 0;               // POINT:RATE, else the header's
  std::size_t first_frame = 1;      // the header's (1-based; not always 1)
  std::size_t frames = 0;
  std::vector<double> xyz;           // frames x points x 3, frame-major; NaN for missing
  std::size_t analog_per_frame = 0;  // analog samples per 3D frame (skipped)
  std::vector<std::string> repairs;  // what a broken file needed, and the analog data skipped
  std::size_t points() const noexcept { return labels.size(); }
};

// Parses the bytes of a C3D. Throws ParseError "path: byte N: what" for anything malformed: a
// truncated header, a parameter block or data past the end, a frame count the file cannot hold
// (checked before anything is allocated for it), an unknown processor type.
C3dFile ParseC3d(std::string_view bytes, const std::string& path);
C3dFile ReadC3dFile(const std::string& path);

// The file as samples: channels LABEL.x, LABEL.y, LABEL.z (positions of joint LABEL, in the
// file's units), times (first_frame - 1 + k) / rate, missing samples NaN; the length unit from
// POINT:UNITS when keyfit knows it; the repairs as notes.
SampledFile C3dSamples(const C3dFile& c3d, const std::string& path);
SampledFile ReadC3d(const std::string& path);

// Channels named LABEL.x, LABEL.y, LABEL.z (in that order, consecutive) as points: the labels,
// or throws InvalidArgument naming the first channel that does not fit.
std::vector<std::string> C3dLabels(const std::vector<std::string>& channel_names);

// A float, Intel C3D of points: values frames x (3 x labels), frame-major, NaN for missing
// (written as residual -1); times uniform at rate_hz starting at frame first_frame (1-based);
// POINT:UNITS `units`, left out when empty (unknown).
std::string FormatC3d(const std::vector<std::string>& labels, const std::string& units,
                      double rate_hz, std::size_t first_frame, std::size_t frames,
                      const double* values);
void WriteC3d(const std::string& path, const std::vector<std::string>& labels,
              const std::string& units, double rate_hz, std::size_t first_frame, std::size_t frames,
              const double* values, const std::vector<std::string>& inputs);

}  // namespace keyfit
