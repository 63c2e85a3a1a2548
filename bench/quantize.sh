#!/usr/bin/env bash
# --quantize under a world bound (issue 24 part 1): for each shared clip of known unit, at 1 mm and
# 10 mm, CUBICSPLINE (the default) and LINEAR, `keyfit fit CLIP.bvh -o OUT.glb --units U
# --world-tolerance W --quantize --threads 1`: the file's bytes, its rotation tracks as int8 /
# int16 / float32 (their accessors' componentType), and the fastest of RUNS fits (the whole
# process). With a second KEYFIT (an older build, say) each row has its bytes and time too.
#   bench/quantize.sh [KEYFIT] [RUNS] [OTHER_KEYFIT]
set -euo pipefail
cd "$(dirname "$0")/.."
KEYFIT=${1:-build/keyfit}
RUNS=${2:-3}
OTHER=${3:-}
M=../shared/mocap
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

# KEYFIT OUT ARGS...: the fastest of RUNS fits, in seconds.
fastest() {
  local keyfit=$1 out=$2 best=""
  shift 2
  for _ in $(seq "$RUNS"); do
    local s e t
    s=$(date +%s.%N)
    "$keyfit" fit "$@" -o "$out" --threads 1 -q
    e=$(date +%s.%N)
    t=$(python3 -c "print(f'{$e - $s:.3f}')")
    if [ -z "$best" ] || python3 -c "import sys; sys.exit(0 if $t < $best else 1)"; then best=$t; fi
  done
  echo "$best"
}

# The rotation accessors of a .glb's animations by component type: int8/int16/float32.
types() {
  python3 - "$1" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
doc = json.loads(b[20:20 + struct.unpack("<I", b[12:16])[0]])
n = {5120: 0, 5122: 0, 5126: 0}
for a in doc.get("animations", []):
    for c in a["channels"]:
        if c["target"]["path"] == "rotation":
            n[doc["accessors"][a["samplers"][c["sampler"]]["output"]]["componentType"]] += 1
print(f"{n[5120]}/{n[5122]}/{n[5126]}")
PY
}

printf '| clip | world | interpolation | bytes | rotations int8/int16/float | s |'
[ -n "$OTHER" ] && printf ' other bytes | other s |'
printf '\n'
while read -r clip units; do
  for world in 1mm 10mm; do
    for interp in cubic linear; do
      args=("$M/$clip.bvh" --units "$units" --world-tolerance "$world" --quantize --interpolation "$interp")
      t=$(fastest "$KEYFIT" "$WORK/new.glb" "${args[@]}")
      printf '| %s | %s | %s | %s | %s | %s |' "$clip" "$world" "$interp" \
        "$(stat -c %s "$WORK/new.glb")" "$(types "$WORK/new.glb")" "$t"
      if [ -n "$OTHER" ]; then
        o=$(fastest "$OTHER" "$WORK/old.glb" "${args[@]}")
        printf ' %s | %s |' "$(stat -c %s "$WORK/old.glb")" "$o"
      fi
      printf '\n'
    done
  done
done <<'CLIPS'
bandai_ds1_walk_happy_001 cm
bandai_ds2_walk-turn-left_normal_001 cm
cmu_05_20_cgspeed_daz cm
cmu_pirouette_threejs2018_daz cm
pybvh_test3_mixed_orders_fingers in
CLIPS
