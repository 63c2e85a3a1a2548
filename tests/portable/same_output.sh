#!/usr/bin/env bash
# The same files from keyfit built by g++ and by clang: keys and glTF of testdata and of every
# ../shared/mocap BVH, byte for byte. (Observed equal; docs/architecture.md says what keyfit
# promises across compilers.)
#   tests/portable/same_output.sh GCC_BUILD CLANG_BUILD
set -uo pipefail
cd "$(dirname "$0")/../.."
A=$1/keyfit
B=$2/keyfit
WORK=$2/same_output
mkdir -p "$WORK"
status=0
for clip in testdata/walk.bvh ../shared/mocap/*.bvh; do
  [ -f "$clip" ] || continue
  stem=$(basename "$clip" .bvh)
  for out in keys.json glb; do
    "$A" fit "$clip" -o "$WORK/$stem.gcc.$out" --units cm -q &&
      "$B" fit "$clip" -o "$WORK/$stem.clang.$out" --units cm -q || { status=1; continue; }
    if cmp -s "$WORK/$stem.gcc.$out" "$WORK/$stem.clang.$out"; then
      echo "ok   $stem.$out: the same bytes from g++ and clang"
    else
      echo "FAIL $stem.$out differs between g++ and clang"
      status=1
    fi
  done
done
exit $status
