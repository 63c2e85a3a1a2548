#!/usr/bin/env bash
# bench/acl_compare.sh [BUILD_DIR]: keyfit's compressed glTF measured on the terms of ACL's CMU
# figure (nfrechette/acl docs/cmu_performance.md, v2.1.0: 21.77 : 1 at a worst 0.0495 cm, the error
# measured on virtual vertices 3 cm from each bone, the raw size 10 float32 a bone a sample, 24 fps).
# For each shared CMU clip of known unit, at its own rate (120 fps) and at ACL's 24 fps (every
# fifth frame, a BVH of its own): keyfit --compress meshopt (cubic, and --interpolation linear) at
# the world tolerance whose worst error, measured by three.js the ACL way
# (tests/clients/gltf_world.mjs with VIRTUAL_M=0.03: each joint and three points 3 cm from it along
# its axes, at every frame, against the BVH's forward kinematics), is at most 0.0495 cm (five fits,
# the tolerance scaled by target / measured each time, the smallest that passes kept). Prints a
# Markdown table: the raw size (10 float32 a bone a frame), keyfit's animation bytes (the
# compressed buffer views; ACL's figure counts its compressed clips) and file bytes, and the
# ratios raw : animation and raw : file.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
KEYFIT="$BUILD/keyfit"
W="$BUILD/acl_compare"
NODE="$BUILD/bench-node"
M=../shared/mocap
TARGET_MM=0.495
mkdir -p "$W"
if [ ! -d "$NODE/node_modules/three" ]; then
  bench/gltf_compare.sh "$BUILD" >/dev/null  # installs the bench's node packages
fi
cp tests/clients/gltf_world.mjs tests/clients/gltf_load.mjs "$NODE/"

acl_error() {  # CLIP FILE SCALE -> worst mm, ACL's way
  VIRTUAL_M=0.03 node "$NODE/gltf_world.mjs" "$1" "$2" "$3" measure |
    python3 -c 'import json,sys; r=json.load(sys.stdin); print("%.4f %d" % (r["worst_m"]*1000, r["animation_bytes"]))'
}

echo "| clip | rate | keyfit | world tolerance (mm) | worst, ACL's way (mm) | raw bytes | animation bytes | file bytes | raw : animation | raw : file |"
echo "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|"
while read -r clip scale; do
  [ -f "$M/$clip.bvh" ] || continue
  # The clip at 24 fps: every fifth frame of 120.
  python3 - "$M/$clip.bvh" "$W/$clip.24fps.bvh" <<'PY'
import sys
lines = open(sys.argv[1]).read().splitlines()
m = next(i for i, l in enumerate(lines) if l.strip() == "MOTION")
frames = [l for l in lines[m + 3:] if l.strip()]
step = round((1 / float(lines[m + 2].split()[-1])) / 24)
kept = frames[::step]
out = lines[:m + 1] + [f"Frames: {len(kept)}", f"Frame Time: {1 / 24:.8f}"] + kept
open(sys.argv[2], "w").write("\n".join(out) + "\n")
PY
  for src in "$M/$clip.bvh" "$W/$clip.24fps.bvh"; do
    read -r bones frames fps < <(python3 - "$src" <<'PY'
import sys
text = open(sys.argv[1]).read().split()
bones = sum(1 for t in text[:text.index("MOTION")] if t in ("ROOT", "JOINT"))
i = text.index("Frames:")
print(bones, int(text[i + 1]), round(1 / float(text[i + 4])))
PY
    )
    raw=$((bones * frames * 40))
    for interp in cubic linear; do
      tol=$TARGET_MM best=""
      for _ in 1 2 3 4 5; do
        out="$W/$(basename "$src" .bvh).$interp.$tol.glb"
        "$KEYFIT" fit "$src" -o "$out" --world-tolerance "${tol}mm" --compress meshopt \
          --interpolation "$interp" -q
        read -r worst bytes < <(acl_error "$src" "$out" "$scale")
        if python3 -c "import sys; sys.exit(0 if $worst <= $TARGET_MM else 1)"; then
          [ -z "$best" ] || [ "$bytes" -lt "$(echo "$best" | cut -d' ' -f3)" ] && best="$tol $worst $bytes $out"
        fi
        tol=$(python3 -c "print('%.4f' % ($tol * $TARGET_MM / max($worst, 1e-6) * 0.98))")
      done
      [ -n "$best" ] || { echo "| $clip | $fps | $interp | none within ${TARGET_MM} mm | | | | | | |"; continue; }
      read -r t worst bytes out <<<"$best"
      file=$(stat -c %s "$out")
      python3 -c "print('| $clip | $fps | $interp, meshopt | $t | $worst | $raw | $bytes | $file | %.2f : 1 | %.2f : 1 |' % ($raw / $bytes, $raw / $file))"
    done
  done
done <<'CLIPS'
cmu_05_20_cgspeed_daz 0.01
cmu_pirouette_threejs2018_daz 0.01
CLIPS
echo
echo "ACL v2.1.0 on the whole CMU database (2534 clips at 24 fps): 21.77 : 1 at a worst 0.0495 cm."
