#!/usr/bin/env bash
# make test-clients: keyfit's output checked by the real clients people load it in.
#   tests/clients/run.sh BUILD_DIR
# Blender 3.4 (Debian's): a --world-tolerance fit, baked to BVH, imported by Blender's own BVH
# importer next to its source; Blender's forward kinematics must agree that every bone stays
# within the bound, and with the distances keyfit reported.
# glTF: every file keyfit writes here passes the Khronos glTF-Validator with 0 errors and 0
# warnings; three.js (GLTFLoader + AnimationMixer, in node) plays it and every joint and End Site
# stays within the world bound of the source BVH's forward kinematics (computed by the test), as
# keyfit reported; Blender's glTF importer builds the armature with every key.
# glTF refits (every file of testdata/gltf and ../shared/mocap/gltf): the validator finds no issue
# in the output that the input did not have; three.js plays input and output of every animation at
# 120 fps and every node, mesh corner and morph weight agrees within the bound keyfit reported.
# The node packages (tests/clients/node/package-lock.json) are installed into BUILD_DIR/node.
set -uo pipefail
cd "$(dirname "$0")/../.."
BUILD="${1:-build}"
KEYFIT="$BUILD/keyfit"
WORK="$BUILD/clients"
rm -rf "$WORK" && mkdir -p "$WORK"
NODE="$BUILD/node"
if ! cmp -s tests/clients/node/package-lock.json "$NODE/package-lock.json" ||
  [ ! -d "$NODE/node_modules/three" ]; then
  rm -rf "$NODE" && mkdir -p "$NODE" &&
    cp tests/clients/node/package.json tests/clients/node/package-lock.json "$NODE/" &&
    (cd "$NODE" && npm ci --no-audit --no-fund --loglevel=error) ||
    { echo "FAIL npm ci of the glTF clients"; exit 1; }
fi
cp tests/clients/gltf_validate.cjs tests/clients/gltf_world.mjs tests/clients/gltf_compare.mjs \
  tests/clients/gltf_same_issues.cjs tests/clients/gltf_load.mjs tests/clients/fbx_reference.mjs \
  tests/clients/gltf_export_three.mjs "$NODE/"
passed=0
failed=0

