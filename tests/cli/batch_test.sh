#!/usr/bin/env bash
# keyfit batch end to end: a dataset of testdata clips (and ../shared/mocap's when present, with
# a bad file among them), fitted, resumed after SIGKILL at several moments (no clip lost, none
# twice, no partial file, the outputs those of an uninterrupted run byte for byte), sharded in 3
# and merged (the same outputs and records as one run), and the bad-input cases with their
# messages.
#   tests/cli/batch_test.sh KEYFIT WORK
set -uo pipefail
KEYFIT=$(realpath "$1")
WORK=$(realpath -m "$2")
cd "$(dirname "$0")/../.."
M=../shared/mocap
rm -rf "$WORK"
mkdir -p "$WORK"
failed=0
ok() { echo "ok   $1"; }
fail() {
  echo "FAIL $1"
  failed=1
}
check() {  # NAME CONDITION...
  local name=$1
  shift
  if "$@"; then ok "$name"; else fail "$name"; fi
}

# The dataset: the walk under several names and folders, a CSV, a bad BVH, and the shared BVHs.
D="$WORK/data"
mkdir -p "$D/a/deep" "$D/b"
for i in 1 2 3 4 5 6; do cp testdata/walk.bvh "$D/a/walk$i.bvh"; done
cp testdata/walk.bvh "$D/a/deep/walk.bvh"
cp testdata/csv/nonuniform.csv "$D/b/"
printf 'HIERARCHY\nROOT Hips\n{\n' >"$D/b/broken.bvh"
if [ -d "$M" ]; then
  mkdir -p "$D/mocap"
  for f in "$M"/cmu_*.bvh "$M"/bandai_*.bvh; do cp "$f" "$D/mocap/"; done
fi
clips=$(find "$D" -type f | wc -l)

lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
same() { [ -s "$1" ] && cmp -s "$1" "$2"; }  # equal, and not both empty
# The manifest's records without their times (what two runs of the same work share).
records() {
  python3 -c '
import json, sys
for line in open(sys.argv[1]):
    r = json.loads(line)
    r.pop("seconds"); r.pop("root")
    print(json.dumps(r, sort_keys=True))' "$1" | sort
}
outputs() { (cd "$1" && find . -name '*.keys.json' -print0 | sort -z | xargs -0 sha256sum); }

# One uninterrupted run: the reference.
"$KEYFIT" batch "$D" -o "$WORK/one" -q --jobs 2
code=$?
check "a bad clip does not stop the run; exit 3 says some failed" [ $code -eq 3 ]
check "one manifest line a clip" [ "$(lines "$WORK/one/manifest.jsonl")" -eq "$clips" ]
check "the bad clip's line says why" grep -q '"message":"[^"]*broken.bvh:4:1: unexpected end of file.*"status":"failed"' "$WORK/one/manifest.jsonl"
check "outputs mirror the input tree" [ -f "$WORK/one/a/deep/walk.keys.json" ] && [ -f "$WORK/one/b/nonuniform.keys.json" ]
check "summary.csv has a row a clip" [ "$(($(lines "$WORK/one/summary.csv") - 1))" -eq "$clips" ]
check "summary.html" grep -q "The 20 worst clips" "$WORK/one/summary.html"
"$KEYFIT" verify "$D/a/walk1.bvh" "$WORK/one/a/walk1.keys.json" -q
check "an output verifies against its input" [ $? -eq 0 ]

# Resumed: nothing to do.
out=$("$KEYFIT" batch "$D" -o "$WORK/one" 2>&1)
check "a resumed run skips what is done (and retries nothing failed)" \
  grep -q "0 fitted, 0 outside tolerance, 1 failed, $((clips - 1)) skipped" <<<"$out"
