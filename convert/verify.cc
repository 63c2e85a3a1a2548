#include "convert/verify.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>

#include "convert/formats.h"
#include "convert/gltf_fit.h"
#include "convert/html_report.h"
#include "fit/between_frames.h"
#include "fit/error.h"
#include "fit/euler_filter.h"
#include "fit/kinematics.h"
#include "fit/units.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/gltf.h"
#include "io/keyfile.h"
#include "io/sampled.h"

namespace keyfit {
namespace {

// Whether joint `a` (of the source) and `b` (of the sampled file) write rotations alike: the
// same rotation channels in the same order, no axis frames or pre- and post-rotations.
bool SameRotationChannels(const Joint& a, const Joint& b) {
  if (a.has_axis() || a.has_frame() || b.has_axis() || b.has_frame()) return false;
  std::vector<Dof> ra, rb;
  for (Dof d : a.channels)
    if (IsRotation(d)) ra.push_back(d);
  for (Dof d : b.channels)
    if (IsRotation(d)) rb.push_back(d);
  return ra == rb;
}

// The angles (degrees) about `axes` (the first n, in their order of composition: R = R_a0 R_a1
// ...) of a rotation r made of rotations about those axes alone. With three, Eigen's Euler
// angles; with fewer, the missing axes complete a Tait-Bryan sequence (three distinct axes),
// of whose two solutions (a, b, c) and (a + 180, 180 - b, c + 180) the one whose added angles
// are nearer 0 is taken.
std::array<double, 3> AnglesAbout(const Eigen::Quaterniond& r, const std::array<int, 3>& axes,
                                  int n) {
  constexpr double kPi = 3.14159265358979323846;
  const Eigen::Matrix3d m = r.toRotationMatrix();
  std::array<int, 3> all = axes;
  int k = n;
  for (int a = 0; a < 3 && k < 3; ++a)
    if (std::find(all.begin(), all.begin() + n, a) == all.begin() + n) all[k++] = a;
  const Eigen::Vector3d e = m.eulerAngles(all[0], all[1], all[2]);
  std::array<double, 3> out{e[0], e[1], e[2]};
  if (n < 3) {
    const auto wrap = [&](double a) { return std::remainder(a, 2 * kPi); };
    const std::array<double, 3> other{e[0] + kPi, kPi - e[1], e[2] + kPi};
    double added = 0, added_other = 0;
    for (int i = n; i < 3; ++i)
      added += std::fabs(wrap(out[i])), added_other += std::fabs(wrap(other[i]));
    if (added_other < added) out = other;
    for (double& a : out) a = wrap(a);
  }
  for (double& a : out) a *= 180 / kPi;
  return out;
}

// A BVH or an AMC has no start time (its first frame is at 0 s): given as the keys of a source
// whose first frame is later (an FBX take, a CSV's times; what a bake of its fit starts at), its
// frames are taken from the source's first, and the note says so.
void StartWithSource(const SampledFile& source, const std::string& keys_path, SampledFile* keys,
                     std::string* note) {
  const FileFormat f = FormatOf(keys_path);
  if (f != FileFormat::kBvh && f != FileFormat::kAmc) return;
  std::vector<double>& t = keys->samples.times_s;
  if (t.empty() || t.front() != 0 || source.samples.times_s.empty()) return;
  const double start = source.samples.times_s.front();
  if (start == 0) return;
  for (double& time : t) time += start;
  *note += fmt::format(
      "{}{}: {} has no start time: its frames are taken from the source's first, "
      "at {:g} s",
      note->empty() ? "" : "; ", keys_path, f == FileFormat::kBvh ? "a BVH" : "an AMC", start);
}

}  // namespace

Clip AlignedToSource(const Clip& clip, const Skeleton& clip_skeleton, const PreparedFile& source) {
  const Samples& s = source.samples;
  const Rig& rig = *source.rig;
  std::map<std::string, std::size_t> by_name, joint_of;
  std::map<std::pair<std::string, Dof>, std::size_t> by_dof;
  for (std::size_t c = 0; c < clip.size(); ++c) {
    by_name.emplace(clip.infos[c].name, c);
    if (!clip.infos[c].joint.empty() && clip.infos[c].dof != Dof::kOther)
      by_dof.emplace(std::make_pair(clip.infos[c].joint, clip.infos[c].dof), c);
  }
  for (std::size_t j = 0; j < clip_skeleton.joints.size(); ++j)
    joint_of.emplace(clip_skeleton.joints[j].name, j);
  // Source joints re-expressed: source joint -> the clip's.
  std::vector<std::pair<std::size_t, std::size_t>> converted;
  std::vector<bool> by_rotation(s.channels(), false);
  std::optional<Rig> clip_rig;
  const Skeleton& skeleton = rig.skeleton();
  for (std::size_t j = 0; j < skeleton.joints.size() && !clip_skeleton.empty(); ++j) {
    const JointBinding& b = rig.binding(j);
    const auto it = joint_of.find(skeleton.joints[j].name);
    if (b.rotations == 0 || it == joint_of.end() ||
        SameRotationChannels(skeleton.joints[j], clip_skeleton.joints[it->second]))
      continue;
    if (!clip_rig) clip_rig.emplace(clip_skeleton, clip.infos);
    if (!clip_rig->binding(it->second).rotates()) continue;
    converted.push_back({j, it->second});
    for (int r = 0; r < b.rotations; ++r)
      by_rotation[static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(r)])] = true;
  }
  PoseArray poses(s.times_s, s.channels());
  std::vector<double>& v = poses.values();
  for (std::size_t c = 0; c < s.channels(); ++c) {
    if (by_rotation[c]) continue;
    // By name, else by joint and DOF: a BVH or FBX names channels "root.Xposition" where an
    // ASF names the same one "root.tx".
    std::size_t k = clip.size();
    if (const auto it = by_name.find(s.infos[c].name); it != by_name.end())
      k = it->second;
    else if (const auto d = by_dof.find({s.infos[c].joint, s.infos[c].dof});
             d != by_dof.end() && s.infos[c].dof != Dof::kOther)
      k = d->second;
    if (k == clip.size())
      throw InvalidArgument("the keyframes have no channel '" + s.infos[c].name + "'");
    for (std::size_t f = 0; f < s.frames(); ++f)
      v[f * s.channels() + c] = clip.channels[k].Evaluate(s.times_s[f]);
  }
  if (!converted.empty()) {
    std::vector<double> cv(clip.size());
    for (std::size_t f = 0; f < s.frames(); ++f) {
      for (std::size_t c = 0; c < clip.size(); ++c) cv[c] = clip.channels[c].Evaluate(s.times_s[f]);
      for (const auto& [j, k] : converted) {
        // L = P (A R A^-1) Q: R = A^-1 P^-1 L Q^-1 A, then R's angles about the listed axes.
        const Joint& joint = skeleton.joints[j];
        const auto q = [](const std::array<double, 4>& w) {
          return Eigen::Quaterniond(w[0], w[1], w[2], w[3]);
        };
        const Eigen::Quaterniond a = q(joint.axis), p = q(joint.pre_rotation),
                                 o = q(joint.post_rotation);
        const Eigen::Quaterniond r = a.conjugate() * p.conjugate() *
                                     clip_rig->LocalRotation(k, cv.data()) * o.conjugate() * a;
        const JointBinding& b = rig.binding(j);
        const std::array<double, 3> e = AnglesAbout(r, b.axis, b.rotations);
        for (int i = 0; i < b.rotations; ++i)
          v[f * s.channels() + static_cast<std::size_t>(b.rotation[static_cast<std::size_t>(i)])] =
              e[i];
      }
    }
  }
  AlignEulerTo(rig, s, &v);
  return ToKeyframes(poses, s.infos);
}

