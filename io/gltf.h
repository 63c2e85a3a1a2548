// glTF 2.0: a skeleton's node animation, written and read with tinygltf, and evaluated exactly as
// the specification's Appendix C says. keyfit writes one node per joint and End Site, a skin over
// them (so that importers build an armature) and one animation whose samplers are the fitted
// curves: CUBICSPLINE (a Hermite curve: in-tangent, value, out-tangent per key, tangents per
// second) or LINEAR (slerp for rotations). Lengths in the file are metres.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fit/clip.h"
#include "fit/skeleton.h"

namespace tinygltf {
class Model;
}

namespace keyfit {

enum class GltfInterpolation { kStep, kLinear, kCubicSpline };
enum class GltfPath { kTranslation, kRotation };

// One animation channel with its sampler: key times in seconds and, per key, the output's
// components (translation x y z; rotation x y z w, glTF's order). A CUBICSPLINE key has three
// elements, in-tangent, value, out-tangent, each a full set of components (tangents per second).
struct GltfTrack {
  std::size_t node = 0;  // index into GltfAnimation::nodes
  GltfPath path = GltfPath::kRotation;
  GltfInterpolation interpolation = GltfInterpolation::kCubicSpline;
  std::vector<double> times;
  std::vector<double> values;
  // Written as normalized int16 (rotations of LINEAR and STEP samplers only, as the core spec
  // allows): RoundToFloat rounds the values to what the file then holds.
  bool quantized = false;

  std::size_t components() const noexcept { return path == GltfPath::kRotation ? 4 : 3; }
  std::size_t elements() const noexcept {
    return interpolation == GltfInterpolation::kCubicSpline ? 3 : 1;
  }
  std::size_t keys() const noexcept { return times.size(); }
  // The sampler at time t per Appendix C (times before the first key or after the last clamp to
  // it; rotations normalized after interpolation) into out[0, components()).
  void Evaluate(double t, double* out) const noexcept;
};

// A node of the skeleton, parents before children. Rest transform in metres.
struct GltfNode {
  std::string name;
  int parent = -1;
  std::array<double, 3> translation{0, 0, 0};
  std::array<double, 4> rotation{0, 0, 0, 1};  // x y z w
  bool end_site = false;                       // a leaf that keyfit wrote for a BVH End Site
  int gltf_index = -1;                         // the node's index in the file it was read from
};

// What keyfit records about the source in the animation's extras (absent in other files).
struct GltfSourceInfo {
  std::string file;
  double frame_time_s = 0;  // 0: unknown
  std::size_t frame_count = 0;
  double start_time_s = 0;
  std::string length_unit;     // the source's, "" when unknown
  double metres_per_unit = 1;  // what the source's lengths were multiplied by
};

struct GltfAnimation {
  std::vector<GltfNode> nodes;
  std::vector<GltfTrack> tracks;
  GltfSourceInfo source;
  std::size_t animation_bytes = 0;  // of the animation's accessors, as read or written
  // The whole file as read (ReadGltf). When set, WriteGltf writes it back with the first
  // animation's rotation and translation channels replaced by `tracks` (the nodes by gltf_index):
  // scenes, nodes, meshes, skins, materials and other channels pass through untouched, and the
  // data of the replaced channels is dropped.
  std::shared_ptr<const tinygltf::Model> original;
  std::string note;  // what a fit had to decide (not written to the file)
  // The source is Z-up (--up z): written under a node "keyfit_up" that turns Z-up into glTF's
  // Y-up (-90 degrees about X), which ReadGltf leaves out again (the joints' own values are the
  // source's).
  bool z_up = false;

  std::size_t KeyCount() const noexcept;
};

// The skeleton and clip of a motion with quaternion rotations (fit/kinematics.h's
// ToQuaternionSkeleton) as glTF: one node per joint, a track per joint with position channels
// (translation; missing axes from the OFFSET) and per joint with quaternion channels (rotation).
// Lengths are multiplied by metres_per_unit. CUBICSPLINE keys reproduce the channels exactly at
// every time in sample_times (in doubles; the file rounds to float32): a value jump between two
// samples becomes an extra key at the sample before it. LINEAR and STEP take the key values.
// Throws InvalidArgument when the channels do not match the skeleton.
GltfAnimation ToGltf(const Skeleton& skeleton, const Clip& clip,
                     const std::vector<double>& sample_times, GltfInterpolation interpolation,
                     double metres_per_unit);

// Every value rounded to float32 (to int16 / 32767 where quantized), as the file holds it. Throws
// InvalidArgument when two key times of a track become equal, or a quantized track is not a
// LINEAR or STEP rotation.
void RoundToFloat(GltfAnimation* animation);

// The skeleton of an animation as keyfit's model (quaternion and position DOFs where tracks
// drive them, offsets in the source's units: metres / metres_per_unit), and its channel list.
Skeleton SkeletonOf(const GltfAnimation& animation, std::vector<ChannelInfo>* infos);

// The animation evaluated at each time: frames x infos.size() values in SkeletonOf's channel
// order and units.
std::vector<double> SampleGltf(const GltfAnimation& animation, const std::vector<double>& times);

struct GltfWriteOptions {
  bool binary = true;     // .glb; otherwise .gltf with its buffer in a .bin beside it
  bool embedded = false;  // .gltf only: the buffer as a data: URI inside it
};

// Writes `animation` (rounded to float32) to `path`: nodes, a skin with inverse bind matrices, the
// animation with keyfit's extras. Atomic, and `check` runs first on the animation read back from
// the exact bytes to be written (with the .bin of a .gltf): if it throws, nothing is written.
// Refuses to replace any of `inputs`. Throws IoError; fills animation->animation_bytes.
void WriteGltf(const std::string& path, GltfAnimation* animation, const GltfWriteOptions& options,
               const std::vector<std::string>& inputs = {},
               const std::function<void(const GltfAnimation& as_read)>& check = {});

// Reads a .glb or .gltf: the default scene's node hierarchy and the first animation's rotation
// and translation channels (LINEAR, STEP, CUBICSPLINE; float or normalized integer outputs).
// Throws ParseError "path: where: what" for anything malformed (a truncated .glb, a missing
// buffer, an accessor out of range, times not increasing, a wrong component type).
GltfAnimation ReadGltf(const std::string& path);
// The same from bytes in memory (`path` names them in errors); external buffers resolve to
// nothing, which is an error.
GltfAnimation ParseGltf(const std::string& bytes, const std::string& path);

bool IsGltfPath(const std::string& path);  // ends in .gltf or .glb, any case

}  // namespace keyfit
