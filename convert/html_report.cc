#include "convert/html_report.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "fit/fitter.h"
#include "fit/measure.h"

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

// The page's script and style: everything is drawn on canvases from the embedded data.
constexpr const char* kPage = R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>keyfit report: @TITLE@</title>
<style>
body { font: 13px system-ui, sans-serif; margin: 0 16px 40px; color: #222; }
h1 { font-size: 18px; margin: 14px 0 4px; }
table.summary td { padding: 1px 10px 1px 0; }
#controls { position: sticky; top: 0; background: #fff; padding: 8px 0; border-bottom: 1px solid #ddd; z-index: 1; }
#controls input { width: 240px; }
h2 { font-size: 14px; margin: 18px 0 4px; }
.card { margin: 6px 0 12px; }
.card .name { font-weight: 600; }
.card .outside { color: #b00; }
canvas { display: block; width: 100%; }
canvas.plot { height: 150px; cursor: grab; }
canvas.error { height: 60px; }
.hint { color: #777; }
</style>
</head>
<body>
<h1>keyfit report: @TITLE@</h1>
<table class="summary" id="summary"></table>
<div id="controls">
<input id="search" type="search" placeholder="search channels" aria-label="search channels">
<label>sort <select id="sort"><option value="worst">worst error first</option><option value="keys">most keys first</option><option value="name">name</option></select></label>
<span class="hint">wheel: zoom in time; drag: pan; double-click: all</span>
<span id="count"></span>
</div>
<div id="list"></div>
<script type="application/json" id="data">@DATA@</script>
<script>
"use strict";
window.addEventListener("error", (e) => { document.body.dataset.error = String(e.message); });
const D = JSON.parse(document.getElementById("data").textContent);
function floats(b64) {
  const s = atob(b64), u = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
  return new Float32Array(u.buffer);
}
const T = floats(D.times);
const view = { t0: T[0], t1: T[T.length - 1] > T[0] ? T[T.length - 1] : T[0] + 1 };
const full = { t0: view.t0, t1: view.t1 };
// The Hermite span of key k (t, v, in, out, v_in or null, step) at time t.
function evaluate(keys, t) {
  const n = keys.length;
  if (t <= keys[0][0] || n === 1) return keys[0][1];
  if (t >= keys[n - 1][0]) return keys[n - 1][1];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) { const m = (lo + hi) >> 1; if (keys[m][0] <= t) lo = m; else hi = m; }
  const a = keys[lo], b = keys[hi], dt = b[0] - a[0], u = (t - a[0]) / dt;
  if (a[5]) return a[1];
  const p1 = b[4] === null ? b[1] : b[4];
  const u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * a[1] + (u3 - 2 * u2 + u) * a[3] * dt + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * b[2] * dt;
}
function summary() {
  const rows = D.summary.map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`).join("");
  document.getElementById("summary").innerHTML = rows;
}
function prepare(c) {
  if (!c.S) { c.S = floats(c.samples); c.E = floats(c.error); }
}
// [pixel x, min, max] of v over the samples i0..i1 that fall in each pixel column; a missing
// sample (NaN: a gap) is left out.
function columns(v, i0, i1, x) {
  const out = [];
  for (let i = i0; i <= i1; i++) {
    if (v[i] !== v[i]) continue;
    const px = Math.round(x(T[i]));
    const last = out[out.length - 1];
    if (last && last[0] === px) { last[1] = Math.min(last[1], v[i]); last[2] = Math.max(last[2], v[i]); }
    else out.push([px, v[i], v[i]]);
  }
  return out;
}
let width = 0;
window.addEventListener("resize", () => { width = document.getElementById("list").clientWidth; redraw(); });
function draw(card) {
  const c = card.channel;
  prepare(c);
  const dpr = window.devicePixelRatio || 1;
  for (const [canvas, kind] of [[card.plot, "plot"], [card.err, "error"]]) {
    // Sizes from the list's width, read once a layout (reading a canvas's own would force a
    // layout of every card after each resize of a canvas).
    const w = width || 800, h = kind === "plot" ? 150 : 60;
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
    const g = canvas.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const L = 56, R = 8, top = 6, bottom = 14;
    let i0 = 0, i1 = T.length - 1;
    while (i0 < T.length - 1 && T[i0] < view.t0) i0++;
    while (i1 > 0 && T[i1] > view.t1) i1--;
    const x = (t) => L + (t - view.t0) / (view.t1 - view.t0) * (w - L - R);
    let lo = Infinity, hi = -Infinity;
    if (kind === "plot") {
      for (let i = i0; i <= i1; i++) {
        if (c.S[i] === c.S[i]) { lo = Math.min(lo, c.S[i] - c.tol); hi = Math.max(hi, c.S[i] + c.tol); }
      }
    } else { lo = -1.2 * Math.max(c.tol, c.max); hi = -lo; }
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    const y = (v) => top + (hi - v) / (hi - lo) * (h - top - bottom);
    g.strokeStyle = "#ccc"; g.strokeRect(L, top, w - L - R, h - top - bottom);
    g.fillStyle = "#555"; g.font = "10px sans-serif";
    g.fillText(hi.toPrecision(4), 2, top + 8); g.fillText(lo.toPrecision(4), 2, h - bottom);
    if (kind === "plot") {
      // The tolerance band around the samples, the samples, the curve, the keys and handles.
      // (Per pixel column: the band's and the error's extent there, so that a drawing costs the
      // plot's width, not the clip's length.)
      const cols = columns(c.S, i0, i1, x);
      g.fillStyle = "rgba(80,140,255,0.15)";
      g.beginPath();
      for (const [px, lo_, hi_] of cols) g.lineTo(px, y(hi_ + c.tol));
      for (let k = cols.length - 1; k >= 0; k--) g.lineTo(cols[k][0], y(cols[k][1] - c.tol));
      g.fill();
      g.fillStyle = "#333";
      const step = Math.max(1, Math.floor((i1 - i0) / (w - L - R)));
      for (let i = i0; i <= i1; i += step) g.fillRect(x(T[i]) - 1, y(c.S[i]) - 1, 2, 2);
      g.strokeStyle = "#d33"; g.lineWidth = 1.2; g.beginPath();
      const px = w - L - R;
      for (let p = 0; p <= px; p++) {
        const t = view.t0 + p / px * (view.t1 - view.t0);
        g.lineTo(L + p, y(evaluate(c.keys, t)));
      }
      g.stroke();
      g.strokeStyle = "#2a2"; g.fillStyle = "#2a2";
      c.keys.forEach((k, n) => {
        if (k[0] < view.t0 || k[0] > view.t1) return;
        const prev = n > 0 ? c.keys[n - 1][0] : k[0], next = n + 1 < c.keys.length ? c.keys[n + 1][0] : k[0];
        const a = (k[0] - prev) / 3, b = (next - k[0]) / 3, vin = k[4] === null ? k[1] : k[4];
        g.beginPath();
        g.moveTo(x(k[0] - a), y(vin - k[2] * a)); g.lineTo(x(k[0]), y(vin));
        g.moveTo(x(k[0]), y(k[1])); g.lineTo(x(k[0] + b), y(k[1] + k[3] * b));
        g.stroke();
        g.fillRect(x(k[0]) - 2.5, y(k[1]) - 2.5, 5, 5);
      });
    } else {
      g.strokeStyle = "#b00"; g.setLineDash([4, 3]); g.beginPath();
      g.moveTo(L, y(c.tol)); g.lineTo(w - R, y(c.tol)); g.moveTo(L, y(-c.tol)); g.lineTo(w - R, y(-c.tol));
      g.stroke(); g.setLineDash([]);
      g.strokeStyle = "#333"; g.beginPath();
      for (const [px, lo_, hi_] of columns(c.E, i0, i1, x)) { g.lineTo(px, y(lo_)); g.lineTo(px, y(hi_)); }
      g.stroke();
    }
  }
  if (card.plot.dataset.drawn) return;
  card.plot.dataset.drawn = "1";
  // How much was drawn at first (pixels not blank), for tests that must tell a plot from an
  // empty page.
  const img = card.plot.getContext("2d").getImageData(0, 0, card.plot.width, card.plot.height).data;
  let ink = 0;
  for (let i = 3; i < img.length; i += 4) if (img[i] > 0) ink++;
  card.plot.dataset.ink = String(ink);
}
const visible = new Set();
const observer = new IntersectionObserver((entries) => {
  for (const e of entries) {
    if (e.isIntersecting) { visible.add(e.target.card); draw(e.target.card); } else visible.delete(e.target.card);
  }
});
function redraw() { for (const card of visible) draw(card); }
function zoom(factor, at) {
  const t0 = at - (at - view.t0) * factor, t1 = at + (view.t1 - at) * factor;
  view.t0 = Math.max(full.t0, t0); view.t1 = Math.min(full.t1, t1);
  if (view.t1 - view.t0 < 1e-6) view.t1 = view.t0 + 1e-6;
  redraw();
}
let drag = null;
function attach(canvas) {
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const r = canvas.getBoundingClientRect(), f = (e.clientX - r.left - 56) / (r.width - 64);
    zoom(e.deltaY > 0 ? 1.25 : 0.8, view.t0 + f * (view.t1 - view.t0));
  }, { passive: false });
  canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, t0: view.t0, t1: view.t1, w: canvas.clientWidth - 64 }; });
  canvas.addEventListener("dblclick", () => { view.t0 = full.t0; view.t1 = full.t1; redraw(); });
}
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const dt = (e.clientX - drag.x) / drag.w * (drag.t1 - drag.t0);
  const span = drag.t1 - drag.t0;
  view.t0 = Math.min(Math.max(full.t0, drag.t0 - dt), full.t1 - span); view.t1 = view.t0 + span;
  redraw();
});
window.addEventListener("mouseup", () => { drag = null; });
function render() {
  const q = document.getElementById("search").value.toLowerCase();
  const sort = document.getElementById("sort").value;
  const score = (c) => sort === "worst" ? -c.ratio : sort === "keys" ? -c.nkeys : 0;
  const shown = D.channels.filter((c) => c.name.toLowerCase().includes(q));
  const groups = new Map();
  for (const c of shown) { if (!groups.has(c.joint)) groups.set(c.joint, []); groups.get(c.joint).push(c); }
  const ordered = [...groups.entries()].map(([j, cs]) => {
    cs.sort((a, b) => score(a) - score(b) || a.name.localeCompare(b.name));
    return [j, cs];
  });
  ordered.sort((a, b) => score(a[1][0]) - score(b[1][0]) || a[0].localeCompare(b[0]));
  const list = document.getElementById("list");
  observer.disconnect(); visible.clear();
  list.textContent = "";
  for (const [joint, cs] of ordered) {
    const h = document.createElement("h2"); h.textContent = joint || "(no joint)"; list.appendChild(h);
    for (const c of cs) {
      const card = document.createElement("div"); card.className = "card";
      const title = document.createElement("div");
      title.innerHTML = `<span class="name"></span> <span class="${c.max > c.tol ? "outside" : ""}"></span>`;
      title.children[0].textContent = c.name;
      title.children[1].textContent = `${c.nkeys} keys` + (c.bound ? `, ${c.spans} spans (bound ${c.bound})` : "") +
        `, max error ${c.max.toPrecision(4)} of ${c.tol} ${c.unit}, rms ${c.rms.toPrecision(3)}`;
      card.appendChild(title);
      card.plot = document.createElement("canvas"); card.plot.className = "plot";
      card.err = document.createElement("canvas"); card.err.className = "error";
      card.appendChild(card.plot); card.appendChild(card.err);
      card.channel = c; card.plot.card = card;
      attach(card.plot);
      list.appendChild(card);
      observer.observe(card.plot);
    }
  }
  document.getElementById("count").textContent = `${shown.length} of ${D.channels.length} channels`;
  width = list.clientWidth;
}
summary();
for (const c of D.channels) { c.ratio = c.tol > 0 ? c.max / c.tol : 0; c.nkeys = c.keys.length; }
// #only=NAME[&from=S&to=S]: that channel alone, without the summary, optionally zoomed to a time
// range (for pictures of one channel).
const hash = new URLSearchParams(location.hash.slice(1));
const only = hash.get("only") || "";
if (hash.get("from") !== null) view.t0 = Math.max(full.t0, Number(hash.get("from")));
if (hash.get("to") !== null) view.t1 = Math.min(full.t1, Number(hash.get("to")));
if (only) {
  D.channels = D.channels.filter((c) => c.name === only);
  for (const id of ["summary", "controls"]) document.getElementById(id).style.display = "none";
  document.querySelector("h1").style.display = "none";
}
document.getElementById("search").addEventListener("input", render);
document.getElementById("sort").addEventListener("change", render);
render();
document.body.dataset.loadms = String(Math.round(performance.now()));
// Responsiveness, measured on the page itself: one zoom step redrawing every visible plot.
{
  // Responsiveness, measured on the page itself: a zoom step redrawing the first three plots (a
  // screenful), in and out again.
  const first = [...document.querySelectorAll(".card")].slice(0, 3);
  const t = performance.now(), mid = 0.5 * (view.t0 + view.t1), saved = { ...view };
  view.t0 = mid - 0.4 * (saved.t1 - saved.t0); view.t1 = mid + 0.4 * (saved.t1 - saved.t0);
  for (const card of first) draw(card);
  Object.assign(view, saved);
  for (const card of first) draw(card);
  document.body.dataset.zoomms = ((performance.now() - t) / 2).toFixed(1);
  document.body.dataset.ready = "1";
}
</script>
</body>
</html>
)HTML";

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::string FormatHtmlReport(const FileReport& f, const Samples& samples, const Clip& clip,
                             const std::string& command) {
  using nlohmann::json;
  const FitReport& r = f.report;
  json data;
  std::vector<float> times(samples.times_s.begin(), samples.times_s.end());
  data["times"] = Base64(times);
  json summary = json::array();
  auto row = [&](const std::string& k, const std::string& v) { summary.push_back({k, Escape(v)}); };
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
  std::string page = kPage;
  const std::string title = Escape(f.input);
  for (std::size_t at = page.find("@TITLE@"); at != std::string::npos; at = page.find("@TITLE@"))
    page.replace(at, 7, title);
  page.replace(page.find("@DATA@"), 6, text);
  return page;
}

}  // namespace keyfit
