// Errors from reading and writing files. Parse errors carry the path, line and column and read
// "path:line:column: message" (or "path: message" where no line applies).
#pragma once

#include <cstddef>
#include <string>
#include <utility>

#include "fit/error.h"

namespace keyfit {

class ParseError : public Error {
 public:
  ParseError(std::string path, std::size_t line, std::size_t column, const std::string& message);
  const std::string& path() const noexcept { return path_; }
  std::size_t line() const noexcept { return line_; }      // 1-based; 0 when none applies
  std::size_t column() const noexcept { return column_; }  // 1-based; 0 when none applies
  const std::string& message() const noexcept { return message_; }

 private:
  std::string path_;
  std::size_t line_, column_;
  std::string message_;
};

// A valid file that uses something keyfit cannot carry (a feature of the format it does not read
// or cannot write back). Reads "path: where: unsupported: what"; the command's exit code 5.
class UnsupportedError : public Error {
 public:
  using Error::Error;
};

// A valid file with nothing to fit (an FBX whose takes animate no node): unsupported, as a glTF
// without an animation is. Reads "path: unsupported: no animation: why".
class NoAnimationError : public UnsupportedError {
 public:
  NoAnimationError(const std::string& path, std::string why)
      : UnsupportedError(path + ": unsupported: no animation: " + why), why_(std::move(why)) {}
  const std::string& why() const noexcept { return why_; }  // what the file lacks

 private:
  std::string why_;
};

// A file that cannot be opened, read or written, or a write that would replace an input.
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace keyfit
