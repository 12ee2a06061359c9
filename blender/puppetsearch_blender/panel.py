"""The sidebar panel (3D view, N, tab "Puppetsearch") and its results list."""
import bpy

from . import operators


class PUPPETSEARCH_UL_results(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        split = row.split(factor=0.1)
        split.label(text=str(item.rank))
        split = split.split(factor=0.3)
        split.label(text=item.stem)
        split = split.split(factor=0.4)
        split.label(text=f"{item.start_s:.2f}-{item.end_s:.2f} s")
        split = split.split(factor=0.7)
        split.label(text=item.description or "-")
        split.label(text=item.quality)


class PUPPETSEARCH_PT_panel(bpy.types.Panel):
    bl_label = "Puppetsearch"
    bl_idname = "PUPPETSEARCH_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Puppetsearch"

    def draw(self, context):
        settings = context.scene.puppetsearch
        layout = self.layout
        layout.prop(settings, "index_path")

        box = layout.box()
        box.label(text="Search with", icon="VIEWZOOM")
        active = context.active_object
        row = box.row()
        row.enabled = active is not None and active.type == "ARMATURE"
        row.operator("puppetsearch.search_action",
                     text=f"Action of {active.name}" if row.enabled else "Action (select an armature)")
        row = box.row(align=True)
        row.prop(settings, "take_path", text="")
        row.operator("puppetsearch.search_take", text="Take")
        box.prop(settings, "port")
        box.prop(settings, "calibration_path")
        recording = operators.recording_status()
        row = box.row(align=True)
        start = row.row(align=True)
        start.enabled = recording is None
        start.operator("puppetsearch.record", icon="REC")
        stop = row.row(align=True)
        stop.enabled = recording is not None
        stop.operator("puppetsearch.stop", icon="PAUSE")
        if recording:
            box.label(text=recording, icon="REC")
        layout.prop(settings, "top")

        layout.label(text="Rank, clip, time, description, match")
        layout.template_list("PUPPETSEARCH_UL_results", "", settings, "results", settings, "result_index", rows=5)
        if 0 <= settings.result_index < len(settings.results):
            # The selected match in full, for a sidebar too narrow for the list's columns.
            item = settings.results[settings.result_index]
            column = layout.box().column(align=True)
            column.label(text=f"{item.rank}. {item.stem}, frames {item.start_frame}-{item.end_frame}")
            column.label(text=f"{item.start_s:.2f}-{item.end_s:.2f} s")
            column.label(text=item.description or "no description")
            column.label(text=f"match: {item.quality}")
        row = layout.row(align=True)
        row.operator("puppetsearch.preview", icon="HIDE_OFF")
        row.operator("puppetsearch.clear_preview", text="", icon="X")
        layout.prop(settings, "bone_map_path")
        layout.operator("puppetsearch.apply", icon="ARMATURE_DATA")
        if settings.status:
            layout.label(text=settings.status, icon="ERROR" if settings.status.startswith("error") else "INFO")


classes = (PUPPETSEARCH_UL_results, PUPPETSEARCH_PT_panel)
