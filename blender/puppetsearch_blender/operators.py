"""The panel's actions. Bad input and set-up problems go to the report area as the
program words them (file, line, problem), never as a traceback."""
import os
import traceback

import bpy

from . import backend, mapping, preview, retarget, rig

_recorder = None  # the puppet's recording session while one runs


class _Action(bpy.types.Operator):
    # Searches make the preview's objects and Apply an action: one undo step each.
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        try:
            return self.run(context)
        except backend.user_errors() as error:
            self.report({"ERROR"}, str(error))
        except Exception as error:  # a bug of the add-on: its traceback goes to the console
            traceback.print_exc()
            self.report({"ERROR"}, f"{type(error).__name__}: {error}")
        return {"CANCELLED"}


def settings_of(context):
    return context.scene.puppetsearch


def _path(value, what):
    path = bpy.path.abspath(value) if value else ""
    if not path:
        raise backend.UserError(f"choose {what} first")
    return path


def _bone_map(settings):
    """The bone map file's path (the module reads and checks it), or None."""
    return bpy.path.abspath(settings.bone_map_path) if settings.bone_map_path else None


def show_results(context, hits):
    settings = settings_of(context)
    settings.results.clear()
    for hit in hits:
        item = settings.results.add()
        item.rank = hit["rank"]
        item.behavior_id = hit["id"]
        item.clip = hit["clip"]
        item.stem = hit.get("stem") or os.path.splitext(os.path.basename(hit["clip"]))[0]
        item.start_frame = hit["start_frame"]
        item.end_frame = hit["end_frame"]
        item.start_s = hit["start_frame"] / hit["fps"]
        item.end_s = hit["end_frame"] / hit["fps"]
        item.description = hit.get("description", "")
        item.quality = f"{hit['quality']}%" if "quality" in hit else f"distance {hit['distance']:.3g}"
    summary = f"{len(hits)} matches" if hits else "no matches"
    settings.status = summary
    settings.result_index = 0 if hits else -1  # previews the best match
    return summary


def _active_armature(context):
    obj = context.active_object
    if obj is None or obj.type != "ARMATURE":
        raise backend.UserError("select an armature (the active object is "
                                f"{'nothing' if obj is None else repr(obj.name) + ', a ' + obj.type.lower()})")
    return obj


class PUPPETSEARCH_OT_search_action(_Action):
    """Search the index with the active armature's motion over the scene's frame range"""
    bl_idname = "puppetsearch.search_action"
    bl_label = "Search with Action"

    def run(self, context):
        settings = settings_of(context)
        armature = _active_armature(context)
        index = backend.open_index(context, settings.index_path)
        scene = context.scene
        frames = range(scene.frame_start, scene.frame_end + 1)
        if len(frames) < 2:
            raise backend.UserError("the scene's frame range holds fewer than 2 frames")
        positions, names, parents, end_sites = rig.sample_positions(context, armature, frames)
        hits = index.query_positions(positions, names, parents, rig.scene_fps(scene), up="z",
                                     end_sites=end_sites, mapping=_bone_map(settings), top=settings.top,
                                     rest=rig.rest_positions(context, armature), source=armature.name)
        summary = show_results(context, hits)
        self.report({"INFO"}, f"{armature.name}, frames {frames.start}-{frames.stop - 1}: {summary}")
        return {"FINISHED"}


class PUPPETSEARCH_OT_search_take(_Action):
    """Search the index with a puppet take file"""
    bl_idname = "puppetsearch.search_take"
    bl_label = "Search with Take"

    def run(self, context):
        settings = settings_of(context)
        index = backend.open_index(context, settings.index_path)
        hits = index.query_take(_path(settings.take_path, "a take file"), top=settings.top)
        self.report({"INFO"}, show_results(context, hits))
        return {"FINISHED"}


def _redraw():
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def _tick():
    if _recorder is None:
        return None
    _redraw()
    return 0.25


class PUPPETSEARCH_OT_record(_Action):
    """Connect to the puppet and start recording a performance"""
    bl_idname = "puppetsearch.record"
    bl_label = "Record"
    bl_options = {"REGISTER"}

    def run(self, context):
        global _recorder
        if _recorder is not None:
            raise backend.UserError("already recording: press Stop")
        settings = settings_of(context)
        ps = backend.module(context)
        calibration = bpy.path.abspath(settings.calibration_path) if settings.calibration_path else None
        recorder = ps.Recorder(_path(settings.port, "the puppet's serial port"), calibration=calibration)
        recorder.start()
        _recorder = recorder
        settings.status = "recording: act it out, then press Stop"
        if not bpy.app.background:
            bpy.app.timers.register(_tick, first_interval=0.25)
        self.report({"INFO"}, settings.status)
        return {"FINISHED"}


