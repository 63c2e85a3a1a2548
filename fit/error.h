// The exceptions keyfit throws. Every one derives from keyfit::Error, so a library user can catch
// them all in one place; the CLI maps them to its exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace keyfit {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A library entry point was given something it cannot use (samples, options, keys). The message
// names the channel, frame or key, never a file: the caller that read the file adds its path.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

}  // namespace keyfit
