#include "convert/report.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>

#include "fit/lower_bound.h"

namespace keyfit {

namespace {

std::string Unit(const ChannelReport& c) { return c.rotation ? "deg" : "units"; }

// Which of a joint's bounds it came nearest (its error over the bound): "world", "angle", or
// "none" where no bound applies.
std::string BoundBy(const JointReport& j) {
  const double world = j.distance_tolerance > 0 ? j.max_distance / j.distance_tolerance : -1;
  const double angle = j.angle_tolerance_deg > 0 ? j.max_angle_deg / j.angle_tolerance_deg : -1;
  if (world < 0 && angle < 0) return "none";
  return world >= angle ? "world" : "angle";
}

}  // namespace

namespace {

// A distance in millimetres when the unit is known, else in file units.
std::string Distance(double d, const FileReport& f) {
  return f.mm_per_unit > 0 ? fmt::format("{:.4g} mm", d * f.mm_per_unit)
                           : fmt::format("{:.4g} units", d);
}

}  // namespace

void PrintSummary(std::ostream& out, const std::string& name, const FileReport& f, double seconds) {
  const FitReport& r = f.report;
  const std::size_t samples = r.TotalSamples();
  const std::size_t keys = r.TotalKeys();
  const std::vector<std::size_t> worst = r.WorstFirst();
  std::string worst_text = "no channels";
  if (!worst.empty()) {
    const ChannelReport& w = r.channels[worst.front()];
    worst_text = std::isfinite(w.tolerance)
                     ? fmt::format("worst {:.4g}/{:g} {} ({} at {:.4g} s)", w.max_error,
                                   w.tolerance, Unit(w), w.name, w.max_error_time_s)
                     : fmt::format("worst {:.4g} {} ({} at {:.4g} s)", w.max_error, Unit(w), w.name,
                                   w.max_error_time_s);
  }
  std::string joints;
  if (const std::size_t j = r.WorstAngleJoint(); j < r.joints.size()) {
    const JointReport& w = r.joints[j];
    joints += fmt::format(
        ", joint {:.4g}{} deg ({} at {:.4g} s)", w.max_angle_deg,
        f.joint_angle_bound_deg > 0 ? fmt::format("/{:g}", f.joint_angle_bound_deg) : std::string(),
        w.name, w.max_angle_time_s);
  }
  if (const std::size_t j = r.WorstDistanceJoint(); j < r.joints.size()) {
    const JointReport& w = r.joints[j];
    joints += fmt::format(", world {}{} ({} at {:.4g} s)", Distance(w.max_distance, f),
                          f.world_bound > 0 ? " of " + Distance(f.world_bound, f) : std::string(),
                          w.name, w.max_distance_time_s);
  }
  std::size_t joints_outside = 0;
  for (const JointReport& j : r.joints) joints_outside += !j.within();
  std::string verdict = "within tolerance";
  if (!r.within()) {
    verdict.clear();
    if (r.ChannelsOutside()) verdict = fmt::format("{} channels", r.ChannelsOutside());
    if (joints_outside)
      verdict += fmt::format("{}{} joints", verdict.empty() ? "" : " and ", joints_outside);
    verdict += " OUTSIDE tolerance";
  }
  out << fmt::format(
      "{}: {} channels, {} frames, {} keys ({:.1f}% of samples), {}{}, {}{}\n", name,
      r.channels.size(), r.frames, keys,
      samples ? 100.0 * static_cast<double>(keys) / static_cast<double>(samples) : 0.0, worst_text,
      joints, verdict, seconds >= 0 ? fmt::format(", {:.3f} s", seconds) : std::string());
}

void PrintNotes(std::ostream& out, const FileReport& f) {
  if (!f.input_note.empty()) out << "  note: " << f.input_note << "\n";
  if (!f.output_note.empty()) out << "  " << f.output_note << "\n";
  if (!f.measured_at.empty()) out << "  measured at " << f.measured_at << "\n";
  if (f.last_resorts > 0)
    out << fmt::format(
        "  note: {} of {} channel groups missed the check and hold a key on every sample (the "
        "last resort)\n",
        f.last_resorts, f.groups_fitted);
  if (const std::size_t b = f.report.TotalLowerBound(); b > 0)
    out << fmt::format(
        "  optimality: {} spans against a lower bound of {} ({:.3f}x: no piecewise cubic within "
        "these tolerances has fewer), computed in {:.3g} s\n",
        f.report.TotalSpans(), b,
        static_cast<double>(f.report.TotalSpans()) / static_cast<double>(b),
        f.report.bound_seconds);
  std::size_t missing = 0, gapped = 0;
  for (const ChannelReport& c : f.report.channels) missing += c.missing, gapped += c.missing > 0;
  if (missing > 0) {
    // Per marker (a joint's channels miss the same samples), the most first.
    std::vector<std::pair<std::size_t, std::string>> by;
    std::set<std::string> joints;
    for (const ChannelReport& c : f.report.channels) {
      const std::string joint = c.name.substr(0, c.name.rfind('.'));
      if (c.missing > 0 && joints.insert(joint).second) by.emplace_back(c.missing, joint);
    }
    std::stable_sort(by.begin(), by.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::string list;
    for (std::size_t i = 0; i < by.size() && i < 5; ++i)
      list += fmt::format("{}{} {}", i ? ", " : "", by[i].second, by[i].first);
    if (by.size() > 5) list += fmt::format(" and {} more", by.size() - 5);
    out << fmt::format(
        "  gaps: {} samples missing in {} channels, never measured (keys bridge "
        "them); missing per marker: {}\n",
        missing, gapped, list);
  }
  if (f.length_unit.empty() && f.position_note != "given")
    out << "  note: length unit " << f.unit_reason << "; position tolerance " << f.position_note
        << "\n";
  if (f.euler_filter && !f.filtered.empty()) {
    std::string joints;
    for (const auto& [name, frames] : f.filtered)
      joints += fmt::format("{}{} ({} frames)", joints.empty() ? "" : ", ", name, frames);
    out << "  note: Euler filter flipped the triples of " << f.filtered.size()
        << " joints: " << joints << "; their channels are compared with the filtered source\n";
  }
}

void AddLowerBounds(FitReport* report, const Samples& samples) {
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t c = 0; c < report->channels.size() && c < samples.channels(); ++c) {
    ChannelReport& r = report->channels[c];
    if (std::isfinite(r.tolerance) && r.tolerance > 0)
      r.lower_bound_spans = LowerBoundSpans(samples, c, r.tolerance);
  }
  report->bound_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void PrintWorstChannels(std::ostream& out, const FitReport& r, std::size_t count) {
  const std::vector<std::size_t> order = r.WorstFirst();
  if (order.empty()) return;
  const bool bound = r.TotalLowerBound() > 0;
  out << fmt::format("  {:<36} {:>6} {:>11} {:>11} {:>9} {:>9}{}\n", "worst channels", "keys",
                     "max error", "rms error", "tolerance", "at (s)",
                     bound ? fmt::format(" {:>6} {:>6}", "spans", "bound") : "");
  for (std::size_t i = 0; i < order.size() && i < count; ++i) {
    const ChannelReport& c = r.channels[order[i]];
    out << fmt::format(
        "  {:<36} {:>6} {:>11.4g} {:>11.4g} {:>9} {:>9.4g}{}{}\n", c.name, c.keys, c.max_error,
        c.rms_error, std::isfinite(c.tolerance) ? fmt::format("{:g}", c.tolerance) : "-",
        c.max_error_time_s, bound ? fmt::format(" {:>6} {:>6}", c.spans, c.lower_bound_spans) : "",
        c.within() ? "" : "  OUTSIDE");
  }
}

std::string FormatReportJson(const std::vector<FileReport>& files, const std::string& command) {
  using nlohmann::json;
  json doc;
  doc["format"] = "keyfit-report";
  doc["version"] = 1;
  doc["command"] = command;
  json list = json::array();
  bool all_within = true;
  for (const FileReport& f : files) {
    const FitReport& r = f.report;
    json channels = json::array();
    for (const ChannelReport& c : r.channels) {
      channels.push_back({{"name", c.name},
                          {"unit", Unit(c)},
                          {"samples", c.samples},
                          {"keys", c.keys},
                          {"max_error", c.max_error},
                          {"max_error_time_s", c.max_error_time_s},
                          {"rms_error", c.rms_error},
                          {"tolerance", c.tolerance},
                          {"spans", c.spans},
                          {"within", c.within()}});
      if (c.lower_bound_spans > 0) channels.back()["lower_bound_spans"] = c.lower_bound_spans;
      if (c.missing > 0) channels.back()["missing"] = c.missing;
    }
    std::size_t missing = 0;
    for (const ChannelReport& c : r.channels) missing += c.missing;
    json totals = {{"channels", r.channels.size()},
                   {"missing_samples", missing},
                   {"frames", r.frames},
                   {"duration_s", r.duration_s},
                   {"samples", r.TotalSamples()},
                   {"keys", r.TotalKeys()},
                   {"keys_per_second", r.KeysPerSecond()},
                   {"sample_bytes_float32", r.SampleBytes()},
                   {"key_bytes_float32", r.KeyBytes()},
                   {"channels_outside", r.ChannelsOutside()},
                   {"within", r.within()}};
    if (command == "fit") {
      totals["fit_seconds"] = r.fit_seconds;
      totals["groups_fitted"] = f.groups_fitted;
      totals["last_resort_groups"] = f.last_resorts;
    }
    totals["spans"] = r.TotalSpans();
    if (const std::size_t b = r.TotalLowerBound(); b > 0) {
      totals["lower_bound_spans"] = b;
      totals["spans_over_lower_bound"] =
          static_cast<double>(r.TotalSpans()) / static_cast<double>(b);
      totals["bound_seconds"] = r.bound_seconds;
    }
    json joints = json::array();
    for (std::size_t k = 0; k < r.joints.size(); ++k) {
      const JointReport& j = r.joints[k];
      json o = {{"name", j.name},
                {"end_site", j.end_site},
                {"max_distance", j.max_distance},
                {"max_distance_time_s", j.max_distance_time_s},
                {"within", j.within()}};
      if (f.mm_per_unit > 0) o["max_distance_mm"] = j.max_distance * f.mm_per_unit;
      if (j.distance_tolerance > 0) o["distance_tolerance"] = j.distance_tolerance;
      if (j.rotates) {
        o["max_angle_deg"] = j.max_angle_deg;
        o["max_angle_time_s"] = j.max_angle_time_s;
        if (j.angle_tolerance_deg > 0) o["angle_tolerance_deg"] = j.angle_tolerance_deg;
      }
      if (k < f.joint_nodes.size() && f.joint_nodes[k] >= 0) o["node"] = f.joint_nodes[k];
      o["bound_by"] = BoundBy(j);
      joints.push_back(std::move(o));
    }
    if (const std::size_t j = r.WorstAngleJoint(); j < r.joints.size())
      totals["max_joint_angle_deg"] = r.joints[j].max_angle_deg;
    if (const std::size_t j = r.WorstDistanceJoint(); j < r.joints.size()) {
      totals["max_world_distance"] = r.joints[j].max_distance;
      if (f.mm_per_unit > 0)
        totals["max_world_distance_mm"] = r.joints[j].max_distance * f.mm_per_unit;
    }
    json file = {{"input", f.input}};
    if (!f.animation.empty()) file["animation"] = f.animation;
    if (!f.measured_at.empty()) file["measured_at"] = f.measured_at;
    if (!f.output.empty()) file["output"] = f.output;
    file["units"] = {{"length_unit", f.length_unit.empty() ? "unknown" : f.length_unit},
                     {"reason", f.unit_reason}};
    if (f.mm_per_unit > 0) file["units"]["mm_per_unit"] = f.mm_per_unit;
    file["position_tolerance"] = f.position_note;
    if (!f.input_note.empty()) file["input_note"] = f.input_note;
    if (f.output_bytes > 0) {
      file["animation_bytes"] = f.output_bytes;
      file["dense_animation_bytes"] = f.dense_bytes;
    }
    json bounds = json::object();
    if (f.joint_angle_bound_deg > 0) bounds["joint_angle_deg"] = f.joint_angle_bound_deg;
    if (f.leaf_angle_bound_deg > 0) bounds["leaf_angle_deg"] = f.leaf_angle_bound_deg;
    if (f.world_bound > 0) bounds["world_distance"] = f.world_bound;
    file["bounds"] = std::move(bounds);
    json filtered = json::array();
    for (const auto& [name, frames] : f.filtered)
      filtered.push_back({{"joint", name}, {"flipped_frames", frames}});
    file["euler_filter"] = {{"on", f.euler_filter}, {"filtered_joints", std::move(filtered)}};
    file["totals"] = std::move(totals);
    file["channels"] = std::move(channels);
    file["joints"] = std::move(joints);
    list.push_back(std::move(file));
    all_within = all_within && r.within();
  }
  doc["within"] = all_within;
  doc["files"] = std::move(list);
  return doc.dump(1) + "\n";
}

std::string ReportName(const FileReport& f) {
  return f.animation.empty() ? f.input : f.input + " [" + f.animation + "]";
}

}  // namespace keyfit
