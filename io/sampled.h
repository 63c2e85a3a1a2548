// Sampled DOF data as read from BVH or CSV: one value per channel per frame.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "fit/clip.h"

namespace keyfit {

// A BVH joint or End Site, in file order (parents before children, depth first).
struct Joint {
  std::string name;  // "End Site" for end sites
  int parent = -1;   // index into Skeleton::joints; -1 for a ROOT
  std::array<double, 3> offset{0, 0, 0};
  std::vector<Dof> channels;  // in the order CHANNELS lists them
  bool end_site = false;
};

struct Skeleton {
  std::vector<Joint> joints;
  bool empty() const noexcept { return joints.empty(); }
  // The rotation order of a joint as its rotation channels appear, e.g. "ZXY" ("" if none).
  static std::string RotationOrder(const Joint& joint);
};

enum class SampleFormat { kBvh, kCsv };

struct SampledClip {
  std::string path;  // where it was read from
  SampleFormat format = SampleFormat::kBvh;
  std::vector<ChannelInfo> infos;
  std::vector<double> times_s;  // one per frame, strictly increasing
  double frame_time_s = 0;      // as written in the file; 0 when the sample times are not uniform
  std::vector<double> values;   // frame-major: values[frame * channels() + channel]
  Skeleton skeleton;            // BVH only

  std::size_t frames() const noexcept { return times_s.size(); }
  std::size_t channels() const noexcept { return infos.size(); }
  double at(std::size_t frame, std::size_t channel) const noexcept {
    return values[frame * infos.size() + channel];
  }
  // The samples of one channel, in frame order.
  std::vector<double> ChannelValues(std::size_t channel) const;
};

// Reads a BVH (".bvh", any case) or CSV (anything else) file. frame_time_s is used for a CSV
// with no time column (0: none given).
SampledClip ReadSampled(const std::string& path, double frame_time_s = 0);
bool IsBvhPath(const std::string& path);
// Whether `path` ends in `extension` (".bvh"), ignoring case.
bool HasExtension(const std::string& path, const std::string& extension);

}  // namespace keyfit
