#include "convert/fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "convert/formats.h"
#include "convert/gltf_fit.h"
#include "convert/html_report.h"
#include "convert/verify.h"
#include "fit/between_frames.h"
#include "fit/error.h"
#include "fit/kinematics.h"
#include "fit/skeletal_fit.h"
#include "fit/tolerance.h"
#include "io/atomic_file.h"
#include "io/bvh.h"
#include "io/error.h"
#include "io/fbx.h"
#include "io/gltf.h"
#include "io/keyfile.h"
#include "io/sampled.h"
#include "keyfit/version.h"

namespace keyfit {
namespace {

namespace fs = std::filesystem;

// A fit whose file as written misses a bound: nothing is written, the report says where.
struct OutsideTolerance : std::runtime_error {
  explicit OutsideTolerance(FitReport r, std::string why = "")
      : std::runtime_error("outside tolerance"), report(std::move(r)), why(std::move(why)) {}
  FitReport report;
  std::string why;  // what keeps the fit from its tolerance, where that is known (": ...")
};

// Why a glTF of `samples` (the motion as fitted) misses the tolerance of a channel outside it in
// `report`, where float32 is why: its room for float32 values and key times (LessFloat32Room) is
// more than half its tolerance, which is all the fit keeps of it; "" otherwise.
std::string Float32Why(const FitReport& report, const Samples& samples) {
  for (std::size_t c = 0; c < report.channels.size() && c < samples.channels(); ++c) {
    const ChannelReport& r = report.channels[c];
    if (r.within() || !(r.tolerance > 0) || samples.infos[c].name != r.name) continue;
    const double room = Float32Room(samples, c, /*times=*/true);
    if (!(room > 0.5 * r.tolerance)) continue;
    return fmt::format(
        "; channel {} is too fast, too late in the clip, for glTF's float32 key times: the room "
        "keyfit keeps for float32 (its largest value, and its fastest speed times its latest "
        "time, {:g} s, over 2^22) is {:.3g}, more than half its tolerance of {:.4g}: loosen it, "
        "fit a shorter clip, or fit to FBX or a keyframe file, whose key times are exact",
        r.name, samples.times_s.back(), room, r.tolerance);
  }
  return "";
}

// An output that could not be written (IoError), or whose written bytes do not read back.
struct WriteFailure : Error {
  using Error::Error;
};
// Runs a write: its IoError, or a ParseError of what it wrote, becomes a WriteFailure.
template <typename F>
void Writing(F write) {
  try {
    write();
  } catch (const IoError& e) {
    throw WriteFailure(e.what());
  } catch (const ParseError& e) {
    throw WriteFailure(e.what());
  }
}

bool IsAsf(const std::string& path) { return FormatOf(path) == FileFormat::kAsf; }

std::string KeyFileName(const std::string& input) {
  return fs::path(input).stem().string() + ".keys.json";
}

// "15 CUBICSPLINE, 2 LINEAR; 9 int16, 6 int8": the tracks' interpolations, and how many hold
// their values as normalized int16 and int8 (--quantize, or meshopt's QUATERNION filter).
std::string Describe(const std::vector<GltfTrack>& tracks) {
  std::size_t cubic = 0, linear = 0, step = 0, int16 = 0, int8 = 0;
  for (const GltfTrack& t : tracks) {
    (t.interpolation == GltfInterpolation::kCubicSpline ? cubic
     : t.interpolation == GltfInterpolation::kStep      ? step
                                                        : linear) += 1;
    if (t.quantized) (t.int8 ? int8 : int16) += 1;
  }
  std::string s;
  if (cubic) s = fmt::format("{} CUBICSPLINE", cubic);
  if (linear) s += fmt::format("{}{} LINEAR", s.empty() ? "" : ", ", linear);
  if (step) s += fmt::format("{}{} STEP", s.empty() ? "" : ", ", step);
  if (s.empty()) return "none";
  if (int16 || int8) s += fmt::format("; {} int16, {} int8", int16, int8);
  return s;
}

void AddNote(std::string* to, const std::string& note) {
  if (!note.empty()) *to += (to->empty() ? "" : "; ") + note;
}

void DescribeOutput(const GltfAnimation& a, std::size_t frames, FileReport* fr) {
  fr->output_bytes = a.animation_bytes;
  fr->dense_bytes = DenseGltfBytes(a.tracks, frames);
  AddNote(&fr->input_note, a.note);
  fr->output_note = fmt::format(
      "glTF: {} tracks ({}), {} keys, animation {} bytes against {} dense ({:.1f}%)",
      a.tracks.size(), Describe(a.tracks), a.KeyCount(), fr->output_bytes, fr->dense_bytes,
      100.0 * static_cast<double>(fr->output_bytes) /
          static_cast<double>(std::max<std::size_t>(fr->dense_bytes, 1)));
}

GltfFitOptions FitOptionsFor(const FitRequest& r, const FitOptions& fit, const GltfPlan& plan) {
  GltfFitOptions o;
  o.fit = fit;
  o.bounds = plan.bounds;
  o.caps = plan.caps;
  o.interpolation = r.linear ? GltfInterpolation::kLinear : GltfInterpolation::kCubicSpline;
  o.quantize = r.quantize;
  o.meshopt = r.meshopt;
  return o;
}

GltfWriteOptions WriteOptionsFor(const FitRequest& r, const std::string& output) {
  GltfWriteOptions w;
  w.binary = HasExtension(output, ".glb");
  w.embedded = r.embed;
  return w;
}

// The metres per unit of a skeleton's lengths in glTF: --scale, or the unit's; never guessed.
double MetresPerUnit(const PreparedFile& prepared, const ToleranceArgs& args,
                     const std::string& input) {
  if (args.scale > 0) return args.scale;
  if (prepared.unit != LengthUnit::kUnknown) return MillimetresPer(prepared.unit) / 1000.0;
  throw UsageError("the length unit is " + prepared.unit_reason +
                   ": glTF's unit is the metre, so give the file's unit (--units m|cm|mm|in) or "
                   "the metres per unit (--scale M) to write " +
                   input + " as glTF");
}

// A skeleton's motion (BVH, ASF/AMC, FBX, CSV with --skeleton) fitted to a new glTF; `resample`:
// the source between its frames, where it has curves there.
void FitToGltf(const FitRequest& r, const PreparedFile& prepared, const FitOptions& fit,
               const std::string& input, const std::string& output, const Resample& resample,
               FitOutcome* outcome) {
  if (!prepared.rig)
    throw UsageError("glTF output needs a skeleton: give one with --skeleton FILE.bvh");
  const double metres = MetresPerUnit(prepared, r.tolerance, input);
  const GltfPlan plan = PlanGltf(prepared, r.tolerance, metres, resample);
  FileReport fr = DescribeFile(input, output, prepared);
  fr.joint_angle_bound_deg = plan.bounds.joint_angle_deg;
  fr.leaf_angle_bound_deg = plan.bounds.leaf_angle_deg;
  fr.measured_at = plan.measured_at;
  GltfScene scene;
  scene.nodes = plan.motion.scene.nodes;
  scene.z_up = r.z_up;
  GltfAnimation a;
  a.tracks = FitGltf(plan.motion, FitOptionsFor(r, fit, plan), &a.note);
  if (r.meshopt) FoldStillTracks(&a.tracks, &scene.nodes, /*own_nodes=*/true);
  GltfSourceInfo& src = a.source;
  src.file = fs::path(input).filename().string();
  src.frame_time_s = plan.motion.frame_time_s;
  src.frame_count = plan.motion.frames();
  src.start_time_s = plan.motion.samples.times_s.front();
  src.metres_per_unit = metres;
  if (prepared.unit != LengthUnit::kUnknown) src.length_unit = std::string(ToString(prepared.unit));
  scene.animations.push_back(std::move(a));
  Writing([&] {
    WriteGltf(
        output, &scene, WriteOptionsFor(r, output), r.inputs,
        [&](const GltfScene& back) {
          if (back.animations.size() != 1)
            throw OutsideTolerance(FitReport());  // not what was written: never within
          fr.report =
              MeasureGltf(back.animations[0], back, plan.motion, plan.promised, plan.bounds);
          if (!fr.report.within())
            throw OutsideTolerance(fr.report, Float32Why(fr.report, plan.motion.samples));
        },
        &outcome->notes);
  });
  DescribeOutput(scene.animations[0], plan.motion.frames(), &fr);
  outcome->files.push_back(std::move(fr));
}

// A glTF's animations refitted: the file written back with only those animations replaced.
void RefitGltf(const FitRequest& r, const FitOptions& fit, const std::string& input,
               const std::string& output, FitOutcome* outcome) {
  if (!IsGltfPath(output))
    throw UsageError("a glTF input is fitted to glTF: give -o OUT.glb or OUT.gltf");
  if (r.z_up) throw UsageError("--up is for a skeleton written new; a glTF keeps its nodes");
  GltfScene scene = ReadGltf(input);
  if (scene.animations.empty())
    throw UnsupportedError(input + ": unsupported: the file has no animation to fit");
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < scene.animations.size(); ++i) {
    GltfAnimation& a = scene.animations[i];
    a.pass_through = a.tracks.empty() || (!r.animation.empty() && a.name != r.animation);
    if (!a.pass_through) chosen.push_back(i);
  }
  if (!r.animation.empty() && chosen.empty()) {
    std::string names;
    for (const GltfAnimation& a : scene.animations)
      names += (names.empty() ? "'" : ", '") + a.name + "'";
    throw UsageError("--animation " + r.animation + ": " + input +
                     " has no animation of that "
                     "name (its animations: " +
                     names + ")");
  }
  if (chosen.empty())
    throw UnsupportedError(input +
                           ": unsupported: no animation drives a node (only other "
                           "targets, which pass through)");
  std::vector<GltfPlan> plans;
  std::vector<FileReport> reports;
  for (std::size_t i : chosen) {
    FileReport fr;
    fr.input = input;
    fr.output = output;
    plans.push_back(PlanGltfRefit(scene, i, r.tolerance, r.frame_time_s, &fr));
    GltfAnimation& a = scene.animations[i];
    a.tracks = FitGltf(plans.back().motion, FitOptionsFor(r, fit, plans.back()), &a.note);
    if (r.meshopt) FoldStillTracks(&a.tracks, &scene.nodes, /*own_nodes=*/false);
    if (!a.keyfit_extras) {
      a.source = GltfSourceInfo();
      a.source.file = fs::path(input).filename().string();
      a.source.length_unit = "m";
    }
    reports.push_back(std::move(fr));
  }
  for (const std::string& n : scene.notes) outcome->notes.push_back(n);
  Writing([&] {
    WriteGltf(
        output, &scene, WriteOptionsFor(r, output), r.inputs,
        [&](const GltfScene& back) {
          if (back.animations.size() != scene.animations.size())
            throw OutsideTolerance(FitReport());
          for (std::size_t k = 0; k < chosen.size(); ++k) {
            reports[k].report = MeasureGltf(back.animations[chosen[k]], back, plans[k].motion,
                                            plans[k].promised, plans[k].bounds);
            if (!reports[k].report.within()) throw OutsideTolerance(reports[k].report);
          }
        },
        &outcome->notes);
  });
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    DescribeOutput(scene.animations[chosen[k]], plans[k].motion.samples.frames(), &reports[k]);
    outcome->files.push_back(std::move(reports[k]));
  }
}

