#include "io/text.h"

#include <fast_float/fast_float.h>
#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <system_error>

#include "io/error.h"

namespace keyfit {

namespace {
std::string Compose(const std::string& path, std::size_t line, std::size_t column,
                    const std::string& message) {
  if (line == 0) return path + ": " + message;
  return path + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
}
}  // namespace

ParseError::ParseError(std::string path, std::size_t line, std::size_t column,
                       const std::string& message)
    : Error(Compose(path, line, column, message)),
      path_(std::move(path)),
      line_(line),
      column_(column),
      message_(message) {}

namespace detail {

std::string ReadFile(const std::string& path, std::size_t reserve) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw IoError(path + ": cannot open: " + std::strerror(errno));
  // Read in one piece where the size is known (a file that grows meanwhile is read on in
  // chunks; one that shrinks, to its end).
  std::string data;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > 0 && size < (std::uintmax_t{1} << 40)) {
    data.reserve(static_cast<std::size_t>(size) + reserve);
    data.resize(static_cast<std::size_t>(size));
    data.resize(std::fread(data.data(), 1, data.size(), f));
  }
  char buf[1 << 16];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, got);
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed) throw IoError(path + ": cannot read");
  return data;
}

void LineColumn(std::string_view text, std::size_t pos, std::size_t* line, std::size_t* column) {
  if (pos > text.size()) pos = text.size();
  std::size_t l = 1, start = 0;
  for (std::size_t i = 0; i < pos; ++i)
    if (text[i] == '\n') ++l, start = i + 1;
  *line = l;
  *column = pos - start + 1;
}

bool ParseDouble(std::string_view token, double* value) noexcept {
  if (token.empty()) return false;
  const char* first = token.data();
  const char* last = first + token.size();
  if (*first == '+') ++first;  // fast_float follows from_chars, which rejects a leading '+'
  double v;
  const auto result = fast_float::from_chars(first, last, v);
  if (result.ec != std::errc() || result.ptr != last || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

std::string FormatShortest(double value) { return fmt::format("{}", value); }

void AppendShortest(std::string& out, double value) {
  fmt::format_to(std::back_inserter(out), "{}", value);
}

void AppendFixed6(std::string& out, double value) {
  char buf[64];
  const auto end = fmt::format_to_n(buf, sizeof buf, "{:.6f}", value).out;
  std::size_t n = static_cast<std::size_t>(end - buf);
  if (n > sizeof buf) n = sizeof buf;
  // Trim trailing zeros and a trailing point; "-0" becomes "0".
  std::size_t dot = std::string_view(buf, n).find('.');
  if (dot != std::string_view::npos) {
    while (n > dot + 1 && buf[n - 1] == '0') --n;
    if (n == dot + 1) --n;
  }
  if (n == 2 && buf[0] == '-' && buf[1] == '0') {
    out.push_back('0');
    return;
  }
  out.append(buf, n);
}

}  // namespace detail
}  // namespace keyfit
