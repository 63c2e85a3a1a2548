"""Blender's FBX importer as a client of keyfit's FBX (and as a second reader of an FBX source,
given keyfit's reading of it baked to BVH as SOURCE.bvh and the source as KEYFIT.fbx).

Imports a source BVH with Blender's BVH importer and keyfit's FBX of it (a --world-tolerance fit
written with --interpolation linear: Blender 3.4's importer joins every key with a straight
line) with Blender's FBX importer, plays both, and measures with Blender's forward kinematics
the distance between the heads of the bones both have, at every frame. Passes (exit 0) when it
stays within BOUND (metres, plus Blender's float32 floor).

  blender -b --factory-startup -noaudio --python-exit-code 3 --python blender_fbx.py -- \
      SOURCE.bvh KEYFIT.fbx METRES_PER_UNIT BOUND_M
"""
import builtins
import sys

import bpy
import io_anim_bvh.import_bvh as import_bvh

# Debian's Blender 3.4 runs Python 3.11, where the importer's open(path, 'rU') raises: drop the U.
import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)

source_path, fbx_path, scale, bound = sys.argv[sys.argv.index("--") + 1:][:4]
scale, bound = float(scale), float(bound)


def added(action):
    before = set(bpy.data.objects)
    action()
    return [o for o in set(bpy.data.objects) - before if o.type == "ARMATURE"][0]


source = added(lambda: bpy.ops.import_anim.bvh(
    filepath=source_path, rotate_mode="NATIVE", update_scene_fps=True,
    update_scene_duration=True, global_scale=scale))
fitted = added(lambda: bpy.ops.import_scene.fbx(filepath=fbx_path))
scene = bpy.context.scene
frames = int(round(source.animation_data.action.frame_range[1]))
names = [b.name for b in source.pose.bones if b.name in fitted.pose.bones]
if len(names) < len(source.pose.bones) // 2:
    print(f"blender: only {len(names)} of {len(source.pose.bones)} bones are in the FBX")
    sys.exit(1)
worst, where = 0.0, ""
for frame in range(1, frames + 1):
    scene.frame_set(frame)
    for name in names:
        a = source.matrix_world @ source.pose.bones[name].head
        b = fitted.matrix_world @ fitted.pose.bones[name].head
        d = (a - b).length
        if d > worst:
            worst, where = d, f"{name} at frame {frame}"
floor = 1e-6 * max(1.0, max(d.length for d in [source.matrix_world @ b.head for b in source.pose.bones]))
ok = worst <= bound * (1 + 1e-4) + floor
print(f"blender: FBX import of {fbx_path.split('/')[-1]}: {len(names)} bones, {frames} frames: "
      f"worst {worst * 1000:.4f} mm ({where}), bound {bound * 1000:.4f} mm{'' if ok else '  OUTSIDE'}")
sys.exit(0 if ok else 1)
