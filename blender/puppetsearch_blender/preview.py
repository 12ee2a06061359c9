"""A behaviour shown in the scene: one empty per joint, keyed at every scene frame,
under one parent empty, in a collection of its own that the next preview replaces."""
import bpy

COLLECTION = "Puppetsearch preview"


def clear():
    collection = bpy.data.collections.get(COLLECTION)
    if collection is None:
        return
    for obj in list(collection.objects):
        action = obj.animation_data.action if obj.animation_data else None
        bpy.data.objects.remove(obj, do_unlink=True)
        if action is not None and action.users == 0:
            bpy.data.actions.remove(action)
    bpy.data.collections.remove(collection)


def show(context, name, joint_names, positions, start_frame):
    """Empties following positions (frames, joints, 3) in Blender units, Z up, one frame
    per scene frame from start_frame. Returns the parent empty."""
    clear()
    collection = bpy.data.collections.new(COLLECTION)
    context.scene.collection.children.link(collection)
    parent = bpy.data.objects.new(f"Preview: {name}", None)
    parent.empty_display_type = "ARROWS"
    parent.empty_display_size = 0.2
    collection.objects.link(parent)
    for j, joint in enumerate(joint_names):
        empty = bpy.data.objects.new(f"{name}: {joint}", None)
        empty.empty_display_type = "SPHERE"
        empty.empty_display_size = 0.03
        empty.parent = parent
        collection.objects.link(empty)
        action = bpy.data.actions.new(empty.name)
        empty.animation_data_create().action = action
        for axis in range(3):
            curve = action.fcurves.new("location", index=axis)
            curve.keyframe_points.add(positions.shape[0])
            flat = []
            for k in range(positions.shape[0]):
                flat += (start_frame + k, float(positions[k, j, axis]))
            curve.keyframe_points.foreach_set("co", flat)
            curve.update()
    return parent
