// ASF/AMC (Acclaim skeleton and motion, the CMU database's native format).
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "fit/skeleton.h"
#include "io/sampled.h"
#include "runtime/clip.h"

namespace keyfit {

// One ASF bone: it starts where its parent ends and runs `length` along `direction` (in the
// world frame of the rest pose). Its rotation is A M A^-1: A from `axis` (degrees about the axes
// of `axis_order`, the first applied first), M from its AMC values (dofs, the first applied
// first).
struct AsfBone {
  std::string name;
  std::array<double, 3> direction{0, 0, 0};
  double length = 0;
  std::array<double, 3> axis_deg{0, 0, 0};
  std::string axis_order = "XYZ";
  std::vector<Dof> dofs;  // rotations and translations, in the ASF's order
  int parent = -1;        // index into bones; -1: the root
};

struct AsfSkeleton {
  std::string path;
  double length_multiplier = 1;  // `:units length`, as written
  bool radians = false;          // `:units angle rad`
  std::vector<Dof> root_order;   // `:root order`, e.g. TX TY TZ RX RY RZ
  std::string root_axis_order = "XYZ";
  std::array<double, 3> root_position{0, 0, 0}, root_orientation_deg{0, 0, 0};
  std::vector<AsfBone> bones;  // in :bonedata order
  // The same as joints: the root, then one joint per bone (at the bone's start, parents first)
  // and an End Site at the end of each bone without children.
  Skeleton skeleton;
  std::vector<ChannelInfo> channels;  // "root.tx", ..., "BONE.rx" in ASF order: the AMC's
};

// Throws ParseError ("path:line:column: ...") for malformed input, IoError when unreadable.
AsfSkeleton ReadAsf(const std::string& path);
AsfSkeleton ParseAsf(std::string_view text, const std::string& path);

// An AMC of `asf`'s skeleton. The AMC stores no frame rate: frame_time_s (> 0) gives it.
SampledFile ReadAmc(const std::string& path, const AsfSkeleton& asf, double frame_time_s);
SampledFile ParseAmc(std::string_view text, const std::string& path, const AsfSkeleton& asf,
                     double frame_time_s);

// Writing back a skeleton that ParseAsf built (a root, a joint with its axis frame at the start of
// each bone, End Sites at the leaves): the ASF, and an AMC of channels named BONE.rx etc. (values
// frames x infos, rounded to 6 decimals). Throws InvalidArgument for a skeleton that is not of
// that shape (a BVH's, say), or a DOF with no channel.
std::string FormatAsf(const Skeleton& skeleton);
std::string FormatAmc(const Skeleton& skeleton, const std::vector<ChannelInfo>& infos,
                      const double* values, std::size_t frames, const std::string& asf_name);

}  // namespace keyfit