// --float32: the channels whose worst error plus the most float32 can move them
// (LessFloat32Room, key times included: Blender keeps frame numbers as float32) is over their
// tolerance, fitted again to the tolerance less that room (with --keys per-joint, with the rest
// of their joint at the tolerances they had).
void LeaveFloat32Room(const Samples& s, const std::vector<double>& tolerances,
                      const FitOptions& options, Clip* clip) {
  const std::size_t C = s.channels();
  std::vector<double> refit_to(C);
  std::vector<bool> redo(C, false);
  for (std::size_t c = 0; c < C; ++c) {
    const double fitted_to =
        options.channel_tolerances.empty() ? tolerances[c] : options.channel_tolerances[c];
    const double less = LessFloat32Room(tolerances[c], s, c, /*times=*/true);
    const double room = tolerances[c] - less;
    redo[c] = MeasureChannel(clip->channels[c], s, c, fitted_to).max_error + room > tolerances[c];
    refit_to[c] = redo[c] ? std::min(less, fitted_to) : fitted_to;
  }
  RefitChannels(s, options, refit_to, redo, clip);
}

// A sampled input's keys, fitted within the tolerances; not yet written.
FittedKeys FitKeys(const FitRequest& r, const SampledFile& file, const PreparedFile& prepared,
                   FitOptions options) {
  if (r.quantize) throw UsageError("--quantize is for glTF output (-o OUT.glb or OUT.gltf)");
  if (r.meshopt) throw UsageError("--compress is for glTF output (-o OUT.glb or OUT.gltf)");
  if (r.embed) throw UsageError("--embed is for .gltf output");
  if (r.z_up) throw UsageError("--up is for glTF output");
  FittedKeys f;
  Clip clip;
  if (prepared.bounds.any()) {
    if (r.float32)
      throw UsageError(
          "--float32 is for per-channel tolerances (--rotation-tolerance, --position-tolerance, "
          "--tolerance): with --world-tolerance or --rotation-error joint, write glTF or FBX, "
          "whose float32 is measured as written");
    SkeletalFit fit =
        FitSkeletal(prepared.samples, *prepared.rig, options, prepared.bounds, prepared.caps);
    clip = std::move(fit.clip);
    f.tolerances = std::move(fit.channel_tolerances);
  } else {
    for (const ChannelInfo& info : prepared.samples.infos)
      f.tolerances.push_back(prepared.tolerance.For(info));
    if (file.format == SampleFormat::kC3d)  // a bake back to C3D stays within tolerance too
      for (std::size_t c = 0; c < f.tolerances.size(); ++c)
        options.channel_tolerances.push_back(
            LessFloat32Room(f.tolerances[c], prepared.samples, c, /*times=*/false));
    clip = FitClip(prepared.samples, options);
    if (r.float32) LeaveFloat32Room(prepared.samples, f.tolerances, options, &clip);
  }
  f.keys = KeyFile{DescribeSource(file), std::move(clip)};
  f.keys.source.skeleton = prepared.skeleton;
  if (prepared.unit != LengthUnit::kUnknown)
    f.keys.source.length_unit = std::string(ToString(prepared.unit));
  f.keys.source.euler_filter = prepared.euler_filter;
  for (const auto& j : prepared.filter.joints)
    f.keys.source.euler_filtered_joints.push_back(j.name);
  return f;
}