# CHECKS=TEXT: only the checks whose name has TEXT in it (while working on them).
check() {  # NAME COMMAND...
  local name=$1
  shift
  [[ -z ${CHECKS:-} || $name == *"$CHECKS"* ]] || return 0
  if "$@" >"$WORK/$name.log" 2>&1; then
    passed=$((passed + 1))
    echo "ok   $name"
    grep -h '^blender:\|^three:\|^chromium:\|^c3d:\|^validator:\|^fbx:' "$WORK/$name.log" | sed 's/^/       /'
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

# CLIP UNITS WORLD(for keyfit, file units) METRES_PER_UNIT BOUND_M
# A CUBICSPLINE .glb, a LINEAR .gltf (+ .bin), a --quantize .glb and a --compress meshopt .glb,
# fitted to the world bound: validated and played by three.js (with its MeshoptDecoder) against the
# source; an angle-only fit (glTF's default bound, 0.5 degrees a joint), and one with --quantize
# (int16 CUBICSPLINE rotations among its tracks), played by three.js against the source's joint
# angles; they and the LINEAR one imported by Blender.
gltf_clients() {
  local clip=$1 units=$2 world=$3 scale=$4 bound=$5 stem
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.glb" --units "$units" --world-tolerance "$world" \
    --report "$WORK/$stem.glb.json" -q &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.linear.gltf" --units "$units" \
      --world-tolerance "$world" --interpolation linear --report "$WORK/$stem.linear.json" -q &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.angle.gltf" --units "$units" \
      --report "$WORK/$stem.angle.json" -q &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.q.glb" --units "$units" --world-tolerance "$world" \
      --quantize --report "$WORK/$stem.q.json" -q &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.mo.glb" --units "$units" --world-tolerance "$world" \
      --compress meshopt --report "$WORK/$stem.mo.json" -q &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.qa.gltf" --units "$units" --quantize \
      --report "$WORK/$stem.qa.json" -q &&
    grep -q '"componentType": *5122' "$WORK/$stem.qa.gltf" &&
    node "$NODE/gltf_validate.cjs" "$WORK/$stem.glb" "$WORK/$stem.linear.gltf" \
      "$WORK/$stem.angle.gltf" "$WORK/$stem.q.glb" "$WORK/$stem.mo.glb" "$WORK/$stem.qa.gltf" &&
    BETWEEN=4 ANGLE_DEG=0.5 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.qa.gltf" "$scale" 1e9 \
      "$WORK/$stem.qa.json" &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_gltf.py -- "$clip" "$WORK/$stem.qa.gltf" "$scale" "$bound" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.q.glb" "$scale" "$bound" "$WORK/$stem.q.json" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.mo.glb" "$scale" "$bound" "$WORK/$stem.mo.json" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.glb" "$scale" "$bound" "$WORK/$stem.glb.json" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.linear.gltf" "$scale" "$bound" \
      "$WORK/$stem.linear.json" &&
    BETWEEN=4 ANGLE_DEG=0.5 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.angle.gltf" "$scale" 1e9 \
      "$WORK/$stem.angle.json" &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_gltf.py -- "$clip" "$WORK/$stem.angle.gltf" "$scale" "$bound" &&
    "$KEYFIT" bake "$WORK/$stem.linear.gltf" -o "$WORK/$stem.slerp.bvh" >/dev/null &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_gltf.py -- "$clip" "$WORK/$stem.linear.gltf" "$scale" \
      "$bound" linear "$WORK/$stem.slerp.bvh"
}

# CLIP UNITS WORLD(for keyfit, file units) METRES_PER_UNIT BOUND_M
# --quantize under a world bound: rotations int8 where the bound holds (the file must have some),
# validated, played by three.js (which does not normalize them) at every frame and 3 points inside
# each, and the LINEAR one imported by Blender and measured there.
gltf_int8() {
  local clip=$1 units=$2 world=$3 scale=$4 bound=$5 stem
  stem=$(basename "$clip" .bvh).int8
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.glb" --units "$units" --world-tolerance "$world" \
    --quantize --report "$WORK/$stem.glb.json" -q &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.linear.gltf" --units "$units" --world-tolerance "$world" \
      --quantize --interpolation linear --report "$WORK/$stem.linear.json" -q &&
    grep -aq '"componentType":5120' "$WORK/$stem.glb" &&
    grep -q '"componentType": *5120' "$WORK/$stem.linear.gltf" &&
    node "$NODE/gltf_validate.cjs" "$WORK/$stem.glb" "$WORK/$stem.linear.gltf" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.glb" "$scale" "$bound" \
      "$WORK/$stem.glb.json" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.linear.gltf" "$scale" "$bound" \
      "$WORK/$stem.linear.json" &&
    "$KEYFIT" bake "$WORK/$stem.linear.gltf" -o "$WORK/$stem.slerp.bvh" >/dev/null &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_gltf.py -- "$clip" "$WORK/$stem.linear.gltf" "$scale" \
      "$bound" linear "$WORK/$stem.slerp.bvh"
}

# glTF in: a dense glTF of the clip (keyfit bake) refitted to a world bound, the animation replaced
# in place; validated and played by three.js against the source BVH.
gltf_refit() {
  "$KEYFIT" bake testdata/walk.bvh -o "$WORK/walk.dense.glb" &&
    "$KEYFIT" fit "$WORK/walk.dense.glb" -o "$WORK/walk.refit.glb" --world-tolerance 1mm \
      --report "$WORK/walk.refit.json" -q &&
    node "$NODE/gltf_validate.cjs" "$WORK/walk.dense.glb" "$WORK/walk.refit.glb" &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" testdata/walk.bvh "$WORK/walk.refit.glb" 0.01 0.001
}

# A glTF as users have it, refitted (every animation): the validator finds nothing new in the
# output, and three.js plays input and output at 120 fps and finds every node, mesh corner and
# morph weight within the bound keyfit reported. FILE [OPTIONS...]
gltf_refit_clients() {
  local in=$1 stem
  shift
  stem=$(basename "$in")
  stem=${stem%.*}
  "$KEYFIT" fit "$in" -o "$WORK/$stem.refit.glb" --report "$WORK/$stem.refit.json" -q "$@" &&
    node "$NODE/gltf_same_issues.cjs" "$in" "$WORK/$stem.refit.glb" &&
    node "$NODE/gltf_compare.mjs" "$in" "$WORK/$stem.refit.glb" "$WORK/$stem.refit.json"
}

# The Blender add-on (io/blender): a fit imported headless must play, at every frame, as
# keyfit's own evaluation (its baked BVH, by forward kinematics computed in Blender's Python).
blender_import() {  # CLIP
  local clip=$1 stem
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.keys.json" -q &&
    "$KEYFIT" bake "$WORK/$stem.keys.json" -o "$WORK/$stem.keys.bvh" >/dev/null &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python io/blender/keyfit_import.py -- "$WORK/$stem.keys.json" "$WORK/$stem.blend" &&
    [ -f "$WORK/$stem.blend" ] &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_import.py -- "$WORK/$stem.keys.json" "$WORK/$stem.keys.bvh"
}
# Every tangent rule, broken tangents, jumps, keys between frames, every extrapolation mode on
# either side, 20 frames before and 3.4 s after: F-Curve by F-Curve and by forward kinematics.
blender_synthetic() {
  python3 tests/clients/make_synthetic_keys.py "$WORK/synthetic.keys.json" &&
    "$KEYFIT" bake "$WORK/synthetic.keys.json" -o "$WORK/synthetic.bvh" --start -2 --end 5 >/dev/null &&
    "$KEYFIT" bake "$WORK/synthetic.keys.json" -o "$WORK/synthetic.csv" --start -2 --end 5 >/dev/null &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_import.py -- "$WORK/synthetic.keys.json" \
      "$WORK/synthetic.bvh" 20 "$WORK/synthetic.csv"
}
# A malformed or newer file, or one whose skeleton names a channel it lacks: exit 1, one line on
# stderr naming the file and place, no .blend written.
blender_errors() {
  local f out status=0
  printf '{"format": "keyfit", "version": 1, "source": ' >"$WORK/broken.keys.json"
  sed 's/"version": 1/"version": 99/' "$WORK/synthetic.keys.json" >"$WORK/newer.keys.json"
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); d["channels"]=d["channels"][1:]; json.dump(d,open(sys.argv[2],"w"))' \
    "$WORK/synthetic.keys.json" "$WORK/lacking.keys.json"
  for f in broken:"not JSON" newer:"version 99" lacking:"no channel 'Root.Xposition'"; do
    out=$(blender -b --factory-startup -noaudio --python-exit-code 3 --python io/blender/keyfit_import.py \
      -- "$WORK/${f%%:*}.keys.json" "$WORK/${f%%:*}.blend" 2>&1 >/dev/null)
    code=$?
    echo "blender: ${f%%:*}: exit $code: $(echo "$out" | grep '^keyfit import:')"
    if [ $code -ne 1 ] || ! echo "$out" | grep -q "^keyfit import: $WORK/${f%%:*}.keys.json: .*${f#*:}" ||
      [ -e "$WORK/${f%%:*}.blend" ]; then status=1; fi
  done
  return $status
}