namespace {

std::string AsfOf(const VerifyRequest& r) {
  return HasExtension(r.tolerance.skeleton, ".asf") ? r.tolerance.skeleton : "";
}

// A glTF against a glTF: each animation of the source (or the one asked for) against the other
// file's animation of the same index (files of as many animations) or name.
void GltfAgainstGltf(const VerifyRequest& r, VerifyOutcome* out) {
  const GltfScene source = ReadGltf(r.source);
  const GltfScene other = ReadGltf(r.keys);
  bool any = false;
  for (std::size_t a = 0; a < source.animations.size(); ++a) {
    const GltfAnimation& anim = source.animations[a];
    if (anim.tracks.empty() || (!r.animation.empty() && anim.name != r.animation)) continue;
    any = true;
    std::size_t b =
        other.animations.size() == source.animations.size() ? a : other.FindAnimation(anim.name);
    if (b >= other.animations.size())
      throw UsageError(r.keys + " has no animation '" + anim.name + "' to compare with " +
                       r.source + "'s");
    FileReport fr;
    fr.input = r.source;
    const GltfPlan plan = PlanGltfRefit(source, a, r.tolerance, r.frame_time_s, &fr);
    fr.report = MeasureGltfAgainst(plan.motion, plan.promised, plan.bounds, other, b);
    out->files.push_back(std::move(fr));
  }
  if (!any)
    throw UsageError(r.animation.empty() ? r.source + " has no animation of nodes to verify"
                                         : "--animation " + r.animation + ": " + r.source +
                                               " has none of that name");
}

// A glTF against a skeleton's source (`resample`: its curves between frames, CurvesOf): in glTF's
// curve space, lengths per the file's extras.
void GltfAgainstSamples(const VerifyRequest& r, const SampledFile& source, const Resample& resample,
                        const std::string& input_note, VerifyOutcome* out) {
  const GltfScene gltf = ReadGltf(r.keys);
  if (gltf.animations.empty()) throw UsageError(r.keys + " has no animation to verify");
  const GltfAnimation& anim = gltf.animations.front();
  ToleranceArgs tolerance = r.tolerance;
  if (tolerance.units.empty()) tolerance.units = anim.source.length_unit;
  const PreparedFile prepared = PrepareFile(tolerance, source, false);
  const double metres = anim.keyfit_extras    ? anim.source.metres_per_unit
                        : tolerance.scale > 0 ? tolerance.scale
                        : prepared.unit != LengthUnit::kUnknown
                            ? MillimetresPer(prepared.unit) / 1000
                            : 0;
  if (!(metres > 0))
    throw UsageError(r.source + ": the length unit is " + prepared.unit_reason +
                     ": give --units or --scale to compare it with a glTF's metres");
  if (prepared.unit != LengthUnit::kUnknown && tolerance.scale <= 0 &&
      std::abs(MillimetresPer(prepared.unit) / 1000 - metres) > 1e-9 * metres)
    throw UsageError(r.keys + " holds lengths at " + std::to_string(metres) +
                     " m per source unit, " + r.source + " is in " +
                     std::to_string(MillimetresPer(prepared.unit) / 1000) +
                     " m units: give --units");
  const GltfPlan plan = PlanGltf(prepared, tolerance, metres, resample);
  FileReport fr = DescribeFile(r.source, "", prepared);
  fr.input_note = input_note;
  fr.joint_angle_bound_deg = plan.bounds.joint_angle_deg;
  fr.leaf_angle_bound_deg = plan.bounds.leaf_angle_deg;
  fr.measured_at = plan.measured_at;
  // The motion's nodes are the source's skeleton; the file's are matched to them by name.
  fr.report = MeasureGltf(anim, gltf, plan.motion, plan.promised, plan.bounds);
  out->files.push_back(std::move(fr));
}

}  // namespace

