#!/usr/bin/env bash
# FBX figures: each FBX of ../shared/mocap/fbx that has an animation, fitted to FBX with the
# defaults (0.5 degrees, 1 mm) and at a 1 mm world bound: keys, the source's and keyfit's bytes,
# and the time of `keyfit fit` (read, fit, write, read back and measure), one thread.
#   bench/fbx_bench.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
M=../shared/mocap/fbx
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
printf '| clip | frames x channels | fit | keys | source bytes | keyfit bytes | ratio | time (s) |\n'
printf '|---|---|---|---|---|---|---|---|\n'
for f in "$M"/mixamo_*.fbx "$M"/ufbx_maya_anim_*.fbx; do
  stem=$(basename "$f" .fbx)
  for fit in "defaults" "1mm world"; do
    opts=()
    [ "$fit" = "1mm world" ] && opts=(--world-tolerance 1mm)
    start=$(date +%s.%N)
    "$BUILD/keyfit" fit "$f" -o "$WORK/$stem.fbx" --threads 1 --report "$WORK/$stem.json" -q "${opts[@]}"
    end=$(date +%s.%N)
    python3 - "$WORK/$stem.json" "$f" "$WORK/$stem.fbx" "$stem" "$fit" "$start" "$end" <<'PY'
import json, os, sys
report, src, out, stem, fit, start, end = sys.argv[1:]
f = json.load(open(report))["files"][0]
keys = sum(c["keys"] for c in f["channels"])
frames = max(c["samples"] + c.get("missing", 0) for c in f["channels"])
a, b = os.path.getsize(src), os.path.getsize(out)
print(f"| {stem} | {frames} x {len(f['channels'])} | {fit} | {keys} | {a:,} | {b:,} | {b / a:.2f} | {float(end) - float(start):.2f} |")
PY
  done
done
