"""The Blender add-on, installed from its zip and enabled, with this build's module:
  --case action      search with an imported CMU BVH's action: that clip ranks first,
                     the best match is previewed; bad input is an error report
  --case apply       apply the result to the same BVH's rig with Mixamo-style bone
                     names and an A-pose rest, at 30 fps: its joints follow the
                     behaviour's within 2 cm; its own action is kept
  --case puppet      record the emulated puppet (a pseudo-terminal) from the panel:
                     the sample take's source clip ranks near the top
  --case screenshot  (in a window, under Xvfb) the panel with results: panel.png
Run by run_blender.sh: -- --case C --cli PUPPETSEARCH --data MOCAP --source CHECKOUT --out FOLDER"""
import math
import os
import runpy
import subprocess
import sys
import time

import bpy
import numpy as np
from mathutils import Matrix

sys.path.insert(0, os.path.dirname(__file__))
from blender_support import arguments, check, import_bvh, run  # noqa: E402

ADDON = "puppetsearch_blender"
CLIP = "02_01"
# CMU-DAZ bone -> Mixamo's name (the apply case's rig).
MIXAMO = {"hip": "Hips", "abdomen": "Spine", "chest": "Spine1", "neck": "Neck", "head": "Head",
          "lCollar": "LeftShoulder", "lShldr": "LeftArm", "lForeArm": "LeftForeArm", "lHand": "LeftHand",
          "rCollar": "RightShoulder", "rShldr": "RightArm", "rForeArm": "RightForeArm", "rHand": "RightHand",
          "lButtock": "LeftHipJoint", "lThigh": "LeftUpLeg", "lShin": "LeftLeg", "lFoot": "LeftFoot",
          "rButtock": "RightHipJoint", "rThigh": "RightUpLeg", "rShin": "RightLeg", "rFoot": "RightFoot"}
FEATURE_BONES = ["hip", "neck", "head", "lShldr", "rShldr", "lForeArm", "rForeArm", "lHand", "rHand",
                 "lThigh", "rThigh", "lShin", "rShin", "lFoot", "rFoot"]


def install_addon(args):
    """Zips the add-on with blender/make_zip.py, installs and enables it, and points its
    preferences at the module's folder."""
    zip_path = os.path.join(args.out, ADDON + ".zip")
    argv = sys.argv
    sys.argv = ["make_zip.py", zip_path]
    try:
        runpy.run_path(os.path.join(args.source, "blender", "make_zip.py"))
    finally:
        sys.argv = argv
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    bpy.ops.preferences.addon_enable(module=ADDON)
    addon = sys.modules[ADDON]
    installed = bpy.utils.user_resource("SCRIPTS", path="addons")
    check(os.path.dirname(addon.__file__).startswith(installed),
          f"the add-on runs from {addon.__file__}, not the installed copy in {installed}")
    # The module is found through the preferences alone.
    prefs = bpy.context.preferences.addons[ADDON].preferences
    prefs.module_dir = os.environ.pop("PUPPETSEARCH_PYTHON_DIR")
    return addon


def make_index(args, *paths):
    db = os.path.join(args.out, "index.db")
    if os.path.exists(db):
        os.remove(db)
    run([args.cli, "import", "--db", db, "-q", "--descriptions", os.path.join(args.data, "index.tsv"),
         *[os.path.join(args.data, p) for p in paths]])
    return db


def settings():
    return bpy.context.scene.puppetsearch


def results():
    return [(r.rank, os.path.basename(r.clip), r.start_frame, r.end_frame) for r in settings().results]


def search_with_action(armature):
    bpy.context.view_layer.objects.active = armature
    started = time.time()
    check(bpy.ops.puppetsearch.search_action() == {"FINISHED"}, "search_action did not finish")
    print(f"search with {armature.name}'s action: {time.time() - started:.2f} s: {results()[:5]}")
    check(results() and results()[0][1] == CLIP + ".bvh", f"{CLIP} does not rank first: {results()}")


def expect_error(operator, *words):
    """The operator refuses with an error report naming words (Blender raises it as a
    RuntimeError in scripts), with no traceback in it."""
    try:
        operator()
    except RuntimeError as error:
        message = str(error)
        check(all(w in message for w in words) and "Traceback" not in message,
              f"the error {message!r} does not name {words}")
        print(f"reported: {message.strip()}")
        return
    raise AssertionError(f"{operator} did not report an error")