// The HTML page of a keyframe fit: a file (one input), or NAME.html in a directory.
void WriteHtml(const FitRequest& r, const FileReport& fr, const PreparedFile& prepared,
               const Clip& written, const std::string& input, FitOutcome* outcome) {
  const bool one = FitInputs(r).size() == 1 && !fs::is_directory(r.html);
  const std::string html =
      one ? r.html : (fs::path(r.html) / (fs::path(input).stem().string() + ".html")).string();
  Writing([&] {
    std::error_code ec;
    if (!one) fs::create_directories(r.html, ec);
    WriteFileAtomically(html, FormatHtmlReport(fr, prepared.samples, written, "fit"), r.inputs);
  });
  outcome->written.push_back(html);
}

// A sampled input fitted to FBX: the keys as FBX curves (io/fbx.h), measured on the file as
// written (read back by keyfit's FBX reader at the times BetweenFramesOf gives) before it
// replaces OUT.
void FitToFbx(const FitRequest& r, const SampledFile& file, const PreparedFile& prepared,
              FitOptions options, const std::string& input, const std::string& output,
              const std::string& input_note, const Resample& resample, FitOutcome* outcome) {
  if (prepared.skeleton.empty())
    throw UsageError(
        "FBX output needs a skeleton: a BVH, FBX or ASF/AMC input, or a CSV with "
        "--skeleton");
  const Samples& s = prepared.samples;
  if (!(s.frame_time_s > 0) || s.frames() < 1)
    throw UnsupportedError(input +
                           ": unsupported in FBX output: samples at uneven times (an FBX "
                           "take is sampled at a frame rate)");
  std::size_t inside = 0;
  const PreparedFile between = BetweenFramesOf(prepared, resample, &inside);
  // Keys tried on the frames, the points inside held within tolerance (FitOptions::key_stride):
  // 0.997x the bytes on the shared BVH and Mixamo clips in all, about 10% faster.
  options.key_stride = inside + 1;
  // Room for KeyValueFloat's float32 values: per channel, a float's step at its largest value
  // off each tolerance; with joint or world bounds, 0.1% off each bound and the same room off
  // each channel's cap.
  std::vector<double> room(s.channels(), 0);
  PreparedFile tight = between;
  for (std::size_t c = 0; c < s.channels(); ++c) {
    double largest = 0;
    for (std::size_t f = 0; f < s.frames(); ++f) largest = std::max(largest, std::fabs(s.at(f, c)));
    room[c] = largest * std::ldexp(1.0, -22);
    const double t = prepared.bounds.any() ? prepared.caps[c] : prepared.tolerance.For(s.infos[c]);
    if (!std::isfinite(t)) continue;  // no cap: the bounds decide
    const double less = std::max(0.5 * t, t - room[c]);
    if (prepared.bounds.any())
      tight.caps[c] = less;
    else
      options.channel_tolerances.push_back(less);
  }
  for (double* b :
       {&tight.bounds.world_distance, &tight.bounds.joint_angle_deg, &tight.bounds.leaf_angle_deg})
    *b *= 1 - 1e-3;
  auto fitted = std::make_shared<FittedKeys>(FitKeys(r, file, tight, options));
  // A linear per-joint FBX is the file for players that slerp each joint's rotation between its
  // keys (three.js's FBXLoader), where the FBX SDK moves each Euler curve straight: it is held
  // to the bounds played both ways, its keys' values as the file's float32 holds them. Where the
  // slerp leaves a bound, the fit is made again to bounds tighter by as much (up to 4 times).
  const bool slerped = prepared.rig && prepared.bounds.any() &&
                       options.tangents == TangentMode::kLinear &&
                       options.keys == KeyMode::kPerJoint;
  auto slerped_joints = [&](const Clip& clip) {
    return MeasureJoints(
        SlerpedBetweenKeys(Float32Keys(clip, input), *between.rig, between.samples),
        between.samples, *between.rig, between.bounds.joint_angle_deg,
        between.bounds.world_distance);
  };
  std::vector<JointReport> slerp;  // the final fit played so, measured once
  for (int round = 0; slerped; ++round) {
    slerp = slerped_joints(fitted->keys.clip);
    double over = 0;  // the largest error over its bound
    for (const JointReport& j : slerp) {
      if (j.distance_tolerance > 0) over = std::max(over, j.max_distance / j.distance_tolerance);
      if (j.angle_tolerance_deg > 0) over = std::max(over, j.max_angle_deg / j.angle_tolerance_deg);
    }
    if (over <= 1 - 2e-3 || round == 4) break;
    for (double* b : {&tight.bounds.world_distance, &tight.bounds.joint_angle_deg})
      *b *= (1 - 2e-3) / over;
    fitted = std::make_shared<FittedKeys>(FitKeys(r, file, tight, options));
  }
  // With joint or world bounds, the file is held to them and to the channels' caps, as verify
  // measures it; the split of the bounds among the channels is the fit's own. (Read back, a
  // joint whose axes are not the FBX's, an ASF's, has its angles worked out from the rotation:
  // near gimbal lock they are far from the fit's for a rotation within its bound.)
  std::vector<double> tolerances = fitted->tolerances;
  if (prepared.bounds.any()) tolerances = prepared.caps;
  FileReport fr = DescribeFile(input, output, prepared);
  fr.input_note = input_note;
  if (inside > 0) fr.measured_at = MeasuredBetween(between.samples, inside, bool(resample));
  if (slerped)
    fr.measured_at += std::string(fr.measured_at.empty() ? "" : "; ") +
                      "also as a player that slerps each joint's rotation between its keys plays "
                      "it (three.js's FBXLoader)";
  FbxOutput out;
  out.path = output;
  out.skeleton = prepared.skeleton;
  out.clip = &fitted->keys.clip;
  out.take = file.take.empty() ? fs::path(input).stem().string() : file.take;
  out.start_s = s.times_s.front();
  out.stop_s = s.times_s.back();
  out.fps = 1 / s.frame_time_s;
  out.unit_cm = FbxCentimetresPer(std::string(ToString(prepared.unit)));
  if (!(out.unit_cm > 0)) {
    out.unit_cm = 1;
    outcome->notes.push_back(output +
                             ": the source's length unit is unknown: the FBX says "
                             "centimetres (its default), lengths as the source's");
  }
  out.creator = std::string("keyfit ") + KEYFIT_VERSION;
  // An FBX source's axis system: its values are in it, so the output says the same.
  if (file.axes) out.axes = *file.axes;
  Clip written;
  Writing([&] {
    WriteFbx(output, out, r.inputs, [&](const std::string& temporary) {
      const SampledFile back = ReadFbx(temporary, "", between.samples.frame_time_s);
      // FBX names channels as BVH does: an ASF's "root.tx" is matched by joint and DOF.
      PoseArray poses(back.samples.times_s, back.samples.channels());
      poses.values() = back.samples.values;
      Clip read = ToKeyframes(poses, back.samples.infos);
      written = prepared.rig ? AlignedToSource(read, back.skeleton, between) : read;
      fr.report = MeasureAll(written, between, tolerances);
      CountFrames(between.samples, inside, &fr.report);
      if (slerped) {
        const std::vector<JointReport>& other = slerp;
        for (std::size_t j = 0; j < other.size() && j < fr.report.joints.size(); ++j) {
          JointReport& mine = fr.report.joints[j];
          if (other[j].max_distance > mine.max_distance) {
            mine.max_distance = other[j].max_distance;
            mine.max_distance_time_s = other[j].max_distance_time_s;
          }
          if (other[j].max_angle_deg > mine.max_angle_deg) {
            mine.max_angle_deg = other[j].max_angle_deg;
            mine.max_angle_time_s = other[j].max_angle_time_s;
          }
        }
      }
      // The errors are the file's (read back at every frame); its keys are the fit's.
      const Clip& keys = fitted->keys.clip;
      for (std::size_t c = 0; c < fr.report.channels.size() && c < keys.size(); ++c) {
        fr.report.channels[c].keys = keys.channels[c].keys().size();
        fr.report.channels[c].spans = std::max<std::size_t>(1, fr.report.channels[c].keys - 1);
      }
      if (!fr.report.within()) throw OutsideTolerance(fr.report);
    });
  });
  outcome->written.push_back(output);
  if (r.bound) AddLowerBounds(&fr.report, prepared.samples);
  if (!r.html.empty()) WriteHtml(r, fr, prepared, fitted->keys.clip, input, outcome);
  outcome->files.push_back(std::move(fr));
}

