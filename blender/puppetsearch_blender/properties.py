"""The panel's settings and results, kept in the scene (scene.puppetsearch)."""
import bpy
from bpy.props import (CollectionProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)


def _selected(settings, context):
    from . import operators  # the preview lives with the operators
    operators.preview_selected(context)


class PuppetsearchResult(bpy.types.PropertyGroup):
    rank: IntProperty()
    behavior_id: IntProperty()
    clip: StringProperty()
    stem: StringProperty()
    start_frame: IntProperty()
    end_frame: IntProperty()
    start_s: FloatProperty()
    end_s: FloatProperty()
    description: StringProperty()
    quality: StringProperty(description="match quality (100: identical) or the distance")


class PuppetsearchSettings(bpy.types.PropertyGroup):
    index_path: StringProperty(name="Index", subtype="FILE_PATH",
                               description="the index file, made with `puppetsearch import`")
    take_path: StringProperty(name="Take", subtype="FILE_PATH", description="a puppet take (*.take.csv)")
    port: StringProperty(name="Port", description="the puppet's serial port, e.g. /dev/ttyACM0")
    calibration_path: StringProperty(name="Calibration", subtype="FILE_PATH",
                                     description="the puppet's calibration file (`puppetsearch calibrate`)")
    bone_map_path: StringProperty(
        name="Bone map", subtype="FILE_PATH",
        description='optional JSON file naming the armature\'s bone for a feature joint, as `query --map`: '
                    '{"left_hand": "LeftWrist"}; the rest are found by name')
    top: IntProperty(name="Results", default=10, min=1, max=100)
    results: CollectionProperty(type=PuppetsearchResult)
    result_index: IntProperty(default=-1, update=_selected)
    status: StringProperty()


classes = (PuppetsearchResult, PuppetsearchSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.puppetsearch = PointerProperty(type=PuppetsearchSettings)


def unregister():
    del bpy.types.Scene.puppetsearch
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
