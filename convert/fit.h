// keyfit's fit, as a library call: what `keyfit fit` does, for a program. A request (inputs, an
// output, tolerances and options as the command takes them) gives, per input, the file written
// and its report, measured on the file as written; or why nothing was written.
//
//   keyfit::FitRequest request;
//   request.inputs = {"walk.bvh"};
//   request.output = "walk.glb";
//   request.tolerance.world = "1mm";
//   const keyfit::FitOutcome outcome = keyfit::Fit(request, 0);
//   if (outcome.status != keyfit::Status::kOk) std::cerr << outcome.message << "\n";
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "convert/report.h"
#include "convert/tolerances.h"
#include "fit/fitter.h"
#include "io/keyfile.h"
#include "io/sampled.h"

namespace keyfit {

// How a request for one input ended; the command's exit codes are these, in this order.
enum class Status {
  kOk = 0,
  kOutsideTolerance = 1,  // the file as written would miss a bound: not written
  kUsage = 2,             // options that do not fit together or do not fit the file
  kBadInput = 3,          // an input that cannot be read or is malformed
  kWriteFailed = 4,       // an output that cannot be written
  kUnsupported = 5,       // a valid input that uses something keyfit cannot carry
};

struct FitRequest {
  std::vector<std::string> inputs;  // BVH, CSV, C3D, glTF, or an ASF then its AMCs
  // The file (one input; .glb/.gltf: glTF), or a directory for several; "": the keys are held
  // in memory (FitOutcome::fitted), as a keyframe file would hold them.
  std::string output;
  double frame_time_s = 0;  // a CSV without a time column, an AMC; a glTF: also sample at it
  ToleranceArgs tolerance;
  KeyMode keys = KeyMode::kPerChannel;
  TangentMode tangents = TangentMode::kBroken;
  int threads = 0;     // 0: every core
  bool polish = true;  // the joint least-squares pass (step 5)
  bool euler_filter = true;
  bool embed = false;     // .gltf output: the buffer inside it, not in a .bin
  bool linear = false;    // straight lines between keys (glTF LINEAR)
  bool quantize = false;  // glTF: rotations, weights as normalized int16 (int8 where it holds)
  bool meshopt = false;   // glTF: animation data with EXT_meshopt_compression (--compress meshopt)
  bool z_up = false;      // glTF output of a Z-up source (--up z)
  bool bound = false;     // each channel's lower bound of spans (keyframe files)
  // Keyframe files whose keys will be held as float32 (a Blender action): each channel fitted
  // with room for float32 (fit/tolerance.h's LessFloat32Room) where it needs it, and measured
  // with its keys rounded to float32.
  bool float32 = false;
  std::string html;       // also the HTML report: a file (one input) or a directory
  std::string animation;  // a glTF input: only this animation ("" every one)
  // An FBX input of several takes and no --take (tolerance.take), with an output: every take
  // fitted, each to its own output (TakeOutputPath); false: only the only or active one.
  bool every_take = true;
  // Called from the fitting threads with channels done and total.
  std::function<void(std::size_t done, std::size_t total)> progress;
};

struct FittedKeys;

// The output of one take of an FBX of several: `output` with ".TAKE" before its extension
// (".keys.json" counts as one), the take's name made safe for a file name (characters other than
// letters, digits, '.', '-' and '_' become '_').
std::string TakeOutputPath(const std::string& output, const std::string& take);

struct FitOutcome {
  Status status = Status::kOk;
  std::string message;  // why it did not end kOk, naming the file and place
  // kOk: the report of each file written (one per glTF animation); kOutsideTolerance: the
  // report that missed.
  std::vector<FileReport> files;
  std::string output;                // the path written (or that would have been)
  std::vector<std::string> written;  // every path written (the .bin of a .gltf, the HTML page)
  std::vector<std::string> notes;    // what writing had to decide
  // kOk with no output: the keys held in memory, measured on their file's text read back
  // (convert/fitted.h writes them, evaluates and bakes them).
  std::shared_ptr<const FittedKeys> fitted;
};

// A fit held in memory: the keyframe file it would write, and what writing it to another format
// later needs (the request, the source, the source as fitted).
struct FittedKeys {
  KeyFile keys;                    // what -o OUT.keys.json writes
  std::vector<double> tolerances;  // per channel, what the fit promises (its report's)
  FitRequest request;              // as fitted (no progress callback)
  SampledFile file;                // the source as read (or made by a program)
  PreparedFile prepared;           // the source as fitted: filtered, its unit, bounds
  std::string input_note;          // what reading had to assume
  FileReport report;               // the fit's, measured on its file's text read back
  Resample resample;  // the source between its frames where it has curves (a file read: FBX)
};

// Checks what can be checked of a request before any file is read (lengths, overrides, the
// output for several inputs, two inputs to one output); throws UsageError. No inputs (FitSamples'
// requests): only the options are checked.
void CheckFitRequest(const FitRequest& request);

// Fits input `index` of the request (an ASF before it is the skeleton of an AMC): reads it,
// fits it within the tolerances, writes the output (checked as written before it replaces
// anything) and the HTML page, and reports. Never throws for a bad input or a failed write: the
// outcome says. CheckFitRequest first.
FitOutcome Fit(const FitRequest& request, std::size_t index);

// Fits samples a program made (or read) as Fit fits a file of them: `file.path` names them in
// messages and reports, `file.format` says which format's rules apply (a CSV's: every channel
// by its name, the skeleton from request.tolerance.skeleton). request.inputs is not read.
// `resample`: the source read again at a finer frame time where it has curves between its frames
// (formats.h's CurvesOf of a file read from its path), which glTF and FBX output are measured
// against there; without it, the frames interpolated as a player does.
FitOutcome FitSamples(const FitRequest& request, const SampledFile& file,
                      const std::string& input_note = "", const Resample& resample = {});

// The motion inputs of a request (its ASFs are skeletons, not inputs) and, for each, the ASF
// before it ("" where none); the output path of each ("" for a fit held in memory).
std::vector<std::string> FitInputs(const FitRequest& request);
std::string FitOutputPath(const FitRequest& request, std::size_t index);

// The report JSON of the outcomes (docs/report.md), for --report.
std::string FormatFitReport(const std::vector<FitOutcome>& outcomes);

}  // namespace keyfit
