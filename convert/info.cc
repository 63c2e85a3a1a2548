#include "convert/info.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <ostream>
#include <sstream>

#include "convert/formats.h"
#include "fit/units.h"
#include "io/asf.h"
#include "io/error.h"
#include "io/fbx.h"
#include "io/gltf.h"
#include "io/keyfile.h"
#include "io/sampled.h"
#include "io/text.h"

namespace keyfit {
namespace {

std::string_view FormatName(SampleFormat f) { return InfoOf(f).name; }

std::string Rate(double frame_time) {
  return frame_time > 0 ? fmt::format("{:g} s ({:.6g} fps)", frame_time, 1.0 / frame_time)
                        : std::string("not uniform");
}

void PrintSkeleton(std::ostream& out, const Skeleton& skeleton) {
  std::size_t joints = 0, end_sites = 0, roots = 0;
  std::map<std::string, std::size_t> orders;
  for (const Joint& j : skeleton.joints) {
    if (j.end_site) {
      ++end_sites;
      continue;
    }
    ++joints;
    if (j.parent < 0) ++roots;
    const std::string order = Skeleton::RotationOrder(j);
    if (!order.empty()) ++orders[order];
  }
  out << fmt::format("joints: {} ({} root{}, {} end site{})\n", joints, roots,
                     roots == 1 ? "" : "s", end_sites, end_sites == 1 ? "" : "s");
  std::string text;
  for (const auto& [order, count] : orders)
    text += fmt::format("{}{} ({} joint{})", text.empty() ? "" : ", ", order, count,
                        count == 1 ? "" : "s");
  out << "rotation orders: " << (text.empty() ? "none" : text) << "\n";
  const UnitGuess g = InferLengthUnit(skeleton);
  out << fmt::format("rest extent: {:.6g} units\n", g.extent);
  out << fmt::format(
      "length unit: {} ({}{})\n", ToString(g.unit),
      g.unit == LengthUnit::kUnknown ? "give --units m, cm, mm or in: " : "inferred: ", g.reason);
}

void PrintSampled(std::ostream& out, const SampledFile& file) {
  const Samples& s = file.samples;
  std::size_t rotations = 0;
  for (const ChannelInfo& i : s.infos) rotations += i.is_angle();
  out << "format: " << FormatName(file.format) << "\n";
  if (!file.skeleton.empty()) PrintSkeleton(out, file.skeleton);
  out << fmt::format("channels: {} ({} rotation, {} other)\n", s.channels(), rotations,
                     s.channels() - rotations);
  out << fmt::format("frames: {}\n", s.frames());
  if (!file.length_unit.empty()) out << "length unit: " << file.length_unit << " (the file's)\n";
  if (s.HasGaps()) {
    std::size_t missing = 0, channels = 0;
    for (std::size_t c = 0; c < s.channels(); ++c) {
      const std::size_t m = s.Missing(c);
      missing += m;
      channels += m > 0;
    }
    out << fmt::format("missing samples: {} in {} channels (gaps: fitted around, never measured)\n",
                       missing, channels);
  }
  out << "frame time: " << Rate(s.frame_time_s) << "\n";
  if (s.frames() > 0)
    out << fmt::format("time: {:g} to {:g} s ({:g} s)\n", s.times_s.front(), s.times_s.back(),
                       s.times_s.back() - s.times_s.front());
}

void PrintKeyFile(std::ostream& out, const KeyFile& f) {
  const SourceInfo& src = f.source;
  out << fmt::format("format: keyfit keyframe file, version {}\n", kKeyFileVersion);
  out << fmt::format("source: {} ({}), {} frames, frame time {}\n", src.file,
                     FormatName(src.format), src.frame_count, Rate(src.frame_time_s));
  if (!src.skeleton.empty()) PrintSkeleton(out, src.skeleton);
  if (!src.length_unit.empty()) out << "fitted with length unit: " << src.length_unit << "\n";
  if (src.euler_filter) {
    std::string joints;
    for (const std::string& j : src.euler_filtered_joints)
      joints += (joints.empty() ? "" : ", ") + j;
    out << fmt::format("Euler filter: on ({} joints with flipped triples{}{})\n",
                       src.euler_filtered_joints.size(), joints.empty() ? "" : ": ", joints);
  }
  std::size_t min_keys = f.clip.size() ? SIZE_MAX : 0, max_keys = 0;
  for (const Channel& c : f.clip.channels) {
    min_keys = std::min(min_keys, c.size());
    max_keys = std::max(max_keys, c.size());
  }
  out << fmt::format("channels: {}, keys: {} ({} to {} per channel)\n", f.clip.size(),
                     f.clip.KeyCount(), min_keys, max_keys);
  out << fmt::format("  {:<36} {:>6} {:>8}  {}\n", "channel", "keys", "unit", "extrapolation");
  for (std::size_t c = 0; c < f.clip.size(); ++c) {
    const Channel& ch = f.clip.channels[c];
    out << fmt::format("  {:<36} {:>6} {:>8}  {}/{}\n", f.clip.infos[c].name, ch.size(),
                       f.clip.infos[c].unit, ToString(ch.pre()), ToString(ch.post()));
  }
}

void PrintGltf(std::ostream& out, const GltfScene& scene) {
  std::size_t end_sites = 0, roots = 0, meshes = 0, morphs = 0, scaled = 0;
  for (const GltfNode& n : scene.nodes) {
    end_sites += n.end_site, roots += n.parent < 0, meshes += !n.mesh_bounds.empty();
    morphs += n.morph_targets > 0, scaled += n.scale != std::array<double, 3>{1, 1, 1};
  }
  out << "format: glTF 2.0\n";
  out << fmt::format(
      "nodes: {} ({} root{}, {} end site{}, {} with a mesh, {} with morph targets, "
      "{} scaled)\n",
      scene.nodes.size(), roots, roots == 1 ? "" : "s", end_sites, end_sites == 1 ? "" : "s",
      meshes, morphs, scaled);
  out << "length unit: m (glTF's)\n";
  out << fmt::format("animations: {}\n", scene.animations.size());
  for (std::size_t i = 0; i < scene.animations.size(); ++i) {
    const GltfAnimation& a = scene.animations[i];
    std::map<std::string, std::size_t> kinds;
    static const char* kPaths[] = {"translation", "rotation", "scale", "weights"};
    for (const GltfTrack& t : a.tracks) {
      const char* interpolation = t.interpolation == GltfInterpolation::kCubicSpline ? "CUBICSPLINE"
                                  : t.interpolation == GltfInterpolation::kLinear    ? "LINEAR"
                                                                                     : "STEP";
      ++kinds[fmt::format("{} {}", kPaths[static_cast<int>(t.path)], interpolation)];
    }
    std::string text;
    for (const auto& [kind, count] : kinds)
      text += fmt::format("{}{} {}", text.empty() ? "" : ", ", count, kind);
    if (a.passed_channels)
      text += fmt::format("{}{} of other targets", text.empty() ? "" : ", ", a.passed_channels);
    out << fmt::format("  [{}] '{}': {} tracks ({}), {} keys, {:g} to {:g} s, {} bytes\n", i,
                       a.name, a.tracks.size(), text.empty() ? "none" : text, a.KeyCount(),
                       a.StartTime(), a.EndTime(), a.animation_bytes);
    const GltfSourceInfo& s = a.source;
    if (a.keyfit_extras && !s.file.empty())
      out << fmt::format(
          "      source: {}, {} frames, frame time {}, length unit {} ({:g} m per unit)\n", s.file,
          s.frame_count, Rate(s.frame_time_s), s.length_unit.empty() ? "unknown" : s.length_unit,
          s.metres_per_unit);
  }
  for (const std::string& n : scene.notes) out << "note: " << n << "\n";
}

}  // namespace

InfoOutcome Info(const InfoRequest& r) {
  std::ostringstream out;
  try {
    if (!r.take.empty() && FormatOf(r.input) != FileFormat::kFbx)
      throw UsageError("--take " + r.take + " picks an FBX's take: this is not an FBX");
    if (IsKeyFilePath(r.input)) {
      PrintKeyFile(out, ReadKeyFile(r.input));
    } else if (IsGltfPath(r.input)) {
      PrintGltf(out, ReadGltf(r.input));
    } else if (IsAsfPath(r.input)) {
      const AsfSkeleton asf = ReadAsf(r.input);
      out << "format: ASF\n";
      PrintSkeleton(out, asf.skeleton);
      out << fmt::format("channels: {} (an AMC of this skeleton has these per frame)\n",
                         asf.channels.size());
    } else if (FormatOf(r.input) == FileFormat::kFbx) {
      const std::shared_ptr<const std::string> bytes = FbxBytes(r.input);  // read once
      const FbxInfo info = ParseFbxInfo(*bytes, r.input);
      out << fmt::format("format: FBX {}.{} {}\n", info.version / 1000, info.version / 100 % 10,
                         info.binary ? "binary" : "ASCII");
      out << fmt::format("unit: {} cm per unit (UnitScaleFactor); axes: {}\n",
                         detail::FormatShortest(info.unit_cm), info.axes);
      out << fmt::format("frame rate: {} fps ({})\nnodes: {}\ntakes: {}\n",
                         detail::FormatShortest(info.fps), info.fps_source, info.nodes,
                         info.takes.size());
      for (const FbxTakeInfo& t : info.takes)
        out << fmt::format("  '{}': {} s to {} s, {} frames\n", t.name,
                           detail::FormatShortest(t.start_s), detail::FormatShortest(t.stop_s),
                           t.frames);
      std::string note;
      try {
        PrintSampled(out, ParseFbxInput(*bytes, r.input, r.frame_time_s, &note, r.take));
      } catch (const NoAnimationError& e) {
        out << "animation: none (no animation: " << e.why() << ")\n";
      }
      if (!note.empty()) out << "note: " << note << "\n";
    } else {
      std::string note;
      PrintSampled(out, ReadInput(r.input, r.frame_time_s, r.skeleton, &note));
      if (!note.empty()) out << "note: " << note << "\n";
    }
  } catch (const UsageError& e) {
    return {Status::kUsage, "", r.input + ": " + e.what()};
  } catch (const UnsupportedError& e) {
    return {Status::kUnsupported, "", e.what()};
  } catch (const Error& e) {  // ParseError, IoError: they name the file
    return {Status::kBadInput, "", e.what()};
  }
  return {Status::kOk, out.str(), ""};
}

}  // namespace keyfit
