#!/usr/bin/env bash
# make fuzz: runs each reader's libFuzzer harness for SECONDS, seeded with testdata/ and the kept
# corpus; merges what it found into tests/fuzz/corpus/READER (small files that reach new code) and
# leaves any crash in tests/fuzz/regressions/READER/ (then kept: ctest replays both).
#   tests/fuzz/run.sh BUILD_FUZZ_DIR SECONDS
set -uo pipefail
cd "$(dirname "$0")/../.."
BUILD=$1
SECONDS_EACH=${2:-60}
status=0
for reader in ${READERS:-bvh csv asf amc keyfile gltf c3d fbx}; do
  corpus="$BUILD/corpus/$reader"
  kept="tests/fuzz/corpus/$reader"
  crashes="tests/fuzz/regressions/$reader"
  mkdir -p "$corpus" "$kept" "$crashes"
  log="$BUILD/fuzz_$reader.log"
  "$BUILD/keyfit_fuzz_$reader" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix="$crashes/" "$corpus" "$kept" testdata \
    >"$log" 2>&1
  code=$?
  runs=$(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$')
  echo "fuzz $reader: ${SECONDS_EACH} s, ${runs:-?} executions, exit $code"
  [ $code -eq 0 ] || { status=1; tail -30 "$log"; }
  # Keep a minimal corpus that covers what this run reached.
  "$BUILD/keyfit_fuzz_$reader" -merge=1 -max_len=65536 "$kept" "$corpus" >/dev/null 2>&1
done
exit $status
