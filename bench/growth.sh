#!/usr/bin/env bash
# Growth of the glTF path with a clip's length: ../shared/mocap's cmu_01_01 (2,752 frames at
# 120 fps) played forward and back 2 and 20 times, each fitted by `keyfit fit CLIP.bvh -o
# OUT.glb --rotation-error joint --scale 0.01 --threads 1` (the whole process) RUNS times; prints
# each length's median time and the ratio 20x / 2x (the target: at most 12x for 10x the frames).
# Two kinds of clip: "whole", every frame, so that its first frame (a T-pose, which jumps 121
# degrees into the take) comes back at every turn, 9 times in the 20x clip; and "no T-pose",
# without that frame.
#   bench/growth.sh [KEYFIT] [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
KEYFIT=${1:-build/keyfit}
RUNS=${2:-3}
SOURCE=../shared/mocap/cmu_01_01_jumps_fairmotion.bvh
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
python3 - "$SOURCE" "$WORK" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
m = next(i for i, l in enumerate(lines) if l.strip() == "MOTION")
head, frame_time = lines[:m + 1], lines[m + 2]
frames = [l for l in lines[m + 3:] if l.strip()]
for kind, body in (("whole", frames), ("no_tpose", frames[1:])):
    for n in (2, 20):
        out = []
        for k in range(n):
            out += body if k % 2 == 0 else body[::-1]
        with open(f"{sys.argv[2]}/{kind}{n}.bvh", "w") as f:
            f.write("\n".join(head + [f"Frames: {len(out)}", frame_time] + out) + "\n")
PY
median() {
  sort -g | awk '{a[NR] = $1} END {printf "%.3f\n", (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'
}
for kind in whole no_tpose; do
  declare -A t=()
  for n in 2 20; do
    times=()
    for _ in $(seq "$RUNS"); do
      start=$(date +%s.%N)
      "$KEYFIT" fit "$WORK/$kind$n.bvh" -o "$WORK/$kind$n.glb" --rotation-error joint --scale 0.01 \
        --threads 1 -q
      times+=("$(echo "$(date +%s.%N) - $start" | bc)")
    done
    t[$n]=$(printf '%s\n' "${times[@]}" | median)
    echo "$kind ${n}x: $(printf '%.2f ' "${times[@]}")s, median ${t[$n]} s, $(stat -c %s "$WORK/$kind$n.glb") bytes"
  done
  echo "$kind: 20x / 2x = $(echo "scale=2; ${t[20]} / ${t[2]}" | bc)"
  unset t
done
