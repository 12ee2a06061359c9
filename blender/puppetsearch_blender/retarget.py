"""Puts a behaviour's joint positions on an armature: a new action whose mapped bones
follow them, whatever the armature's bone names and rest pose.

Per frame, parents first: the root bone is moved to the behaviour's root and turned
so that its hips and spine line up; every other bone keeps its parent's motion and is
then aimed from its head at the target of the nearest mapped joint below it (turned
about that aim so a left/right pair below it lines up too). Bones with no mapped
joint below them (fingers, toes) keep their rest pose relative to their parent. The
behaviour is scaled by the ratio of the legs' lengths and starts where the rig
stands."""
import bpy
from mathutils import Matrix, Quaternion, Vector

from . import rig

_PAIRS = (("left_shoulder", "right_shoulder"), ("left_hip", "right_hip"),
          ("left_elbow", "right_elbow"), ("left_knee", "right_knee"),
          ("left_hand", "right_hand"), ("left_foot", "right_foot"))


class Plan:
    """What the solver needs of the armature, worked out once."""

    def __init__(self, armature, mapping):
        self.bones = rig.bones_in_order(armature)
        self.index = {b.name: i for i, b in enumerate(self.bones)}
        self.feature_of = {i: f for f, i in mapping.items()}
        self.mapping = mapping
        self.root = mapping["root"]
        self.rest = [b.matrix_local.copy() for b in self.bones]
        self.parent = [self.index[b.parent.name] if b.parent else -1 for b in self.bones]
        self.in_root_tree = [self._below(i, self.root) for i in range(len(self.bones))]
        self.anchors = [self._anchors(i) for i in range(len(self.bones))]

    def _below(self, i, ancestor):
        while i >= 0:
            if i == ancestor:
                return True
            i = self.parent[i]
        return False

    def _anchors(self, i):
        """The nearest mapped bones below bone i: {feature: head in bone i's rest frame}."""
        found = {}
        inverse = self.rest[i].inverted()
        stack = list(self.bones[i].children)
        while stack:
            child = stack.pop()
            j = self.index[child.name]
            if j in self.feature_of:
                found[self.feature_of[j]] = inverse @ child.head_local
            else:
                stack.extend(child.children)
        return found


def _frame(across, up):
    x = across.normalized()
    z = (up - x * up.dot(x)).normalized()
    return Matrix((x, z.cross(x), z)).transposed()


def _about(point, rotation, matrix):
    return Matrix.Translation(point) @ rotation.to_matrix().to_4x4() @ Matrix.Translation(-point) @ matrix


def _twist(axis, have, want):
    """The turn about axis taking have's part across it onto want's."""
    axis = axis.normalized()
    a = have - axis * have.dot(axis)
    b = want - axis * want.dot(axis)
    if a.length < 1e-9 or b.length < 1e-9:
        return Quaternion()
    return a.rotation_difference(b)


def solve_frame(plan, target):
    """Armature-space pose matrices of every bone for one frame of targets
    ({feature: armature-space position})."""
    pose = []
    for i, bone in enumerate(plan.bones):
        p = plan.parent[i]
        inherited = plan.rest[i] if p < 0 else pose[p] @ (plan.rest[p].inverted() @ plan.rest[i])
        matrix = inherited
        head = inherited.translation.copy()
        anchors = plan.anchors[i]
        if i == plan.root:
            matrix = _solve_root(plan, inherited, head, target)
        elif plan.in_root_tree[i] and anchors:
            matrix = _aim(inherited, head, anchors, target)
        pose.append(matrix)
    return pose


def _solve_root(plan, inherited, head, target):
    rest_head = {f: plan.bones[j].head_local for f, j in plan.mapping.items()}
    up_joint = "neck" if "neck" in target else "head"
    turn = Quaternion()
    if {"left_hip", "right_hip", up_joint} <= target.keys() and up_joint in rest_head:
        have = _frame(rest_head["left_hip"] - rest_head["right_hip"], rest_head[up_joint] - rest_head["root"])
        want = _frame(target["left_hip"] - target["right_hip"], target[up_joint] - target["root"])
        # The rest frame is the armature's; the inherited matrix may differ from it only
        # by the root's parents, which stay at rest.
        turn = (want @ have.transposed()).to_quaternion()
    return Matrix.Translation(target["root"] - head) @ _about(head, turn, inherited)


