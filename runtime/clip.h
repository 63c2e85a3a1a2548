// Clips: named channels with their metadata, in two layouts. An array of channels (keyframes:
// flexible, small) and an array of poses (dense samples: the fastest playback).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "runtime/channel.h"

namespace keyfit {

// Which degree of freedom a channel drives. (The words formats use for them live in io/.)
// kQuatW..kQuatZ are the four components of a joint's local rotation as a quaternion (glTF's
// form): unitless, the rotation is the normalized quaternion.
enum class Dof {
  kXPosition,
  kYPosition,
  kZPosition,
  kXRotation,
  kYRotation,
  kZRotation,
  kOther,
  kQuatW,
  kQuatX,
  kQuatY,
  kQuatZ,
  kXScale,  // a node's scale along its own axes (glTF's scale); unitless
  kYScale,
  kZScale,
};

inline bool IsRotation(Dof dof) noexcept {
  return dof == Dof::kXRotation || dof == Dof::kYRotation || dof == Dof::kZRotation;
}
// Axis 0 (X) to 2 (Z) of a scale DOF; -1 for any other.
inline int ScaleAxis(Dof dof) noexcept {
  return dof == Dof::kXScale ? 0 : dof == Dof::kYScale ? 1 : dof == Dof::kZScale ? 2 : -1;
}
// Component 0 (w) to 3 (z) of a quaternion DOF; -1 for any other.
inline int QuaternionComponent(Dof dof) noexcept {
  return dof == Dof::kQuatW   ? 0
         : dof == Dof::kQuatX ? 1
         : dof == Dof::kQuatY ? 2
         : dof == Dof::kQuatZ ? 3
                              : -1;
}

// A run of missing source samples (a marker out of sight): the times of its first and last
// missing sample. Keys may bridge it; nothing inside it is measured, and a bake writes it back
// as missing.
struct Gap {
  double from_s = 0, to_s = 0;
  bool Holds(double t) const noexcept { return t >= from_s && t <= to_s; }
};

// The gaps of n values in time order: runs of NaN (missing(i) true), with their times time(i).
template <typename Missing, typename Time>
std::vector<Gap> GapsOf(std::size_t n, Missing missing, Time time) {
  std::vector<Gap> gaps;
  for (std::size_t i = 0; i < n; ++i) {
    if (!missing(i)) continue;
    if (i > 0 && missing(i - 1))
      gaps.back().to_s = time(i);
    else
      gaps.push_back({time(i), time(i)});
  }
  return gaps;
}

struct ChannelInfo {
  ChannelInfo() = default;
  ChannelInfo(std::string name_, std::string joint_, Dof dof_ = Dof::kOther, std::string unit_ = "",
              std::vector<Gap> gaps_ = {})
      : name(std::move(name_)),
        joint(std::move(joint_)),
        dof(dof_),
        unit(std::move(unit_)),
        gaps(std::move(gaps_)) {}

  std::string name;   // "JOINT.CHANNEL" for BVH channels, e.g. "Hips.Zrotation"
  std::string joint;  // the joint it belongs to ("" when unknown)
  Dof dof = Dof::kOther;
  std::string unit;       // "deg" for angles, "units" (the file's length unit) otherwise
  std::vector<Gap> gaps;  // of the source, in time order; set by FitClip, kept by the key file

  // Whether t falls in one of the gaps (binary search).
  bool InGap(double t) const noexcept;

  bool is_rotation() const noexcept { return IsRotation(dof); }
  // An angle in degrees: compared modulo 360 and held to the rotation tolerance. A rotation DOF,
  // or any channel whose unit says degrees (a CSV column named "...rotation").
  bool is_angle() const noexcept { return is_rotation() || unit == "deg"; }
};

// One value per channel, in the clip's channel order.
struct Pose {
  std::vector<double> values;
};

// Dense samples: frames x channels, frame-major (one pose after another), each frame with its
// time. Copying a frame out is the fastest playback there is.
class PoseArray {
 public:
  PoseArray() = default;
  // Uniform times start_time_s + i * frame_time_s.
  PoseArray(std::size_t frames, std::size_t channels, double frame_time_s, double start_time_s = 0);
  // Any increasing times; frame_time_s() is then 0.
  PoseArray(std::vector<double> times_s, std::size_t channels);

