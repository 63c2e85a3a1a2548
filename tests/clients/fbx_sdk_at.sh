#!/usr/bin/env bash
# The FBX SDK's evaluation of an FBX at RATE fps (60 times a power of two), as OUT.glb:
#   tests/clients/fbx_sdk_at.sh FBX2GLTF RATE IN.fbx OUT
# FBX2glTF bakes a take at 60 fps at most, so it bakes the file played RATE / 60 times slower
# (fbx_time_stretch.py: key times, spans and slopes), whose times are then divided again
# (gltf_time_scale.py). make test-clients checks that this is the SDK's own evaluation
# (fbx_sdk_stretch in run.sh).
set -euo pipefail
here=$(dirname "$0")
n=$(($2 / 60))
python3 "$here/fbx_time_stretch.py" "$n" "$3" "$4.stretched.fbx" >/dev/null
"$1" -b --anim-framerate bake60 -i "$4.stretched.fbx" -o "$4.stretched" >/dev/null
python3 "$here/gltf_time_scale.py" "$n" "$4.stretched.glb" "$4.glb" >/dev/null
