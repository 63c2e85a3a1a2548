#!/usr/bin/env bash
# FBX between the source's frames: each shared BVH clip in centimetres fitted to FBX at a 1 mm
# world bound, and each Mixamo clip to FBX and to glTF at 1 mm, by KEYFIT and (optionally) BASE:
# the keys and bytes each writes, the worst distance `keyfit verify` (KEYFIT's, which measures
# between frames) finds, and the FBX SDK's worst at RATE fps (FBX2glTF, through
# tests/clients/fbx_sdk_at.sh; between the source's frames: the BVH clips against the frames
# slerped, as three.js's BVHLoader plays them, the Mixamo clips against the SDK's own reading of
# the source at RATE fps).
#   RATE=960 bench/fbx_between_frames.sh [BUILD_DIR] [KEYFIT] [BASE]   (RATE: 60 times 2^k)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
KEYFIT="${2:-$BUILD/keyfit}"
BASE="${3:-}"
RATE="${RATE:-960}"
# The test clients' node packages (three.js, FBX2glTF), set up as make test-clients does.
NODE="$BUILD/node"
if ! cmp -s tests/clients/node/package-lock.json "$NODE/package-lock.json" ||
  [ ! -d "$NODE/node_modules/three" ]; then
  rm -rf "$NODE" && mkdir -p "$NODE" &&
    cp tests/clients/node/package.json tests/clients/node/package-lock.json "$NODE/" &&
    (cd "$NODE" && npm ci --no-audit --no-fund --loglevel=error) >&2
fi
cp tests/clients/gltf_world.mjs tests/clients/gltf_load.mjs tests/clients/fbx_reference.mjs "$NODE/"
FBX2GLTF="$NODE/node_modules/fbx2gltf/bin/Linux/FBX2glTF"
chmod +x "$FBX2GLTF"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
M=../shared/mocap
# The worst distance (mm) keyfit verify reports; the SDK's worst (mm) at RATE fps.
verify_mm() {  # (outside the bound it exits 1 and reports on stderr: that is measured too)
  { "$KEYFIT" verify "$@" 2>&1 || true; } | sed -n '1s/.*world \([0-9.e+-]*\) mm.*/\1/p'
}
sdk_bvh_mm() {  # BVH FBX
  tests/clients/fbx_sdk_at.sh "$FBX2GLTF" "$RATE" "$2" "$2.sdk"
  WITHIN_KEYS=1 AT_KEYS=1 node "$NODE/gltf_world.mjs" "$1" "$2.sdk.glb" 0.01 1e9 |
    sed -n 's/.*worst \([0-9.]*\) mm.*/\1/p'
}
sdk_fbx_mm() {  # SOURCE.sdk.glb FILE (FBX or glTF)
  local sdk=$2.sdk.glb
  case $2 in *.fbx) tests/clients/fbx_sdk_at.sh "$FBX2GLTF" "$RATE" "$2" "$2.sdk" ;; *) sdk=$2 ;; esac
  node "$NODE/fbx_reference.mjs" "$1" "$sdk" 0 1e9 | sed -n 's/.*worst \([0-9.e+-]*\) .*/\1/p' |
    python3 -c 'import sys; print(f"{float(sys.stdin.read()) * 1000:.3f}")'
}
keys_of() { sed -n 's/.* \([0-9]*\) keys (.*/\1/p' | head -1; }
echo "| file | build | keys | bytes | keyfit verify, worst (mm) | FBX SDK at $RATE fps, worst (mm) |"
echo "|---|---|---|---|---|---|"
for f in "$M"/bandai_ds1_walk_happy_001.bvh "$M"/bandai_ds2_walk-turn-left_normal_001.bvh \
  "$M"/cmu_05_20_cgspeed_daz.bvh "$M"/cmu_pirouette_threejs2018_daz.bvh; do
  stem=$(basename "$f" .bvh)
  for b in $BASE "$KEYFIT"; do
    name=$([ "$b" = "$KEYFIT" ] && echo keyfit || echo base)
    out="$WORK/$stem.$name.fbx"
    keys=$("$b" fit "$f" -o "$out" --units cm --world-tolerance 1mm --threads 1 | keys_of)
    sdk=$(sdk_bvh_mm "$f" "$out")
    echo "| $stem.bvh to FBX | $name | $keys | $(stat -c %s "$out") | $(verify_mm "$f" "$out" --units cm --world-tolerance 1mm) | $sdk |"
  done
done
for f in "$M"/fbx/mixamo_*.fbx; do
  stem=$(basename "$f" .fbx)
  tests/clients/fbx_sdk_at.sh "$FBX2GLTF" "$RATE" "$f" "$WORK/$stem.source.sdk"
  for ext in fbx glb; do
    for b in $BASE "$KEYFIT"; do
      name=$([ "$b" = "$KEYFIT" ] && echo keyfit || echo base)
      out="$WORK/$stem.$name.$ext"
      keys=$("$b" fit "$f" -o "$out" --world-tolerance 1mm --threads 1 | keys_of)
      echo "| $stem.fbx to ${ext^^} | $name | $keys | $(stat -c %s "$out") | $(verify_mm "$f" "$out" --world-tolerance 1mm) | $(sdk_fbx_mm "$WORK/$stem.source.sdk.glb" "$out") |"
    done
  done
done
