"""keyfit keyframes for Blender: File > Import > keyfit keyframes (.keys.json), and Key > Reduce
keys with keyfit in the Graph Editor and Dope Sheet (the active object's action, in place).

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
from bpy.props import FloatProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import keyfit_import, keyfit_reduce


class KeyfitPreferences(bpy.types.AddonPreferences):
    bl_idname = __name__
    keyfit_path: StringProperty(name="keyfit executable", subtype="FILE_PATH",
                                description="The keyfit command (empty: found on PATH)")

    def draw(self, context):
        self.layout.prop(self, "keyfit_path")


class POSE_OT_keyfit_reduce(bpy.types.Operator):
    """Fit the active object's action with keyfit: as few keys as keep every frame within the
    tolerances (undo restores the original)"""
    bl_idname = "anim.keyfit_reduce"
    bl_label = "Reduce keys with keyfit"
    bl_options = {"REGISTER", "UNDO"}
    rotation_tolerance: FloatProperty(name="Rotation tolerance (deg)", default=0.5, min=1e-9)
    position_tolerance: StringProperty(
        name="Position tolerance", default="",
        description="A length (1mm, 0.002m) or plain units; empty: keyfit's default")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.animation_data is not None and obj.animation_data.action

    def execute(self, context):
        prefs = context.preferences.addons[__name__].preferences
        try:
            before, after, worst = keyfit_reduce.reduce_action(
                context.active_object, prefs.keyfit_path, self.rotation_tolerance,
                self.position_tolerance)
        except keyfit_reduce.ReduceError as e:
            self.report({"ERROR"}, f"keyfit: {e}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"keyfit: {before} keys to {after}, worst error "
                              f"{100 * worst:.0f}% of its tolerance")
        return {"FINISHED"}


class IMPORT_OT_keyfit(bpy.types.Operator, ImportHelper):
    """Import a keyfit keyframe file as an armature with one action"""
    bl_idname = "import_anim.keyfit"
    bl_label = "Import keyfit keyframes"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.keys.json;*.json", options={"HIDDEN"})

    def execute(self, context):
        try:
            obj = keyfit_import.import_keyfile(
                self.filepath, context, warn=lambda m: self.report({"WARNING"}, m))
        except keyfit_import.KeyfitImportError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        keys = sum(len(fc.keyframe_points) for fc in obj.animation_data.action.fcurves)
        self.report({"INFO"}, f"keyfit: {obj.name}: {len(obj.pose.bones)} bones, {keys} keys")
        return {"FINISHED"}


def menu_func_import(self, context):
    self.layout.operator(IMPORT_OT_keyfit.bl_idname, text="keyfit keyframes (.keys.json)")


def menu_func_reduce(self, context):
    self.layout.operator(POSE_OT_keyfit_reduce.bl_idname)


CLASSES = (KeyfitPreferences, IMPORT_OT_keyfit, POSE_OT_keyfit_reduce)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(menu_func_import)
    bpy.types.GRAPH_MT_key.append(menu_func_reduce)
    bpy.types.DOPESHEET_MT_key.append(menu_func_reduce)


def unregister():
    bpy.types.DOPESHEET_MT_key.remove(menu_func_reduce)
    bpy.types.GRAPH_MT_key.remove(menu_func_reduce)
    bpy.types.TOPBAR_MT_file_import.remove(menu_func_import)
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
