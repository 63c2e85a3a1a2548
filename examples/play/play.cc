// play KEYS.json [FPS]: loads a keyframe file (docs/formats.md) into a keyfit::Clip, builds its
// playback form and plays it from start to end at FPS (default 60), printing the first channels
// of a few frames. Built with -fno-exceptions against keyfit::runtime alone: every error is a
// value (Channel::Make, PlaybackContext::Evaluate's bool).
#include <keyfit/runtime/channel.h>
#include <keyfit/runtime/clip.h>
#include <keyfit/runtime/playback.h>
#include <keyfit/version.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: play KEYS.json [FPS]\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || doc.value("format", "") != "keyfit") {
    std::fprintf(stderr, "%s: not a keyfit keyframe file\n", argv[1]);
    return 1;
  }
  keyfit::Clip clip;
  for (const nlohmann::json& c : doc["channels"]) {
    std::vector<keyfit::Keyframe> keys;
    for (const nlohmann::json& k : c["keys"]) {
      keyfit::Keyframe key;
      key.time_s = k.value("t", 0.0);
      key.value = k.value("v", 0.0);
      key.in_slope_per_s = k.value("in", 0.0);
      key.out_slope_per_s = k.value("out", 0.0);
      keyfit::ParseTangentRule(k.value("in_rule", "smooth"), &key.in_rule);
      keyfit::ParseTangentRule(k.value("out_rule", "smooth"), &key.out_rule);
      if (k.contains("v_in")) key.has_jump = true, key.in_value = k["v_in"].get<double>();
      keys.push_back(key);
    }
    keyfit::Extrapolation pre = keyfit::Extrapolation::kConstant, post = pre;
    keyfit::ParseExtrapolation(c.value("pre", "constant"), &pre);
    keyfit::ParseExtrapolation(c.value("post", "constant"), &post);
    keyfit::Channel channel;
    const std::string error = keyfit::Channel::Make(std::move(keys), pre, post, &channel);
    if (!error.empty()) {
      std::fprintf(stderr, "%s: channel %s: %s\n", argv[1], c.value("name", "?").c_str(),
                   error.c_str());
      return 1;
    }
    clip.infos.push_back({c.value("name", ""), c.value("joint", "")});
    clip.channels.push_back(std::move(channel));
  }
  const double fps = argc > 2 ? std::atof(argv[2]) : 60;
  const keyfit::PlaybackClip playback(clip);
  keyfit::PlaybackContext context(playback);
  std::vector<double> pose(clip.size());
  std::size_t frames = 0;
  for (double t = clip.start_time_s(); t <= clip.end_time_s(); t += 1 / fps, ++frames) {
    if (!context.Evaluate(t, pose.data(), pose.size())) {
      std::fprintf(stderr, "playback refused the pose at %g s\n", t);
      return 1;
    }
    if (frames % 60 == 0 && !pose.empty())
      std::printf("t %.3f s: %s %.6g\n", t, clip.infos[0].name.c_str(), pose[0]);
  }
  std::printf("keyfit %s runtime: %zu channels, %zu frames played\n", KEYFIT_VERSION, clip.size(),
              frames);
  return 0;
}
