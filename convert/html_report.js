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