// A sampled input fitted to a keyframe file (and the HTML page), or held in memory (no output):
// then measured on the file's text read back, as a written file is.
void FitToKeyFile(const FitRequest& r, const SampledFile& file, const PreparedFile& prepared,
                  const FitOptions& options, const std::string& input, const std::string& output,
                  const std::string& input_note, const Resample& resample, FitOutcome* outcome) {
  auto fitted = std::make_shared<FittedKeys>(FitKeys(r, file, prepared, options));
  FileReport fr = DescribeFile(input, output, prepared);
  fr.input_note = input_note;
  Clip written;
  if (output.empty()) {
    KeyFile back = ParseKeyFile(FormatKeyFile(fitted->keys), input);
    fr.report = MeasureAll(r.float32 ? Float32Keys(back.clip, input) : back.clip, prepared,
                           fitted->tolerances);
    written = std::move(back.clip);
    if (!fr.report.within()) throw OutsideTolerance(fr.report);
  } else {
    // The promise is checked on the file as written, read back, before it replaces OUT.
    Writing([&] {
      WriteKeyFile(output, fitted->keys, r.inputs, [&](const std::string& temporary) {
        KeyFile back = ReadKeyFile(temporary);
        fr.report = MeasureAll(r.float32 ? Float32Keys(back.clip, input) : back.clip, prepared,
                               fitted->tolerances);
        written = std::move(back.clip);
        if (!fr.report.within()) throw OutsideTolerance(fr.report);
      });
    });
    outcome->written.push_back(output);
  }
  if (r.bound) AddLowerBounds(&fr.report, prepared.samples);
  if (!r.html.empty()) WriteHtml(r, fr, prepared, written, input, outcome);
  if (output.empty()) {
    fitted->request = r;
    fitted->request.progress = nullptr;
    fitted->file = file;
    fitted->prepared = prepared;
    fitted->input_note = input_note;
    fitted->resample = resample;
    fitted->report = fr;
    outcome->fitted = std::move(fitted);
  }
  outcome->files.push_back(std::move(fr));
}

