"""Puppetsearch for Blender: find motion capture behaviours by the action you have, a
puppet take or the puppet itself, preview them, and put one on your own rig.
Needs the puppetsearch Python module (docs/blender.md)."""

bl_info = {
    "name": "Puppetsearch",
    "author": "puppetsearch",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar (N) > Puppetsearch",
    "description": "Search a motion capture index by action, take or puppet; apply a result to your rig",
    "category": "Animation",
}

import bpy  # noqa: E402

from . import backend, bvh_fix, operators, panel, properties  # noqa: E402


class PuppetsearchPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    module_dir: bpy.props.StringProperty(
        name="Module folder", subtype="DIR_PATH",
        description="the folder holding the built puppetsearch module (build/release/python); "
                    "empty: PUPPETSEARCH_PYTHON_DIR, else an installed copy")

    def draw(self, context):
        self.layout.prop(self, "module_dir")


_classes = (PuppetsearchPreferences,) + operators.classes + panel.classes


def register():
    properties.register()
    for cls in _classes:
        bpy.utils.register_class(cls)
    bvh_fix.apply()


def unregister():
    bvh_fix.undo()
    operators.unregister()
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
    properties.unregister()
    backend.close_index()
