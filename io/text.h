// Small text helpers shared by the readers and writers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace keyfit::detail {

// The whole file; throws IoError naming the path when it cannot be read.
// The whole file; `reserve` bytes more are allocated beyond its end (for a parser that reads past
// it), not part of the string.
std::string ReadFile(const std::string& path, std::size_t reserve = 0);

// 1-based line and column of byte offset `pos` in `text`.
void LineColumn(std::string_view text, std::size_t pos, std::size_t* line, std::size_t* column);

// Parses the whole of `token` as a finite double (fast_float: decimal or scientific notation, a
// leading zero not needed: ".0083"). False for anything else, including NaN, infinities and
// overflow.
bool ParseDouble(std::string_view token, double* value) noexcept;

// The shortest text that reads back as the identical double.
std::string FormatShortest(double value);
// Appends `value` rounded to 6 decimals without trailing zeros (|error| <= 5e-7).
void AppendFixed6(std::string& out, double value);
void AppendShortest(std::string& out, double value);

}  // namespace keyfit::detail
