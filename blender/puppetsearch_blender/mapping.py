"""Which bone of an armature is which of the 14 feature joints and the root.

The program's own finder does it (the module's feature_joints; docs/formats.md,
Feature joints), so a rig maps in Blender as it does on import and query: names of
any usual convention, then the limb chains and the topology. A bone map file in the
CLI's `--map` format ({"left_hand": "LeftWrist"}) takes precedence; its errors, and
a rig that is not a humanoid, raise the module's error naming what is wrong."""
from . import rig

FEATURE_JOINTS = ("root", "neck", "head", "left_shoulder", "right_shoulder", "left_elbow",
                  "right_elbow", "left_hand", "right_hand", "left_hip", "right_hip",
                  "left_knee", "right_knee", "left_foot", "right_foot")


def map_armature(module, context, armature, bone_map=None):
    """{feature joint: index into the armature's bones in rig.bones_in_order order}.
    Bone heads only (no tips), so that each feature joint is a bone a pose can move."""
    names, parents, _, bones = rig.skeleton(armature)
    count = len(bones)
    rest = rig.rest_positions(context, armature)[:count]
    return found_joints(module.feature_joints(names[:count], parents[:count], rest, mapping=bone_map,
                                              source=armature.name))


def found_joints(found):
    """The module's {feature joint: index or None} without the joints it lacks; a rig
    without a head (the finder puts the head on the neck) keeps only its neck."""
    joints = {joint: i for joint, i in found.items() if i is not None}
    if joints.get("head") is not None and joints.get("head") == joints.get("neck"):
        del joints["head"]
    return joints
