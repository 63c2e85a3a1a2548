// glTF 2.0: a scene's node animations, read from any glTF and written back with only those
// animations replaced (everything else passes through as JSON and bytes), or written new for a
// skeleton (one node per joint and End Site, a skin over them, one animation). Curves are
// evaluated exactly as the specification's Appendix C says: STEP, LINEAR (slerp for rotations) and
// CUBICSPLINE (a Hermite curve: in-tangent, value, out-tangent per key, tangents per second).
// Lengths are what the file holds: glTF's metres.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fit/skeleton.h"
#include "io/formats.h"
#include "runtime/clip.h"

namespace keyfit {

namespace detail {
struct GltfDocument;
}

enum class GltfInterpolation { kStep, kLinear, kCubicSpline };
enum class GltfPath { kTranslation, kRotation, kScale, kWeights };

// One animation channel with its sampler: key times in seconds and, per key, the output's
// components (translation and scale x y z; rotation x y z w, glTF's order; weights one per morph
// target). A CUBICSPLINE key has three elements, in-tangent, value, out-tangent, each a full set
// of components (tangents per second).
struct GltfTrack {
  std::size_t node = 0;  // index into GltfScene::nodes
  GltfPath path = GltfPath::kRotation;
  GltfInterpolation interpolation = GltfInterpolation::kCubicSpline;
  std::size_t width = 0;  // components per element: 3, 4, or (weights) the morph target count
  std::vector<double> times;
  std::vector<double> values;
  // Written as normalized int16 (rotations and morph weights, as the core spec allows: where
  // NormalizedHolds, and a rotation not through a meshopt filter, weights not meshopt at all):
  // RoundToFloat rounds the values to what the file then holds.
  bool quantized = false;
  // With quantized, and not meshopt: normalized int8 (steps of 1/127) in place of int16.
  bool int8 = false;
  // Written with EXT_meshopt_compression (meshoptimizer's vertex codec; TrackBytes counts the
  // compressed bytes). With filter_bits > 0 the values go through a lossy filter first: a quantized
  // rotation through the QUATERNION filter with that many bits (4 to 16), floats through the
  // EXPONENTIAL filter with that many mantissa bits (1 to 23). RoundToFloat rounds the values to
  // what the filter's decoder gives and keeps the filter's words in `filtered`, which the writer
  // writes (cleared: computed again from the values).
  bool meshopt = false;
  int filter_bits = 0;
  std::string filtered;

  std::size_t components() const noexcept {
    return width ? width : path == GltfPath::kRotation ? 4 : 3;
  }
  std::size_t elements() const noexcept {
    return interpolation == GltfInterpolation::kCubicSpline ? 3 : 1;
  }
  std::size_t keys() const noexcept { return times.size(); }
  // The sampler at time t per Appendix C (times before the first key or after the last clamp to
  // it; rotations normalized after interpolation) into out[0, components()).
  void Evaluate(double t, double* out) const noexcept;
  // The same, the span found from *cursor on (a key index, 0 to start): sampling at times in
  // order walks forward in place of a binary search each time; any time gives the same values.
  void Evaluate(double t, double* out, std::size_t* cursor) const noexcept;
};

// The bytes of a track's accessors as WriteGltf writes them alone: times (float) and values
// (float, or int16 or int8 padded to 4 bytes; a one-key track its value alone), compressed for a
// meshopt track.
std::size_t TrackBytes(const GltfTrack& track);
// The bytes of an animation's accessors as WriteGltf writes them: each track's values, and one
// time accessor for every set of equal key times (compared as float32). The one count: the
// writer's animation_bytes, the fit's choices and the dense comparison agree with it.
std::size_t AnimationBytes(const std::vector<GltfTrack>& tracks);

// A node of the scene, parents before children: its rest transform (what no animation drives).
struct GltfNode {
  std::string name;
  int parent = -1;
  std::array<double, 3> translation{0, 0, 0};
  std::array<double, 4> rotation{0, 0, 0, 1};  // x y z w
  std::array<double, 3> scale{1, 1, 1};
  bool end_site = false;  // a leaf that keyfit wrote for a BVH End Site
  int gltf_index = -1;    // the node's index in the file it was read from
  // The node's mesh: its morph target count (0: none or no mesh), default weights and the
  // bounds of its first POSITION attributes in the node's space (min x y z, max x y z; empty when
  // it has no mesh).
  std::size_t morph_targets = 0;
  std::vector<double> weights;
  std::vector<double> mesh_bounds;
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

// One animation: its tracks (rotation, translation, scale and weights of nodes).
struct GltfAnimation {
  std::string name;
  std::vector<GltfTrack> tracks;
  GltfSourceInfo source;
  bool keyfit_extras = false;       // the file's animation has keyfit's extras (source)
  std::size_t animation_bytes = 0;  // of the tracks' accessors, as read or written
  std::size_t passed_channels = 0;  // channels that pass through as they are (other targets)
  std::string note;                 // what a fit had to decide (not written to the file)
  // Written back as the original file has it (WriteGltf with an original), tracks unchanged.
  bool pass_through = false;

