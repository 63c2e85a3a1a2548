"""Blender 3.4's glTF importer as a client of keyfit's glTF.

Imports keyfit's glTF (io_import_scene_gltf2) next to its source BVH (the stock BVH importer),
and checks that Blender builds one armature whose bones are the glTF's nodes, with one keyframe
per glTF key on each bone's F-Curves. For a LINEAR file it also measures, with Blender's own
forward kinematics, every bone head against the source's at every frame: Blender interpolates
quaternion components linearly (not slerp), so this is the distance users see in Blender.

  blender -b --factory-startup -noaudio --python-exit-code 3 --python blender_gltf.py -- \
      SOURCE.bvh FILE.gltf METRES_PER_UNIT BOUND_M [linear SLERP.bvh]

SLERP.bvh (keyfit's bake of the LINEAR file: the specification's slerp, evaluated by keyfit) is
also played, to measure how far Blender's linear interpolation of quaternion components is from
slerp.
"""
import builtins
import json
import os
import sys

import bpy
import io_anim_bvh.import_bvh as import_bvh

# Debian's Blender 3.4 runs Python 3.11, where the importer's open(path, 'rU') raises: drop the U.
import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)

args = sys.argv[sys.argv.index("--") + 1:]
source_path, gltf_path, scale, bound = args[0], args[1], float(args[2]), float(args[3])
linear = len(args) > 4 and args[4] == "linear"
slerp_path = args[5] if len(args) > 5 else None
failures = []

gltf = json.load(open(gltf_path))
nodes = [n["name"] for n in gltf["nodes"]]
keys = {}  # (node name, path) -> keys
for channel in gltf["animations"][0]["channels"]:
    sampler = gltf["animations"][0]["samplers"][channel["sampler"]]
    keys[(nodes[channel["target"]["node"]], channel["target"]["path"])] = \
        gltf["accessors"][sampler["input"]]["count"]

# The source first: its importer sets the scene's frame rate, which the glTF importer then uses
# to place keys (time t at frame t * fps, from the first key's frame).
bpy.ops.import_anim.bvh(filepath=source_path, rotate_mode="NATIVE", update_scene_fps=True,
                        update_scene_duration=True, global_scale=scale)
source = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
before = set(bpy.data.objects)
bpy.ops.import_scene.gltf(filepath=gltf_path)
armatures = [o for o in set(bpy.data.objects) - before if o.type == "ARMATURE"]
if len(armatures) != 1:
    print(f"FAIL {len(armatures)} armatures imported")
    sys.exit(1)
arm = armatures[0]
bones = [b.name for b in arm.data.bones]
if sorted(bones) != sorted(nodes):
    failures.append(f"bones {sorted(set(bones) ^ set(nodes))} differ from the glTF's nodes")
action = arm.animation_data.action
counts = {}
for fc in action.fcurves:
    bone = fc.data_path.split('"')[1]
    path = "rotation" if fc.data_path.endswith("rotation_quaternion") else \
           "translation" if fc.data_path.endswith("location") else None
    if path:
        counts.setdefault((bone, path), set()).add(len(fc.keyframe_points))
for (name, path), n in keys.items():
    got = counts.get((name, path))
    if got != {n}:
        failures.append(f"{name} {path}: Blender has {got} keyframes per F-Curve, the glTF {n}")
print(f"blender: one armature, {len(bones)} bones, {len(keys)} animated bone paths, "
      f"{sum(keys.values())} keys, every one kept")

if linear:
    scene = bpy.context.scene
    frames = int(round(source.animation_data.action.frame_range[1]))
    first = min(fc.keyframe_points[0].co.x for fc in action.fcurves if len(fc.keyframe_points))

    def farthest_head(reference):
        """The largest distance between a bone head of `reference` (a BVH import) and the glTF
        armature's, over the source frames, and where."""
        far, at = 0.0, ""
        for k in range(frames):
            # The BVH importer puts source frame k at Blender frame 1 + k; the glTF importer puts
            # time t at frame first + t * fps.
            scene.frame_set(1 + k)
            ref = {b.name: reference.matrix_world @ b.head for b in reference.pose.bones}
            scene.frame_set(int(round(first)) + k)
            for name, a in ref.items():
                d = (a - arm.matrix_world @ arm.pose.bones[name].head).length
                if d > far:
                    far, at = d, f"{name}, source frame {k}"
        return far, at

    worst, where = farthest_head(source)
    print(f"blender: LINEAR file, bone heads against the source: worst {worst * 1000:.4f} mm "
          f"({where}); keyfit's bound (slerp) {bound * 1000:.4f} mm")
    if slerp_path:
        before = set(bpy.data.objects)
        bpy.ops.import_anim.bvh(filepath=slerp_path, rotate_mode="NATIVE", update_scene_fps=False,
                                update_scene_duration=False, global_scale=scale)
        slerp = [o for o in set(bpy.data.objects) - before if o.type == "ARMATURE"][0]
        gap, gap_where = farthest_head(slerp)
        print(f"blender: LINEAR file, Blender's component interpolation against slerp: worst "
              f"{gap * 1000:.4f} mm ({gap_where})")
    if worst > bound + 0.5e-3:
        failures.append(f"worst {worst} m exceeds the bound by more than 0.5 mm")
for f in failures:
    print("FAIL " + f)
sys.exit(1 if failures else 0)
