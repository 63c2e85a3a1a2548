#include "convert/bake.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <ostream>
#include <sstream>
#include <unordered_map>

#include "convert/formats.h"
#include "convert/gltf_fit.h"
#include "fit/error.h"
#include "fit/kinematics.h"
#include "fit/units.h"
#include "io/asf.h"
#include "io/atomic_file.h"
#include "io/bvh.h"
#include "io/c3d.h"
#include "io/csv.h"
#include "io/error.h"
#include "io/fbx.h"
#include "io/gltf.h"
#include "io/keyfile.h"
#include "io/sampled.h"
#include "keyfit/version.h"
#include "runtime/clip.h"

namespace keyfit {
namespace {

// The command's exit codes, as the Status they are.
constexpr int kExitOk = 0, kExitUsage = 2, kExitBadInput = 3, kExitWriteFailed = 4,
              kExitUnsupported = 5;

// Writes a motion whose rotations BVH cannot hold as they are (axis frames, quaternions) to
// args.output (.bvh, else .csv): each joint's local rotation as Zrotation Xrotation Yrotation
// (continuous by the Euler filter). `make` gives the rig and its values at `times`; `note` says
// what was converted.
int WriteAsEuler(const BakeRequest& args, const std::vector<double>& times, double frame_time,
                 const std::function<Rig(std::vector<double>*)>& make, const char* note,
                 std::ostream& out, std::ostream& err) {
  Skeleton skeleton;
  std::vector<double> values;
  try {
    std::vector<double> sampled;
    const Rig rig = make(&sampled);
    const std::size_t channels = times.empty() ? 0 : sampled.size() / times.size();
    ToEulerSkeleton(rig, sampled.data(), times.size(), channels, &skeleton, &values);
    if (HasExtension(args.output, ".bvh")) {
      WriteBvh(args.output, skeleton, frame_time, values.data(), times.size(), {args.input});
    } else {
      std::vector<std::string> names;
      for (const ChannelInfo& i : BvhChannelInfos(skeleton)) names.push_back(i.name);
      WriteCsv(args.output, names, times, values.data(), {args.input});
    }
  } catch (const InvalidArgument& e) {
    err << args.input << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const IoError& e) {
    err << e.what() << "\n";
    return kExitWriteFailed;
  }
  std::size_t channels = 0;
  for (const Joint& j : skeleton.joints) channels += j.channels.size();
  out << fmt::format("{}: {} frames x {} channels at {:g} fps\n", args.output, times.size(),
                     channels, 1.0 / frame_time);
  out << "  note: " << note << ", written as Zrotation Xrotation Yrotation\n";
  return kExitOk;
}

// An ASF source's skeleton has axis frames, which BVH cannot hold.
int BakeAxesToBvh(const BakeRequest& args, const KeyFile& file, const std::vector<double>& times,
                  double frame_time, std::ostream& out, std::ostream& err) {
  return WriteAsEuler(
      args, times, frame_time,
      [&](std::vector<double>* values) {
        *values = Bake(file.clip, times).values();
        return Rig(file.source.skeleton, file.clip.infos);
      },
      "the source's axis frames (ASF), pre- and post-rotations (FBX) and rest rotations are folded "
      "into each joint's rotation",
      out, err);
}

// An ASF/AMC fit back to AMC, with its ASF next to it (OUT.asf): the skeleton as the fit kept it.
int BakeAmc(const BakeRequest& args, const KeyFile& file, const std::vector<double>& times,
            std::ostream& out, std::ostream& err) {
  if (file.source.format != SampleFormat::kAmc) {
    err << "keyfit bake: " << args.input
        << ": only a fit of an ASF/AMC bakes to .amc (its source is not one); bake to .bvh or "
           ".csv\n";
    return kExitUsage;
  }
  const std::string asf_path =
      (std::filesystem::path(args.output).replace_extension(".asf")).string();
  std::string asf, amc;
  try {
    const PoseArray poses = Bake(file.clip, times);
    asf = FormatAsf(file.source.skeleton);
    amc = FormatAmc(file.source.skeleton, file.clip.infos, poses.values().data(), poses.frames(),
                    std::filesystem::path(asf_path).filename().string());
  } catch (const InvalidArgument& e) {
    err << args.input << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  try {
    CheckNotAnInput(asf_path, {args.input});
    WriteFileAtomically(asf_path, asf, {args.input});
    WriteFileAtomically(args.output, amc, {args.input});
  } catch (const IoError& e) {
    err << e.what() << "\n";
    return kExitWriteFailed;
  }
  out << fmt::format("{}: {} frames x {} channels, skeleton in {}\n", args.output, times.size(),
                     file.clip.size(), asf_path);
  return kExitOk;
}

// A glTF: its first animation (or --animation's) evaluated per Appendix C at the times, each
// rotation written as Zrotation Xrotation Yrotation (continuous by the Euler filter), lengths back
// in the source's unit. A scale (BVH holds none) is unsupported.
int BakeGltf(const BakeRequest& args, std::ostream& out, std::ostream& err) {
  GltfScene gltf;
  std::size_t index = 0;
  try {
    gltf = ReadGltf(args.input);
    index = args.animation.empty() ? 0 : gltf.FindAnimation(args.animation);
    if (gltf.animations.empty() || index >= gltf.animations.size())
      throw UnsupportedError(args.input + ": unsupported: " +
                             (gltf.animations.empty() ? std::string("the file has no animation")
                                                      : "no animation '" + args.animation + "'"));
    for (const GltfNode& n : gltf.nodes)
      if (n.scale != std::array<double, 3>{1, 1, 1})
        throw UnsupportedError(args.input + ": node '" + n.name +
                               "': unsupported: a scale (BVH and keyfit's CSV hold none)");
    for (const GltfTrack& t : gltf.animations[index].tracks)
      if (t.path == GltfPath::kScale || t.path == GltfPath::kWeights)
        throw UnsupportedError(args.input + ": node '" + gltf.nodes[t.node].name +
                               "': unsupported: an animated " +
                               (t.path == GltfPath::kScale ? "scale" : "morph weights") +
                               " (BVH and keyfit's CSV hold none)");
  } catch (const UnsupportedError& e) {
    err << e.what() << "\n";
    return kExitUnsupported;
  } catch (const Error& e) {
    err << e.what() << "\n";
    return kExitBadInput;
  }
  const GltfAnimation& anim = gltf.animations[index];
  const GltfSourceInfo& src = anim.source;
  const double frame_time = args.frame_time_s > 0 ? args.frame_time_s
                            : args.fps > 0        ? 1.0 / args.fps
                                                  : src.frame_time_s;
  if (!(frame_time > 0)) {
    err << "keyfit bake: " << args.input
        << ": the glTF does not say its source's frame time; give --fps or --frame-time\n";
    return kExitUsage;
  }
  const bool resample = args.frame_time_s > 0 || args.fps > 0 || args.start_s || args.end_s;
  const double start = args.start_s         ? *args.start_s
                       : anim.keyfit_extras ? src.start_time_s
                                            : anim.StartTime();
  const double end = args.end_s ? *args.end_s : anim.EndTime();
  if (!(end >= start) || !std::isfinite(start) || !std::isfinite(end)) {
    err << "keyfit bake: --end " << end << " is before --start " << start << "\n";
    return kExitUsage;
  }
  std::size_t frames = 0;
  if (!resample && src.frame_count > 0) {
    frames = src.frame_count;
  } else {
    try {
      frames = FrameCount(start, end, frame_time);
    } catch (const InvalidArgument& e) {
      err << "keyfit bake: " << args.input << ": " << e.what() << "\n";
      return kExitUsage;
    }
  }
  std::vector<double> times(frames);
  for (std::size_t f = 0; f < frames; ++f) times[f] = start + static_cast<double>(f) * frame_time;
  return WriteAsEuler(
      args, times, frame_time,
      [&](std::vector<double>* values) {
        std::vector<ChannelInfo> infos;
        const Skeleton q = SkeletonOf(gltf, anim, &infos);
        *values = SampleGltf(gltf, anim, times);
        return Rig(q, infos);
      },
      "glTF rotations (quaternions)", out, err);
}

// Samples (a source, or keys baked at `times`) on `skeleton` as a dense glTF: a LINEAR key on
// every frame, exact at each (to float32): what glTF tools start from. Lengths in metres: the
// unit (given or inferred) or --scale; an unknown unit is a usage error.
int WriteDenseGltf(const BakeRequest& args, const Skeleton& skeleton, const Samples& samples,
                   const std::string& source_name, const std::string& length_unit,
                   std::ostream& out, std::ostream& err) {
  LengthUnit unit = LengthUnit::kUnknown;
  ParseLengthUnit(args.units.empty() ? length_unit : args.units, &unit);
  const double metres = args.scale > 0                 ? args.scale
                        : unit != LengthUnit::kUnknown ? MillimetresPer(unit) / 1000
                                                       : 0;
  if (!(metres > 0)) {
    err << "keyfit bake: " << args.input
        << ": the length unit is unknown: glTF's unit is the metre, so give the file's unit "
           "(--units m|cm|mm|in) or the metres per unit (--scale M)\n";
    return kExitUsage;
  }
  try {
    const Rig rig(skeleton, samples.infos);
    const GltfMotion motion = ToGltfMotion(rig, samples, metres);
    PoseArray poses(samples.times_s, motion.samples.channels());
    poses.values() = motion.samples.values;
    GltfScene scene;
    scene.nodes = motion.scene.nodes;
    GltfAnimation a;
    a.tracks = TracksOf(motion.skeleton, ToKeyframes(poses, motion.samples.infos), samples.times_s,
                        GltfInterpolation::kLinear, metres);
    a.source.file = source_name;
    a.source.frame_time_s = samples.frame_time_s;
    a.source.frame_count = samples.frames();
    a.source.start_time_s = samples.times_s.empty() ? 0 : samples.times_s.front();
    a.source.length_unit = unit == LengthUnit::kUnknown ? "" : std::string(ToString(unit));
    a.source.metres_per_unit = metres;
    scene.animations.push_back(std::move(a));
    GltfWriteOptions w;
    w.binary = HasExtension(args.output, ".glb");
    WriteGltf(args.output, &scene, w, {args.input});
    out << fmt::format(
        "{}: {} frames, {} tracks (LINEAR, a key on every frame), animation {} bytes\n",
        args.output, samples.frames(), scene.animations[0].tracks.size(),
        scene.animations[0].animation_bytes);
  } catch (const InvalidArgument& e) {
    err << args.input << ": " << e.what() << "\n";
    return kExitBadInput;
  } catch (const IoError& e) {
    err << e.what() << "\n";
    return kExitWriteFailed;
  }
  return kExitOk;
}

// Baked points as a float, Intel C3D: channels LABEL.x, .y, .z, frames numbered from 1 at the
// rate (the first frame's number from its time), NaN written missing. Usage errors: 2.
int WriteBakedC3d(const BakeRequest& args, const std::vector<std::string>& names,
                  const std::string& length_unit, const std::vector<double>& times,
                  double frame_time, const std::vector<double>& values, std::ostream& err) {
  std::vector<std::string> labels;
  try {
    labels = C3dLabels(names);
  } catch (const InvalidArgument& e) {
    err << "keyfit bake: " << args.input << ": " << e.what() << "\n";
    return kExitUsage;
  }
  const double first = times.empty() ? 0 : times[0] / frame_time;
  if (!(frame_time > 0) || times.empty() || !(first > -0.5) ||
      std::fabs(first - std::round(first)) > kOnFrame) {
    err << "keyfit bake: " << args.input
        << ": C3D frames are numbered from 1 at a uniform rate: the first frame's time must be a "
           "whole number of frames, 0 or more (--start)\n";
    return kExitUsage;
  }
  try {
    WriteC3d(args.output, labels, length_unit, 1.0 / frame_time,
             static_cast<std::size_t>(std::llround(first)) + 1, times.size(), values.data(),
             {args.input});
  } catch (const InvalidArgument& e) {
    err << "keyfit bake: " << args.output << ": " << e.what() << "\n";
    return kExitUsage;
  }
  return kExitOk;
}

// The times to bake a keyframe file at: the source's own, or a uniform grid from the options;
// *frame_time the grid's step (0 where the times are the source's and not uniform).
int BakeTimes(const BakeRequest& args, const KeyFile& file, bool to_bvh,
              std::vector<double>* times_out, double* frame_time_out, std::ostream& err) {
  const SourceInfo& src = file.source;
  const bool resample = args.frame_time_s > 0 || args.fps > 0 || args.start_s || args.end_s;
  std::vector<double>& times = *times_out;
  double& frame_time = *frame_time_out;
  frame_time = args.frame_time_s > 0 ? args.frame_time_s
               : args.fps > 0        ? 1.0 / args.fps
                                     : src.frame_time_s;
  if (!resample && src.frame_time_s == 0 && !src.times_s.empty()) {
    if (to_bvh) {
      err << "keyfit bake: " << args.input
          << ": the source's sample times are not uniform; give --frame-time or --fps for BVH\n";
      return kExitUsage;
    }
    times = src.times_s;
  } else {
    if (!(frame_time > 0)) {
      err << "keyfit bake: " << args.input << ": no frame time in the file; give --frame-time\n";
      return kExitUsage;
    }
    const double start = args.start_s ? *args.start_s : src.start_time_s;
    const double source_end =
        !src.times_s.empty()
            ? src.times_s.back()
            : src.start_time_s +
                  static_cast<double>(src.frame_count ? src.frame_count - 1 : 0) * src.frame_time_s;
    const double end = args.end_s ? *args.end_s : source_end;
    if (!(end >= start) || !std::isfinite(start) || !std::isfinite(end)) {
      err << "keyfit bake: --end " << end << " is before --start " << start << "\n";
      return kExitUsage;
    }
    std::size_t frames;
    if (!resample && src.frame_count > 0) {
      frames = src.frame_count;
    } else {
      try {
        frames = FrameCount(start, end, frame_time);
      } catch (const InvalidArgument& e) {
        err << "keyfit bake: " << args.input << ": " << e.what() << "\n";
        return kExitUsage;
      }
    }
    times.resize(frames);
    for (std::size_t f = 0; f < frames; ++f) times[f] = start + static_cast<double>(f) * frame_time;
  }

  return kExitOk;
}

// A keyframe file baked at `times` into args.output (.amc, .glb/.gltf, .bvh, .c3d or .csv).
int WriteBaked(const BakeRequest& args, const KeyFile& file, const std::vector<double>& times,
               double frame_time, std::ostream& out, std::ostream& err) {
  const SourceInfo& src = file.source;
  const bool resample = args.frame_time_s > 0 || args.fps > 0 || args.start_s || args.end_s;
  const bool to_gltf = IsGltfPath(args.output);
  const bool to_bvh = HasExtension(args.output, ".bvh");
  const bool to_amc = HasExtension(args.output, ".amc");
  const bool to_c3d = HasExtension(args.output, ".c3d");
  if (to_amc) return BakeAmc(args, file, times, out, err);
  if (to_gltf) {
    if (src.skeleton.empty()) {
      err << "keyfit bake: " << args.input << ": glTF needs the source's skeleton, which this "
          << "keyframe file has not (its source was not a BVH or ASF/AMC)\n";
      return kExitUsage;
    }
    const PoseArray poses = Bake(file.clip, times);
    Samples samples;
    samples.infos = file.clip.infos;
    samples.times_s = times;
    samples.frame_time_s = frame_time;
    samples.values = poses.values();
    return WriteDenseGltf(args, src.skeleton, samples, src.file, src.length_unit, out, err);
  }

  if (HasExtension(args.output, ".fbx")) {
    // A key on every frame, joined linearly.
    if (src.skeleton.empty()) {
      err << "keyfit bake: " << args.input << ": FBX needs the source's skeleton, which this "
          << "keyframe file has not (its source was not a BVH, FBX or ASF/AMC)\n";
      return kExitUsage;
    }
    if (!(frame_time > 0)) {
      err << "keyfit bake: " << args.input << ": an FBX take has a frame rate: give --fps\n";
      return kExitUsage;
    }
    const Clip dense = ToKeyframes(Bake(file.clip, times), file.clip.infos);
    FbxOutput o;
    o.path = args.output;
    o.skeleton = src.skeleton;
    o.clip = &dense;
    o.take = std::filesystem::path(src.file).stem().string();
    o.start_s = times.front();
    o.stop_s = times.back();
    o.fps = 1 / frame_time;
    o.unit_cm = FbxCentimetresPer(src.length_unit);
    if (!(o.unit_cm > 0)) o.unit_cm = 1;
    o.creator = std::string("keyfit ") + KEYFIT_VERSION;
    try {
      WriteFbx(args.output, o, {args.input});
    } catch (const UnsupportedError& e) {
      err << e.what() << "\n";
      return kExitUnsupported;
    } catch (const IoError& e) {
      err << e.what() << "\n";
      return kExitWriteFailed;
    }
    out << fmt::format("{}: {} frames x {} channels at {:g} fps\n", args.output, times.size(),
                       dense.size(), 1.0 / frame_time);
    return kExitOk;
  }

  // Channel order of the output: the skeleton's for BVH, the file's for CSV.
  std::vector<std::size_t> order;
  if (to_bvh) {
    if (src.skeleton.empty()) {
      err << "keyfit bake: " << args.input
          << ": no skeleton in the keyframe file (its source was not a BVH); bake to .csv\n";
      return kExitUsage;
    }
    const bool axes = std::any_of(
        src.skeleton.joints.begin(), src.skeleton.joints.end(),
        [](const Joint& j) { return j.has_axis() || j.has_frame() || j.has_rest_rotation(); });
    if (axes) return BakeAxesToBvh(args, file, times, frame_time, out, err);
    std::unordered_map<std::string, std::size_t> by_name;
    for (std::size_t c = 0; c < file.clip.size(); ++c) by_name.emplace(file.clip.infos[c].name, c);
    for (const ChannelInfo& info : BvhChannelInfos(src.skeleton)) {
      const auto it = by_name.find(info.name);
      if (it == by_name.end()) {
        err << args.input << ": the skeleton's channel '" << info.name
            << "' has no keyframe channel\n";
        return kExitBadInput;
      }
      order.push_back(it->second);
    }
  } else {
    for (std::size_t c = 0; c < file.clip.size(); ++c) order.push_back(c);
  }

  // Bake at the times, then lay the values out in the output's channel order; the source's gaps
  // are missing again (NaN: an empty CSV cell, a C3D residual of -1).
  const PoseArray poses = Bake(file.clip, times);
  std::vector<double> values(times.size() * order.size());
  std::size_t missing = 0;
  for (std::size_t f = 0; f < times.size(); ++f)
    for (std::size_t c = 0; c < order.size(); ++c) {
      const ChannelInfo& info = file.clip.infos[order[c]];
      const bool gap = !info.gaps.empty() && info.InGap(times[f]);
      missing += gap;
      values[f * order.size() + c] = gap ? std::nan("") : poses.at(f, order[c]);
    }
  try {
    if (to_c3d) {
      std::vector<std::string> names;
      for (std::size_t c : order) names.push_back(file.clip.infos[c].name);
      if (const int code =
              WriteBakedC3d(args, names, src.length_unit, times, frame_time, values, err);
          code != kExitOk)
        return code;
    } else if (to_bvh) {
      WriteBvh(args.output, src.skeleton, frame_time, values.data(), times.size(), {args.input});
    } else {
      std::vector<std::string> names;
      for (std::size_t c : order) names.push_back(file.clip.infos[c].name);
      WriteCsv(args.output, names, times, values.data(), {args.input});
    }
  } catch (const IoError& e) {
    err << e.what() << "\n";
    return kExitWriteFailed;
  }
  out << fmt::format("{}: {} frames x {} channels", args.output, times.size(), order.size());
  if (frame_time > 0 && (resample || src.frame_time_s > 0))
    out << fmt::format(" at {:g} fps", 1.0 / frame_time);
  out << "\n";
  if (missing > 0)
    out << fmt::format("  note: {} samples in the source's gaps written as missing\n", missing);
  if (!src.euler_filtered_joints.empty()) {
    std::string joints;
    for (const std::string& j : src.euler_filtered_joints)
      joints += (joints.empty() ? "" : ", ") + j;
    out << "  note: Euler-filtered before fitting: the rotation channels of " << joints
        << " hold the source's rotations as other, equivalent triples\n";
  }
  return kExitOk;
}

// An output of a format bake writes, or exit 2.
int CheckBakeOutput(const BakeRequest& args, std::ostream& err) {
  for (const char* e : {".bvh", ".amc", ".csv", ".c3d", ".fbx", ".glb", ".gltf"})
    if (HasExtension(args.output, e)) return kExitOk;
  err << "keyfit bake: -o " << args.output
      << ": the output must end in .bvh, .amc, .csv, .c3d, .fbx, .glb or .gltf\n";
  return kExitUsage;
}

// Bakes keys (args.input names them) to args.output.
int BakeKeys(const BakeRequest& args, const KeyFile& file, std::ostream& out, std::ostream& err) {
  const bool to_bvh = HasExtension(args.output, ".bvh");
  std::vector<double> times;
  double frame_time = 0;
  if (const int code = BakeTimes(args, file, to_bvh, &times, &frame_time, err); code != kExitOk)
    return code;
  return WriteBaked(args, file, times, frame_time, out, err);
}

int RunBake(const BakeRequest& args, std::ostream& out, std::ostream& err) {
  const bool to_gltf = IsGltfPath(args.output);
  if (to_gltf && IsBvhPath(args.input)) {
    // A source as a dense glTF (the BVH is its own exact keys).
    SampledFile file;
    try {
      file = ReadSampled(args.input);
    } catch (const Error& e) {
      err << e.what() << "\n";
      return kExitBadInput;
    }
    const UnitGuess g = InferLengthUnit(file.skeleton);
    return WriteDenseGltf(
        args, file.skeleton, file.samples, std::filesystem::path(args.input).filename().string(),
        g.unit == LengthUnit::kUnknown ? "" : std::string(ToString(g.unit)), out, err);
  }
  if (const int code = CheckBakeOutput(args, err); code != kExitOk) return code;
  // A file of samples (by its extension) given as the keys: say so, rather than fail to parse
  // it as a keyframe file.
  const FileFormat f = FormatOf(args.input);
  bool samples = false;
  for (const char* e : {".bvh", ".csv", ".c3d", ".amc", ".asf", ".fbx"})
    samples = samples || HasExtension(args.input, e);
  if (samples) {
    const bool an = f == FileFormat::kAmc || f == FileFormat::kAsf || f == FileFormat::kFbx;
    err << "keyfit bake: " << args.input << ": " << (an ? "an " : "a ") << InfoOf(f).name
        << (f == FileFormat::kAsf ? " holds a skeleton" : " holds samples")
        << ", not keys: bake evaluates a keyframe file (.json) or a glTF (fit it "
           "first: keyfit fit "
        << (f == FileFormat::kAsf ? "SKELETON.asf MOTION.amc" : args.input) << " -o KEYS.json)"
        << (f == FileFormat::kBvh ? "; a BVH bakes to .glb or .gltf as its dense glTF" : "")
        << "\n";
    return kExitUsage;
  }
  if (IsGltfPath(args.input)) {
    if (HasExtension(args.output, ".amc")) {
      err << "keyfit bake: " << args.input << ": a glTF bakes to .bvh or .csv\n";
      return kExitUsage;
    }
    return BakeGltf(args, out, err);
  }
  KeyFile file;
  try {
    file = ReadKeyFile(args.input);
  } catch (const Error& e) {  // ParseError, IoError: they name the file
    err << e.what() << "\n";
    return kExitBadInput;
  }
  return BakeKeys(args, file, out, err);
}

}  // namespace

namespace {

template <typename F>
BakeOutcome Outcome(F run) {
  std::ostringstream out, err;
  BakeOutcome outcome;
  outcome.status = static_cast<Status>(run(out, err));
  outcome.text = out.str();
  outcome.message = err.str();
  while (!outcome.message.empty() && outcome.message.back() == '\n') outcome.message.pop_back();
  return outcome;
}

}  // namespace

BakeOutcome Bake(const BakeRequest& request) {
  return Outcome([&](std::ostream& out, std::ostream& err) { return RunBake(request, out, err); });
}

BakeOutcome Bake(const BakeRequest& request, const KeyFile& keys) {
  return Outcome([&](std::ostream& out, std::ostream& err) {
    if (const int code = CheckBakeOutput(request, err); code != kExitOk) return code;
    return BakeKeys(request, keys, out, err);
  });
}

}  // namespace keyfit
