// The playback form of a clip: every span of every channel in one array, in the order playback
// needs them, and a sampling context that reads it front to back. The lecture's trade-off between
// poses and channels, made nearly even: see docs/performance.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "runtime/channel.h"
#include "runtime/clip.h"

namespace keyfit {

// Built once from a clip, then immutable. Each channel becomes a run of records, one per span plus
// one for each extrapolated end, each valid from its start time until the channel's next record
// starts; all records are sorted by start time, then channel. A record holds what evaluation needs
// in one cache line: the cubic of the span in u = (t - t0) * inv_dt (a constant or a line for a
// held or linear end). Cycling and bouncing ends are records that hand the channel to
// Channel::Evaluate.
class PlaybackClip {
 public:
  PlaybackClip() = default;
  explicit PlaybackClip(const Clip& clip);

  std::size_t channels() const noexcept {
    return channel_begin_.empty() ? 0 : channel_begin_.size() - 1;
  }
  std::size_t records() const noexcept { return records_.size(); }

  // Whether every record's numbers fit a float (what PlaybackPrecision::kFloat needs).
  bool float_ok() const noexcept { return float_ok_; }

  // The float32 path's copy of a record (half its size; its start is in starts_). The channel's
  // top bit (kFlip) says that loading it changes whether the channel falls back, against the
  // channel's record before it (what forward playback has loaded).
  // Its cubic is in s = t - t0 seconds (the record's a, b, c times inv_dt^3, ^2, ^1): one
  // multiply and one stream fewer.
  struct alignas(32) FloatRecord {
    double t0;
    float a, b, c, d;
    std::uint32_t channel;
  };
  static constexpr std::uint32_t kFlip = 1u << 31;

  struct alignas(64) Record {
    double start;  // the record applies from this time (-inf for the part before the first key)
    double t0, inv_dt, a, b, c, d;
    std::uint32_t channel;
    std::uint32_t fallback;  // 1: evaluate the channel with Channel::Evaluate
  };

 private:
  friend class PlaybackContext;
  std::vector<Record> records_;
  std::vector<double> starts_;              // records_[i].start, contiguous for the forward loop
  std::vector<FloatRecord> float_records_;  // when float_ok_
  // Per channel, the indices of its records in start order (channel c: [begin[c], begin[c+1])).
  std::vector<std::uint32_t> channel_records_;
  std::vector<std::size_t> channel_begin_;
  // Channels that may fall back, by channel (-1: never), into fallback_channels_.
  std::vector<int> fallback_index_;
  std::vector<Channel> fallback_channels_;
  bool float_ok_ = true;
};

// How a PlaybackContext computes: kExact, in double, equal to Channel::Evaluate bit for bit; or
// kFloat, the state and the cubics in float32 (times relative to a base that follows playback,
// rebased every second), for engines that keep float poses: about 1.4 times faster (measured on
// the benchmark's clip), within the bound FloatPlaybackBound gives (a few times 2^-24 of the
// values' magnitude).
enum class PlaybackPrecision { kExact, kFloat };

// A sampling context for a PlaybackClip, in the manner of ozz-animation's: the caller owns it,
// binds it to a playback clip that outlives it, and reuses it frame after frame. Forward playback
// reads records strictly in memory order: each frame copies the records whose start has come into
// their channels' slots of a structure-of-arrays state, then evaluates every channel in one
// branch-free loop the compiler vectorizes. Going backwards, each channel steps back through its
// own records; the first frame (or Seek) positions by binary search. Exact: every value equals
// Channel::Evaluate bit for bit (no FMA), or with PlaybackPrecision::kFloat in float32.
class PlaybackContext {
 public:
  PlaybackContext() = default;
  explicit PlaybackContext(const PlaybackClip& clip) { Bind(clip); }
  explicit PlaybackContext(const PlaybackClip&&) = delete;

  PlaybackContext(const PlaybackClip& clip, PlaybackPrecision precision) { Bind(clip, precision); }
  PlaybackContext(const PlaybackClip&&, PlaybackPrecision) = delete;

  // Allocates the state. kFloat on a clip whose numbers do not fit a float (float_ok() false)
  // plays exactly instead: precision() says which.
  void Bind(const PlaybackClip& clip, PlaybackPrecision precision = PlaybackPrecision::kExact);
  void Bind(const PlaybackClip&&, PlaybackPrecision = PlaybackPrecision::kExact) = delete;
  PlaybackPrecision precision() const noexcept { return precision_; }
  void Unbind() noexcept;
  bool is_bound_to(const PlaybackClip& clip) const noexcept { return clip_ == &clip; }
  std::size_t channels() const noexcept { return fallback_.size(); }

  // Writes the clip at time t into out[0, size). False, writing nothing, when unbound or size is
  // not channels(). No allocation, no exception.
  bool Evaluate(double t, double* out, std::size_t size) noexcept;
  // Repositions at time t by binary search (what Evaluate does by itself on its first call).
  void Seek(double t) noexcept;

 private:
  void Load(std::size_t record) noexcept;  // records_[record] into its channel's slot
  // Going backwards: each channel steps back through its own records (usually none or one).
  void StepBack(double t) noexcept;
  // kFloat: times relative to a new base (every channel's t0 again from its record).
  void Rebase(double t) noexcept;

  const PlaybackClip* clip_ = nullptr;
  std::size_t next_ = 0;  // the first record not yet loaded
  double last_t_ = 0;
  bool positioned_ = false;
  PlaybackPrecision precision_ = PlaybackPrecision::kExact;
  std::vector<double> t0_, inv_dt_, a_, b_, c_, d_;
  // kFloat: the same state in float, t0 as t0 - base_ (the last rebase's time).
  std::vector<float> ft0_, fa_, fb_, fc_, fd_;  // the cubic in s = t - t0 (FloatRecord's)
  double base_ = 0;
  std::vector<std::uint32_t> position_;  // per channel, its loaded record in its own list
  std::vector<std::uint8_t> fallback_;
  std::size_t fallbacks_ = 0;  // channels in fallback now
  std::vector<ChannelCursor> cursors_;
};

// The bound on |kFloat - Channel::Evaluate| for a span whose cubic is a u^3 + b u^2 + c u + d
// in u = (t - t0) / length, u in [0, 1] (length in seconds):
//   2^-24 (8 (|a| + |b| + |c| + |d|) + (3|a| + 2|b| + |c|) (4 + 2 / length)),
// and outside the keys, on a linear end of value v and slope m per second at time s past it,
// 2^-24 (3 |v| + |m| (5 s + 4)) (a held end: 2^-24 |v|).
double FloatPlaybackBound(double a, double b, double c, double d, double length) noexcept;
double FloatPlaybackBoundLinear(double value, double slope, double seconds_past) noexcept;

}  // namespace keyfit