check "a resumed run adds no line" [ "$(lines "$WORK/one/manifest.jsonl")" -eq "$clips" ]
# An edited input, a removed output: fitted again; other settings: every clip again, said.
printf '\n' >>"$D/a/walk2.bvh"
rm "$WORK/one/a/walk3.keys.json"
out=$("$KEYFIT" batch "$D" -o "$WORK/one" 2>&1)
check "an edited input and a lost output are fitted again" grep -q "^$WORK/one: 2 fitted" <<<"$out"
check "still one line a clip" [ "$(lines "$WORK/one/manifest.jsonl")" -eq "$clips" ]
out=$("$KEYFIT" batch "$D" -o "$WORK/one" --rotation-tolerance 0.4 2>&1)
check "other settings fit every clip again, and say so" grep -q "done before with other settings" <<<"$out"
"$KEYFIT" batch "$D" -o "$WORK/one" -q   # back to the defaults
out=$("$KEYFIT" batch "$D" -o "$WORK/one" --retry-failed 2>&1)
check "--retry-failed fits only the failed clip" grep -q "0 fitted, 0 outside tolerance, 1 failed, $((clips - 1)) skipped" <<<"$out"
records "$WORK/one/manifest.jsonl" >"$WORK/one.records"
outputs "$WORK/one" >"$WORK/one.outputs"

# Killed with SIGKILL at several moments, then resumed: no clip lost, none twice, no partial file.
for moment in 1 3 5; do
  K="$WORK/killed$moment"
  "$KEYFIT" batch "$D" -o "$K" -q --jobs 1 &
  pid=$!
  for _ in $(seq 1 400); do
    [ "$(lines "$K/manifest.jsonl")" -ge "$moment" ] && break
    kill -0 $pid 2>/dev/null || break
    sleep 0.01
  done
  kill -9 $pid 2>/dev/null
  wait $pid 2>/dev/null
  before=$(lines "$K/manifest.jsonl")
  "$KEYFIT" batch "$D" -o "$K" -q --jobs 2
  check "killed after $before of $clips clips, resumed: one line a clip" \
    [ "$(lines "$K/manifest.jsonl")" -eq "$clips" ]
  check "killed at $moment: no temporary left" [ -z "$(find "$K" -name '*.tmp.*')" ]
  records "$K/manifest.jsonl" >"$K.records"
  outputs "$K" >"$K.outputs"
  check "killed at $moment: the records of an uninterrupted run" same "$K.records" "$WORK/one.records"
  check "killed at $moment: its outputs byte for byte" same "$K.outputs" "$WORK/one.outputs"
done
# A manifest line cut short (a kill mid-write): left out, said, the clip fitted again.
K="$WORK/cut"
cp -r "$WORK/one" "$K"
head -c -40 "$WORK/one/manifest.jsonl" >"$K/manifest.jsonl"
out=$("$KEYFIT" batch "$D" -o "$K" 2>&1)
check "a line cut short is said and its clip fitted again" grep -q "was cut short" <<<"$out"
records "$K/manifest.jsonl" >"$K.records"
check "then the records of an uninterrupted run" same "$K.records" "$WORK/one.records"
# A line that is not JSON in the middle: refused, naming the line; nothing lost.
K="$WORK/garbled"
cp -r "$WORK/one" "$K"
sed -i '2s/.*/{not json/' "$K/manifest.jsonl"
out=$("$KEYFIT" batch "$D" -o "$K" 2>&1)
check "a garbled line is an error naming it (exit 3)" \
  grep -q "manifest.jsonl:2: not a manifest record" <<<"$out"
check "and the manifest is left as it was" [ "$(lines "$K/manifest.jsonl")" -eq "$clips" ]

# Sharded in 3, merged: the records and outputs of one run.
S="$WORK/sharded"
for i in 0 1 2; do "$KEYFIT" batch "$D" -o "$S" --shard "$i/3" -q; done
"$KEYFIT" batch --merge "$S" -q
code=$?
check "merge exits 3 (a clip failed)" [ $code -eq 3 ]
records "$S/manifest.jsonl" >"$S.records"
outputs "$S" >"$S.outputs"
check "3 shards merged: the records of one run" same "$S.records" "$WORK/one.records"
check "3 shards merged: its outputs byte for byte" same "$S.outputs" "$WORK/one.outputs"
# A shard that did not run: its clips are named.
S2="$WORK/missing"
for i in 0 2; do "$KEYFIT" batch "$D" -o "$S2" --shard "$i/3" -q; done
out=$("$KEYFIT" batch --merge "$S2" 2>&1)
check "merge names the inputs no shard did" grep -q "not done by any shard" <<<"$out"

