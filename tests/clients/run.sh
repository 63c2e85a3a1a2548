#!/usr/bin/env bash
# make test-clients: keyfit's output checked by the real clients people load it in.
#   tests/clients/run.sh BUILD_DIR
# Blender 3.4 (Debian's): a --world-tolerance fit, baked to BVH, imported by Blender's own BVH
# importer next to its source; Blender's forward kinematics must agree that every bone stays
# within the bound, and with the distances keyfit reported.
set -uo pipefail
cd "$(dirname "$0")/../.."
BUILD="${1:-build}"
KEYFIT="$BUILD/keyfit"
WORK="$BUILD/clients"
rm -rf "$WORK" && mkdir -p "$WORK"
passed=0
failed=0

check() {  # NAME COMMAND...
  local name=$1
  shift
  if "$@" >"$WORK/$name.log" 2>&1; then
    passed=$((passed + 1))
    echo "ok   $name: $(grep -h '^blender:' "$WORK/$name.log" || true)"
  else
    failed=$((failed + 1))
    echo "FAIL $name"
    sed 's/^/  /' "$WORK/$name.log" | grep -v '^  $' | tail -20
  fi
}

# CLIP BOUND(file units) LENGTH(for keyfit)
blender_world() {
  local clip=$1 bound=$2 length=$3 stem
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.keys.json" --world-tolerance "$length" \
    --report "$WORK/$stem.report.json" -q &&
    "$KEYFIT" bake "$WORK/$stem.keys.json" -o "$WORK/$stem.baked.bvh" >/dev/null &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_world.py -- "$clip" "$WORK/$stem.baked.bvh" \
      "$WORK/$stem.report.json" "$bound"
}

check blender_world_walk blender_world testdata/walk.bvh 0.5 5mm
if [ -f ../shared/mocap/cmu_05_20_cgspeed_daz.bvh ]; then
  check blender_world_cmu_05_20 blender_world ../shared/mocap/cmu_05_20_cgspeed_daz.bvh 0.5 5mm
elif [ -n "${KEYFIT_REQUIRE_MOCAP:-}" ]; then
  echo "FAIL blender_world_cmu_05_20: ../shared/mocap is absent (KEYFIT_REQUIRE_MOCAP)"
  failed=$((failed + 1))
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