def _aim(inherited, head, anchors, target):
    present = {f: v for f, v in anchors.items() if f in target}
    if not present:
        return inherited
    current = {f: inherited @ v for f, v in present.items()}
    spine = [f for f in ("neck", "head") if f in present]
    if spine:
        have, want = current[spine[0]] - head, target[spine[0]] - head
    else:
        have = sum((current[f] for f in present), Vector()) / len(present) - head
        want = sum((target[f] for f in present), Vector()) / len(present) - head
    if have.length < 1e-6 or want.length < 1e-6:
        return inherited
    turn = have.rotation_difference(want)
    for left, right in _PAIRS:
        if left in present and right in present:
            turn = _twist(want, turn @ (current[left] - current[right]), target[left] - target[right]) @ turn
            break
    return _about(head, turn, inherited)


def basis_matrices(plan, pose):
    """Each bone's local (pose-bone basis) matrix from the armature-space pose."""
    out = []
    for i in range(len(plan.bones)):
        p = plan.parent[i]
        if p < 0:
            out.append(plan.rest[i].inverted() @ pose[i])
        else:
            out.append(plan.rest[i].inverted() @ plan.rest[p] @ pose[p].inverted() @ pose[i])
    return out


def targets_for(armature, plan, positions, mapping, scene):
    """Armature-space targets per frame from behaviour positions (frames, joints, 3; metres,
    Blender world Z up): scaled to the rig's legs, started where the rig stands."""
    units = rig.metres_per_unit(scene)
    world = armature.matrix_world
    rest_world = {f: world @ plan.bones[j].head_local for f, j in plan.mapping.items()}

    def legs(points):
        lengths = [(points[f"{s}_hip"] - points[f"{s}_knee"]).length + (points[f"{s}_knee"] - points[f"{s}_foot"]).length
                   for s in ("left", "right")
                   if all(f"{s}_{j}" in points for j in ("hip", "knee", "foot"))]
        return sum(lengths) / len(lengths) if lengths else None

    first = {f: Vector(positions[0][j]) / units for f, j in mapping.items()}
    rig_legs, clip_legs = legs(rest_world), legs(first)
    scale = rig_legs / clip_legs if rig_legs and clip_legs else 1.0
    offset = rest_world["root"] - first["root"] * scale
    offset.z = 0.0
    inverse = world.inverted()
    frames = []
    for frame in positions:
        frames.append({f: inverse @ (Vector(frame[j]) / units * scale + offset) for f, j in mapping.items()
                       if f in plan.mapping})
    return frames


def apply_action(context, armature, positions, behaviour_mapping, rig_mapping, name):
    """A new action on the armature following the positions (at the scene's rate, one
    frame per scene frame from its start); the armature's former action is kept (fake
    user). Returns the action."""
    scene = context.scene
    plan = Plan(armature, rig_mapping)
    frames = targets_for(armature, plan, positions, behaviour_mapping, scene)
    bases = [basis_matrices(plan, solve_frame(plan, t)) for t in frames]

    armature.animation_data_create()
    former = armature.animation_data.action
    if former is not None:
        former.use_fake_user = True
    action = bpy.data.actions.new(name)
    armature.animation_data.action = action
    start = scene.frame_start
    for i, bone in enumerate(plan.bones):
        pose_bone = armature.pose.bones[bone.name]
        mode = pose_bone.rotation_mode
        locations, rotations = [], []
        previous = None
        for basis in bases:
            location, rotation, _ = basis[i].decompose()
            if previous is not None and mode == "QUATERNION" and rotation.dot(previous) < 0:
                rotation.negate()
            locations.append(location)
            if mode == "QUATERNION":
                value = rotation
            elif mode == "AXIS_ANGLE":
                axis, angle = rotation.to_axis_angle()
                value = (angle, *axis)
            else:
                value = rotation.to_euler(mode, previous) if previous is not None else rotation.to_euler(mode)
            previous = value if mode != "AXIS_ANGLE" else None
            rotations.append(tuple(value))
        path = f'pose.bones["{bpy.utils.escape_identifier(bone.name)}"]'
        rotation_path = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}.get(mode, "rotation_euler")
        _key(action, path + ".location", bone.name, start, locations)
        _key(action, f"{path}.{rotation_path}", bone.name, start, rotations)
    return action


def _key(action, path, group, start, values):
    for axis in range(len(values[0])):
        curve = action.fcurves.new(path, index=axis, action_group=group)
        curve.keyframe_points.add(len(values))
        flat = []
        for k, value in enumerate(values):
            flat += (start + k, value[axis])
        curve.keyframe_points.foreach_set("co", flat)
        curve.update()