// A sampled file (read, or made by a program) fitted as the request says.
void FitSampledFile(const FitRequest& r, const SampledFile& file, FitOptions options,
                    const std::string& input, const std::string& output,
                    const std::string& input_note, FitOutcome* outcome,
                    const Resample& resample = {}) {
  RequireFrames(file, "fit");
  const PreparedFile prepared = PrepareFile(r.tolerance, file, r.euler_filter);
  options.tolerance = prepared.tolerance;
  if (IsGltfPath(output)) {
    if (!r.animation.empty()) throw UsageError("--animation NAME picks a glTF input's animation");
    FitToGltf(r, prepared, options, input, output, resample, outcome);
    AddNote(&outcome->files.back().input_note, input_note);
  } else if (FormatOf(output) == FileFormat::kFbx) {
    FitToFbx(r, file, prepared, options, input, output, input_note, resample, outcome);
  } else {
    FitToKeyFile(r, file, prepared, options, input, output, input_note, resample, outcome);
  }
}

// A glTF input fitted to FBX: each animation (or --animation's) sampled at the source's frame
// rate where a keyfit glTF says it, else --fps/--frame-time, else 120 fps, and fitted as a
// sampled file; several animations each to their own output, as an FBX's takes.
void FitGltfToFbx(const FitRequest& r, const FitOptions& options, const std::string& input,
                  const std::string& output, FitOutcome* outcome) {
  const GltfScene scene = ReadGltf(input);
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < scene.animations.size(); ++i)
    if (!scene.animations[i].tracks.empty() &&
        (r.animation.empty() || scene.animations[i].name == r.animation))
      chosen.push_back(i);
  if (chosen.empty() && !r.animation.empty())
    throw UsageError("--animation " + r.animation + ": " + input +
                     " has no animation of that name");
  if (chosen.empty())
    throw UnsupportedError(input + ": unsupported: the file has no animation to fit");
  // Every animation made samples (and what cannot be carried refused) before any is written.
  std::vector<SampledFile> files;
  std::vector<std::string> notes;
  for (std::size_t i : chosen) {
    const GltfAnimation& anim = scene.animations[i];
    const bool own = anim.keyfit_extras && anim.source.frame_time_s > 0;
    const double frame_time = r.frame_time_s > 0 ? r.frame_time_s
                              : own              ? anim.source.frame_time_s
                                                 : 1.0 / 120;
    std::string left_out;
    files.push_back(GltfAsSamples(scene, i, input, frame_time, &left_out));
    notes.push_back(fmt::format(
        "glTF animation '{}' sampled every {:g} s ({}), rotations as Zrotation Xrotation "
        "Yrotation{}",
        anim.name, frame_time,
        r.frame_time_s > 0 ? "given"
        : own              ? "its source's frame time"
                           : "120 fps; --fps to change",
        left_out.empty() ? "" : "; " + left_out));
  }
  std::set<std::string> paths;
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    const std::string& name = scene.animations[chosen[k]].name;
    std::string path = output;
    if (chosen.size() > 1) {
      path = TakeOutputPath(output, name.empty() ? "animation" : name);
      for (int n = 2; !paths.insert(path).second; ++n)
        path = TakeOutputPath(output, name + "_" + std::to_string(n));
    }
    // Without tolerance options, a glTF refit's bounds: the world bound 0.1% of the extent of
    // what the animation moves (the leaf angle 0.5 degrees), where a skeleton's defaults (0.5
    // degrees a channel) leave 20 cm at the robot's head.
    FitRequest one = r;
    std::string note = notes[k];
    const std::string bounds = WithGltfDefaultBounds(files[k], &one.tolerance);
    if (!bounds.empty()) note += "; " + bounds;
    const std::size_t a = chosen[k];
    FitSampledFile(one, files[k], options, input, path, note, outcome, [&](double frame_time) {
      return GltfAsSamples(scene, a, input, frame_time, nullptr).samples;
    });
  }
}

}  // namespace

