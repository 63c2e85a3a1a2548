#include "convert/html_report.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "fit/fitter.h"
#include "fit/measure.h"
#include "keyfit/detail/html_report_assets.h"

namespace keyfit {
namespace {

std::string Base64(const std::vector<float>& v) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string bytes(v.size() * 4, '\0');
  if (!v.empty()) std::memcpy(bytes.data(), v.data(), bytes.size());
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned b0 = static_cast<unsigned char>(bytes[i]);
    const unsigned b1 = i + 1 < bytes.size() ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const unsigned b2 = i + 2 < bytes.size() ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    out += k[b0 >> 2];
    out += k[((b0 & 3) << 4) | (b1 >> 4)];
    out += i + 1 < bytes.size() ? k[((b1 & 15) << 2) | (b2 >> 6)] : '=';
    out += i + 2 < bytes.size() ? k[b2 & 63] : '=';
  }
  return out;
}

}  // namespace

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

std::string FormatHtmlReport(const FileReport& f, const Samples& samples, const Clip& clip,
                             const std::string& command) {
  using nlohmann::json;
  const FitReport& r = f.report;
  json data;
  std::vector<float> times(samples.times_s.begin(), samples.times_s.end());
  data["times"] = Base64(times);
  json summary = json::array();
  auto row = [&](const std::string& k, const std::string& v) {
    summary.push_back({k, HtmlEscape(v)});
  };
  row("input", f.input);
  if (!f.output.empty()) row("output", f.output);
  row("command", command);
  if (!r.joints.empty()) {
    std::size_t end_sites = 0;
    for (const JointReport& j : r.joints) end_sites += j.end_site;
    row("skeleton",
        fmt::format("{} joints and {} End Sites", r.joints.size() - end_sites, end_sites));
  }
  row("clip",
      fmt::format("{} frames, {} channels, {}", r.frames, r.channels.size(),
                  samples.frame_time_s > 0 ? fmt::format("{:.6g} fps", 1.0 / samples.frame_time_s)
                                           : std::string("times not uniform")));
  row("keys", fmt::format("{} ({:.1f}% of {} samples), {} key bytes against {} sample bytes "
                          "(float32)",
                          r.TotalKeys(),
                          100.0 * static_cast<double>(r.TotalKeys()) /
                              static_cast<double>(std::max<std::size_t>(1, r.TotalSamples())),
                          r.TotalSamples(), r.KeyBytes(), r.SampleBytes()));
  if (const std::size_t b = r.TotalLowerBound(); b > 0)
    row("optimality", fmt::format("{} spans against a lower bound of {} ({:.3f}x)", r.TotalSpans(),
                                  b, static_cast<double>(r.TotalSpans()) / static_cast<double>(b)));
  {
    // The tolerances: per channel kind as the report holds them, and the bounds.
    double rotation = 0, position = 0;
    for (const ChannelReport& c : r.channels)
      if (std::isfinite(c.tolerance)) (c.rotation ? rotation : position) = c.tolerance;
    std::string t;
    if (rotation > 0) t += fmt::format("rotation channels {:g} deg", rotation);
    if (position > 0)
      t += fmt::format("{}other channels {:g} units", t.empty() ? "" : ", ", position);
    if (!f.position_note.empty()) t += fmt::format(" ({})", f.position_note);
    if (f.joint_angle_bound_deg > 0)
      t += fmt::format("; joint angle {:g} deg", f.joint_angle_bound_deg);
    if (f.world_bound > 0) t += fmt::format("; world distance {:g} units", f.world_bound);
    row("tolerances", t.empty() ? "none" : t);
    if (!f.length_unit.empty())
      row("length unit", fmt::format("{} ({})", f.length_unit, f.unit_reason));
  }
  if (r.fit_seconds > 0) row("time", fmt::format("{:.3g} s", r.fit_seconds));
  const std::vector<std::size_t> worst = r.WorstFirst();
  if (!worst.empty()) {
    const ChannelReport& w = r.channels[worst.front()];
    row("worst channel", fmt::format("{} {:.4g} of {:g} at {:.4g} s", w.name, w.max_error,
                                     w.tolerance, w.max_error_time_s));
  }
  if (const std::size_t j = r.WorstAngleJoint(); j < r.joints.size())
    row("worst joint angle",
        fmt::format("{} {:.4g} deg{}", r.joints[j].name, r.joints[j].max_angle_deg,
                    f.joint_angle_bound_deg > 0 ? fmt::format(" of {:g}", f.joint_angle_bound_deg)
                                                : std::string()));
  if (const std::size_t j = r.WorstDistanceJoint(); j < r.joints.size())
    row("worst world distance",
        fmt::format("{} {:.4g} units{}{}", r.joints[j].name, r.joints[j].max_distance,
                    f.mm_per_unit > 0
                        ? fmt::format(" ({:.4g} mm)", r.joints[j].max_distance * f.mm_per_unit)
                        : std::string(),
                    f.world_bound > 0 ? fmt::format(" of {:g}", f.world_bound) : std::string()));
  row("verdict", r.within() ? "within tolerance" : "OUTSIDE tolerance");
  data["summary"] = summary;
  json channels = json::array();
  for (std::size_t c = 0; c < r.channels.size() && c < samples.channels(); ++c) {
    const ChannelReport& cr = r.channels[c];
    const ChannelInfo& info = samples.infos[c];
    std::vector<double> y = samples.ChannelValues(c);
    if (info.is_angle()) y = UnwrapDegrees(y);
    std::vector<float> s(y.size()), e(y.size());
    const Channel* channel = nullptr;
    for (std::size_t k = 0; k < clip.size(); ++k)
      if (clip.infos[k].name == info.name) channel = &clip.channels[k];
    json keys = json::array();
    if (channel) {
      for (std::size_t k = 0; k < channel->size(); ++k) {
        const Keyframe& key = channel->keys()[k];
        const bool step =
            key.out_rule == TangentRule::kStep ||
            (k + 1 < channel->size() && channel->keys()[k + 1].in_rule == TangentRule::kStep);
        keys.push_back({key.time_s, key.value, key.in_slope_per_s, key.out_slope_per_s,
                        key.has_jump ? json(key.in_value) : json(nullptr), step});
      }
      ChannelCursor cursor;
      for (std::size_t i = 0; i < y.size(); ++i) {
        const double fitted = channel->Evaluate(samples.times_s[i], cursor);
        s[i] = static_cast<float>(y[i]);
        e[i] = static_cast<float>(info.is_angle() ? RotationDifferenceDeg(fitted, y[i])
                                                  : fitted - y[i]);
      }
    }
    json o = {{"name", info.name},
              {"joint", info.joint},
              {"unit", info.is_angle() ? "deg" : "units"},
              {"tol", std::isfinite(cr.tolerance) ? cr.tolerance : 0.0},
              {"max", std::isfinite(cr.max_error) ? cr.max_error : 1e300},
              {"rms", cr.rms_error},
              {"spans", cr.spans},
              {"bound", cr.lower_bound_spans},
              {"keys", keys},
              {"samples", Base64(s)},
              {"error", Base64(e)}};
    channels.push_back(std::move(o));
  }
  data["channels"] = channels;
  std::string text = data.dump();
  // Inside <script>: no "</" may close it early.
  for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 2))
    text.replace(at, 2, "<\\/");
  // The page (convert/html_report.html, embedded at build time) around the title, the data and
  // the script (html_evaluate.js, then html_report.js): split at its markers once, then joined.
  const std::string_view html = detail::kHtmlReportPage;
  const std::string title = HtmlEscape(f.input);
  std::string page;
  std::size_t from = 0;
  for (std::size_t at = html.find('@'); at != std::string_view::npos; at = html.find('@', from)) {
    const std::size_t end = html.find('@', at + 1);
    if (end == std::string_view::npos) break;
    const std::string_view marker = html.substr(at, end + 1 - at);
    page.append(html.substr(from, at - from));
    if (marker == "@TITLE@")
      page += title;
    else if (marker == "@DATA@")
      page += text;
    else if (marker == "@SCRIPT@")
      page.append(detail::kHtmlReportEvaluate).append(detail::kHtmlReportScript);
    else
      page.append(marker);  // not a marker
    from = end + 1;
  }
  page.append(html.substr(from));
  return page;
}

}  // namespace keyfit