  std::size_t KeyCount() const noexcept;
  double StartTime() const noexcept;  // of its first key; 0 when it has none
  double EndTime() const noexcept;    // of its last key
};

struct GltfScene {
  std::vector<GltfNode> nodes;
  std::vector<GltfAnimation> animations;
  // The whole file as read (ReadGltf). When set, WriteGltf writes it back with its animations'
  // node channels replaced by `animations` (in order): nodes, meshes, skins, materials, images,
  // extensions and other channels pass through, and what only the replaced channels used is
  // dropped.
  std::shared_ptr<const detail::GltfDocument> original;
  // The source is Z-up (--up z): written under a node "keyfit_up" that turns Z-up into glTF's
  // Y-up (-90 degrees about X), which ReadGltf leaves out again (the joints' own values are the
  // source's).
  bool z_up = false;
  std::vector<std::string> notes;  // what reading passed over (pointer channels, ...)

  std::size_t KeyCount() const noexcept;
  // The index of the animation named `name`; animations.size() when none is.
  std::size_t FindAnimation(const std::string& name) const noexcept;
};

// The skeleton and clip of a motion with quaternion rotations (fit/kinematics.h's
// ToQuaternionSkeleton) as glTF: one node per joint, a track per joint with position channels
// (translation; missing axes from the OFFSET) and per joint with quaternion channels (rotation).
// Lengths are multiplied by metres_per_unit. CUBICSPLINE keys reproduce the channels exactly at
// every time in sample_times (in doubles; the file rounds to float32): a value jump between two
// samples becomes an extra key at the sample before it. LINEAR and STEP take the key values.
// Throws InvalidArgument when the channels do not match the skeleton.
GltfScene ToGltf(const Skeleton& skeleton, const Clip& clip,
                 const std::vector<double>& sample_times, GltfInterpolation interpolation,
                 double metres_per_unit);

// The nodes of a skeleton: one per joint and End Site ("PARENT/End Site"), offsets times
// metres_per_unit, as ToGltf writes them.
std::vector<GltfNode> GltfNodesOf(const Skeleton& skeleton, double metres_per_unit);

// The tracks of `clip` for the joints of `skeleton` (SkeletonOf's, or ToGltf's): one per node and
// path whose channels the clip has, joint j on node node_of[j] (or j when node_of is empty),
// positions scaled by metres_per_unit; as ToGltf fills them.
std::vector<GltfTrack> TracksOf(const Skeleton& skeleton, const Clip& clip,
                                const std::vector<double>& sample_times,
                                GltfInterpolation interpolation, double metres_per_unit,
                                const std::vector<std::size_t>& node_of = {});

// Whether a track's tangents (CUBICSPLINE; true for any other) are all within -1 to 1 per second:
// what a normalized int16 accessor holds.
bool Int16Tangents(const GltfTrack& track);
// Whether a normalized accessor holds the track's outputs: a rotation whose tangents it holds
// (Int16Tangents), or morph weights all within -1 to 1 (tangents too); never a translation or
// scale, which the core spec keeps float.
bool NormalizedHolds(const GltfTrack& track);
// Every value rounded to float32 (to int16 / 32767 where quantized, int8 / 127 where int8; through
// the filter of a meshopt track with filter_bits), as the file holds it. Throws InvalidArgument
// when two key times of a track become equal; a quantized track is neither a rotation nor morph
// weights, or is one a normalized accessor cannot hold (!NormalizedHolds), a CUBICSPLINE rotation
// through the QUATERNION filter or meshopt weights; an int8 one is not quantized or is meshopt; or
// filter_bits is out of its filter's range.
void RoundToFloat(GltfScene* scene);
void RoundToFloat(std::vector<GltfTrack>* tracks, const std::vector<GltfNode>& nodes);

// The names keyfit gives the scene's nodes as joints: their own, "node7" for none, "NAME#7" for
// the second and later of a name (7: the node's index in the file); "End Site" for end sites.
std::vector<std::string> JointNames(const GltfScene& scene);

// The skeleton of the scene as keyfit's model, every node a joint (rest translation, rotation and
// scale; offsets in the source's units: metres / metres_per_unit), with DOFs where `animation`'s
// tracks drive them: positions (translation), quaternion (rotation), scale; and its channel list,
// which also holds each weights track's morph weights (Dof::kOther, joint "NODE.weights", named
// "NODE.weights[k]"). With `corners`, each node with a mesh gets eight End Sites at the corners
// of its mesh's bounds (named "corner k", End Sites of the node), so that distances see a rigid
// mesh turn. With `every_path`, every node has every DOF (translation, rotation, scale, and its
// morph weights), animated or not: the whole state a player poses.
Skeleton SkeletonOf(const GltfScene& scene, const GltfAnimation& animation,
                    std::vector<ChannelInfo>* infos, bool corners = false, bool every_path = false);

// The animation evaluated at each time: frames x infos.size() values in SkeletonOf's channel
// order and units (with `every_path`, a path no track drives holds the node's rest value). Each
// rotation's sign follows the previous time's (so that every component is a continuous curve;
// the rotation is the same).
// `cache`, when given, keeps each track's samples for the next call at the same times, which
// takes them again for a track whose curve is the same (the rounds of a fit change some tracks
// and keep the others): the same values, only faster.
struct GltfSampleCache;
std::vector<double> SampleGltf(const GltfScene& scene, const GltfAnimation& animation,
                               const std::vector<double>& times, bool every_path = false,
                               GltfSampleCache* cache = nullptr);
// The same into `out` (resized: a buffer kept from call to call is not allocated again).
void SampleGltf(const GltfScene& scene, const GltfAnimation& animation,
                const std::vector<double>& times, bool every_path, GltfSampleCache* cache,
                std::vector<double>* out);
struct GltfSampleCache {
  struct Entry {
    GltfTrack track;              // as sampled
    std::vector<double> columns;  // times x its components, as SampleGltf gives them
    std::size_t column = std::numeric_limits<std::size_t>::max();  // its first, in `out`
  };
  std::vector<double> times;  // what the entries were sampled at, and with
  double metres_per_unit = 0;
  std::map<std::pair<std::size_t, GltfPath>, Entry> entries;  // by node and path
  // False: the entries keep each track as sampled and where it went, not its samples, which are
  // taken from `out` itself: a buffer the last call filled, with the same tracks' columns, not
  // changed since (a fit's rounds, each into the buffer of the last: no memory of the cache's
  // own). A buffer of another size, or a track whose column moved, is sampled again.
  bool columns = true;
};

// The times at which a fit of `animation` is measured: every key of every track, 3 points inside
// every span (at a quarter, half and three quarters), and every 1/120 s from 0 that falls in the
// animation's range, merged where closer than a microsecond (a key wins). Throws UnsupportedError
// ("animation 'NAME': unsupported: ...") for keys spanning more than kMaxMeasureTimes / 120 s
// (about 9.7 hours), before the points every 1/120 s are made.
inline constexpr std::size_t kMaxMeasureTimes = std::size_t{1} << 22;
std::vector<double> MeasureTimes(const GltfAnimation& animation);

struct GltfWriteOptions {
  bool binary = true;     // .glb; otherwise .gltf with its buffer in a .bin beside it
  bool embedded = false;  // .gltf only: the buffer as a data: URI inside it
};

// Writes `scene` (rounded to float32) to `path`. Atomic (with the .bin of a .gltf: both or
// neither), and `check` runs first on the scene read back from the exact bytes to be written: if
// it throws, nothing is written. Refuses to replace any of `inputs`. Throws IoError; fills each
// animation's animation_bytes. Sets *notes (when not null) to what the writer had to decide.
void WriteGltf(const std::string& path, GltfScene* scene, const GltfWriteOptions& options,
               const std::vector<std::string>& inputs = {},
               const std::function<void(const GltfScene& as_read)>& check = {},
               std::vector<std::string>* notes = nullptr);

// Reads a .glb or .gltf: every node (the hierarchy of all scenes; a matrix decomposed into
// translation, rotation and scale) and every animation's translation, rotation, scale and weights
// channels (LINEAR, STEP, CUBICSPLINE; float or normalized integer outputs; sparse accessors).
// Throws ParseError "path: where: what" for anything malformed (a truncated .glb, a missing
// buffer, an accessor out of range, times not increasing, a wrong component type), and
// UnsupportedError "path: where: unsupported: what" for a valid file keyfit cannot carry.
GltfScene ReadGltf(const std::string& path);
// The same from bytes in memory (`path` names them in errors); external buffers resolve to
// nothing, which is an error.
GltfScene ParseGltf(const std::string& bytes, const std::string& path);

}  // namespace keyfit