  std::size_t frames() const noexcept { return times_s_.size(); }
  std::size_t channels() const noexcept { return channels_; }
  double frame_time_s() const noexcept { return frame_time_s_; }  // 0 when not uniform
  double FrameTime(std::size_t frame) const noexcept { return times_s_[frame]; }
  const std::vector<double>& times_s() const noexcept { return times_s_; }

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
  // Copies frame `frame` into out[0, size). False, writing nothing, when the frame does not exist
  // or size is not channels(). No allocation.
  bool CopyFrame(std::size_t frame, double* out, std::size_t size) const noexcept;

  std::vector<double>& values() noexcept { return values_; }
  const std::vector<double>& values() const noexcept { return values_; }

 private:
  std::size_t channels_ = 0;
  double frame_time_s_ = 0;
  std::vector<double> times_s_;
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

// A sampling context for one clip, in the manner of ozz-animation's and ACL's: the caller owns it,
// binds it to a clip that outlives it, and reuses it from frame to frame. It keeps, per channel, a
// cursor and (structure of arrays) the cubic of the span it is in; a frame is two passes: every
// channel's cubic and a "stale" mark in one loop the compiler vectorizes, then a refresh of the
// few channels whose span ended.
//
// Invalidation is explicit: after editing a channel of the bound clip (SetKeys,
// SetExtrapolation, assignment), call Invalidate(channel) (or Invalidate() for all); the sampler
// keeps no process-wide state to find out itself. A change in the number of channels needs Bind
// again; until then Evaluate refuses. Binding allocates; Evaluate never allocates or throws.
class ClipSampler {
 public:
  ClipSampler() = default;
  explicit ClipSampler(const Clip& clip) { Bind(clip); }
  explicit ClipSampler(const Clip&&) = delete;  // a temporary would not outlive the sampler

  void Bind(const Clip& clip);  // forgets everything about a previous clip
  void Bind(const Clip&&) = delete;
  void Unbind() noexcept;
  // Forgets the cached spans (Evaluate re-reads every channel); the binding stays.
  void Invalidate() noexcept;
  // Forgets one channel's cached span, after that channel was edited; false when there is no
  // such channel.
  bool Invalidate(std::size_t channel) noexcept;
  bool is_bound() const noexcept { return clip_ != nullptr; }
  bool is_bound_to(const Clip& clip) const noexcept { return clip_ == &clip; }
  std::size_t channels() const noexcept { return lo_.size(); }

  // Writes the bound clip at time t into out[0, size), identical value for value to
  // Channel::Evaluate. Returns false, writing nothing, when unbound, when size is not channels(),
  // or when the clip's channel count is no longer the one it was bound with.
  bool Evaluate(double t, double* out, std::size_t size) noexcept;

 private:
  double Refresh(std::size_t channel, double t) noexcept;  // updates the cached cubic
  void Forget(std::size_t channel) noexcept;

  const Clip* clip_ = nullptr;
  std::vector<ChannelCursor> cursors_;
  // The cached cubic of channel i gives it for lo_[i] <= t < hi_[i] (a constant for a held end
  // value); outside, Refresh decides.
  std::vector<double> lo_, hi_, t0_, inv_dt_, a_, b_, c_, d_;
  std::vector<std::uint64_t> stale_;
};

// Evaluates the clip at frame_count frames start_time_s + i * frame_time_s.
PoseArray Bake(const Clip& clip, double frame_time_s, std::size_t frame_count,
               double start_time_s = 0);
// Evaluates the clip at the given times (increasing; uniform or not).
PoseArray Bake(const Clip& clip, std::vector<double> times_s);

// The lossless way back from poses to channels: a key on every frame, linear in between; a
// missing value (NaN) gets no key and joins the channel's gaps (a channel with none: one key of
// 0). (The compact way is the fitter's.)
Clip ToKeyframes(const PoseArray& poses, const std::vector<ChannelInfo>& infos);

}  // namespace keyfit
