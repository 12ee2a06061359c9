"""Shared pieces of the headless Blender tests (run inside Blender by run_blender.sh)."""
import argparse
import builtins
import os
import subprocess
import sys

import bpy


def arguments(*extra):
    """The script's own options: those after Blender's `--`."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", required=True, help="the staged mocap folder")
    parser.add_argument("--out", required=True, help="a folder for this test's files")
    for name in extra:
        parser.add_argument(name)
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    return args


def _bvh_importer_opens_on_python_311():
    # Blender 3.4's BVH importer opens files with mode 'rU', which Python 3.11 removed
    # (Debian's Blender runs on the system Python 3.11): drop the 'U'.
    import io_anim_bvh.import_bvh as import_bvh

    def open_without_u(path, mode="r", *args, **kwargs):
        return builtins.open(path, mode.replace("U", ""), *args, **kwargs)

    import_bvh.open = open_without_u


def import_bvh(path, name=None, fix_importer=True):
    """Imports a BVH with Blender's own importer, in metres (CMU's files are in
    centimetres), the scene's rate and range set to the file's. Returns the armature.
    fix_importer=False relies on the add-on's own fix of the importer."""
    if fix_importer:
        _bvh_importer_opens_on_python_311()
    bpy.ops.import_anim.bvh(filepath=path, global_scale=0.01, update_scene_fps=True,
                            update_scene_duration=True)
    armature = bpy.context.view_layer.objects.active
    check(armature is not None and armature.type == "ARMATURE", f"no armature from {path}")
    if name:
        armature.name = name
    return armature


def run(command, expect=0):
    """Runs a program; fails the test with its output when the exit status differs."""
    done = subprocess.run(command, capture_output=True, text=True)
    check(done.returncode == expect,
          f"{' '.join(command)} exited {done.returncode}, not {expect}:\n{done.stdout}\n{done.stderr}")
    return done.stdout


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def world_heads(armature, bone_names, frames):
    """World positions of the named bones' heads (metres) at each frame: {name: [xyz...]}."""
    scene = bpy.context.scene
    heads = {name: [] for name in bone_names}
    for frame in frames:
        scene.frame_set(frame)
        matrix = armature.matrix_world
        for name in bone_names:
            heads[name].append((matrix @ armature.pose.bones[name].head).copy())
    return heads
