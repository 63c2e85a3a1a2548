#!/usr/bin/env bash
# keyfit verify X X exits 0 on every file of ../shared/mocap (and testdata's walk): a file is
# within any tolerance of itself, however its rotations are written (Euler-filtered or not).
# Also a bake of a fit made with --euler-filter off against its source.
#   tests/cli/verify_self.sh KEYFIT WORK
# Exit 77 (skipped) when ../shared/mocap is absent, unless KEYFIT_REQUIRE_MOCAP is set.
set -uo pipefail
cd "$(dirname "$0")/../.."
KEYFIT=$1
WORK=$2
M=../shared/mocap
mkdir -p "$WORK"
if [ ! -d "$M" ]; then
  echo "../shared/mocap is absent"
  [ -n "${KEYFIT_REQUIRE_MOCAP:-}" ] && exit 1
  exit 77
fi
status=0
self() {  # FILE [OPTIONS...]
  local file=$1
  shift
  "$KEYFIT" verify "$file" "$file" -q "$@"
  local code=$?
  if [ $code -eq 0 ]; then
    echo "ok   verify $(basename "$file") itself"
  else
    echo "FAIL verify $(basename "$file") itself: exit $code"
    status=1
  fi
}
self testdata/walk.bvh
for f in "$M"/*.bvh "$M"/other/*.c3d "$M"/gltf/*.glb "$M"/gltf/*/*.gltf; do
  [ -f "$f" ] && self "$f"
done
self "$M/other/cmu_01_01.amc" --skeleton "$M/other/cmu_01.asf"
# A fit with the filter off, baked: the bake's triples are not the filtered source's.
for f in "$M"/*.bvh; do
  stem=$(basename "$f" .bvh)
  "$KEYFIT" fit "$f" -o "$WORK/$stem.off.keys.json" --euler-filter off -q &&
    "$KEYFIT" bake "$WORK/$stem.off.keys.json" -o "$WORK/$stem.off.bvh" -q &&
    "$KEYFIT" verify "$f" "$WORK/$stem.off.bvh" -q ||
    { echo "FAIL verify $stem against the bake of an unfiltered fit"; status=1; }
done
[ $status -eq 0 ] && echo "every file verifies against itself"
exit $status
