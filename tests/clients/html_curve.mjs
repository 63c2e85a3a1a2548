// The HTML report draws each channel's curve with its own evaluator (convert/html_evaluate.js, in
// the page). This checks that the curve the page draws is keyfit's: every channel's keys as the
// page holds them, evaluated by the page's function, against keyfit's own bake of the same keys
// (a CSV at a rate finer than the keys).
//   node html_curve.mjs REPORT.html BAKED.csv
import { createRequire } from "node:module";
import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const require = createRequire(import.meta.url);
const here = dirname(fileURLToPath(import.meta.url));
const { evaluate } = require(join(here, "../../convert/html_evaluate.js"));

const [page, csv] = process.argv.slice(2);
const html = readFileSync(page, "utf8");
const found = html.match(/<script type="application\/json" id="data">([\s\S]*?)<\/script>/);
if (!found) throw new Error(`${page}: no data script`);
const data = JSON.parse(found[1].replaceAll("<\\/", "</"));

// The page must carry the evaluator this script checks, not another one.
const source = readFileSync(join(here, "../../convert/html_evaluate.js"), "utf8");
if (!html.includes(source.slice(source.indexOf("function evaluate")).trim()))
  throw new Error(`${page}: the page's evaluator is not convert/html_evaluate.js`);

const lines = readFileSync(csv, "utf8").trim().split("\n");
const header = lines[0].split(",");
const rows = lines.slice(1).map((l) => l.split(",").map(Number));
let worst = 0, where = "", compared = 0;
for (const ch of data.channels) {
  const column = header.indexOf(ch.name);
  if (column < 0) throw new Error(`${csv}: no column ${ch.name}`);
  if (ch.keys.length === 0) throw new Error(`${page}: ${ch.name} has no keys`);
  for (const row of rows) {
    const t = row[0], baked = row[column];
    let d = evaluate(ch.keys, t) - baked;
    if (ch.unit === "deg") d -= 360 * Math.round(d / 360);  // the bake may wrap angles
    const relative = Math.abs(d) / (1 + Math.abs(baked));
    if (relative > worst) { worst = relative; where = `${ch.name} at ${t} s`; }
    ++compared;
  }
}
console.log(`${page}: ${data.channels.length} channels, ${compared} values; ` +
            `worst relative difference ${worst.toExponential(2)}${where ? " (" + where + ")" : ""}`);
if (!(worst <= 1e-9)) {
  console.error(`${page}: the page's curve is not keyfit's`);
  process.exit(1);
}
