#include "convert/formats.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include "convert/gltf_fit.h"
#include "convert/tolerances.h"
#include "fit/between_frames.h"
#include "fit/error.h"
#include "fit/kinematics.h"
#include "io/asf.h"
#include "io/bvh.h"
#include "io/error.h"
#include "io/fbx.h"
#include "io/gltf.h"
#include "io/text.h"

namespace keyfit {

SampledFile ParseFbxInput(std::string_view bytes, const std::string& path, double frame_time_s,
                          std::string* note, const std::string& take) {
  if (!take.empty()) {
    const FbxInfo info = ParseFbxInfo(bytes, path);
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
  SampledFile file = ParseFbx(bytes, path, take, frame_time_s);
  if (note)
    for (const std::string& n : file.notes) *note += (note->empty() ? "" : "; ") + n;
  return file;
}

void RequireFrames(const SampledFile& file, const std::string& what) {
  if (file.samples.frames() == 0)
    throw UnsupportedError(file.path + ": unsupported: no frames: nothing to " + what);
}

SampledFile ReadInput(const std::string& path, double frame_time_s, const std::string& asf,
                      std::string* note, const std::string& take) {
  if (IsGltfPath(path))
    throw UsageError(path +
                     ": a glTF is read as a scene of animations, not as samples (fit it to "
                     "glTF, or verify it against a glTF)");
  if (FormatOf(path) == FileFormat::kKeyFile)
    throw UsageError(path +
                     ": a keyfit keyframe file, not samples (to compare it with its source: "
                     "keyfit verify SOURCE " +
                     path + "; to evaluate it into samples: keyfit bake " + path + " -o OUT)");
  if (FormatOf(path) == FileFormat::kFbx)
    return ParseFbxInput(detail::ReadFile(path), path, frame_time_s, note, take);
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

// (The scale tolerance, 1e-6: 0.99999982 to 1 in the Blender exports.)
SampledFile GltfAsSamples(GltfScene scene, std::size_t a, const std::string& path,
                          double frame_time_s, std::string* note) {
  GltfAnimation& anim = scene.animations[a];
  std::vector<GltfTrack> kept;
  std::size_t weights = 0;
  for (const GltfTrack& t : anim.tracks) {
    if (t.path == GltfPath::kWeights) {
      ++weights;
      continue;
    }
    if (t.path == GltfPath::kScale) {
      const std::size_t e = t.elements(), at = e == 3 ? 3 : 0;
      bool held = true;
      for (std::size_t k = 0; k < t.keys() && held; ++k)
        for (std::size_t i = 0; i < 3; ++i) {
          held = held && std::abs(t.values[k * e * 3 + at + i] - t.values[at + i]) <=
                             1e-6 * std::abs(t.values[at + i]);
          if (e == 3)  // CUBICSPLINE: tangents zero
            held = held && t.values[k * 9 + i] == 0 && t.values[k * 9 + 6 + i] == 0;
        }
      if (!held)
        throw UnsupportedError(path + ": animation '" + anim.name + "': node '" +
                               scene.nodes[t.node].name +
                               "': unsupported in FBX output: a scale that changes (keyfit's FBX "
                               "curves are translations and rotations)");
      std::copy(t.values.begin() + static_cast<long>(at),
                t.values.begin() + static_cast<long>(at + 3), scene.nodes[t.node].scale.begin());
      continue;
    }
    kept.push_back(t);
  }
  if (kept.empty())
    throw UnsupportedError(path + ": animation '" + anim.name +
                           "': unsupported in FBX output: it moves no node (only morph weights "
                           "or held scales)");
  if (weights && note)
    *note = fmt::format("its {} morph weight tracks are not carried (FBX output holds the nodes)",
                        weights);
  const double start = anim.StartTime(), end = anim.EndTime();
  anim.tracks = std::move(kept);
  anim.source.metres_per_unit = 1;
  if (frame_time_s > 0 && std::isfinite(end - start) &&
      !((end - start) / frame_time_s < static_cast<double>(kMaxMeasureTimes)))
    throw UnsupportedError(fmt::format(
        "{}: animation '{}': unsupported: {:g} s ({:g} to {:g} s) at {:g} s a frame is more than "
        "the {} frames keyfit samples (a longer frame time, --fps, takes fewer)",
        path, anim.name, end - start, start, end, frame_time_s, kMaxMeasureTimes));
  const std::size_t frames = FrameCount(start, end, frame_time_s);
  std::vector<double> times(frames);
  for (std::size_t f = 0; f < frames; ++f) times[f] = start + static_cast<double>(f) * frame_time_s;
  std::vector<ChannelInfo> infos;
  const Skeleton q = SkeletonOf(scene, anim, &infos);
  const std::vector<double> values = SampleGltf(scene, anim, times);
  SampledFile file;
  file.path = path;
  file.format = SampleFormat::kGltf;
  file.length_unit = "m";
  file.take = anim.name;
  std::vector<double> euler;
  ToEulerSkeleton(Rig(q, infos), values.data(), frames, infos.size(), &file.skeleton, &euler,
                  /*keep_rest_scale=*/true);
  file.samples.infos = BvhChannelInfos(file.skeleton);
  file.samples.times_s = std::move(times);
  file.samples.frame_time_s = frame_time_s;
  file.samples.values = std::move(euler);
  return file;
}

std::string WithGltfDefaultBounds(const SampledFile& f, ToleranceArgs* t) {
  if (!t->world.empty() || t->rotation_given || !t->position.empty() || !t->overrides.empty() ||
      t->rotation_error != RotationError::kChannel)
    return "";
  const Rig rig(f.skeleton, f.samples.infos);
  PoseScratch scratch(rig);
  std::vector<Eigen::Quaterniond> q(rig.joints());
  std::vector<Eigen::Vector3d> p(rig.joints());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  // What the animation moves: the nodes whose channels change and every node below them.
  std::vector<bool> changes(f.samples.channels(), false), moves(rig.joints(), false);
  for (std::size_t n = 1; n < f.samples.frames(); ++n)
    for (std::size_t c = 0; c < f.samples.channels(); ++c)
      changes[c] = changes[c] || f.samples.at(n, c) != f.samples.at(0, c);
  std::map<std::string, bool> joint_changes;
  for (std::size_t c = 0; c < f.samples.channels(); ++c)
    joint_changes[f.samples.infos[c].joint] = joint_changes[f.samples.infos[c].joint] || changes[c];
  for (std::size_t j = 0; j < rig.joints(); ++j) {
    const Joint& joint = f.skeleton.joints[j];
    moves[j] = joint_changes[joint.name] ||
               (joint.parent >= 0 && moves[static_cast<std::size_t>(joint.parent)]);
  }
  for (std::size_t n = 0; n < f.samples.frames(); ++n) {
    rig.Pose(&f.samples.values[n * f.samples.channels()], scratch, q.data(), p.data());
    for (std::size_t j = 0; j < rig.joints(); ++j)
      if (moves[j]) lo = lo.cwiseMin(p[j]), hi = hi.cwiseMax(p[j]);
  }
  const double extent = lo.x() <= hi.x() ? (hi - lo).norm() : 0;
  const double world = extent > 0 ? 0.001 * extent : 0.001;
  t->world = fmt::format("{:.9g}m", world);
  return fmt::format(
      "world bound {:.4g} mm ({}), as a glTF refit's", world * 1000,
      extent > 0 ? fmt::format("0.1% of the {:.4g} m that the animation moves spans", extent)
                 : std::string("what the animation moves has no extent"));
}

Resample CurvesOf(const SampledFile& file, std::shared_ptr<const std::string> bytes) {
  if (file.format != SampleFormat::kFbx) return {};
  return [path = file.path, take = file.take, bytes = std::move(bytes)](double frame_time_s) {
    return bytes ? ParseFbx(*bytes, path, take, frame_time_s).samples
                 : ReadFbx(path, take, frame_time_s).samples;
  };
}

std::shared_ptr<const std::string> FbxBytes(const std::string& path) {
  if (FormatOf(path) != FileFormat::kFbx) return nullptr;
  return std::make_shared<const std::string>(detail::ReadFile(path));
}

PreparedFile BetweenFramesOf(const PreparedFile& prepared, const Resample& resample,
                             std::size_t* inside) {
  const Samples& s = prepared.samples;
  // An FBX's own curves at 240 points a second; the frames slerped at 480 and at least 7 inside a
  // span for Euler curves held to joint or world bounds, where 3 left cmu_05_20's 1 mm FBX 17 mm
  // off as the FBX SDK played it at 960 fps (its right hand through gimbal lock) and bandai_ds2's
  // 5.2 mm; at 120 a second for Euler channels each held to its own tolerance, which near gimbal
  // lock the slerp's angles leave inside a frame (held at 15 points a span to 0.5 degrees a
  // channel, the CMU ASF/AMC take read at 30 fps was refused: its root passes Y = -90 degrees).
  *inside = !prepared.rig || s.frames() < 2 ? 0
            : resample                      ? PointsInsideFrames(s.frame_time_s, kCurvesPerSecond)
            : prepared.bounds.any()         ? PointsInsideFrames(s.frame_time_s, kEulerPerSecond, 7)
                                            : PointsInsideFrames(s.frame_time_s);
  if (*inside == 0) return prepared;
  PreparedFile between = prepared;
  std::optional<Samples> curves;
  if (resample) curves = resample(s.frame_time_s / static_cast<double>(*inside + 1));
  between.samples = BetweenFrames(*prepared.rig, s, *inside, curves ? &*curves : nullptr);
  return between;
}

std::string MeasuredBetween(const Samples& s, std::size_t inside, bool curves) {
  return fmt::format(
      "{} times from {:g} to {:g} s: every frame and {} points inside every frame span, as the FBX "
      "SDK evaluates the curves, against {}",
      s.frames(), s.times_s.front(), s.times_s.back(), inside,
      curves ? "the source's own curves there"
             : "the frames interpolated as a player does (each rotation slerped, the rest "
               "straight)");
}

}  // namespace keyfit
