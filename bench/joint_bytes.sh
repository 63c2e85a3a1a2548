#!/usr/bin/env bash
# The joint-bound glTF of every BVH clip of ../shared/mocap: `keyfit fit CLIP.bvh -o CLIP.glb
# --scale 0.01 --rotation-error joint --rotation-tolerance 0.5 --threads 1` (glTF's default
# bound, 0.5 degrees a joint), its animation bytes and worst joint angle as the report measures
# the file written, beside a second keyfit's (another build's) when given.
#   bench/joint_bytes.sh [KEYFIT] [OTHER_KEYFIT] [extra fit options...]
set -euo pipefail
cd "$(dirname "$0")/.."
KEYFIT=${1:-build/keyfit}
OTHER=${2:-}
shift $(($# < 2 ? $# : 2))
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
fit() {  # fit BIN TAG CLIP -> the report's path
  local stem
  stem=$(basename "$3" .bvh)
  "$1" fit "$3" -o "$WORK/$stem.$2.glb" --scale 0.01 --rotation-error joint \
    --rotation-tolerance 0.5 --threads 1 --report "$WORK/$stem.$2.json" -q "${@:4}"
  echo "$WORK/$stem.$2.json"
}
rows=()
for f in ../shared/mocap/*.bvh; do
  a=$(fit "$KEYFIT" this "$f" "$@")
  b=-
  [ -n "$OTHER" ] && b=$(fit "$OTHER" other "$f" "$@")
  rows+=("$(basename "$f" .bvh)" "$a" "$b")
done
python3 - "${rows[@]}" <<'PY'
import json, sys
args = sys.argv[1:]
other = args[2] != "-"
print("| clip | bytes | worst angle (deg) |" + (" other's bytes | other's worst | bytes / other's |" if other else ""))
print("|---|---|---|" + ("---|---|---|" if other else ""))
total = total_other = 0
for i in range(0, len(args), 3):
    stem, a, b = args[i:i + 3]
    fa = json.load(open(a))["files"][0]
    line = f"| {stem} | {fa['animation_bytes']:,} | {fa['totals']['max_joint_angle_deg']:.4f} |"
    total += fa["animation_bytes"]
    if other:
        fb = json.load(open(b))["files"][0]
        total_other += fb["animation_bytes"]
        line += (f" {fb['animation_bytes']:,} | {fb['totals']['max_joint_angle_deg']:.4f} |"
                 f" {fa['animation_bytes'] / fb['animation_bytes']:.3f} |")
    print(line)
print(f"| total | {total:,} | |" + (f" {total_other:,} | | {total / total_other:.3f} |" if other else ""))
PY