# The add-on's reduce on a dense action (the stock importer's): far fewer keys, every frame within
# tolerance by Blender's own evaluation; a missing keyfit fails and changes nothing.
blender_reduce() {  # CLIP POSITION_TOLERANCE
  blender -b --factory-startup -noaudio --python-exit-code 3 \
    --python tests/clients/blender_reduce.py -- "$1" "$PWD/$KEYFIT" "$2"
}

# A baked C3D, read by a reader of the test's own (no C3D client is installable here) against
# keyfit's CSV bake of the same keys: a C3D of testdata and, when there, the PhaseSpace sample.
c3d_bake() {  # C3D
  local stem
  stem=$(basename "$1" .c3d)
  "$KEYFIT" fit "$1" -o "$WORK/$stem.keys.json" -q &&
    "$KEYFIT" bake "$WORK/$stem.keys.json" -o "$WORK/$stem.baked.c3d" >/dev/null &&
    "$KEYFIT" bake "$WORK/$stem.keys.json" -o "$WORK/$stem.baked.csv" >/dev/null &&
    python3 tests/clients/c3d_check.py "$WORK/$stem.baked.c3d" "$WORK/$stem.baked.csv"
}

# The FBX SDK's evaluation of an FBX at RATE fps (60 times a power of two) as OUT.glb.
sdk_at() {  # RATE IN.fbx OUT
  tests/clients/fbx_sdk_at.sh "$FBX2GLTF" "$@"
}
# FBX out: a BVH fitted to a world bound and written as FBX; the FBX SDK (FBX2glTF, at 1920 fps:
# 15 times inside each frame span of a 120 fps clip, twice as often as keyfit measures) plays it,
# and every joint and End Site at each of its times is within the bound of the source's forward
# kinematics (gltf_world.mjs; between frames, the frames slerped); the same fit with
# --interpolation linear, imported by Blender's FBX importer, is within the bound at every frame.
# (Measured at 3 points inside each span, CMU 05_20's FBX was 17 mm off at 960 fps, its right
# hand passing gimbal lock.)
# CLIP UNITS WORLD(file units) METRES_PER_UNIT BOUND_M
fbx_out_bvh() {
  local clip=$1 units=$2 world=$3 scale=$4 bound=$5 stem
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.fbx" --units "$units" --world-tolerance "$world" -q &&
    sdk_at 1920 "$WORK/$stem.fbx" "$WORK/$stem.fbx.sdk" &&
    AT_KEYS=1 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.fbx.sdk.glb" "$scale" "$bound" &&
    "$KEYFIT" fit "$clip" -o "$WORK/$stem.linear.fbx" --units "$units" --world-tolerance "$world" \
      --interpolation linear -q &&
    blender -b --factory-startup -noaudio --python-exit-code 3 \
      --python tests/clients/blender_fbx.py -- "$clip" "$WORK/$stem.linear.fbx" "$scale" "$bound"
}
FBX2GLTF="$NODE/node_modules/fbx2gltf/bin/Linux/FBX2glTF"
chmod +x "$FBX2GLTF" # npm leaves the binary without its execute bit
check fbx_out_walk fbx_out_bvh testdata/walk.bvh cm 0.1 0.01 0.001
# The stretch is the SDK's own evaluation: the SDK's bake at 60 fps of the file as it is, against
# the 960 fps one at those times (each a time of both), every node within float32 noise, for
# keyfit's cubic FBX of the walk (user tangents, whose slopes the stretch scales: left as they
# are, it is 3.6 m off) and for a Mixamo clip (auto tangents the SDK works out).
fbx_sdk_stretch() {  # FBX
  local in=$1 stem
  stem=$(basename "$in" .fbx)
  "$FBX2GLTF" -b --anim-framerate bake60 -i "$in" -o "$WORK/$stem.stretch60" >/dev/null &&
    sdk_at 960 "$in" "$WORK/$stem.stretch960" &&
    node "$NODE/fbx_reference.mjs" "$WORK/$stem.stretch60.glb" "$WORK/$stem.stretch960.glb" 1e-6
}
fbx_sdk_stretch_walk() {
  "$KEYFIT" fit testdata/walk.bvh -o "$WORK/walk.stretch.fbx" --units cm --world-tolerance 0.1 -q &&
    fbx_sdk_stretch "$WORK/walk.stretch.fbx"
}
check fbx_sdk_stretch_walk fbx_sdk_stretch_walk
# Between frames: a 30 fps clip's FBX at 1 mm, played by the FBX SDK at 960 fps (its frames and
# 31 times inside every frame span, twice as often as keyfit measures) against the source as
# three.js's BVHLoader plays it there (each rotation slerped between frames): within the bound.
# Fitted at the frames alone, keyfit's FBX was 9.3 mm out there; measured at 3 points inside each
# span, 1.5 and 5.2 mm.
fbx_between_frames() {  # CLIP
  local clip=$1 stem
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.between.fbx" --units cm --world-tolerance 1mm -q &&
    sdk_at 960 "$WORK/$stem.between.fbx" "$WORK/$stem.between.fbx.sdk" &&
    WITHIN_KEYS=1 AT_KEYS=1 node "$NODE/gltf_world.mjs" "$clip" \
      "$WORK/$stem.between.fbx.sdk.glb" 0.01 0.001
}
# Rotation and scaling pivots and offsets (no shared file has them): keyfit's FBX of the walk
# given them on every node (fbx_pivots.py), read by the FBX SDK and by keyfit, every node within
# 1e-4 of the extent at every frame; the pivots move the nodes (the SDK's readings of the file
# with and without them differ); a 1 mm world fit of it written as FBX, read by the SDK, within
# 1 mm of the SDK's reading of it.
fbx_pivots() {
  "$KEYFIT" fit testdata/walk.bvh -o "$WORK/walk.nopivots.fbx" --units cm --world-tolerance 0.1 -q &&
    python3 tests/clients/fbx_pivots.py "$WORK/walk.nopivots.fbx" "$WORK/walk.pivots.fbx" &&
    "$FBX2GLTF" -b -i "$WORK/walk.nopivots.fbx" -o "$WORK/walk.nopivots.sdk" >/dev/null &&
    "$FBX2GLTF" -b -i "$WORK/walk.pivots.fbx" -o "$WORK/walk.pivots.sdk" >/dev/null &&
    "$KEYFIT" fit "$WORK/walk.pivots.fbx" --fps 24 -o "$WORK/walk.pivots.read.glb" \
      --world-tolerance 0.001mm -q &&
    node "$NODE/fbx_reference.mjs" "$WORK/walk.pivots.sdk.glb" "$WORK/walk.pivots.read.glb" 1e-4 &&
    ! node "$NODE/fbx_reference.mjs" "$WORK/walk.nopivots.sdk.glb" "$WORK/walk.pivots.sdk.glb" 0.01 &&
    "$KEYFIT" fit "$WORK/walk.pivots.fbx" -o "$WORK/walk.pivots.1mm.fbx" --world-tolerance 1mm -q &&
    "$FBX2GLTF" -b -i "$WORK/walk.pivots.1mm.fbx" -o "$WORK/walk.pivots.1mm.sdk" >/dev/null &&
    node "$NODE/fbx_reference.mjs" "$WORK/walk.pivots.sdk.glb" "$WORK/walk.pivots.1mm.sdk.glb" 0 0.001
}
check fbx_pivots fbx_pivots
# three.js's FBXLoader (r187) reads keyfit's FBX: it joins keys with straight lines, holds an axis's
# value where only another axis has a key, and slerps rotations between keys, so the file for it is
# --interpolation linear --keys per-joint, which keyfit holds to its bounds played that way too;
# played at every source frame and 3 times inside each against the source's forward kinematics,
# slerped between frames (a BVH in cm: keyfit's FBX is in cm, which FBXLoader does not scale).
# Before keyfit measured the slerp, three.js had the walk's file at 1.11 mm against 1 mm.
fbx_three_bvh() {  # CLIP WORLD(cm) BOUND_M
  local clip=$1 world=$2 bound=$3 stem
  stem=$(basename "$clip" .bvh)
  "$KEYFIT" fit "$clip" -o "$WORK/$stem.three.fbx" --units cm --world-tolerance "$world" \
    --interpolation linear --keys per-joint -q &&
    BETWEEN=4 node "$NODE/gltf_world.mjs" "$clip" "$WORK/$stem.three.fbx" 0.01 "$bound"
}
check fbx_three_walk fbx_three_bvh testdata/walk.bvh 0.1 0.001

