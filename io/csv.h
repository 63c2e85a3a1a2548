// CSV of sampled channels: a header row of channel names, an optional "time" column (seconds).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "io/sampled.h"

namespace keyfit {

// The metadata a CSV column name implies: the joint is the part before the last '.', a BVH
// channel keyword after it gives the DOF, and a name ending in "rotation" (any case) is an angle
// in degrees; anything else is in the file's units.
ChannelInfo CsvChannelInfo(std::string name);

// A column named "time" (any case) gives the sample times; without one, frame_time_s (> 0) must
// be given. Comma separators, quoted or bare names, CRLF or LF. An empty cell is a missing
// sample (NaN: a gap). Throws ParseError / IoError.
SampledFile ReadCsv(const std::string& path, double frame_time_s = 0);
SampledFile ParseCsv(std::string_view text, const std::string& path, double frame_time_s = 0);

// The frame time of sample times read from a file: the first step when every step equals the
// mean step to 1e-9 of it, else 0 (not uniform).
double UniformStep(const std::vector<double>& times_s);

// A "time" column first, then one column per channel; numbers in shortest round-trip form, a
// missing sample (NaN) as an empty cell.
std::string FormatCsv(const std::vector<std::string>& names, const std::vector<double>& times_s,
                      const double* values);
void WriteCsv(const std::string& path, const std::vector<std::string>& names,
              const std::vector<double>& times_s, const double* values,
              const std::vector<std::string>& inputs);

}  // namespace keyfit
