#!/usr/bin/env bash
# bench/gltf_compare.sh [BUILD_DIR]: keyfit beside the glTF tools users pick today, on dense glTFs
# (a key on every frame, `keyfit bake CLIP.bvh -o CLIP.glb`) of the ../shared/mocap clips of known
# unit: `gltf-transform resample` (npm @gltf-transform/cli, default tolerance), `gltfpack`
# (Debian, default settings; -c and -cc: EXT_meshopt_compression), and keyfit at resample's worst
# error, at gltfpack's and at a tenth of gltfpack's, plain, --quantize and --compress meshopt.
# Every file is measured the same way: three.js plays it at every source frame and the worst
# distance of any joint or End Site from the source BVH's forward kinematics (computed by
# tests/clients/gltf_world.mjs with three.js's MeshoptDecoder, not by keyfit) is reported with the
# keys, animation bytes (of a compressed view, its compressed bytes) and file bytes. Prints a
# Markdown table, then the goals of the "smaller and faster" issue per clip: keyfit --compress
# meshopt at gltfpack's worst error against gltfpack -cc (goal <= 0.5x), and at a tenth of it
# against gltfpack's default (goal <= 1x), in file bytes. Needs npm and gltfpack (installed when
# missing, as make test-clients does).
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
cp tests/clients/gltf_world.mjs tests/clients/gltf_load.mjs "$NODE/"
# gltf_load.mjs's Draco decoder comes with the clients' packages.
[ -d "$NODE/node_modules/draco3dgltf" ] ||
  (cd "$NODE" && npm install --no-save --no-audit --no-fund --loglevel=error draco3dgltf@1.5.7) >&2

measure() {  # CLIP FILE SCALE -> "worst_mm keys bytes missing"
  node "$NODE/gltf_world.mjs" "$1" "$2" "$3" measure |
    python3 -c 'import json,sys; r=json.load(sys.stdin); print("%.3f %d %d %d" % (r["worst_m"]*1000, r["keys"], r["animation_bytes"], r["missing"]))'
}
row() {  # CLIP TOOL FILE SCALE
  read -r worst keys bytes missing < <(measure "$1" "$3" "$4")
  printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$(basename "$1" .bvh)" "$2" "$bytes" \
    "$(stat -c %s "$3")" "$keys" "$worst" "$([ "$missing" = 0 ] && echo all || echo "$missing missing")"
  echo "$worst" >"$3.worst"
}
GOALS=$W/goals.md
: >"$GOALS"

echo "| clip | tool | animation bytes | file bytes | keys | worst world error (mm) | joints and End Sites |"
echo "|---|---|---:|---:|---:|---:|---|"
while read -r clip scale; do
  src="$M/$clip.bvh"
  [ -f "$src" ] || continue
  d="$W/$clip"
  "$KEYFIT" bake "$src" -o "$d.dense.glb" >/dev/null
  "$NODE/node_modules/.bin/gltf-transform" resample "$d.dense.glb" "$d.resample.glb" >/dev/null 2>&1
  gltfpack -i "$d.dense.glb" -o "$d.gltfpack.glb" >/dev/null 2>&1
  gltfpack -i "$d.dense.glb" -o "$d.gltfpack-c.glb" -c >/dev/null 2>&1
  gltfpack -i "$d.dense.glb" -o "$d.gltfpack-cc.glb" -cc >/dev/null 2>&1
  row "$src" "dense (keyfit bake)" "$d.dense.glb" "$scale"
  row "$src" "gltf-transform resample" "$d.resample.glb" "$scale"
  row "$src" "gltfpack" "$d.gltfpack.glb" "$scale"
  row "$src" "gltfpack -c" "$d.gltfpack-c.glb" "$scale"
  row "$src" "gltfpack -cc" "$d.gltfpack-cc.glb" "$scale"
  at_resample=$(cat "$d.resample.glb.worst")
  at_pack=$(cat "$d.gltfpack.glb.worst")
  tenth_pack=$(python3 -c "print(float('$at_pack') / 10)")
  for tol in "$at_pack" "$tenth_pack"; do
    "$KEYFIT" fit "$src" -o "$d.keyfit_mo_$tol.glb" --world-tolerance "${tol}mm" --compress meshopt -q
    row "$src" "keyfit --world-tolerance ${tol}mm --compress meshopt" "$d.keyfit_mo_$tol.glb" "$scale"
  done
  python3 - "$(basename "$src" .bvh)" "$at_pack" "$(stat -c %s "$d.keyfit_mo_$at_pack.glb")" \
    "$(stat -c %s "$d.gltfpack-cc.glb")" "$tenth_pack" "$(stat -c %s "$d.keyfit_mo_$tenth_pack.glb")" \
    "$(stat -c %s "$d.gltfpack.glb")" >>"$GOALS" <<'PY'
import sys
clip, at, mo, cc, tenth, mo10, pack = sys.argv[1:]
r1, r2 = int(mo) / int(cc), int(mo10) / int(pack)
print(f"| {clip} | {float(at):.2f} | {mo} / {cc} = {r1:.2f}x {'met' if r1 <= 0.5 else 'NOT met'} "
      f"| {float(tenth):.3f} | {mo10} / {pack} = {r2:.2f}x {'met' if r2 <= 1 else 'NOT met'} |")
PY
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
echo
echo "| clip | gltfpack's worst (mm) | keyfit meshopt / gltfpack -cc, file bytes (goal <= 0.5x) | a tenth (mm) | keyfit meshopt / gltfpack, file bytes (goal <= 1x) |"
echo "|---|---:|---|---:|---|"
cat "$GOALS"
