// keyfit's HTML report: a channel's curve from its keys, as the page draws it. Its own file, so
// that make test-clients checks it against keyfit's evaluation (tests/clients/html_curve.mjs).
// keys: [t, v, in, out, v_in or null, step] per key; constant beyond the ends.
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
if (typeof module !== "undefined") module.exports = { evaluate };
