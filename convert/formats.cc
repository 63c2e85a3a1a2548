#include "convert/formats.h"

#include "convert/tolerances.h"
#include "io/asf.h"
#include "io/fbx.h"
#include "io/gltf.h"

namespace keyfit {

SampledFile ReadInput(const std::string& path, double frame_time_s, const std::string& asf,
                      std::string* note, const std::string& take) {
  if (IsGltfPath(path))
    throw UsageError(path +
                     ": a glTF is read as a scene of animations, not as samples (fit it to "
                     "glTF, or verify it against a glTF)");
  if (FormatOf(path) == FileFormat::kFbx && !take.empty()) {
    const FbxInfo info = ReadFbxInfo(path);
    std::string names;
    for (const FbxTakeInfo& t : info.takes) {
      if (t.name == take) names.clear();
      if (t.name == take) break;
      names += (names.empty() ? "'" : ", '") + t.name + "'";
    }
    if (!names.empty() || info.takes.empty())
      throw UsageError("--take " + take + ": " + path +
                       " has no such take (its takes: " + (names.empty() ? "none" : names) + ")");
  }
  if (FormatOf(path) == FileFormat::kFbx) {
    SampledFile file = ReadFbx(path, take, frame_time_s);
    if (note)
      for (const std::string& n : file.notes) *note += (note->empty() ? "" : "; ") + n;
    return file;
  }
  if (FormatOf(path) != FileFormat::kAmc) {
    SampledFile file = ReadSampled(path, frame_time_s);
    if (note)
      for (const std::string& n : file.notes) *note += (note->empty() ? "" : "; ") + n;
    return file;
  }
  if (asf.empty())
    throw UsageError(
        "an AMC needs its ASF: give it before the AMC (keyfit fit subject.asf "
        "trial.amc) or with --skeleton subject.asf");
  if (!(frame_time_s > 0)) {
    frame_time_s = 1.0 / 120;
    if (note) *note = "the AMC stores no frame rate: 120 fps assumed (CMU's; --fps to change)";
  }
  return ReadAmc(path, ReadAsf(asf), frame_time_s);
}

}  // namespace keyfit
