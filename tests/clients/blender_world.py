"""Blender as the real client of keyfit's world-space promise.

Imports a source BVH and the BVH keyfit baked from a --world-tolerance fit with Blender's own BVH
importer, plays both, and measures with Blender's own forward kinematics the distance between
every bone's head in the two at every frame. Passes (exit 0) when that distance stays within the
bound (plus Blender's float32 floor) and agrees with what keyfit reported for its joints.

  blender -b --factory-startup -noaudio --python-exit-code 3 --python blender_world.py -- \
      SOURCE.bvh BAKED.bvh REPORT.json BOUND
"""
import builtins
import json
import sys

import bpy
import io_anim_bvh.import_bvh as import_bvh

# Debian's Blender 3.4 runs Python 3.11, where the importer's open(path, 'rU') raises: drop the U.
import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)

source_path, baked_path, report_path, bound = sys.argv[sys.argv.index("--") + 1:][:4]
bound = float(bound)


def load(path):
    before = set(bpy.data.objects)
    bpy.ops.import_anim.bvh(filepath=path, rotate_mode="NATIVE", update_scene_fps=True,
                            update_scene_duration=True, global_scale=1.0)
    return (set(bpy.data.objects) - before).pop()


source, baked = load(source_path), load(baked_path)
frames = int(round(source.animation_data.action.frame_range[1]))
scene = bpy.context.scene
worst = {}
for frame in range(1, frames + 1):
    scene.frame_set(frame)
    for bone in source.pose.bones:
        a = source.matrix_world @ bone.head
        b = baked.matrix_world @ baked.pose.bones[bone.name].head
        d = (a - b).length
        if d > worst.get(bone.name, (-1.0, 0))[0]:
            worst[bone.name] = (d, frame)

report = json.load(open(report_path))["files"][0]
keyfit = {j["name"]: j["max_distance"] for j in report["joints"] if not j["end_site"]}
# Blender keeps poses in float32: about 1e-7 of the skeleton's size, a few 1e-5 units here.
floor = 1e-4 * max(1.0, max(abs(v) for v in source.dimensions))
failures = []
for name, (d, frame) in worst.items():
    if d > bound + floor:
        failures.append(f"{name}: {d:.6g} at frame {frame} > bound {bound}")
    if abs(d - keyfit[name]) > floor:
        failures.append(f"{name}: Blender measures {d:.6g}, keyfit reported {keyfit[name]:.6g}")
name, (d, frame) = max(worst.items(), key=lambda kv: kv[1][0])
print(f"blender: {len(worst)} bones x {frames} frames, worst {d:.6g} ({name}, frame {frame}), "
      f"bound {bound}, keyfit reported {max(keyfit.values()):.6g}")
for f in failures:
    print("FAIL " + f)
sys.exit(1 if failures else 0)
