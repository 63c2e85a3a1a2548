// The playback form of a clip: every span of every channel in one array, in the order playback
// needs them, and a sampling context that reads it front to back. The lecture's trade-off between
// poses and channels, made nearly even: see the README's performance table.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fit/channel.h"
#include "fit/clip.h"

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

  struct alignas(64) Record {
    double start;  // the record applies from this time (-inf for the part before the first key)
    double t0, inv_dt, a, b, c, d;
    std::uint32_t channel;
    std::uint32_t fallback;  // 1: evaluate the channel with Channel::Evaluate
  };

 private:
  friend class PlaybackContext;
  std::vector<Record> records_;
  // Per channel, the indices of its records in start order (channel c: [begin[c], begin[c+1])).
  std::vector<std::uint32_t> channel_records_;
  std::vector<std::size_t> channel_begin_;
  // Channels that may fall back, by channel (-1: never), into fallback_channels_.
  std::vector<int> fallback_index_;
  std::vector<Channel> fallback_channels_;
};

// A sampling context for a PlaybackClip, in the manner of ozz-animation's: the caller owns it,
// binds it to a playback clip that outlives it, and reuses it frame after frame. Forward playback
// reads records strictly in memory order: each frame copies the records whose start has come into
// their channels' slots of a structure-of-arrays state, then evaluates every channel in one
// branch-free loop the compiler vectorizes. Going backwards, each channel steps back through its
// own records; the first frame (or Seek) positions by binary search. Exact: every value equals
// Channel::Evaluate bit for bit (no FMA). (A float32 state was tried and measured: 1 to 10% faster
// on the benchmark's clip, not worth a second path.)
class PlaybackContext {
 public:
  PlaybackContext() = default;
  explicit PlaybackContext(const PlaybackClip& clip) { Bind(clip); }
  explicit PlaybackContext(const PlaybackClip&&) = delete;

  void Bind(const PlaybackClip& clip);  // allocates the state
  void Bind(const PlaybackClip&&) = delete;
  void Unbind() noexcept;
  bool is_bound_to(const PlaybackClip& clip) const noexcept { return clip_ == &clip; }
  std::size_t channels() const noexcept { return fallback_.size(); }

  // Writes the clip at time t into out[0, size). False, writing nothing, when unbound or size is
  // not channels(). No allocation, no exception.
  bool Evaluate(double t, double* out, std::size_t size) noexcept;
  // Repositions at time t by binary search (what Evaluate does by itself on its first call).
  void Seek(double t) noexcept;

 private:
  void Load(const PlaybackClip::Record& r) noexcept;
  // Going backwards: each channel steps back through its own records (usually none or one).
  void StepBack(double t) noexcept;

  const PlaybackClip* clip_ = nullptr;
  std::size_t next_ = 0;  // the first record not yet loaded
  double last_t_ = 0;
  bool positioned_ = false;
  std::vector<double> t0_, inv_dt_, a_, b_, c_, d_;
  std::vector<std::uint32_t> position_;  // per channel, its loaded record in its own list
  std::vector<std::uint8_t> fallback_;
  std::size_t fallbacks_ = 0;  // channels in fallback now
  std::vector<ChannelCursor> cursors_;
};

}  // namespace keyfit
