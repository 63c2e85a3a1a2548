// One group of channels that share key times, fitted and checked: the unit FitClip runs in
// parallel. Exposed (privately) so that tests can drive the last resort. Private to fit/.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "fit/fitter.h"
#include "fit/samples.h"
#include "runtime/channel.h"

namespace keyfit::detail {

// Step 6's check of one fitted channel: true when every sample of samples' channel `channel` is
// within tolerance. FitClip passes MeasureChannel against the channel's tolerance.
using ChannelCheck = std::function<bool(std::size_t channel, const Channel& fitted)>;

// Steps 1-5 for the channels `channels` of `samples`, then step 6: when `within` rejects any of
// them, the whole group is fitted again with a key on every sample (no jumps, no flat key), which
// reproduces every sample exactly. Returns one Channel per member, in order.
std::vector<Channel> FitGroupChecked(const Samples& samples,
                                     const std::vector<std::size_t>& channels,
                                     const FitOptions& options, const ChannelCheck& within);

}  // namespace keyfit::detail
