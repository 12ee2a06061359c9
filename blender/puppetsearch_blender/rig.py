"""An armature's skeleton and its bones' world positions, as the module takes them."""
import numpy as np


def bones_in_order(armature):
    """The armature's bones, every parent before its children."""
    ordered = []

    def visit(bone):
        ordered.append(bone)
        for child in bone.children:
            visit(child)

    for bone in armature.data.bones:
        if bone.parent is None:
            visit(bone)
    return ordered


def skeleton(armature):
    """(joint names, parents, end-site flags, bones): one joint per bone at its head,
    and an end site `<bone>_end` at the tail of each bone without children."""
    bones = bones_in_order(armature)
    index = {b.name: i for i, b in enumerate(bones)}
    names = [b.name for b in bones]
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    end_sites = [False] * len(bones)
    for i, bone in enumerate(bones):
        if not bone.children:
            names.append(bone.name + "_end")
            parents.append(i)
            end_sites.append(True)
    return names, parents, end_sites, bones


def metres_per_unit(scene):
    return scene.unit_settings.scale_length if scene.unit_settings.system != "NONE" else 1.0


def sample_positions(context, armature, frames):
    """World positions (len(frames), joints, 3) in metres, Z up, of skeleton()'s joints,
    evaluated by Blender (constraints, drivers and all) at each frame."""
    scene = context.scene
    names, parents, end_sites, bones = skeleton(armature)
    leaves = [b.name for b in bones if not b.children]
    scale = metres_per_unit(scene)
    positions = np.empty((len(frames), len(names), 3))
    current = scene.frame_current
    try:
        for f, frame in enumerate(frames):
            scene.frame_set(frame)
            evaluated = armature.evaluated_get(context.evaluated_depsgraph_get())
            world = evaluated.matrix_world
            pose = evaluated.pose.bones
            row = [world @ pose[b.name].head for b in bones] + [world @ pose[n].tail for n in leaves]
            positions[f] = np.array([tuple(p) for p in row]) * scale
    finally:
        scene.frame_set(current)
    return positions, names, parents, end_sites


def rest_positions(context, armature):
    """The armature's rest pose as world positions (joints, 3) in metres, Z up, of
    skeleton()'s joints: which way the rig faces at rest."""
    names, parents, end_sites, bones = skeleton(armature)
    world = armature.matrix_world
    leaves = [b for b in bones if not b.children]
    row = [world @ b.head_local for b in bones] + [world @ b.tail_local for b in leaves]
    return np.array([tuple(p) for p in row]) * metres_per_unit(context.scene)


def scene_fps(scene):
    return scene.render.fps / scene.render.fps_base


def y_up_to_blender(positions):
    """Positions with +Y up (the program's world) to Blender's +Z up, as Blender's own
    importers turn them (forward -Z becomes +Y)."""
    p = np.asarray(positions, dtype=np.float64)
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def resample(positions, fps, new_fps):
    """Positions (frames, joints, 3) at fps, linearly resampled to new_fps over the same
    time span."""
    frames = positions.shape[0]
    if frames < 2 or abs(fps - new_fps) < 1e-9 * fps:
        return np.asarray(positions, dtype=np.float64)
    duration = (frames - 1) / fps
    count = int(np.floor(duration * new_fps + 1e-6)) + 1
    at = np.arange(count) / new_fps * fps
    low = np.minimum(np.floor(at).astype(int), frames - 2)
    w = (at - low)[:, None, None]
    return positions[low] * (1 - w) + positions[low + 1] * w
