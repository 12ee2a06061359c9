"""Issue #15 with Blender-written files: a staged CMU BVH, imported by Blender's own
importer and exported as binary FBX and as Collada, reads back through the project's
CLI: `info` maps the 14 feature joints, `import` indexes both, `query --example` with
each ranks its own clip first (and the BVH it came from next), and the feature
joints' positions of the read-back clips follow the BVH's.

Run by run_blender.sh: -- --cli PUPPETSEARCH --data MOCAP --out FOLDER"""
import json
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(__file__))
from blender_support import arguments, check, import_bvh, run, world_heads  # noqa: E402

FEATURE_JOINTS = ["neck", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
                  "left_hand", "right_hand", "left_hip", "right_hip", "left_knee",
                  "right_knee", "left_foot", "right_foot", "head"]


def mapped_joints(cli, path):
    """The joint `info` maps to each feature joint (and the root)."""
    lines = run([cli, "info", path]).splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("features"))
    mapping = {}
    for line in lines[start + 1:start + 16]:
        words = line.split()
        if len(words) >= 2:
            mapping[words[0]] = words[1]
    return mapping


def main():
    args = arguments("--cli")
    source = os.path.join(args.data, "bvh-daz", "02", "02_01.bvh")
    original = import_bvh(source)  # named 02_01 by the importer
    fbx = os.path.join(args.out, "blender_02_01.fbx")
    dae = os.path.join(args.out, "blender_02_01.dae")
    # File > Export's defaults, but FBX keys every frame: its default curve
    # simplification moves joints by up to 6.4 mm on this clip (docs/formats.md).
    bpy.ops.export_scene.fbx(filepath=fbx, bake_anim_simplify_factor=0.0)
    bpy.ops.wm.collada_export(filepath=dae)
    # An armature of any name: its name goes before every node's (Hero_lHand).
    hero = os.path.join(args.out, "blender_hero.dae")
    original.name = "Hero"
    bpy.ops.wm.collada_export(filepath=hero)

    bvh_mapping = mapped_joints(args.cli, source)
    for path in (fbx, dae, hero):
        mapping = mapped_joints(args.cli, path)
        for joint in FEATURE_JOINTS + ["root"]:
            check(joint in mapping, f"info {path} does not map {joint}: {mapping}")
            # Collada's node names carry the armature's name in front: _2_01_lHand, Hero_lHand.
            check(mapping[joint].endswith(bvh_mapping[joint]),
                  f"info {path} maps {joint} to {mapping[joint]}, the BVH to {bvh_mapping[joint]}")

    db = os.path.join(args.out, "index.db")
    if os.path.exists(db):
        os.remove(db)
    run([args.cli, "import", "--db", db, "-q", "--descriptions",
         os.path.join(args.data, "index.tsv"), os.path.join(args.data, "bvh-daz", "02"), fbx, dae])
    for path in (fbx, dae):
        results = json.loads(run([args.cli, "query", "--db", db, "--example", path, "--json",
                                  "--top", "5"]))
        clips = [os.path.basename(r["clip"]) for r in results]
        print(f"query --example {os.path.basename(path)}: {clips}")
        check(clips[0] == os.path.basename(path), f"{path}'s own clip is not first: {clips}")
        check("02_01.bvh" in clips[:3], f"the BVH it came from is not in the top 3: {clips}")

    # Positions: each file as the project reads it, written back as BVH by `convert`
    # and imported by Blender like the original.
    frames = range(bpy.context.scene.frame_start, bpy.context.scene.frame_end)
    names = [bvh_mapping[j] for j in FEATURE_JOINTS + ["root"]]
    want = world_heads(original, names, frames)
    for path, step in ((fbx, 1), (dae, 1)):
        back = os.path.join(args.out, os.path.basename(path) + ".bvh")
        run([args.cli, "convert", path, back])
        read = import_bvh(back, "read_" + os.path.splitext(path)[1][1:])
        # Both at the BVH's 120 fps (Collada's float key times: docs/formats.md).
        got_frames = range(1, 1 + len(frames) // step)
        bones = {n: next(b.name for b in read.pose.bones if b.name.endswith(n)) for n in names}
        got = world_heads(read, [bones[n] for n in names], got_frames)
        errors = [(want[n][i * step] - got[bones[n]][i]).length
                  for n in names for i in range(len(got_frames))]
        worst = max(errors)
        at = errors.index(worst)
        print(f"{os.path.basename(path)}: {len(got_frames)} frames, feature joints within "
              f"{worst * 1000:.2f} mm of the BVH's (mean {sum(errors) / len(errors) * 1000:.3f} mm; worst: "
              f"{names[at // len(got_frames)]} at frame {at % len(got_frames)})")
        check(worst < 0.005, f"{path}'s feature joints are {worst * 1000:.1f} mm off the BVH's")


main()
