#!/usr/bin/env bash
# The joint-bound glTF of every BVH clip of ../shared/mocap (as bench/joint_bytes.sh fits it)
# played by three.js at each source frame and 3 times inside each frame span, against the
# source's local rotations slerped between its frames (as three.js's BVHLoader plays a BVH):
# the worst angle at the frames (keyfit's bound) and inside them, and how many joint-times
# inside exceed the bound. keyfit fits and measures a BVH's glTF there too (docs/gltf.md): none
# should; run with an older KEYFIT to see what measuring at the frames alone left.
#   bench/between_frames.sh [BUILD_DIR] [KEYFIT]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
KEYFIT="${2:-$BUILD/keyfit}"
NODE="$BUILD/bench-node"
if ! cmp -s bench/node/package-lock.json "$NODE/package-lock.json" || [ ! -d "$NODE/node_modules" ]; then
  rm -rf "$NODE" && mkdir -p "$NODE" && cp bench/node/package.json bench/node/package-lock.json "$NODE/"
  (cd "$NODE" && npm ci --no-audit --no-fund --loglevel=error) >&2
fi
cp tests/clients/gltf_world.mjs tests/clients/gltf_load.mjs "$NODE/"
[ -d "$NODE/node_modules/draco3dgltf" ] ||
  (cd "$NODE" && npm install --no-save --no-audit --no-fund --loglevel=error draco3dgltf@1.5.7) >&2
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
echo "| clip | frame time (s) | worst at frames (deg) | worst inside (deg) | where | inside over 0.5 deg |"
echo "|---|---|---|---|---|---|"
for f in ../shared/mocap/*.bvh; do
  stem=$(basename "$f" .bvh)
  "$KEYFIT" fit "$f" -o "$WORK/$stem.glb" --scale 0.01 --rotation-error joint \
    --rotation-tolerance 0.5 --threads 1 -q
  out=$(BETWEEN=4 ANGLE_DEG=0.5 node "$NODE/gltf_world.mjs" "$f" "$WORK/$stem.glb" 0.01 1e12)
  python3 - "$stem" "$f" "$out" <<'PY'
import re, sys
stem, bvh, out = sys.argv[1:]
frame_time = re.search(r"Frame Time:\s*([0-9.]+)", open(bvh).read()).group(1)
at = re.search(r"worst joint angle ([0-9.]+)", out).group(1)
m = re.search(r"worst ([0-9.]+) deg \((.*)\); (\d+) of (\d+) joint-times", out)
print(f"| {stem} | {float(frame_time):.4f} | {at} | {m.group(1)} | {m.group(2)} | {m.group(3)} of {m.group(4)} "
      f"({100 * int(m.group(3)) / int(m.group(4)):.1f}%) |")
PY
done
