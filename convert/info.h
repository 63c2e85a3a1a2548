// keyfit's info, as a library call: what a file holds (its format, skeleton, channels, frames,
// rates and units; a keyframe file's keys; a glTF's nodes and every animation), as the text
// `keyfit info` prints.
#pragma once

#include <string>

#include "convert/fit.h"

namespace keyfit {

struct InfoRequest {
  std::string input;        // any file keyfit reads
  double frame_time_s = 0;  // a CSV without a time column, an AMC
  std::string skeleton;     // the ASF of an AMC
  std::string take;         // an FBX's take ("": its only or active one)
};

struct InfoOutcome {
  Status status = Status::kOk;
  std::string text;     // the description (kOk)
  std::string message;  // why not, naming the file and place
};

InfoOutcome Info(const InfoRequest& request);

}  // namespace keyfit