std::vector<std::string> FitInputs(const FitRequest& request) {
  std::vector<std::string> inputs;
  for (const std::string& in : request.inputs)
    if (!IsAsf(in)) inputs.push_back(in);
  return inputs;
}

std::string FitOutputPath(const FitRequest& request, std::size_t index) {
  const std::vector<std::string> inputs = FitInputs(request);
  std::error_code ec;
  if (request.output.empty() || (inputs.size() == 1 && !fs::is_directory(request.output, ec)))
    return request.output;
  return (fs::path(request.output) / KeyFileName(inputs.at(index))).string();
}

void CheckFitRequest(const FitRequest& r) {
  CheckToleranceArgs(r.tolerance);
  const std::vector<std::string> inputs = FitInputs(r);
  if (inputs.empty() && !r.inputs.empty())
    throw UsageError("an ASF alone has no motion: give its AMC after it");
  std::error_code ec;
  if (!r.output.empty() && (inputs.size() > 1 || fs::is_directory(r.output, ec))) {
    if (fs::exists(r.output, ec) && !fs::is_directory(r.output, ec))
      throw UsageError("-o " + r.output + ": with several inputs, the output must be a directory");
    std::map<std::string, std::string> seen;
    for (const std::string& in : inputs) {
      const std::string name = KeyFileName(in);
      const auto [it, fresh] = seen.emplace(name, in);
      if (!fresh) throw UsageError(in + " and " + it->second + " would both be written to " + name);
    }
  }
  // A fit writes keys: a file of samples named as its output would be keys under a sample
  // format's name, which the programs that open it cannot read.
  if (!r.output.empty() && inputs.size() <= 1 && !fs::is_directory(r.output, ec))
    for (const char* samples : {".bvh", ".csv", ".amc", ".asf", ".c3d"})
      if (HasExtension(r.output, samples))
        throw UsageError(
            "-o " + r.output +
            ": fit writes keys (OUT.keys.json, OUT.glb, OUT.gltf or OUT.fbx); for " +
            std::string(samples + 1) +
            " samples at every frame, fit to keys and bake them: keyfit bake OUT.keys.json -o " +
            r.output);
  if (r.float32 && (IsGltfPath(r.output) || FormatOf(r.output) == FileFormat::kFbx))
    throw UsageError(
        "--float32 is for keyframe files: glTF and FBX hold float32 already, and "
        "their files are measured as written");
  if (r.embed && !HasExtension(r.output, ".gltf"))
    throw UsageError("--embed is for a .gltf output (a .glb holds its buffer already)");
  if ((r.bound || !r.html.empty()) && IsGltfPath(r.output))
    throw UsageError(std::string(r.bound ? "--bound" : "--html") +
                     " is for keyframe-file fits (a glTF's channels are quaternions)");
  if (!r.animation.empty())
    for (const std::string& in : inputs)
      if (!IsGltfPath(in)) throw UsageError("--animation NAME picks a glTF input's animation");
  if (!r.tolerance.take.empty())
    for (const std::string& in : inputs)
      if (FormatOf(in) != FileFormat::kFbx)
        throw UsageError("--take " + r.tolerance.take + " picks an FBX input's take: " + in +
                         " has none");
}

