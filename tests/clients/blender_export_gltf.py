"""A glTF as Blender 3.4 writes it, for keyfit to read: a BVH brought in by the stock BVH importer
(centimetres to metres, Z-up) and written by the stock glTF exporter with its defaults (an
armature of bones with their rest rotations, the action sampled at every frame, translation,
rotation and scale tracks on every bone). OUT ends in .glb (binary) or .gltf (JSON beside a .bin).

  blender -b --factory-startup -noaudio --python-exit-code 3 --python blender_export_gltf.py -- \
      SOURCE.bvh OUT.glb|OUT.gltf
"""
import builtins
import sys

import bpy
import io_anim_bvh.import_bvh as import_bvh

# Debian's Blender 3.4 runs Python 3.11, where the importer's open(path, 'rU') raises: drop the U.
import_bvh.open = lambda path, mode="r", *a, **k: builtins.open(path, mode.replace("U", ""), *a, **k)

source_path, out_path = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=source_path, global_scale=0.01, rotate_mode="NATIVE",
                        update_scene_fps=True, update_scene_duration=True)
bpy.ops.export_scene.gltf(filepath=out_path, export_animations=True,
                          export_format="GLB" if out_path.endswith(".glb") else "GLTF_SEPARATE")
print(f"blender: exported {source_path} as {out_path}")