# The HTML report: valid HTML (html-validate), and rendered by headless Chromium with its plots
# drawn, no script error, and the JSON report's numbers.
html_report() {
  "$KEYFIT" fit testdata/walk.bvh -o "$WORK/walk.html.keys.json" --bound --html "$WORK/walk.html" \
    --report "$WORK/walk.html.json" -q &&
    "$NODE/node_modules/.bin/html-validate" "$WORK/walk.html" &&
    timeout 120 chromium --headless --no-sandbox --disable-gpu --window-size=1200,2000 \
      --virtual-time-budget=5000 --dump-dom "file://$PWD/$WORK/walk.html" \
      >"$WORK/walk.dom.html" 2>/dev/null &&
    timeout 120 chromium --headless --no-sandbox --disable-gpu --window-size=1200,1600 \
      --virtual-time-budget=5000 --screenshot="$PWD/$WORK/walk.html.png" \
      "file://$PWD/$WORK/walk.html" >/dev/null 2>&1 &&
    python3 tests/clients/html_check.py "$WORK/walk.dom.html" "$WORK/walk.html.json"
}

check html_report html_report

# The page's curves are keyfit's: its evaluator on its keys against keyfit's bake at 240 fps (and
# at the samples of a clip with uneven times).
html_curve() {  # INPUT [BAKE OPTIONS]
  local in=$1 stem
  shift
  stem=$(basename "$in")
  "$KEYFIT" fit "$in" -o "$WORK/$stem.curve.keys.json" --html "$WORK/$stem.curve.html" -q &&
    "$KEYFIT" bake "$WORK/$stem.curve.keys.json" -o "$WORK/$stem.curve.csv" "$@" -q &&
    node tests/clients/html_curve.mjs "$WORK/$stem.curve.html" "$WORK/$stem.curve.csv"
}
check html_curve_walk html_curve testdata/walk.bvh --fps 240
check html_curve_nonuniform html_curve testdata/csv/nonuniform.csv
check blender_world_walk blender_world testdata/walk.bvh 0.5 5mm
check blender_reduce_walk blender_reduce testdata/walk.bvh 0.1
check blender_import_walk blender_import testdata/walk.bvh
check blender_synthetic blender_synthetic
check blender_errors blender_errors
check gltf_refit_walk gltf_refit
check gltf_walk gltf_clients testdata/walk.bvh cm 0.1 0.01 0.001
check gltf_walk_int8 gltf_int8 testdata/walk.bvh cm 0.5 0.01 0.005
check c3d_bake_markers c3d_bake testdata/c3d/markers_intel_int16.c3d
for f in testdata/gltf/*.gltf; do
  case $f in *unknown_required* | *long_span*) continue ;; esac  # unsupported (cli_test.cmake checks them)
  check "gltf_refit_$(basename "$f" .gltf)" gltf_refit_clients "$f"
done
check gltf_refit_cubic_as_linear gltf_refit_clients testdata/gltf/cubic.gltf --interpolation linear
# Morph weights normalized (--quantize): refitted as gltf_refit_clients does, and every weights
# output of the .glb of componentType TYPE. TYPE FILE [OPTIONS...]
gltf_refit_weights() {
  local type=$1 stem
  shift
  stem=$(basename "$1")
  gltf_refit_clients "$@" &&
    python3 - "$WORK/${stem%.*}.refit.glb" "$type" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
doc = json.loads(b[20:20 + struct.unpack("<I", b[12:16])[0]])
types = [doc["accessors"][a["samplers"][c["sampler"]]["output"]]["componentType"]
         for a in doc["animations"] for c in a["channels"] if c["target"]["path"] == "weights"]
print(f"weights outputs: {types}")
sys.exit(0 if types and all(t == int(sys.argv[2]) for t in types) else 1)
PY
}
check gltf_refit_morph_int16 gltf_refit_weights 5122 testdata/gltf/morph.gltf \
  --interpolation linear --quantize
check gltf_refit_morph_int8 gltf_refit_weights 5120 testdata/gltf/morph.gltf \
  --interpolation linear --quantize --weight-tolerance 0.1
check gltf_refit_soldier_1mm gltf_refit_clients testdata/gltf/soldier_mixamo.gltf --world-tolerance 1mm
check gltf_refit_soldier_meshopt gltf_refit_clients testdata/gltf/soldier_mixamo.gltf --compress meshopt
check gltf_refit_morph_meshopt gltf_refit_clients testdata/gltf/morph.gltf --compress meshopt
# A file gltfpack compressed (EXT_meshopt_compression, quantized): keyfit decodes it as three.js's
# MeshoptDecoder does, refits it, and three.js finds the refit within the bound at 120 fps.
gltf_refit_gltfpack() {
  "$KEYFIT" bake testdata/walk.bvh -o "$WORK/walk.bake.glb" >/dev/null &&
    gltfpack -i "$WORK/walk.bake.glb" -o "$WORK/walk.gltfpack.glb" -cc >/dev/null &&
    gltf_refit_clients "$WORK/walk.gltfpack.glb" "$@"
}
check gltf_refit_gltfpack_cc gltf_refit_gltfpack
check gltf_refit_gltfpack_cc_meshopt gltf_refit_gltfpack --compress meshopt
# A file three.js's GLTFExporter wrote (of a BVH as BVHLoader loads it, under a group scaled to
# metres and turned Z-up to Y-up; or of a glTF as GLTFLoader loads it), refitted as above: the
# validator finds nothing new, and three.js plays export and refit within keyfit's bound at 120
# fps. INPUT EXPORT(.glb|.gltf) [SCALE [OPTIONS...]]
gltf_refit_three_export() {
  local in=$1 out=$WORK/$2 scale=${3:-}
  shift 2
  [ $# -gt 0 ] && shift
  node "$NODE/gltf_export_three.mjs" "$in" "$out" $scale && gltf_refit_clients "$out" "$@"
}
# The same for a file Blender's glTF exporter wrote (a BVH imported as an armature; scale tracks
# on every bone). INPUT EXPORT(.glb|.gltf) [OPTIONS...]
gltf_refit_blender_export() {
  local in=$1 out=$WORK/$2
  shift 2
  blender -b --factory-startup -noaudio --python-exit-code 3 \
    --python tests/clients/blender_export_gltf.py -- "$in" "$out" 2>&1 | grep '^blender:' &&
    gltf_refit_clients "$out" "$@"
}
check gltf_refit_blender_export_walk gltf_refit_blender_export testdata/walk.bvh walk.blender.glb
check gltf_refit_three_export_walk gltf_refit_three_export testdata/walk.bvh walk.three.gltf 0.01
check gltf_refit_three_export_walk_1mm gltf_refit_three_export testdata/walk.bvh walk.three.glb \
  0.01 --world-tolerance 1mm
M=../shared/mocap
if [ -d "$M" ]; then
  check c3d_bake_phasespace c3d_bake "$M/other/c3dorg_phasespace_30hz.c3d"
  for f in "$M"/gltf/*.glb "$M"/gltf/*/*.gltf; do
    check "gltf_refit_$(basename "${f%.*}")" gltf_refit_clients "$f"
  done
  # Compressed (int16 and few-bit float rotations, which three.js poses without normalizing):
  # the Blender exports; the robot below.
  for f in "$M"/gltf/*/*.gltf; do
    check "gltf_refit_$(basename "${f%.*}")_meshopt" gltf_refit_clients "$f" --compress meshopt
  done
  check gltf_refit_robot_quantized gltf_refit_clients "$M/gltf/robot_expressive.glb" \
    --interpolation linear --quantize
  # Quantized (int16 and int8 rotations, int16 weights): the Blender exports.
  for f in "$M"/gltf/*/*.gltf; do
    check "gltf_refit_$(basename "${f%.*}")_quantized" gltf_refit_clients "$f" \
      --interpolation linear --quantize
  done
  check gltf_refit_robot_meshopt gltf_refit_clients "$M/gltf/robot_expressive.glb" --compress meshopt
  check gltf_refit_three_export_robot gltf_refit_three_export "$M/gltf/robot_expressive.glb" \
    robot.three.glb
  check gltf_refit_three_export_cmu_05_20 gltf_refit_three_export "$M/cmu_05_20_cgspeed_daz.bvh" \
    cmu_05_20.three.glb 0.01 --rotation-error joint
  check gltf_refit_blender_export_cmu_05_20 gltf_refit_blender_export \
    "$M/cmu_05_20_cgspeed_daz.bvh" cmu_05_20.blender.gltf --world-tolerance 1mm
  "$KEYFIT" fit "$M/cmu_05_20_cgspeed_daz.bvh" -o "$WORK/cmu_05_20.cubic.glb" --units cm -q
  check gltf_refit_three_export_keyfit_cubic gltf_refit_three_export "$WORK/cmu_05_20.cubic.glb" \
    cmu_05_20.cubic.three.gltf
  # FBX: the FBX SDK's own evaluation of every animated shared FBX (FBX2glTF, npm fbx2gltf: a key
  # on every frame, at its 24 fps) against keyfit's reading (a glTF fitted to 0.005 mm: every node
  # within 1e-4 of the extent at every frame) and against a 1 mm world fit (within 1 mm); both
  # glTFs pass the validator. (Held to the FBX's curves at 9 points inside each frame too, the
  # 0.002 mm fit of the Maya cube is refused: a glTF cannot jump, and its repetition's jumps take
  # keyfit one point's span, 1/240 s, at whose end the curve is 2.3 um off.)
  fbx_reference() {  # FBX
    local in=$1 stem
    stem=$(basename "$in" .fbx)
    "$FBX2GLTF" -b -i "$in" -o "$WORK/$stem.sdk" >/dev/null &&
      "$KEYFIT" fit "$in" --fps 24 -o "$WORK/$stem.read.glb" --world-tolerance 0.005mm -q &&
      "$KEYFIT" fit "$in" --fps 24 -o "$WORK/$stem.1mm.glb" --world-tolerance 1mm -q &&
      node "$NODE/gltf_validate.cjs" "$WORK/$stem.read.glb" "$WORK/$stem.1mm.glb" &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.sdk.glb" "$WORK/$stem.read.glb" 1e-4 &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.sdk.glb" "$WORK/$stem.1mm.glb" 0 0.001
  }
  for f in "$M"/fbx/mixamo_*.fbx "$M"/fbx/ufbx_maya_anim_*.fbx; do
    check "fbx_reference_$(basename "$f" .fbx)" fbx_reference "$f"
  done
  # Between the keys: the SDK's evaluation at 960 fps (40 times a 24 fps frame) against keyfit's
  # reading at 960 fps (a glTF fitted to 0.01 mm), every node within 1e-4 of the extent (Mixamo's
  # keys are auto tangents stored as 0, which the SDK works out: keyfit read them flat and was 43
  # mm off between frames), and against a 1 mm world fit at the file's rate, within 1 mm there
  # (fitted against the frames slerped, it was 11 to 37 mm off the SDK's curves; measured at 120
  # times a second, 1.005 mm off between those times).
  fbx_reference_between() {  # FBX
    local in=$1 stem
    stem=$(basename "$in" .fbx)
    sdk_at 960 "$in" "$WORK/$stem.sdk960" &&
      "$KEYFIT" fit "$in" --fps 960 -o "$WORK/$stem.read960.glb" --world-tolerance 0.01mm -q &&
      "$KEYFIT" fit "$in" -o "$WORK/$stem.between.1mm.glb" --world-tolerance 1mm -q &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.sdk960.glb" "$WORK/$stem.read960.glb" 1e-4 &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.sdk960.glb" "$WORK/$stem.between.1mm.glb" 0 0.001
  }
  for f in "$M"/fbx/mixamo_*.fbx; do
    check "fbx_reference_between_$(basename "$f" .fbx)" fbx_reference_between "$f"
  done
  check fbx_sdk_stretch_mixamo_jump fbx_sdk_stretch "$M/fbx/mixamo_jump.fbx"
  # FBX 6 takes: the shared Blender 2.79 6.1 file (nothing animated) given linear and constant
  # keys and a child limb (fbx6_keys.py), then as above.
  fbx6_reference() {
    python3 tests/clients/fbx6_keys.py "$M/fbx/ufbx_blender_279_ball_6100_ascii.fbx" \
      "$WORK/fbx6_keys.fbx" && fbx_reference "$WORK/fbx6_keys.fbx"
  }
  check fbx_reference_fbx6_keys fbx6_reference
  # FBX in and out: a Mixamo clip fitted to 1 mm and written as FBX, read by the FBX SDK, within
  # 1 mm of the SDK's reading of the source at every frame, and at 960 fps (between the 24 fps
  # frames; keyfit's FBX fitted at the frames alone was 13 to 230 mm out there, and measured at
  # 120 times a second, 1.004 mm).
  fbx_out_fbx() {  # FBX
    local in=$1 stem
    stem=$(basename "$in" .fbx)
    "$FBX2GLTF" -b -i "$in" -o "$WORK/$stem.source.sdk" >/dev/null &&
      sdk_at 960 "$in" "$WORK/$stem.source.sdk960" &&
      "$KEYFIT" fit "$in" -o "$WORK/$stem.1mm.fbx" --world-tolerance 1mm -q &&
      "$FBX2GLTF" -b -i "$WORK/$stem.1mm.fbx" -o "$WORK/$stem.1mm.fbx.sdk" >/dev/null &&
      sdk_at 960 "$WORK/$stem.1mm.fbx" "$WORK/$stem.1mm.fbx.sdk960" &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.source.sdk.glb" "$WORK/$stem.1mm.fbx.sdk.glb" 0 0.001 &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.source.sdk960.glb" "$WORK/$stem.1mm.fbx.sdk960.glb" \
        0 0.001
  }
  for f in "$M"/fbx/mixamo_*.fbx; do
    check "fbx_out_$(basename "$f" .fbx)" fbx_out_fbx "$f"
  done
  # Blender's FBX importer, a second reader of the Mixamo sources: keyfit's reading (a 0.001 mm
  # fit baked to BVH at the source's frames, imported with Blender's BVH importer) against
  # Blender's import of the source FBX, every bone head at every frame within 0.1 mm.
  fbx_blender_source() {  # FBX
    local in=$1 stem
    stem=$(basename "$in" .fbx)
    "$KEYFIT" fit "$in" --world-tolerance 0.001mm -o "$WORK/$stem.read.keys.json" -q &&
      "$KEYFIT" bake "$WORK/$stem.read.keys.json" -o "$WORK/$stem.read.bvh" >/dev/null &&
      blender -b --factory-startup -noaudio --python-exit-code 3 \
        --python tests/clients/blender_fbx.py -- "$WORK/$stem.read.bvh" "$in" 0.01 0.0001
  }
  for f in "$M"/fbx/mixamo_*.fbx; do
    check "fbx_blender_$(basename "$f" .fbx)" fbx_blender_source "$f"
  done
  # glTF into FBX: each animation of the Blender export and of the 14-clip robot fitted to 1 mm
  # (its own FBX each), read by the FBX SDK, within 1 mm of three.js's play of the source glTF at
  # every 1/480 s.
  gltf_to_fbx() {  # GLTF
    local in=$1 stem f
    stem=$(basename "${in%.*}")
    "$KEYFIT" fit "$in" -o "$WORK/$stem.g2f.fbx" --world-tolerance 1mm -q || return 1
    for f in "$WORK/$stem".g2f*.fbx; do
      sdk_at 480 "$f" "${f%.fbx}.sdk" &&
        node "$NODE/fbx_reference.mjs" "${f%.fbx}.sdk.glb" "$in" 0 0.001 || return 1
    done
  }
  check gltf_to_fbx_skinned_cylinder gltf_to_fbx "$M/gltf/blio_03_skinned_cylinder/03_skinned_cylinder.gltf"
  check gltf_to_fbx_robot gltf_to_fbx "$M/gltf/robot_expressive.glb"
  check fbx_out_cmu_05_20 fbx_out_bvh "$M/cmu_05_20_cgspeed_daz.bvh" cm 0.1 0.01 0.001
  check fbx_three_cmu_05_20 fbx_three_bvh "$M/cmu_05_20_cgspeed_daz.bvh" 0.1 0.001
  # A Mixamo clip to FBX for FBXLoader, against the FBX SDK's reading of the source.
  fbx_three_fbx() {  # FBX
    local in=$1 stem
    stem=$(basename "$in" .fbx)
    "$FBX2GLTF" -b -i "$in" -o "$WORK/$stem.three.source.sdk" >/dev/null &&
      "$KEYFIT" fit "$in" -o "$WORK/$stem.three.fbx" --world-tolerance 1mm --interpolation linear \
        --keys per-joint -q &&
      node "$NODE/fbx_reference.mjs" "$WORK/$stem.three.source.sdk.glb" "$WORK/$stem.three.fbx" 0 0.001
  }
  for f in "$M"/fbx/mixamo_*.fbx; do
    check "fbx_three_$(basename "$f" .fbx)" fbx_three_fbx "$f"
  done
  check fbx_out_pybvh_mixed_orders fbx_out_bvh "$M/pybvh_test3_mixed_orders_fingers.bvh" in 0.03937 0.0254 0.001
  check fbx_between_frames_bandai_ds1 fbx_between_frames "$M/bandai_ds1_walk_happy_001.bvh"
  check fbx_between_frames_bandai_ds2 fbx_between_frames "$M/bandai_ds2_walk-turn-left_normal_001.bvh"
  check blender_world_cmu_05_20 blender_world $M/cmu_05_20_cgspeed_daz.bvh 0.5 5mm
  for clip in "$M"/*.bvh; do
    check "blender_import_$(basename "$clip" .bvh)" blender_import "$clip"
  done
  # ASF/AMC: bones with axis frames (folded into each bone's rest).
  blender_import_asf() {
    "$KEYFIT" fit "$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc" -o "$WORK/cmu_01_01_asf.keys.json" -q &&
      "$KEYFIT" bake "$WORK/cmu_01_01_asf.keys.json" -o "$WORK/cmu_01_01_asf.bvh" >/dev/null &&
      blender -b --factory-startup -noaudio --python-exit-code 3 \
        --python tests/clients/blender_import.py -- "$WORK/cmu_01_01_asf.keys.json" "$WORK/cmu_01_01_asf.bvh"
  }
  check blender_import_cmu_01_01_asf blender_import_asf
  # ASF/AMC to glTF (CMU units: 0.056444 m): three.js plays a world-bound and a joint-bound fit
  # at every frame and 3 times inside each span against the take as a BVH (keyfit's, fitted at
  # 1e-6 a channel and baked: the axis frames folded in), slerped between frames as BVHLoader
  # does; every joint within the bound and agreeing with keyfit's report.
  amc_source() {  # the take as a BVH, once
    [ -s "$WORK/amc_src.bvh" ] ||
      { "$KEYFIT" fit "$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc" -o "$WORK/amc_src.keys.json" \
        --tolerance '*=0.000001' -q &&
        "$KEYFIT" bake "$WORK/amc_src.keys.json" -o "$WORK/amc_src.bvh" >/dev/null; }
  }
  gltf_amc() {
    local s=0.056444
    amc_source &&
      "$KEYFIT" fit "$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc" -o "$WORK/amc.w.glb" \
        --scale $s --world-tolerance 0.02 --report "$WORK/amc.w.json" -q &&
      "$KEYFIT" fit "$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc" -o "$WORK/amc.a.glb" \
        --scale $s --rotation-error joint --report "$WORK/amc.a.json" -q &&
      BETWEEN=4 node "$NODE/gltf_world.mjs" "$WORK/amc_src.bvh" "$WORK/amc.w.glb" $s 0.00113 \
        "$WORK/amc.w.json" &&
      BETWEEN=4 ANGLE_DEG=0.5 node "$NODE/gltf_world.mjs" "$WORK/amc_src.bvh" "$WORK/amc.a.glb" $s \
        1e9 "$WORK/amc.a.json"
  }
  check gltf_cmu_01_01_amc gltf_amc
  # ASF/AMC to FBX: the FBX SDK (FBX2glTF, at 960 fps: the 120 fps frames and the 7 points inside
  # each span that keyfit measures) plays a world-bound and a joint-bound fit against the same
  # BVH: every joint within the bound at each of the SDK's times (between the frames, the frames
  # slerped). (At 1920 fps the world-bound file is 0.62 mm off against its 0.2 mm: formats.md.) The FBX's
  # lengths are the AMC's, said to be centimetres (its default for a unit keyfit cannot know).
  fbx_amc() {
    amc_source &&
      "$KEYFIT" fit "$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc" -o "$WORK/amc.w.fbx" \
        --world-tolerance 0.02 -q &&
      "$KEYFIT" fit "$M/other/cmu_01.asf" "$M/other/cmu_01_01.amc" -o "$WORK/amc.a.fbx" \
        --rotation-error joint -q &&
      sdk_at 960 "$WORK/amc.w.fbx" "$WORK/amc.w.fbx.sdk" &&
      sdk_at 960 "$WORK/amc.a.fbx" "$WORK/amc.a.fbx.sdk" &&
      AT_KEYS=1 node "$NODE/gltf_world.mjs" "$WORK/amc_src.bvh" "$WORK/amc.w.fbx.sdk.glb" 0.01 0.0002 &&
      AT_KEYS=1 ANGLE_DEG=0.5 node "$NODE/gltf_world.mjs" "$WORK/amc_src.bvh" \
        "$WORK/amc.a.fbx.sdk.glb" 0.01 1e9
  }
  check fbx_cmu_01_01_amc fbx_amc
  check blender_reduce_cmu_05_20 blender_reduce "$M/cmu_05_20_cgspeed_daz.bvh" 0.1
  # Clips of unknown unit are read as metres (--units m) with a bound of 0.1% of their height.
  while read -r clip units world scale bound; do
    check "gltf_$clip" gltf_clients "$M/$clip.bvh" "$units" "$world" "$scale" "$bound"
  done <<'CLIPS'
bandai_ds1_walk_happy_001 cm 0.1 0.01 0.001
bandai_ds2_walk-turn-left_normal_001 cm 0.1 0.01 0.001
cmu_01_01_jumps_fairmotion m 0.026 1 0.026
cmu_05_20_cgspeed_daz cm 0.1 0.01 0.001
cmu_12_01_walk_cgspeed m 0.025 1 0.025
cmu_pirouette_threejs2018_daz cm 0.1 0.01 0.001
dynamicus_pelvis_full_spine_100fps m 0.027 1 0.027
pybvh_test3_mixed_orders_fingers in 0.03937 0.0254 0.001
CLIPS
  check gltf_cmu_05_20_int8 gltf_int8 "$M/cmu_05_20_cgspeed_daz.bvh" cm 1 0.01 0.01
elif [ -n "${KEYFIT_REQUIRE_MOCAP:-}" ]; then
  echo "FAIL the mocap clients: ../shared/mocap is absent (KEYFIT_REQUIRE_MOCAP)"
  failed=$((failed + 1))
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
