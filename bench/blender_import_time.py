"""Times the Blender add-on's import of a keyframe file (the import alone, after Blender's start).

  blender -b --factory-startup -noaudio --python bench/blender_import_time.py -- KEYS.json
"""
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "io", "blender"))
import keyfit_import  # noqa: E402

for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
start = time.perf_counter()
obj = keyfit_import.import_keyfile(sys.argv[-1])
seconds = time.perf_counter() - start
action = obj.animation_data.action
print(f"import: {len(action.fcurves)} F-Curves, "
      f"{sum(len(f.keyframe_points) for f in action.fcurves)} keys, {seconds:.3f} s")
