// keyfit's bake, as a library call: keys (a keyframe file, a glTF) evaluated into samples (BVH
// with the source's skeleton, CSV, C3D, AMC with its ASF, or a dense glTF), or a BVH written as a
// dense glTF; what `keyfit bake` does, for a program.
#pragma once

#include <optional>
#include <string>

#include "convert/fit.h"

namespace keyfit {

struct BakeRequest {
  std::string input;                     // a keyframe file, a glTF, or (to a glTF output) a BVH
  std::string output;                    // .bvh, .csv, .c3d, .amc, .glb, .gltf
  double frame_time_s = 0;               // 0: the source's (or fps)
  double fps = 0;                        // 0: the source's (or frame_time_s)
  std::optional<double> start_s, end_s;  // the first and last frame's times; the source's
  std::string animation;                 // a glTF input's animation ("" the first)
  std::string units;                     // glTF output of a source of unknown unit
  double scale = 0;                      // glTF output: metres per source unit
};

struct BakeOutcome {
  Status status = Status::kOk;
  std::string text;     // what the command prints on success: the file written, its notes
  std::string message;  // why it did not end kOk, naming the file and place (as printed)
};

BakeOutcome Bake(const BakeRequest& request);

// Bakes keys held in memory (a fit's, convert/fitted.h) as Bake bakes a keyframe file;
// request.input names them in messages.
BakeOutcome Bake(const BakeRequest& request, const KeyFile& keys);

}  // namespace keyfit
