#include "io/sampled.h"

#include <algorithm>
#include <cctype>

#include "io/bvh.h"
#include "io/csv.h"

namespace keyfit {

std::string Skeleton::RotationOrder(const Joint& joint) {
  std::string order;
  for (Dof d : joint.channels) {
    if (d == Dof::kXRotation) order += 'X';
    if (d == Dof::kYRotation) order += 'Y';
    if (d == Dof::kZRotation) order += 'Z';
  }
  return order;
}

std::vector<double> SampledClip::ChannelValues(std::size_t channel) const {
  std::vector<double> out(frames());
  const std::size_t n = channels();
  for (std::size_t f = 0; f < out.size(); ++f) out[f] = values[f * n + channel];
  return out;
}

bool HasExtension(const std::string& path, const std::string& extension) {
  if (path.size() < extension.size()) return false;
  std::string tail = path.substr(path.size() - extension.size());
  std::transform(tail.begin(), tail.end(), tail.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return tail == extension;
}

bool IsBvhPath(const std::string& path) { return HasExtension(path, ".bvh"); }

SampledClip ReadSampled(const std::string& path, double frame_time_s) {
  if (IsBvhPath(path)) return ReadBvh(path);
  return ReadCsv(path, frame_time_s);
}

}  // namespace keyfit
