#!/usr/bin/env bash
# bench/gltf_compare.sh [BUILD_DIR]: keyfit beside the glTF tools users pick today, on dense glTFs
# (a key on every frame, `keyfit bake CLIP.bvh -o CLIP.glb`) of the ../shared/mocap clips of known
# unit: `gltf-transform resample` (npm @gltf-transform/cli, default tolerance), `gltfpack`
# (Debian, default settings), and keyfit at resample's worst error and at a tenth of gltfpack's.
# Every file is measured the same way: three.js plays it at every source frame and the worst
# distance of any joint or End Site from the source BVH's forward kinematics (computed by
# tests/clients/gltf_world.mjs, not by keyfit) is reported with the keys and animation bytes.
# Prints a Markdown table. Needs npm and gltfpack (installed when missing, as make test-clients
# does).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
KEYFIT="$BUILD/keyfit"
W="$BUILD/gltf_compare"
NODE="$BUILD/bench-node"
M=../shared/mocap
mkdir -p "$W"
command -v gltfpack >/dev/null || make --no-print-directory deps DEBIAN_PACKAGES=gltfpack >&2
if ! cmp -s bench/node/package-lock.json "$NODE/package-lock.json" || [ ! -d "$NODE/node_modules" ]; then
  rm -rf "$NODE" && mkdir -p "$NODE" && cp bench/node/package.json bench/node/package-lock.json "$NODE/"
  (cd "$NODE" && npm ci --no-audit --no-fund --loglevel=error) >&2
fi
cp tests/clients/gltf_world.mjs "$NODE/"

measure() {  # CLIP FILE SCALE -> "worst_mm keys bytes missing"
  node "$NODE/gltf_world.mjs" "$1" "$2" "$3" measure |
    python3 -c 'import json,sys; r=json.load(sys.stdin); print("%.3f %d %d %d" % (r["worst_m"]*1000, r["keys"], r["animation_bytes"], r["missing"]))'
}
row() {  # CLIP TOOL FILE SCALE
  read -r worst keys bytes missing < <(measure "$1" "$3" "$4")
  printf '| %s | %s | %s | %s | %s | %s |\n' "$(basename "$1" .bvh)" "$2" "$bytes" "$keys" "$worst" \
    "$([ "$missing" = 0 ] && echo all || echo "$missing missing")"
  echo "$worst" >"$3.worst"
}

echo "| clip | tool | animation bytes | keys | worst world error (mm) | joints and End Sites |"
echo "|---|---|---:|---:|---:|---|"
while read -r clip scale; do
  src="$M/$clip.bvh"
  [ -f "$src" ] || continue
  d="$W/$clip"
  "$KEYFIT" bake "$src" -o "$d.dense.glb" >/dev/null
  "$NODE/node_modules/.bin/gltf-transform" resample "$d.dense.glb" "$d.resample.glb" >/dev/null 2>&1
  gltfpack -i "$d.dense.glb" -o "$d.gltfpack.glb" >/dev/null 2>&1
  row "$src" "dense (keyfit bake)" "$d.dense.glb" "$scale"
  row "$src" "gltf-transform resample" "$d.resample.glb" "$scale"
  row "$src" "gltfpack" "$d.gltfpack.glb" "$scale"
  at_resample=$(cat "$d.resample.glb.worst")
  tenth_pack=$(python3 -c "print(float('$(cat "$d.gltfpack.glb.worst")') / 10)")
  for q in "" --quantize; do
    "$KEYFIT" fit "$src" -o "$d.keyfit_r$q.glb" --world-tolerance "${at_resample}mm" $q -q
    row "$src" "keyfit --world-tolerance ${at_resample}mm $q" "$d.keyfit_r$q.glb" "$scale"
    "$KEYFIT" fit "$src" -o "$d.keyfit_p$q.glb" --world-tolerance "${tenth_pack}mm" $q -q
    row "$src" "keyfit --world-tolerance ${tenth_pack}mm $q" "$d.keyfit_p$q.glb" "$scale"
  done
done <<'CLIPS'
bandai_ds1_walk_happy_001 0.01
bandai_ds2_walk-turn-left_normal_001 0.01
cmu_05_20_cgspeed_daz 0.01
cmu_pirouette_threejs2018_daz 0.01
pybvh_test3_mixed_orders_fingers 0.0254
CLIPS
