// Clips: named channels with their metadata, in two layouts. An array of channels (keyframes:
// flexible, small) and an array of poses (dense samples: the fastest playback).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fit/channel.h"

namespace keyfit {

// Which degree of freedom a channel drives.
enum class Dof { kXPosition, kYPosition, kZPosition, kXRotation, kYRotation, kZRotation, kOther };

// The BVH channel keyword of a DOF ("Xposition" ... "Zrotation"; "other" for kOther).
std::string_view ToString(Dof dof) noexcept;
// Parses a BVH channel keyword, case-sensitively as BVH writes them; false when unknown.
bool ParseBvhDof(std::string_view keyword, Dof* dof) noexcept;
inline bool IsRotation(Dof dof) noexcept {
  return dof == Dof::kXRotation || dof == Dof::kYRotation || dof == Dof::kZRotation;
}

struct ChannelInfo {
  std::string name;   // "JOINT.CHANNEL" for BVH channels, e.g. "Hips.Zrotation"
  std::string joint;  // the joint it belongs to ("" when unknown)
  Dof dof = Dof::kOther;
  std::string unit;  // "deg" for rotations, "units" (the file's) otherwise

  bool is_rotation() const noexcept { return IsRotation(dof); }
};

// Metadata for a channel name alone (as CSV columns have): the joint is the part before the last
// '.', a name ending in "rotation" (any case) is a rotation in degrees, and a BVH channel keyword
// after the '.' gives the DOF.
ChannelInfo InfoFromName(std::string name);

// One value per channel, in the clip's channel order.
struct Pose {
  std::vector<double> values;
};

// Dense samples: frames x channels, frame-major (one pose after another), at uniform times
// start_time_s + i * frame_time_s. Copying a frame out is the fastest playback there is.
class PoseArray {
 public:
  PoseArray() = default;
  PoseArray(std::size_t frames, std::size_t channels, double frame_time_s, double start_time_s = 0);

  std::size_t frames() const noexcept { return frames_; }
  std::size_t channels() const noexcept { return channels_; }
  double frame_time_s() const noexcept { return frame_time_s_; }
  double start_time_s() const noexcept { return start_time_s_; }
  double FrameTime(std::size_t frame) const noexcept {
    return start_time_s_ + static_cast<double>(frame) * frame_time_s_;
  }

  double* Frame(std::size_t frame) noexcept { return values_.data() + frame * channels_; }
  const double* Frame(std::size_t frame) const noexcept {
    return values_.data() + frame * channels_;
  }
  double& at(std::size_t frame, std::size_t channel) noexcept {
    return values_[frame * channels_ + channel];
  }
  double at(std::size_t frame, std::size_t channel) const noexcept {
    return values_[frame * channels_ + channel];
  }
  // Copies frame `frame` into pose (resized by the caller to channels()); no allocation.
  void CopyFrame(std::size_t frame, Pose& pose) const noexcept;

  std::vector<double>& values() noexcept { return values_; }
  const std::vector<double>& values() const noexcept { return values_; }

 private:
  std::size_t frames_ = 0, channels_ = 0;
  double frame_time_s_ = 0, start_time_s_ = 0;
  std::vector<double> values_;
};

// An array of keyframe channels with their metadata.
struct Clip {
  std::vector<ChannelInfo> infos;
  std::vector<Channel> channels;

  std::size_t size() const noexcept { return channels.size(); }
  // One value per channel at time t into pose.values (resized to size()). Each channel finds its
  // span by binary search; for playback frame after frame, ClipSampler is faster.
  void Evaluate(double t, Pose& pose) const;
  double start_time_s() const noexcept;
  double end_time_s() const noexcept;
  std::size_t KeyCount() const noexcept;
};

// Caller-owned playback state for one clip: per channel a cursor and, structure of arrays, the
// cubic of the span it is in. A frame is two passes: every channel's cubic and a "stale" mark in
// one loop the compiler vectorizes, then a refresh of the few channels whose span ended.
// Reusing it between frames allocates nothing.
class ClipSampler {
 public:
  explicit ClipSampler(const Clip& clip);
  // Fills pose.values (resized to the clip's channel count on the first call) with the clip at t.
  // Identical, value for value, to Channel::Evaluate.
  void Evaluate(double t, Pose& pose) noexcept;
  void Evaluate(double t, double* values) noexcept;

 private:
  double Refresh(std::size_t channel, double t) noexcept;  // updates the cached cubic

  const Clip* clip_;
  std::vector<ChannelCursor> cursors_;
  // The cached cubic of channel i gives it for lo_[i] <= t < hi_[i] (a constant for a held end
  // value); outside, Refresh decides.
  std::vector<double> lo_, hi_, t0_, inv_dt_, a_, b_, c_, d_;
  std::vector<std::uint64_t> stale_;
};

// Evaluates the clip at frame_count frames start_time_s + i * frame_time_s.
PoseArray Bake(const Clip& clip, double frame_time_s, std::size_t frame_count,
               double start_time_s = 0);

// The lossless way back from poses to channels: a key on every frame, linear in between.
// (The compact way is the fitter's.)
Clip ToKeyframes(const PoseArray& poses, const std::vector<ChannelInfo>& infos);

}  // namespace keyfit