class PUPPETSEARCH_OT_stop(_Action):
    """Stop recording and search the index with the performance"""
    bl_idname = "puppetsearch.stop"
    bl_label = "Stop"

    def run(self, context):
        global _recorder
        if _recorder is None:
            raise backend.UserError("not recording: press Record first")
        recorder, _recorder = _recorder, None
        take = recorder.stop()
        settings = settings_of(context)
        index = backend.open_index(context, settings.index_path)
        hits = index.query_take_arrays(take["times"], take["quaternions"], take["angles"], top=settings.top,
                                       source="the puppet")
        summary = show_results(context, hits)
        self.report({"INFO"}, f"{len(take['times'])} samples: {summary}")
        return {"FINISHED"}


def recording_status():
    if _recorder is None:
        return None
    try:
        status = _recorder.status
    except Exception:
        return "recording"
    if isinstance(status, dict):
        return ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}" for k, v in status.items())
    return str(status)


def _selected_result(context):
    settings = settings_of(context)
    if not 0 <= settings.result_index < len(settings.results):
        raise backend.UserError("search first, then pick a result")
    return settings.results[settings.result_index]


def _behaviour(context, result):
    """The behaviour's joints: names, parents, feature joints, and positions at the scene's
    rate in metres, Blender's world (Z up)."""
    index = backend.open_index(context, settings_of(context).index_path)
    shown = index.preview(result.behavior_id)
    positions = rig.resample(rig.y_up_to_blender(shown["positions"]), shown["fps"], rig.scene_fps(context.scene))
    # As the index found them (with the mapping it was imported with, if any).
    found = shown["feature_joints"]
    if found is None:
        raise backend.UserError(f"behaviour {result.behavior_id}: its skeleton's feature joints cannot be found")
    return list(shown["joint_names"]), positions, mapping.found_joints(found)


def show_preview(context):
    """Shows the selected result on the preview empties, starting where the active
    armature stands (as Apply puts it), else at the origin."""
    settings = settings_of(context)
    result = _selected_result(context)
    names, positions, found = _behaviour(context, result)
    scene = context.scene
    points = positions / rig.metres_per_unit(scene)
    root = points[0, found.get("root", 0)].copy()
    at = _standing_place(context.active_object)
    points[..., 0] += at[0] - root[0]
    points[..., 1] += at[1] - root[1]
    preview.show(context, result.stem, names, points, scene.frame_start)
    settings.status = f"previewing {result.stem} {result.start_s:.2f}-{result.end_s:.2f} s"


def _standing_place(obj):
    """Where an armature stands: its root bone's rest head in the world (where Apply
    starts a behaviour), else the object's origin; the world's origin for no armature."""
    if obj is None or obj.type != "ARMATURE":
        return (0.0, 0.0, 0.0)
    bones = rig.bones_in_order(obj)
    try:
        found = mapping.map_armature(backend.module(), bpy.context, obj)
    except backend.user_errors():
        return obj.matrix_world.translation  # not a humanoid: where the object is
    return obj.matrix_world @ bones[found["root"]].head_local


def preview_selected(context):
    """The list's selection changed: preview it; a problem shows in the panel."""
    settings = settings_of(context)
    if not 0 <= settings.result_index < len(settings.results):
        return
    try:
        show_preview(context)
    except backend.user_errors() as error:
        settings.status = f"error: {error}"
        print(f"puppetsearch: {error}")


class PUPPETSEARCH_OT_preview(_Action):
    """Show the selected result on the preview empties"""
    bl_idname = "puppetsearch.preview"
    bl_label = "Preview"

    def run(self, context):
        show_preview(context)
        return {"FINISHED"}


class PUPPETSEARCH_OT_clear_preview(_Action):
    """Remove the preview empties"""
    bl_idname = "puppetsearch.clear_preview"
    bl_label = "Clear Preview"

    def run(self, context):
        preview.clear()
        return {"FINISHED"}


class PUPPETSEARCH_OT_apply(_Action):
    """Put the selected behaviour on the active armature as a new action (its current
    action is kept)"""
    bl_idname = "puppetsearch.apply"
    bl_label = "Apply to My Rig"

    def run(self, context):
        result = _selected_result(context)
        armature = _active_armature(context)
        names, positions, behaviour_joints = _behaviour(context, result)
        rig_joints = mapping.map_armature(backend.module(context), context, armature,
                                          _bone_map(settings_of(context)))
        action = retarget.apply_action(context, armature, positions, behaviour_joints, rig_joints,
                                       f"{result.stem} {result.start_frame}-{result.end_frame}")
        frames = f"{context.scene.frame_start}-{context.scene.frame_start + positions.shape[0] - 1}"
        self.report({"INFO"}, f"{action.name} on {armature.name}, frames {frames}")
        return {"FINISHED"}


classes = (PUPPETSEARCH_OT_search_action, PUPPETSEARCH_OT_search_take, PUPPETSEARCH_OT_record,
           PUPPETSEARCH_OT_stop, PUPPETSEARCH_OT_preview, PUPPETSEARCH_OT_clear_preview,
           PUPPETSEARCH_OT_apply)


def unregister():
    global _recorder
    if _recorder is not None:
        try:
            _recorder.stop()
        except Exception:
            pass
        _recorder = None
    backend.close_index()