VerifyOutcome Verify(const VerifyRequest& r) {
  VerifyOutcome out;
  try {
    CheckToleranceArgs(r.tolerance);
    if (IsGltfPath(r.keys) && (!r.html.empty() || r.bound))
      throw UsageError(std::string(r.bound ? "--bound" : "--html") +
                       " is for keyframe files (a glTF's channels are quaternions)");
    // A glTF source against FBX keys (keyfit fit IN.glb -o OUT.fbx): the source's animation as
    // the fit sampled it, at the FBX's frames.
    const bool gltf_fbx = IsGltfPath(r.source) && FormatOf(r.keys) == FileFormat::kFbx;
    if (!r.animation.empty() && !(IsGltfPath(r.source) && (IsGltfPath(r.keys) || gltf_fbx)))
      throw UsageError("--animation NAME is for a glTF verified against a glTF or an FBX");
    if (!r.tolerance.take.empty() && FormatOf(r.source) != FileFormat::kFbx &&
        FormatOf(r.keys) != FileFormat::kFbx)
      throw UsageError("--take " + r.tolerance.take +
                       " picks an FBX's take: neither file is an FBX");
    if (IsGltfPath(r.source) && !gltf_fbx) {
      if (!IsGltfPath(r.keys))
        throw UsageError(r.source +
                         ": a glTF is verified against a glTF (keyfit fits a glTF to "
                         "glTF)");
      GltfAgainstGltf(r, &out);
    } else {
      std::string input_note;
      ToleranceArgs tolerance = r.tolerance;
      SampledFile source, fbx;  // fbx: the keys, read first (their take and frame rate)
      Resample resample;        // the source between its frames, where it has curves there
      GltfScene scene;
      // Each FBX read from disk once, and parsed from those bytes at every frame time it is read
      // at.
      const std::shared_ptr<const std::string> source_bytes = FbxBytes(r.source);
      const std::shared_ptr<const std::string> keys_bytes = FbxBytes(r.keys);
      auto read_keys = [&](double frame_time_s) {
        return keys_bytes
                   ? ParseFbxInput(*keys_bytes, r.keys, frame_time_s, nullptr, r.tolerance.take)
                   : ReadInput(r.keys, frame_time_s, AsfOf(r), nullptr, r.tolerance.take);
      };
      if (gltf_fbx) {
        // The animation: --animation's, else the one named as the FBX's take, else the only one.
        fbx = read_keys(r.frame_time_s);
        scene = ReadGltf(r.source);
        const std::string& name = r.animation.empty() ? fbx.take : r.animation;
        std::size_t a = scene.animations.size();
        for (std::size_t i = 0; i < scene.animations.size(); ++i)
          if (scene.animations[i].name == name) a = i;
        if (a == scene.animations.size() && r.animation.empty() && scene.animations.size() == 1)
          a = 0;
        if (a == scene.animations.size())
          throw UsageError(r.source + " has no animation '" + name + "'" +
                           (r.animation.empty() ? " (the FBX's take): give --animation NAME" : ""));
        source = GltfAsSamples(scene, a, r.source, fbx.samples.frame_time_s, &input_note);
        resample = [&scene, a, &r](double frame_time_s) {
          return GltfAsSamples(scene, a, r.source, frame_time_s, nullptr).samples;
        };
        const std::string bounds = WithGltfDefaultBounds(source, &tolerance);
        if (!bounds.empty()) input_note += (input_note.empty() ? "" : "; ") + bounds;
      } else {
        source = source_bytes
                     ? ParseFbxInput(*source_bytes, r.source, r.frame_time_s, &input_note,
                                     r.tolerance.take)
                     : ReadInput(r.source, r.frame_time_s, AsfOf(r), &input_note, r.tolerance.take);
        resample = CurvesOf(source, source_bytes);
        RequireFrames(source, "verify against");
      }
      if (IsGltfPath(r.keys)) {
        GltfAgainstSamples(r, source, resample, input_note, &out);
      } else {
        KeyFile keys;
        bool sampled = false;  // KEYS is a sampled file
        // A sampled file (a baked BVH or CSV, another export of the motion; an FBX read at its
        // frames): its frames, each joint's triples made continuous and joined linearly, against
        // the source as it is, with rotations compared as rotations: the same motion written with
        // other Euler triples is the same motion.
        auto sampled_keys = [&](const SampledFile& other) {
          Samples frames = other.samples;
          if (!other.skeleton.empty()) ApplyEulerFilter(Rig(other.skeleton, frames.infos), &frames);
          PoseArray poses(frames.times_s, frames.channels());
          poses.values() = frames.values;
          keys.clip = ToKeyframes(poses, frames.infos);
          keys.source.skeleton = other.skeleton;
          keys.source.euler_filter = false;
          sampled = true;
        };
        SampledFile other;  // KEYS read at its frames, when it is a sampled file
        if (IsKeyFilePath(r.keys)) {
          keys = ReadKeyFile(r.keys);
        } else {
          other = gltf_fbx ? std::move(fbx) : read_keys(r.frame_time_s);
          StartWithSource(source, r.keys, &other, &input_note);
          sampled_keys(other);
        }
        // What the fit knew: the skeleton a CSV was fitted with, the unit it was given, whether
        // the Euler filter ran (then the channels are compared with the filtered source).
        if (source.skeleton.empty() && tolerance.skeleton.empty())
          source.skeleton = keys.source.skeleton;
        if (tolerance.units.empty()) tolerance.units = keys.source.length_unit;
        const PreparedFile source_prepared =
            PrepareFile(tolerance, source, keys.source.euler_filter);
        // FBX keys, whose curves a player evaluates between frames, measured there too, as a fit
        // to FBX is: the FBX read again at those times.
        std::size_t inside = 0;
        const PreparedFile prepared = FormatOf(r.keys) == FileFormat::kFbx
                                          ? BetweenFramesOf(source_prepared, resample, &inside)
                                          : source_prepared;
        if (inside > 0) {
          // At the source's frames, the FBX as read there (a curve that steps on a frame steps
          // at the same time in both readings); inside them, as read at the finer times.
          SampledFile between = read_keys(prepared.samples.frame_time_s);
          const Samples& at = other.samples;
          bool same_frames = at.frames() == source_prepared.samples.frames();
          for (std::size_t f = 0; same_frames && f < at.frames(); ++f)
            same_frames =
                std::fabs(at.times_s[f] - source_prepared.samples.times_s[f]) <= kSameTimeS;
          if (same_frames && !other.skeleton.empty())
            between.samples =
                BetweenFrames(Rig(other.skeleton, at.infos), at, inside, &between.samples);
          sampled_keys(between);
        }
        std::vector<double> tolerances;
        for (std::size_t c = 0; c < prepared.samples.channels(); ++c)
          tolerances.push_back(prepared.bounds.any()
                                   ? prepared.caps[c]
                                   : prepared.tolerance.For(prepared.samples.infos[c]));
        if (sampled && prepared.rig)
          keys.clip = AlignedToSource(keys.clip, keys.source.skeleton, prepared);
        FileReport fr = DescribeFile(r.source, "", source_prepared);
        fr.input_note = input_note;
        fr.report = MeasureAll(keys.clip, prepared, tolerances);
        CountFrames(prepared.samples, inside, &fr.report);
        if (inside > 0) fr.measured_at = MeasuredBetween(prepared.samples, inside, bool(resample));
        // An FBX's keys are its curves' (the channel's of the same name, or joint and DOF), not
        // one a frame as it was read; a frame's where no curve matches.
        if (inside > 0 || !other.curve_keys.empty())
          for (std::size_t s = 0; s < fr.report.channels.size(); ++s) {
            ChannelReport& c = fr.report.channels[s];
            c.keys = other.samples.frames();
            const ChannelInfo& want = prepared.samples.infos[s];
            for (std::size_t k = 0; k < other.curve_keys.size(); ++k) {
              const ChannelInfo& have = other.samples.infos[k];
              if (have.name == want.name ||
                  (have.joint == want.joint && have.dof == want.dof && want.dof != Dof::kOther)) {
                c.keys = std::max<std::size_t>(other.curve_keys[k], 1);
                break;
              }
            }
            c.spans = std::max<std::size_t>(1, c.keys - 1);
          }
        if (r.bound) AddLowerBounds(&fr.report, source_prepared.samples);
        if (!r.html.empty())
          WriteFileAtomically(r.html,
                              FormatHtmlReport(fr, source_prepared.samples, keys.clip, "verify"),
                              {r.source, r.keys});
        out.files.push_back(std::move(fr));
      }
    }
  } catch (const UsageError& e) {
    out.status = Status::kUsage;
    out.message = e.what();
    return out;
  } catch (const UnsupportedError& e) {
    out.status = Status::kUnsupported;
    out.message = e.what();
    return out;
  } catch (const InvalidArgument& e) {  // a channel the keys lack
    out.status = Status::kBadInput;
    out.message = r.keys + ": " + e.what();
    return out;
  } catch (const IoError& e) {
    out.status = Status::kBadInput;
    out.message = e.what();
    return out;
  } catch (const Error& e) {  // ParseError: it names the file
    out.status = Status::kBadInput;
    out.message = e.what();
    return out;
  }
  for (const FileReport& f : out.files)
    if (!f.report.within()) out.status = Status::kOutsideTolerance;
  return out;
}

}  // namespace keyfit
