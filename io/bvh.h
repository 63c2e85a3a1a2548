// BVH (Biovision Hierarchy) reading and writing.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "io/sampled.h"

namespace keyfit {

// The BVH channel keyword of a DOF ("Xposition" ... "Zrotation"; "other" for Dof::kOther).
std::string_view BvhChannelName(Dof dof) noexcept;
// Parses a BVH channel keyword, case-sensitively as BVH writes them; false when unknown.
bool ParseBvhDof(std::string_view keyword, Dof* dof) noexcept;

// Limits that keep a hostile file from exhausting the stack or memory.
struct BvhLimits {
  std::size_t max_depth = 512;  // joints nested deeper than this are an error
};

// Throws ParseError ("path:line:column: message") for malformed input, IoError when unreadable.
SampledFile ReadBvh(const std::string& path);
SampledFile ParseBvh(std::string_view text, const std::string& path, BvhLimits limits = {});

// The hierarchy exactly as read (names, order, offsets, channel order) and the frames. Offsets
// and the frame time are written in shortest round-trip form (read back identical); frame values
// rounded to 6 decimals, so writing then reading changes none by more than 5e-7.
std::string FormatBvh(const Skeleton& skeleton, double frame_time_s, const double* values,
                      std::size_t frames);
void WriteBvh(const std::string& path, const Skeleton& skeleton, double frame_time_s,
              const double* values, std::size_t frames, const std::vector<std::string>& inputs);

// The channel metadata a skeleton implies: "JOINT.CHANNEL" names in file order.
std::vector<ChannelInfo> BvhChannelInfos(const Skeleton& skeleton);

}  // namespace keyfit
