// The formats keyfit reads and writes, found from a path: one place that maps a path to its
// reader.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "convert/tolerances.h"
#include "io/sampled.h"

namespace keyfit {

// Reads a sampled input: BVH, CSV, C3D, FBX, or an AMC with the ASF `asf` (its skeleton; "" when
// none was given, which is a UsageError for an AMC). frame_time_s: as --frame-time or --fps set it
// (0: none given). Sets *note when it had to assume something (an AMC's 120 fps). A glTF is not
// samples (io/gltf.h reads it as a scene): UsageError. An FBX: its take `take` ("" for its only or
// active one; an unknown name is a UsageError listing the takes).
// Throws UnsupportedError ("PATH: unsupported: no frames: nothing to WHAT") where `file` has no
// frames: a BVH of "Frames: 0" is valid, a skeleton and no motion. `what`: "fit", "verify
// against".
void RequireFrames(const SampledFile& file, const std::string& what);
SampledFile ReadInput(const std::string& path, double frame_time_s, const std::string& asf,
                      std::string* note, const std::string& take = "");
// ReadInput of an FBX whose contents (`bytes`, of `path`) the caller has read: a caller that reads
// each of its takes in turn reads the file once.
SampledFile ParseFbxInput(std::string_view bytes, const std::string& path, double frame_time_s,
                          std::string* note, const std::string& take = "");

struct GltfScene;

// Animation `animation` of a glTF scene as samples on Euler channels, what FBX curves hold (a
// glTF fitted or verified against FBX): every node of the skeleton SkeletonOf makes is a joint
// with its rest scale, each rotating one Zrotation Xrotation Yrotation from its quaternions,
// sampled every frame_time_s from the animation's first key to its last; lengths in metres. A
// scale track that holds one value to 1e-6 (float32 noise: Blender exports one for every bone)
// is the node's scale; one that changes is unsupported (UnsupportedError, naming the animation
// and node), as is an animation that moves no node. Morph weights are left out, said in *note.
SampledFile GltfAsSamples(GltfScene scene, std::size_t animation, const std::string& path,
                          double frame_time_s, std::string* note);

// Without tolerance options (none of --world-tolerance, --rotation-tolerance, --position-
// tolerance, overrides, --rotation-error joint), a glTF refit's bounds for a glTF's samples
// (GltfAsSamples): t->world set to 0.1% of the extent of what the animation moves (the nodes
// whose channels change and those below them; 1 mm when that has none), the leaf angle 0.5
// degrees. Returns a note ("world bound ...") or "" when options were given.
std::string WithGltfDefaultBounds(const SampledFile& samples, ToleranceArgs* t);

// A file read again at a finer frame time: an FBX's take, from `bytes` (its contents as the caller
// read them) or else from its path again; empty for the other formats, whose samples are all there
// is.
Resample CurvesOf(const SampledFile& file, std::shared_ptr<const std::string> bytes = nullptr);
// An FBX's contents, for ParseFbxInput and CurvesOf; null for any other format.
std::shared_ptr<const std::string> FbxBytes(const std::string& path);

// An FBX's curves are evaluated between the frames too (the FBX SDK, a player at the display's
// rate): a skeleton's motion fitted to FBX, or verified against one, is measured at the source's
// frames and at PointsInsideFrames points inside every frame span, against the source there: its
// own curves where it has them (`resample`), else its frames slerped (fit/between_frames.h).
// *inside: the points inside each span (0 without a skeleton or with one frame: then `prepared`
// as it is).
PreparedFile BetweenFramesOf(const PreparedFile& prepared, const Resample& resample,
                             std::size_t* inside);

// Where BetweenFramesOf's samples are, as a report says them (FileReport::measured_at).
std::string MeasuredBetween(const Samples& s, std::size_t inside, bool curves);

}  // namespace keyfit
