#!/usr/bin/env bash
# keyfit's lower bound (fit --bound) against ../shared/tools/lower_bound.py, channel by channel,
# on testdata/walk.bvh and every ../shared/mocap clip, at 0.5 degrees and 0.1 units with the
# Euler filter off (the tool bounds the file's own values).
#   tests/cli/lower_bound_check.sh KEYFIT WORK
# Exit 77 (skipped) when the tool or Python's numpy and scipy are missing, unless
# KEYFIT_REQUIRE_MOCAP is set.
set -uo pipefail
cd "$(dirname "$0")/../.."
KEYFIT=$1
WORK=$2
TOOL=../shared/tools/lower_bound.py
mkdir -p "$WORK"
if [ ! -f "$TOOL" ] || ! /usr/bin/python3 -c 'import numpy, scipy' 2>/dev/null; then
  echo "lower_bound.py or numpy/scipy missing"
  [ -n "${KEYFIT_REQUIRE_MOCAP:-}" ] && exit 1
  exit 77
fi
clips="testdata/walk.bvh"
for c in ../shared/mocap/*.bvh; do
  [ -f "$c" ] && clips="$clips $c"
done
status=0
for clip in $clips; do
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.keys.json" --bound --euler-filter off \
    --rotation-tolerance 0.5 --position-tolerance 0.1 --report "$WORK/$stem.report.json" -q || status=1
  /usr/bin/python3 "$TOOL" "$clip" 0.5 0.1 --json "$WORK/$stem.lb.json" >/dev/null || status=1
  /usr/bin/python3 - "$WORK/$stem.report.json" "$WORK/$stem.lb.json" "$stem" <<'PY' || status=1
import json, sys
ours = json.load(open(sys.argv[1]))["files"][0]["channels"]
theirs = {r["channel"]: r["groups"] for r in json.load(open(sys.argv[2]))["rows"]}
diff = [(c["name"], c["lower_bound_spans"], theirs[c["name"]]) for c in ours
        if c["lower_bound_spans"] != theirs[c["name"]]]
total = sum(c["lower_bound_spans"] for c in ours)
print(f"{sys.argv[3]}: {len(ours)} channels, keyfit {total} spans, lower_bound.py "
      f"{sum(theirs.values())}; {len(diff)} channels differ {diff[:5]}")
sys.exit(1 if diff or len(ours) != len(theirs) else 0)
PY
done
exit $status
