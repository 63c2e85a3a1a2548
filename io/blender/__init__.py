"""keyfit keyframes for Blender: File > Import > keyfit keyframes (.keys.json).

Install: Edit > Preferences > Add-ons > Install..., pick this folder zipped (io/blender), or copy
it to Blender's scripts/addons/ as `keyfit_import_addon`. The import itself is in
keyfit_import.py, which also runs headless (see there).
"""
bl_info = {
    "name": "keyfit keyframes",
    "author": "keyfit",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > keyfit keyframes (.keys.json)",
    "description": "Import keyfit's fitted keys exactly, as an armature and one action",
    "category": "Import-Export",
}

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ImportHelper

from . import keyfit_import


class IMPORT_OT_keyfit(bpy.types.Operator, ImportHelper):
    """Import a keyfit keyframe file as an armature with one action"""
    bl_idname = "import_anim.keyfit"
    bl_label = "Import keyfit keyframes"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.keys.json;*.json", options={"HIDDEN"})

    def execute(self, context):
        try:
            obj = keyfit_import.import_keyfile(self.filepath, context)
        except keyfit_import.KeyfitImportError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        keys = sum(len(fc.keyframe_points) for fc in obj.animation_data.action.fcurves)
        self.report({"INFO"}, f"keyfit: {obj.name}: {len(obj.pose.bones)} bones, {keys} keys")
        return {"FINISHED"}


def menu_func_import(self, context):
    self.layout.operator(IMPORT_OT_keyfit.bl_idname, text="keyfit keyframes (.keys.json)")


def register():
    bpy.utils.register_class(IMPORT_OT_keyfit)
    bpy.types.TOPBAR_MT_file_import.append(menu_func_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_func_import)
    bpy.utils.unregister_class(IMPORT_OT_keyfit)