def case_action(args):
    db = make_index(args, "bvh-daz/02")
    armature = import_bvh(os.path.join(args.data, "bvh-daz", "02", CLIP + ".bvh"), fix_importer=False)
    expect_error(bpy.ops.puppetsearch.search_action, "choose an index file")
    not_an_index = os.path.join(args.out, "not-an-index.db")
    with open(not_an_index, "w") as f:
        f.write("hello\n")
    settings().index_path = not_an_index
    expect_error(bpy.ops.puppetsearch.search_action, "not-an-index.db")
    settings().index_path = db
    search_with_action(armature)
    # The best match is previewed: one empty per joint of the behaviour, keyed per frame.
    ps = sys.modules["puppetsearch"]
    shown = ps.Index(db).preview(settings().results[0].behavior_id)
    collection = bpy.data.collections.get("Puppetsearch preview")
    check(collection is not None, "no preview collection")
    check(len(collection.objects) == len(shown["joint_names"]) + 1,
          f"{len(collection.objects)} preview objects for {len(shown['joint_names'])} joints")
    # A take file that is not one is refused with the program's message.
    settings().take_path = os.path.join(args.data, "bvh-daz", "02", CLIP + ".bvh")
    expect_error(bpy.ops.puppetsearch.search_take, CLIP + ".bvh:1:1")
    # So is a bone map that is not JSON, with its line and column.
    bad_map = os.path.join(args.out, "bones.json")
    with open(bad_map, "w") as f:
        f.write('{"left_hand":\n  LeftWrist}\n')
    settings().bone_map_path = bad_map
    expect_error(bpy.ops.puppetsearch.search_action, "bones.json:2:3", "not valid JSON")


def mixamo_rig(path):
    """The same BVH's armature with Mixamo's bone names and its arms lowered 40 degrees
    and legs spread 10 in its rest pose (edit mode)."""
    rig = import_bvh(path, "rig", fix_importer=False)
    for bone in rig.data.bones:
        if bone.name in MIXAMO:
            bone.name = "mixamorig:" + MIXAMO[bone.name]
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    bones = rig.data.edit_bones

    def subtree(bone):
        return [bone] + [b for child in bone.children for b in subtree(child)]

    for name, axis, degrees in (("LeftArm", "Y", 40), ("RightArm", "Y", -40),
                                ("LeftUpLeg", "Y", -10), ("RightUpLeg", "Y", 10)):
        top = bones["mixamorig:" + name]
        turn = Matrix.Translation(top.head) @ Matrix.Rotation(math.radians(degrees), 4, axis) @ \
            Matrix.Translation(-top.head)
        for bone in subtree(top):
            bone.transform(turn)
    bpy.ops.object.mode_set(mode="OBJECT")
    rig.location = (1.5, 0.5, 0.0)
    return rig


def case_apply(args):
    db = make_index(args, "bvh-daz/02")
    path = os.path.join(args.data, "bvh-daz", "02", CLIP + ".bvh")
    source = import_bvh(path, fix_importer=False)
    settings().index_path = db
    search_with_action(source)
    rig = mixamo_rig(path)
    turned = math.degrees(rig.data.bones["mixamorig:LeftArm"].vector.angle(source.data.bones["lShldr"].vector))
    check(abs(turned - 40) < 1, f"the rig's rest pose is not the A-pose asked for ({turned:.1f} degrees)")
    former = rig.animation_data.action
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    bpy.context.view_layer.objects.active = rig
    settings().result_index = 0
    started = time.time()
    check(bpy.ops.puppetsearch.apply() == {"FINISHED"}, "apply did not finish")
    print(f"apply: {time.time() - started:.2f} s")
    action = rig.animation_data.action
    check(action is not former and CLIP in action.name, f"the rig's action is {action.name}")
    check(former.name in bpy.data.actions and former.use_fake_user, "the rig's own action was not kept")

    # The behaviour's positions, independently: Y up to Z up, resampled at 30 fps.
    ps = sys.modules["puppetsearch"]
    result = settings().results[0]
    shown = ps.Index(db).preview(result.behavior_id)
    names = list(shown["joint_names"])
    p = np.asarray(shown["positions"], dtype=np.float64)
    p = np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)
    times = np.arange(p.shape[0]) / shown["fps"]
    at = np.arange(0, times[-1] + 1e-9, 1 / 30)
    want = {n: np.stack([np.interp(at, times, p[:, names.index(n), k]) for k in range(3)], axis=-1)
            for n in FEATURE_BONES}
    bones = {n: rig.pose.bones["mixamorig:" + MIXAMO[n]] for n in FEATURE_BONES}
    got = {n: [] for n in FEATURE_BONES}
    for k in range(len(at)):
        scene.frame_set(scene.frame_start + k)
        for n, bone in bones.items():
            got[n].append(tuple(rig.matrix_world @ bone.head))
    got = {n: np.array(v) for n, v in got.items()}
    # The behaviour starts where the rig stands: its hips over the rig's at rest.
    rest_hips = rig.matrix_world @ rig.data.bones["mixamorig:Hips"].head_local
    offset = np.array([rest_hips.x, rest_hips.y, 0.0]) - want["hip"][0] * np.array([1, 1, 0])
    errors = {n: np.linalg.norm(got[n] - want[n] - offset, axis=1).max() for n in FEATURE_BONES}
    worst = max(errors, key=errors.get)
    print(f"applied {len(at)} frames at 30 fps; joints within {errors[worst] * 1000:.1f} mm of the "
          f"behaviour's (worst: {worst}; mean of maxima {np.mean(list(errors.values())) * 1000:.1f} mm)")
    check(errors[worst] < 0.02, f"{worst} is {errors[worst] * 100:.1f} cm off the behaviour")


