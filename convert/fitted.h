// A fit held in memory (convert/fit.h: a FitRequest without an output, or FitSamples): its keys
// evaluated at any times, and written to any format keyfit writes, as the command writes it.
// What `import keyfit` (python/) calls.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "convert/bake.h"
#include "convert/fit.h"

namespace keyfit {

// The fitted channels at `times` (any order), frame-major: out[i * channels + c], in the units
// they were fitted in (angles in degrees, unwrapped; lengths in the file's units).
std::vector<double> EvaluateFitted(const FittedKeys& fitted, const std::vector<double>& times);

// The times a bake writes: the source's own (no fps or frame time given), or a uniform grid of
// that step from `start_s` (default the source's first time) to `end_s` (its last). Throws
// UsageError for a step that is not positive or an end before the start.
std::vector<double> BakeTimesOf(const FittedKeys& fitted, double frame_time_s,
                                std::optional<double> start_s, std::optional<double> end_s);

// Writes the fit to `path`, by its extension, as the command would write it:
//  - .json, a keyframe file: `keyfit fit SOURCE -o path`'s bytes, checked as written;
//  - .html: the report page (`keyfit fit --html`);
//  - .glb, .gltf: the source fitted to glTF as `keyfit fit SOURCE -o path` fits it (in glTF's
//    curve space: its own keys and report, checked as written);
//  - .fbx: likewise fitted to FBX (with room for its float32 values, checked as written);
//  - .bvh, .csv, .c3d, .amc: the keys baked (`keyfit bake KEYS -o path`, with `bake`'s
//    frame time, start and end).
// The outcome's files hold the report of what was written (a bake's: the fit's). Never throws
// for a bad path or a failed write: the outcome says.
FitOutcome WriteFitted(const FittedKeys& fitted, const std::string& path,
                       const BakeRequest& bake = {});

}  // namespace keyfit
