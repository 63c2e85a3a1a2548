#!/usr/bin/env bash
# bench/batch_bench.sh [BUILD_DIR] [COPIES]: keyfit batch's throughput on the shared BVH clips
# repeated to COPIES copies each (default 40: 360 files), with 1 and 2 workers (--jobs), and the
# manifest's overhead: a resumed run over the finished dataset does nothing but find the clips and
# hash every input and output, so its time over a full run's is what hashing costs. Prints a
# Markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
COPIES=${2:-40}
KEYFIT="$BUILD/keyfit"
W="$BUILD/batch_bench"
M=../shared/mocap
rm -rf "$W"
mkdir -p "$W/data"
for f in "$M"/*.bvh; do
  for i in $(seq 1 "$COPIES"); do cp "$f" "$W/data/$(basename "$f" .bvh)_$i.bvh"; done
done
files=$(ls "$W/data" | wc -l)
samples=$(python3 - "$W/data" <<'PY'
import os, sys
total = 0
for name in os.listdir(sys.argv[1]):
    text = open(os.path.join(sys.argv[1], name)).read()
    channels = sum(int(l.split()[1]) for l in text.splitlines() if l.strip().startswith("CHANNELS"))
    frames = int(next(l for l in text.splitlines() if l.startswith("Frames:")).split()[1])
    total += channels * frames
print(total)
PY
)
bytes=$(du -sb "$W/data" | cut -f1)
echo "| run | workers | seconds | clips/s | M channel-samples/s |"
echo "|---|---:|---:|---:|---:|"
for jobs in 1 2; do
  start=$(date +%s.%N)
  "$KEYFIT" batch "$W/data" -o "$W/out$jobs" --jobs "$jobs" -q
  end=$(date +%s.%N)
  s=$(python3 -c "print(f'{$end - $start:.2f}')")
  python3 -c "print(f'| fit {$files} files ({$bytes / 1e6:.1f} MB, {$samples / 1e6:.1f} M samples) | $jobs | $s | {$files / $s:.1f} | {$samples / $s / 1e6:.2f} |')"
done
start=$(date +%s.%N)
"$KEYFIT" batch "$W/data" -o "$W/out2" --jobs 2 -q
end=$(date +%s.%N)
python3 -c "print(f'| resume, all done (find + hash every input and output) | 2 | {$end - $start:.2f} | | |')"
