#include "convert/fitted.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "convert/html_report.h"
#include "fit/samples.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/formats.h"
#include "io/gltf.h"

namespace keyfit {

std::vector<double> EvaluateFitted(const FittedKeys& fitted, const std::vector<double>& times) {
  const Clip& clip = fitted.keys.clip;
  const std::size_t n = clip.size();
  std::vector<double> out(times.size() * n);
  for (std::size_t c = 0; c < n; ++c) {
    ChannelCursor cursor;
    for (std::size_t i = 0; i < times.size(); ++i)
      out[i * n + c] = clip.channels[c].Evaluate(times[i], cursor);
  }
  return out;
}

std::vector<double> BakeTimesOf(const FittedKeys& fitted, double frame_time_s,
                                std::optional<double> start_s, std::optional<double> end_s) {
  const std::vector<double>& source = fitted.file.samples.times_s;
  if (frame_time_s == 0 && !start_s && !end_s) return source;
  if (frame_time_s == 0) frame_time_s = fitted.file.samples.frame_time_s;
  if (!(frame_time_s > 0) || !std::isfinite(frame_time_s))
    throw UsageError("the source's times are not uniform: give a frame time or fps to bake at");
  const double start = start_s.value_or(source.empty() ? 0 : source.front());
  const double end = end_s.value_or(source.empty() ? start : source.back());
  std::size_t count = 0;
  try {
    count = FrameCount(start, end, frame_time_s);
  } catch (const InvalidArgument& e) {
    throw UsageError(e.what());
  }
  std::vector<double> times(count);
  for (std::size_t i = 0; i < count; ++i) times[i] = start + static_cast<double>(i) * frame_time_s;
  return times;
}

namespace {

// Writes the keyframe file (checked as written: read back and measured before it replaces
// anything) or the HTML page.
FitOutcome WriteKeysOrPage(const FittedKeys& f, const std::string& path, bool page) {
  FitOutcome outcome;
  outcome.output = path;
  FileReport fr = f.report;
  fr.output = path;
  try {
    if (page) {
      WriteFileAtomically(path, FormatHtmlReport(fr, f.prepared.samples, f.keys.clip, "fit"),
                          f.request.inputs);
    } else {
      bool within = true;
      WriteKeyFile(path, f.keys, f.request.inputs, [&](const std::string& temporary) {
        const KeyFile back = ReadKeyFile(temporary);
        fr.report = MeasureAll(f.request.float32 ? Float32Keys(back.clip, path) : back.clip,
                               f.prepared, f.tolerances);
        fr.report.fit_seconds = f.report.report.fit_seconds;
        within = fr.report.within();
        if (!within) throw IoError(path + ": not written: the file read back is outside tolerance");
      });
    }
  } catch (const Error& e) {  // IoError, ParseError of what was written
    outcome.status = Status::kWriteFailed;
    outcome.message = e.what();
    return outcome;
  }
  outcome.files.push_back(std::move(fr));
  outcome.written.push_back(path);
  return outcome;
}

}  // namespace

FitOutcome WriteFitted(const FittedKeys& f, const std::string& path, const BakeRequest& bake) {
  if (IsGltfPath(path) || HasExtension(path, ".fbx")) {
    FitRequest r = f.request;
    r.output = path;
    r.html.clear();
    r.bound = false;
    return FitSamples(r, f.file, f.input_note, f.resample);
  }
  if (HasExtension(path, ".json")) return WriteKeysOrPage(f, path, false);
  bool known = false;
  for (const char* e : {".html", ".bvh", ".csv", ".c3d", ".amc"})
    known = known || HasExtension(path, e);
  if (!known) {
    FitOutcome outcome;
    outcome.output = path;
    outcome.status = Status::kUsage;
    outcome.message = path +
                      ": the output must end in .json (keys), .glb or .gltf, .fbx, .html (the "
                      "report), or .bvh, .csv, .c3d, .amc (a bake)";
    return outcome;
  }
  if (HasExtension(path, ".html")) return WriteKeysOrPage(f, path, true);
  BakeRequest b = bake;
  b.input = f.file.path;
  b.output = path;
  const BakeOutcome baked = Bake(b, f.keys);
  FitOutcome outcome;
  outcome.output = path;
  outcome.status = baked.status;
  if (baked.status != Status::kOk) {
    outcome.message = baked.message;
    return outcome;
  }
  outcome.files.push_back(f.report);
  outcome.files.back().output = path;
  outcome.written.push_back(path);
  outcome.notes.push_back(baked.text);
  return outcome;
}

}  // namespace keyfit