namespace {

FitOptions FitOptionsOf(const FitRequest& r, FitStats* stats) {
  FitOptions options;
  options.keys = r.keys;
  options.tangents = r.linear ? TangentMode::kLinear : r.tangents;
  options.threads = r.threads;
  options.polish = r.polish;
  options.progress = r.progress;
  options.stats = stats;
  return options;
}

// Where a report leaves a joint's bound, for a message: the joint furthest over its bound (by
// the ratio to it), by how much and when; "" when no joint is (the channels' table says the rest).
std::string JointOutside(const FitReport& report) {
  const JointReport* worst = nullptr;
  bool angle = false;
  double over = 1;
  for (const JointReport& j : report.joints) {
    if (j.distance_tolerance > 0 && j.max_distance > over * j.distance_tolerance) {
      worst = &j, angle = false, over = j.max_distance / j.distance_tolerance;
    }
    if (j.angle_tolerance_deg > 0 && j.max_angle_deg > over * j.angle_tolerance_deg) {
      worst = &j, angle = true, over = j.max_angle_deg / j.angle_tolerance_deg;
    }
  }
  if (!worst) return "";
  if (angle)
    return fmt::format(
        ": joint '{}' turns {:.4g} deg from the source at {:g} s, over its bound of "
        "{:.4g} deg",
        worst->name, worst->max_angle_deg, worst->max_angle_time_s, worst->angle_tolerance_deg);
  return fmt::format(
      ": joint '{}' is {:.4g} from the source at {:g} s, over its bound of {:.4g} (the source's "
      "length units)",
      worst->name, worst->max_distance, worst->max_distance_time_s, worst->distance_tolerance);
}

// Runs one input's fit: every error becomes the outcome's status and message (naming `input`),
// and the reports get the time and the fit's statistics.
template <typename F>
FitOutcome Guarded(const std::string& input, const std::string& output, const FitStats& stats,
                   F fit) {
  FitOutcome outcome;
  outcome.output = output;
  const auto start = std::chrono::steady_clock::now();
  try {
    fit(&outcome);
  } catch (const OutsideTolerance& e) {
    outcome.fitted.reset();
    outcome.status = Status::kOutsideTolerance;
    outcome.message = (output.empty() ? input : output) +
                      (output.empty() ? ": the fit is outside tolerance"
                                      : ": not written: the fit is outside tolerance") +
                      JointOutside(e.report) + e.why;
    FileReport fr;
    fr.input = input;
    fr.output = output;
    fr.report = e.report;
    outcome.files = {fr};
    return outcome;
  } catch (const UsageError& e) {
    outcome.status = Status::kUsage;
    // Named after the input, unless the message names it first already.
    const std::string what = e.what();
    outcome.message = what.rfind(input + ": ", 0) == 0 ? what : input + ": " + what;
    return outcome;
  } catch (const UnsupportedError& e) {
    outcome.status = Status::kUnsupported;
    outcome.message = e.what();
    return outcome;
  } catch (const InvalidArgument& e) {  // the library names the frame and channel
    outcome.status = Status::kBadInput;
    outcome.message = input + ": " + e.what();
    return outcome;
  } catch (const WriteFailure& e) {
    outcome.status = Status::kWriteFailed;
    outcome.message = e.what();
    return outcome;
  } catch (const Error& e) {  // ParseError, IoError of the input: they name the file
    outcome.status = Status::kBadInput;
    outcome.message = e.what();
    return outcome;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (FileReport& f : outcome.files) {
    f.report.fit_seconds = seconds;
    f.groups_fitted = stats.groups;
    f.last_resorts = stats.last_resorts;
  }
  if (outcome.written.empty() && !output.empty()) outcome.written.push_back(output);
  return outcome;
}

}  // namespace

std::string TakeOutputPath(const std::string& output, const std::string& take) {
  std::string safe;
  for (char c : take)
    safe +=
        std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' ? c : '_';
  if (safe.empty()) safe = "take";
  const fs::path p(output);
  const std::string name = p.filename().string();
  std::size_t dot = HasExtension(name, ".keys.json") ? name.size() - 10 : name.rfind('.');
  if (dot == std::string::npos || dot == 0) dot = name.size();
  return (p.parent_path() / (name.substr(0, dot) + "." + safe + name.substr(dot))).string();
}

FitOutcome Fit(const FitRequest& r, std::size_t index) {
  const std::vector<std::string> inputs = FitInputs(r);
  const std::string& input = inputs.at(index);
  const std::string output = FitOutputPath(r, index);
  // The ASF before this input in the request, or --skeleton's.
  std::string asf = IsAsf(r.tolerance.skeleton) ? r.tolerance.skeleton : "";
  for (std::size_t i = 0, motion = 0; i < r.inputs.size(); ++i) {
    if (IsAsf(r.inputs[i])) {
      asf = r.inputs[i];
      continue;
    }
    if (motion++ == index) break;
  }
  FitStats stats;
  const FitOptions options = FitOptionsOf(r, &stats);
  return Guarded(input, output, stats, [&](FitOutcome* outcome) {
    if (!output.empty() && (inputs.size() > 1 || fs::is_directory(r.output))) {
      std::error_code ec;
      fs::create_directories(r.output, ec);
      if (ec) throw WriteFailure(r.output + ": cannot create the directory: " + ec.message());
    }
    if (IsGltfPath(input)) {
      if (output.empty())
        throw UsageError("a glTF input is refitted to a glTF file: give its output");
      if (FormatOf(output) == FileFormat::kFbx)
        FitGltfToFbx(r, options, input, output, outcome);
      else
        RefitGltf(r, options, input, output, outcome);
      return;
    }
    // An FBX is read from disk once: its takes, each take's samples and its curves between frames
    // (CurvesOf) from the same bytes.
    const std::shared_ptr<const std::string> bytes = FbxBytes(input);
    if (r.every_take && !output.empty() && r.tolerance.take.empty() && bytes) {
      const FbxInfo info = ParseFbxInfo(*bytes, input);
      if (info.takes.size() > 1) {
        // Each take its own clip, as several inputs are.
        std::set<std::string> paths;
        for (const FbxTakeInfo& take : info.takes) {
          FitRequest one = r;
          one.tolerance.take = take.name;
          std::string path = TakeOutputPath(output, take.name);
          for (int k = 2; !paths.insert(path).second; ++k)
            path = TakeOutputPath(output, take.name + "_" + std::to_string(k));
          std::string note;
          SampledFile file;
          try {
            file = ParseFbxInput(*bytes, input, r.frame_time_s, &note, take.name);
          } catch (const NoAnimationError& e) {  // a take that animates nothing is left out, said
            outcome->notes.push_back(input + ": take '" + take.name +
                                     "' left out: no animation: " + e.why());
            continue;
          }
          FitSampledFile(one, file, options, input, path, note, outcome, CurvesOf(file, bytes));
        }
        if (outcome->files.empty())
          throw NoAnimationError(
              input, "none of its " + std::to_string(info.takes.size()) + " takes animates a node");
        return;
      }
    }
    std::string input_note;
    const SampledFile file =
        bytes ? ParseFbxInput(*bytes, input, r.frame_time_s, &input_note, r.tolerance.take)
              : ReadInput(input, r.frame_time_s, asf, &input_note, r.tolerance.take);
    FitSampledFile(r, file, options, input, output, input_note, outcome, CurvesOf(file, bytes));
  });
}

FitOutcome FitSamples(const FitRequest& r, const SampledFile& file, const std::string& input_note,
                      const Resample& resample) {
  const std::string output = r.output;
  FitStats stats;
  const FitOptions options = FitOptionsOf(r, &stats);
  return Guarded(file.path, output, stats, [&](FitOutcome* outcome) {
    RequireFrames(file, "fit");
    file.samples.Validate();
    FitSampledFile(r, file, options, file.path, output, input_note, outcome, resample);
  });
}

std::string FormatFitReport(const std::vector<FitOutcome>& outcomes) {
  std::vector<FileReport> files;
  for (const FitOutcome& o : outcomes)
    if (o.status == Status::kOk) files.insert(files.end(), o.files.begin(), o.files.end());
  return FormatReportJson(files, "fit");
}

}  // namespace keyfit
