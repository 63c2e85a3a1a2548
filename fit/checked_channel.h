// Channels for offline code, where a bad key is an exception: the runtime's Channel makes an
// empty channel of keys that fail CheckKeys (and says why only through Channel::Make).
#pragma once

#include <vector>

#include "fit/error.h"
#include "runtime/channel.h"

namespace keyfit {

// Keys that cannot make a channel; the message names the key.
class ChannelError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

// Channel(keys, pre, post), or ChannelError with what CheckKeys says.
inline Channel MakeChannel(std::vector<Keyframe> keys, Extrapolation pre = Extrapolation::kConstant,
                           Extrapolation post = Extrapolation::kConstant) {
  Channel c;
  const std::string error = Channel::Make(std::move(keys), pre, post, &c);
  if (!error.empty()) throw ChannelError(error);
  return c;
}

}  // namespace keyfit
