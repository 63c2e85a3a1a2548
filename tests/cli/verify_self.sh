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
for f in "$M"/*.bvh "$M"/other/*.c3d "$M"/gltf/*.glb "$M"/gltf/*/*.gltf "$M"/fbx/mixamo_*.fbx \
  "$M"/fbx/ufbx_maya_anim_*.fbx; do
  [ -f "$f" ] && self "$f"
done
self "$M/other/cmu_01_01.amc" --skeleton "$M/other/cmu_01.asf"
# A take that starts after 0 s (1/24 s): its fit baked to BVH, which has no start time, verifies
# against it frame for frame (its frames taken from the take's first), not one frame behind.
f="$M/fbx/ufbx_maya_anim_extrapolation_7700_binary.fbx"
if [ -f "$f" ]; then
  "$KEYFIT" fit "$f" -o "$WORK/late_start.keys.json" -q &&
    "$KEYFIT" bake "$WORK/late_start.keys.json" -o "$WORK/late_start.bvh" -q &&
    "$KEYFIT" verify "$f" "$WORK/late_start.bvh" | grep -q "a BVH has no start time: its frames are taken from the source's first, at 0.0416667 s" &&
    "$KEYFIT" verify "$f" "$WORK/late_start.bvh" -q &&
    echo "ok   a take from 1/24 s baked to BVH verifies against it" ||
    { echo "FAIL a take from 1/24 s baked to BVH verifies against it"; status=1; }
fi
# An AMC's fit as FBX and baked to BVH (the ASF's axis frames folded into the joints, joints of one
# and two DOFs among them) against the AMC; the bake's 6 decimals, re-expressed, get 0.1% of room.
asf=("$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc")
"$KEYFIT" fit "${asf[@]}" -o "$WORK/cmu_01_01_amc.fbx" -q &&
  "$KEYFIT" verify "$M/other/cmu_01_01.amc" "$WORK/cmu_01_01_amc.fbx" --skeleton "${asf[0]}" -q &&
  "$KEYFIT" fit "${asf[@]}" -o "$WORK/cmu_01_01_amc.keys.json" -q &&
  "$KEYFIT" bake "$WORK/cmu_01_01_amc.keys.json" -o "$WORK/cmu_01_01_amc.bvh" -q &&
  "$KEYFIT" verify "$M/other/cmu_01_01.amc" "$WORK/cmu_01_01_amc.bvh" --skeleton "${asf[0]}" \
    --rotation-tolerance 0.5005 -q &&
  echo "ok   fit cmu_01_01.amc to FBX and to a baked BVH, verify both" ||
  { echo "FAIL fit cmu_01_01.amc to FBX and to a baked BVH, verify both"; status=1; }
# A fit with the filter off, baked: the bake's triples are not the filtered source's.
for f in "$M"/*.bvh; do
  stem=$(basename "$f" .bvh)
  "$KEYFIT" fit "$f" -o "$WORK/$stem.off.keys.json" --euler-filter off -q &&
    "$KEYFIT" bake "$WORK/$stem.off.keys.json" -o "$WORK/$stem.off.bvh" -q &&
    "$KEYFIT" verify "$f" "$WORK/$stem.off.bvh" -q ||
    { echo "FAIL verify $stem against the bake of an unfiltered fit"; status=1; }
done
# FBX: a fit verifies against its source, and so does a 1 mm world fit baked to BVH (pre-rotations
# folded into ZXY triples, re-expressed by verify in the source's channels; BVH's 6 decimals get
# 0.1% of room) and one written as FBX (read back by keyfit's reader); a file with nothing animated is refused as unsupported (exit 5) with a message naming it, and
# nothing is written.
for f in "$M"/fbx/mixamo_*.fbx "$M"/fbx/ufbx_maya_anim_*.fbx; do
  stem=$(basename "$f" .fbx)
  "$KEYFIT" fit "$f" -o "$WORK/$stem.keys.json" -q &&
    "$KEYFIT" verify "$f" "$WORK/$stem.keys.json" -q &&
    { [[ $stem != mixamo_* ]] ||
      { "$KEYFIT" fit "$f" -o "$WORK/$stem.1mm.keys.json" --world-tolerance 1mm -q &&
        "$KEYFIT" bake "$WORK/$stem.1mm.keys.json" -o "$WORK/$stem.bvh" -q &&
        "$KEYFIT" verify "$f" "$WORK/$stem.bvh" --world-tolerance 1.001mm -q &&
        "$KEYFIT" fit "$f" -o "$WORK/$stem.1mm.fbx" --world-tolerance 1mm -q &&
        "$KEYFIT" verify "$f" "$WORK/$stem.1mm.fbx" --world-tolerance 1mm -q; }; } &&
    echo "ok   fit, verify $stem.fbx" || { echo "FAIL fit, verify $stem.fbx"; status=1; }
done
# ... and one 5 mm off is not within 1 mm.
"$KEYFIT" fit "$M/fbx/mixamo_jump.fbx" -o "$WORK/jump.5mm.keys.json" --world-tolerance 5mm -q &&
  "$KEYFIT" bake "$WORK/jump.5mm.keys.json" -o "$WORK/jump.5mm.bvh" -q
"$KEYFIT" verify "$M/fbx/mixamo_jump.fbx" "$WORK/jump.5mm.bvh" --world-tolerance 1.001mm -q >/dev/null 2>&1
code=$?
[ $code -eq 1 ] && echo "ok   a 5 mm bake of mixamo_jump is outside 1 mm" ||
  { echo "FAIL a 5 mm bake of mixamo_jump: verify exit $code, not 1"; status=1; }
for f in "$M"/fbx/ufbx_maya_human_ik_7400_binary.fbx "$M"/fbx/ufbx_blender_279_ball_6100_ascii.fbx; do
  rm -f "$WORK/none.glb"
  out=$("$KEYFIT" fit "$f" -o "$WORK/none.glb" 2>&1)
  code=$?
  if [ $code -eq 5 ] && echo "$out" | grep -q "^$f: unsupported: no animation: " &&
    [ ! -e "$WORK/none.glb" ]; then
    echo "ok   $(basename "$f"): $out"
  else
    echo "FAIL $(basename "$f"): exit $code: $out"
    status=1
  fi
done
[ $status -eq 0 ] && echo "every file verifies against itself"
exit $status