def jumping_jacks_rank():
    """As tests/cli/sample_take_cli_test.cpp: the best rank of a behaviour of 14_06
    overlapping the sample take's source frames (40 to 448)."""
    return next((rank for rank, clip, start, end in results()
                 if clip == "14_06.amc" and start < 448 and end > 40), None)


def case_puppet(args):
    db = make_index(args, "asf-amc/14/14_06.amc", "bvh-daz/02")
    take = os.path.join(args.source, "examples", "jumping-jacks.take.csv")
    # The sample take as a file first.
    settings().index_path, settings().take_path = db, take
    check(bpy.ops.puppetsearch.search_take() == {"FINISHED"}, "search_take did not finish")
    print(f"search with the sample take: {results()[:5]}")
    check((jumping_jacks_rank() or 99) <= 3, f"14_06's jumping jacks are not in the top 3: {results()}")
    calibration = os.path.join(args.source, "tests", "device", "data", "calibration_v1.json")
    link = os.path.join(args.out, "puppet.tty")
    if os.path.lexists(link):
        os.remove(link)
    log = open(os.path.join(args.out, "emulate.log"), "w")
    emulator = subprocess.Popen([args.cli, "emulate", "--take", take, "--calib", calibration, "--link", link,
                                 "--lead-in", "0.3", "--duration", "30"], stdout=log, stderr=log)
    try:
        for _ in range(200):
            if os.path.exists(link):
                break
            time.sleep(0.05)
        check(os.path.exists(link), "the emulator made no pseudo-terminal")
        s = settings()
        s.index_path, s.port, s.calibration_path = db, link, calibration
        expect_error(bpy.ops.puppetsearch.stop, "not recording")
        check(bpy.ops.puppetsearch.record() == {"FINISHED"}, "record did not start")
        time.sleep(4.6)  # the take's 3.85 s after the 0.3 s lead-in
        started = time.time()
        check(bpy.ops.puppetsearch.stop() == {"FINISHED"}, "stop did not finish")
        print(f"stop and search: {time.time() - started:.2f} s: {results()[:5]}")
    finally:
        emulator.terminate()
        emulator.wait(5)
        log.close()
    check((jumping_jacks_rank() or 99) <= 3, f"14_06's jumping jacks are not in the top 3: {results()}")


def case_screenshot(args):
    db = make_index(args, "bvh-daz/02")
    armature = import_bvh(os.path.join(args.data, "bvh-daz", "02", CLIP + ".bvh"), fix_importer=False)
    settings().index_path = db
    out = os.path.join(args.out, "panel.png")
    if os.path.exists(out):
        os.remove(out)
    bpy.context.preferences.view.show_splash = False
    # Blender 3.4 cannot pick a sidebar tab from Python: the test clicks down the tab
    # strip (run_blender.sh --window enables event simulation) until the panel draws.
    panel = sys.modules[ADDON].panel.PUPPETSEARCH_PT_panel
    drawn = []
    draw = panel.draw

    def draw_and_tell(self, context):
        drawn.append(True)
        draw(self, context)

    panel.draw = draw_and_tell
    clicks = iter(range(20, 400, 25))

    def search():
        try:
            window = bpy.context.window_manager.windows[0]
            area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
            area.spaces.active.show_region_ui = True
            with bpy.context.temp_override(window=window, area=area):
                search_with_action(armature)
            bpy.app.timers.register(lambda: pick_tab(window, area), first_interval=0.5)
        except Exception as error:
            fail(error)

    def pick_tab(window, area):
        try:
            region = next(r for r in area.regions if r.type == "UI")
            if drawn:
                bpy.app.timers.register(lambda: save(window, area), first_interval=0.5)
                return None
            x, y = region.x + region.width - 10, region.y + region.height - next(clicks)
            for kind, value in (("MOUSEMOVE", "NOTHING"), ("LEFTMOUSE", "PRESS"), ("LEFTMOUSE", "RELEASE")):
                window.event_simulate(type=kind, value=value, x=x, y=y)
            return 0.3
        except StopIteration:
            fail(AssertionError("the Puppetsearch tab was not found in the sidebar"))
        except Exception as error:
            fail(error)

    def save(window, area):
        try:
            with bpy.context.temp_override(window=window, area=area):
                bpy.ops.screen.screenshot(filepath=out)
            check(os.path.getsize(out) > 10000, f"{out} is too small to show the panel")
            print(f"screenshot: {out}")
            os._exit(0)  # quit_blender would save a recovery file
        except Exception as error:
            fail(error)

    bpy.app.timers.register(search, first_interval=1.0)


def fail(error):
    import traceback
    traceback.print_exception(error)
    os._exit(1)


def main():
    args = arguments("--case", "--cli", "--source")
    install_addon(args)
    {"action": case_action, "apply": case_apply, "puppet": case_puppet,
     "screenshot": case_screenshot}[args.case](args)


main()