# Bad input: a clear message, exit 2, nothing done.
expect() {  # NAME MESSAGE ARGS...
  local name=$1 message=$2
  shift 2
  local out
  out=$("$KEYFIT" batch "$@" 2>&1)
  local code=$?
  if [ $code -eq 2 ] && grep -qF -- "$message" <<<"$out"; then ok "$name"; else
    fail "$name: exit $code: $out"
  fi
}
expect "--shard 3/2" "part 3 of 2 does not exist" "$D" -o "$WORK/x" --shard 3/2
expect "--shard 0/0" "must be at least 1" "$D" -o "$WORK/x" --shard 0/0
expect "--shard x" "give I/N" "$D" -o "$WORK/x" --shard x
mkdir -p "$WORK/loop/inner"
ln -s .. "$WORK/loop/inner/up"
expect "a symlink loop" "a symbolic link loop" "$WORK/loop" -o "$WORK/x"
mkdir -p "$WORK/twice/a" "$WORK/twice/b"
cp testdata/walk.bvh "$WORK/twice/a/walk.bvh"
cp testdata/walk.bvh "$WORK/twice/a/walk.csv" 2>/dev/null
expect "two inputs, one output" "would both be written to" "$WORK/twice/a" -o "$WORK/x"
expect "no such input" "no such file or directory" "$WORK/nothing" -o "$WORK/x"
expect "an unknown per-path option" "unknown option" "$D" -o "$WORK/x" --set "a/*:rotaton-tolerance=1"
check "nothing written for a refused batch" [ ! -e "$WORK/x/manifest.jsonl" ]

# A profile and per-path options: the settings hash follows them.
echo '{"rotation-tolerance": 0.3, "paths": {"deep/*": {"keys": "per-joint"}}}' >"$WORK/profile.json"
"$KEYFIT" batch "$D/a" -o "$WORK/profiled" --options "$WORK/profile.json" -q
"$KEYFIT" fit "$D/a/deep/walk.bvh" -o "$WORK/deep.keys.json" --rotation-tolerance 0.3 --keys per-joint -q
check "a profile's per-path options are those the clip was fitted with" \
  same "$WORK/deep.keys.json" "$WORK/profiled/deep/walk.keys.json"

# --take picks each FBX clip's take: the clips of other formats, which have none, are fitted as
# without it.
"$KEYFIT" batch "$D/a/deep" -o "$WORK/take" --take "Take 001" -q
check "--take leaves a BVH clip as it is" same "$WORK/take/walk.keys.json" "$WORK/one/a/deep/walk.keys.json"

# Per-clip HTML reports, linked from the summary; glTF outputs.
"$KEYFIT" batch "$D/a" -o "$WORK/html" --html -q
check "--html writes each clip's report" [ -f "$WORK/html/reports/deep/walk.html" ]
check "the summary links the worst clips to their reports" \
  grep -q 'href="reports/deep/walk.html"' "$WORK/html/summary.html"
"$KEYFIT" batch "$D/a/deep" "$D/b" -o "$WORK/glb" --format glb --units cm -q
check "--format glb: glTF at the mirrored paths (several inputs under their names)" \
  [ -f "$WORK/glb/deep/walk.glb" ]
"$KEYFIT" verify "$D/a/deep/walk.bvh" "$WORK/glb/deep/walk.glb" --units cm -q
check "and the glTF verifies against its input" [ $? -eq 0 ]
check "a CSV without a skeleton cannot be glTF: its line says why" \
  grep -q '"status":"failed"' <(grep nonuniform "$WORK/glb/manifest.jsonl")
# A glTF among keyframe files (--format keys, the default): its animations are refitted into a
# .glb beside them (a glTF is fitted to glTF), not refused.
mkdir -p "$WORK/mixed"
cp testdata/walk.bvh testdata/gltf/two_animations.gltf "$WORK/mixed/"
"$KEYFIT" batch "$WORK/mixed" -o "$WORK/mixed_out" -q
check "--format keys: a glTF input is refitted to .glb, the BVH to keys" \
  [ $? -eq 0 ] && [ -f "$WORK/mixed_out/two_animations.glb" ] && [ -f "$WORK/mixed_out/walk.keys.json" ]
check "and the .glb verifies against its glTF" \
  "$KEYFIT" verify "$WORK/mixed/two_animations.gltf" "$WORK/mixed_out/two_animations.glb" -q

exit $failed
