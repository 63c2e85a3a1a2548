"""The add-on's reduce, checked in Blender: a dense action (the stock BVH importer's, a key on
every frame) reduced by keyfit in place must keep far fewer keys and evaluate, at every frame,
within the tolerance of the original: Euler F-Curves within the rotation tolerance, locations
within the position tolerance. With a missing keyfit executable it must fail and change nothing.

  blender -b --factory-startup -noaudio --python-exit-code 3 --python blender_reduce.py -- \
      SOURCE.bvh KEYFIT POSITION_TOLERANCE
"""
import addon_utils
import builtins
import math
import os
import shutil
import sys
import tempfile

import bpy
import io_anim_bvh.import_bvh as import_bvh

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "io", "blender"))
import keyfit_reduce  # noqa: E402

import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)
source, keyfit, position = sys.argv[sys.argv.index("--") + 1:][:3]
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
bpy.ops.import_anim.bvh(filepath=source, rotate_mode="NATIVE", update_scene_fps=True,
                        update_scene_duration=True)
obj = bpy.context.view_layer.objects.active
action = obj.animation_data.action
first, last = int(action.frame_range[0]), int(action.frame_range[1])
original = {(fc.data_path, fc.array_index): [fc.evaluate(f) for f in range(first, last + 1)]
            for fc in action.fcurves}
keys_before = sum(len(fc.keyframe_points) for fc in action.fcurves)
failures = []

# The add-on's operator, as a user runs it, then Edit > Undo and Redo: undo must restore the
# original action (every F-Curve at every frame), redo the reduced one.
addons = tempfile.mkdtemp()
shutil.copytree(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "io", "blender"),
                os.path.join(addons, "keyfit_addon"))
sys.path.insert(0, addons)
addon_utils.enable("keyfit_addon", default_set=True)
bpy.context.preferences.addons["keyfit_addon"].preferences.keyfit_path = keyfit
for menu in (bpy.types.TOPBAR_MT_file_import, bpy.types.GRAPH_MT_key, bpy.types.DOPESHEET_MT_key):
    if not any(f.__module__ == "keyfit_addon" for f in getattr(menu.draw, "_draw_funcs", [])):
        failures.append(f"the add-on is not in {menu.__name__}")
name = obj.name


def curves():
    act = bpy.data.objects[name].animation_data.action
    return (sum(len(fc.keyframe_points) for fc in act.fcurves),
            {(fc.data_path, fc.array_index): [fc.evaluate(f) for f in range(first, last + 1)]
             for fc in act.fcurves})


bpy.ops.ed.undo_push(message="imported")
# undo=True: push the operator's undo step as a click in Blender's UI does (bpy.ops leaves it
# out by default).
result = bpy.ops.anim.keyfit_reduce("EXEC_DEFAULT", True, rotation_tolerance=0.5,
                                    position_tolerance=position)
reduced_keys, reduced = curves()
bpy.ops.ed.undo()
undone_keys, undone = curves()
bpy.ops.ed.redo()
redone_keys, redone = curves()
bpy.ops.ed.undo()
print(f"blender: operator {sorted(result)}: {keys_before} keys, {reduced_keys} reduced, "
      f"{undone_keys} after undo, {redone_keys} after redo")
if result != {"FINISHED"} or reduced_keys >= keys_before / 5:
    failures.append(f"the operator: {sorted(result)}, {keys_before} -> {reduced_keys} keys")
if undone_keys != keys_before or undone != original:
    failures.append("undo did not restore the original action")
if redone_keys != reduced_keys or redone != reduced:
    failures.append("redo did not restore the reduced action")
obj = bpy.data.objects[name]
action = obj.animation_data.action

try:
    keyfit_reduce.reduce_action(obj, "/nonexistent/keyfit")
    failures.append("a missing keyfit did not fail")
except keyfit_reduce.ReduceError as e:
    print(f"blender: missing keyfit: {e}")
if sum(len(fc.keyframe_points) for fc in action.fcurves) != keys_before:
    failures.append("the failed reduce changed the action")
before, after, worst = keyfit_reduce.reduce_action(obj, keyfit, 0.5, position)
tol_rad = math.radians(0.5) * (1 + 1e-6) + 1e-6
worst_rot = worst_loc = 0.0
for fc in action.fcurves:
    was = original[(fc.data_path, fc.array_index)]
    for i, f in enumerate(range(first, last + 1)):
        d = abs(fc.evaluate(f) - was[i])
        if fc.data_path.endswith("rotation_euler"):
            worst_rot = max(worst_rot, d)
        else:
            worst_loc = max(worst_loc, d)
print(f"blender: reduce: {before} keys to {after}; worst {math.degrees(worst_rot):.4f} deg of 0.5, "
      f"{worst_loc:.5f} units of {position}; keyfit reported {100 * worst:.0f}% of tolerance")
if before != keys_before or after >= before / 5:
    failures.append(f"keys {before} -> {after}")
if worst_rot > tol_rad or worst_loc > float(position) * (1 + 1e-6) + 1e-6:
    failures.append("outside tolerance")
for f in failures:
    print("FAIL " + f)
sys.exit(1 if failures else 0)
