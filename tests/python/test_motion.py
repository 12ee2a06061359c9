# Reading motion files and takes, exporting behaviours and importing files.
import filecmp

import numpy as np
import pytest

from conftest import CMU, INDEX_INPUTS, SAMPLE_TAKE, cli_json, run_cli, ps


def frames_declared(bvh):
    line = next(line for line in bvh.read_text().splitlines() if line.startswith("Frames:"))
    return int(line.split()[1])


def test_read_motion_of_a_bvh_gives_world_positions_in_metres():
    path = CMU / "bvh-daz" / "02" / "02_01.bvh"
    motion = ps.read_motion(str(path))
    positions = motion["positions"]
    assert positions.dtype == np.float32
    assert positions.shape == (frames_declared(path), len(motion["joint_names"]), 3)
    assert motion["fps"] == pytest.approx(120.0, rel=1e-4)
    assert motion["format"] == "bvh" and motion["up"] == "y"
    assert motion["parents"][0] == -1 and all(0 <= p < j for j, p in enumerate(motion["parents"]) if j)
    assert any(motion["end_sites"]) and not motion["end_sites"][0]
    # A person walking: the lowest joint near the floor, the highest 1.4 to 2 m up,
    # and the hips travelling more than a metre.
    assert abs(positions[..., 1].min()) < 0.1
    assert 1.4 < positions[..., 1].max() < 2.0
    assert np.linalg.norm(positions[-1, 0, [0, 2]] - positions[0, 0, [0, 2]]) > 1.0


def test_read_motion_of_an_amc_finds_its_asf():
    motion = ps.read_motion(str(CMU / "asf-amc" / "14" / "14_06.amc"))
    assert motion["format"] == "asf/amc" and motion["up"] == "y"
    assert "lhumerus" in motion["joint_names"] and "rfemur" in motion["joint_names"]
    positions = motion["positions"]
    assert positions.shape[0] > 400 and np.isfinite(positions).all()
    # Jumping jacks: the hands go above the head.
    head = motion["joint_names"].index("head")
    hand = motion["joint_names"].index("lhand")
    assert (positions[:, hand, 1] > positions[:, head, 1]).any()


def test_a_take_written_reads_back(tmp_path):
    take = ps.read_take(str(SAMPLE_TAKE))
    path = tmp_path / "copy.take.csv"
    ps.write_take(str(path), take["times"], take["quaternions"], take["angles"])
    again = ps.read_take(str(path))
    # Shortest round-trip numbers; quaternions normalised again on reading (an ulp).
    np.testing.assert_array_equal(again["times"], take["times"])
    np.testing.assert_array_equal(again["angles"], take["angles"])
    np.testing.assert_allclose(again["quaternions"], take["quaternions"], rtol=0, atol=1e-15)


def test_an_export_equals_the_clis_and_reads_back_as_the_preview(db, index, tmp_path):
    behavior = next(b for b in index.behaviors() if b["stem"] == "02_01")
    written = index.export(behavior["id"], str(tmp_path / "walk.bvh"))
    assert written == str(tmp_path / "walk.bvh")
    run_cli("export", "--db", db, behavior["id"], "-o", tmp_path / "cli")
    by_cli = tmp_path / "cli" / f"02_01_{behavior['start_frame']}-{behavior['end_frame']}.bvh"
    assert filecmp.cmp(written, by_cli, shallow=False)
    again = ps.read_motion(written)
    preview = index.preview(behavior["id"])
    assert preview["behavior"] == behavior
    assert preview["positions"].shape[0] == behavior["end_frame"] - behavior["start_frame"]
    assert preview["joint_names"] == again["joint_names"]
    assert np.abs(again["positions"] - preview["positions"]).max() < 1e-3
    # Without a file name: the CLI's name in that folder; by extension: glb.
    into = index.export(behavior["id"], str(tmp_path / "cli"), overwrite=True)
    assert into == str(by_cli)
    glb = index.export(behavior["id"], str(tmp_path / "walk.glb"))
    assert ps.read_motion(glb)["positions"].shape == preview["positions"].shape
    with pytest.raises(ps.UsageError):
        index.export(behavior["id"], written)  # exists, no overwrite
    with pytest.raises(ps.UsageError):
        index.export(10**9, str(tmp_path / "none.bvh"))


def test_import_files_into_a_new_index_as_the_cli(db, tmp_path):
    steps = []
    path = tmp_path / "mine.db"
    summary = ps.import_files(str(path), [str(p) for p in INDEX_INPUTS], str(CMU / "index.tsv"),
                              progress=steps.append, jobs=2)
    files = len(list((CMU / "bvh-daz" / "02").glob("*.bvh"))) + len(list((CMU / "bvh-daz" / "14").glob("*.bvh"))) + 1
    assert summary["files"] == summary["imported"] == files
    assert summary["failed"] == 0 and summary["errors"] == []
    assert len(steps) == files and steps[-1]["files_done"] == files
    assert all(step["outcome"] == "imported" for step in steps)
    with ps.Index(str(path)) as mine:
        assert mine.behaviors() == cli_json("behaviors", "--db", db)
        assert summary["behaviors"] == len(mine.behaviors())
    again = ps.import_files(str(path), [str(INDEX_INPUTS[0])])
    assert again["skipped"] == again["files"] > 0 and again["imported"] == 0


def test_import_of_a_missing_path_raises(tmp_path):
    with pytest.raises(ps.FileError) as raised:
        ps.import_files(str(tmp_path / "x.db"), [str(tmp_path / "absent")])
    assert "absent" in str(raised.value)


def test_feature_joints_are_the_programs_own_for_a_renamed_rig():
    motion = ps.read_motion(str(CMU / "bvh-daz" / "02" / "02_01.bvh"))
    names = motion["joint_names"]
    found = motion["feature_joints"]
    assert names[found["left_hand"]] == "lHand" and names[found["right_knee"]] == "rShin"
    assert names[found["root"]] == "hip" and names[found["head"]] == "head"
    # The same rig with Mixamo's names, in reversed joint order: the same joints.
    mixamo = {"hip": "mixamorig:Hips", "lHand": "mixamorig:LeftHand", "rHand": "mixamorig:RightHand",
              "lForeArm": "mixamorig:LeftForeArm", "rForeArm": "mixamorig:RightForeArm",
              "lShldr": "mixamorig:LeftArm", "rShldr": "mixamorig:RightArm", "lThigh": "mixamorig:LeftUpLeg",
              "rThigh": "mixamorig:RightUpLeg", "lShin": "mixamorig:LeftLeg", "rShin": "mixamorig:RightLeg",
              "lFoot": "mixamorig:LeftFoot", "rFoot": "mixamorig:RightFoot", "neck": "mixamorig:Neck",
              "head": "mixamorig:Head"}
    order = list(range(len(names)))[::-1]
    where = {j: i for i, j in enumerate(order)}
    renamed = [mixamo.get(names[j], names[j]) for j in order]
    parents = [where[motion["parents"][j]] if motion["parents"][j] >= 0 else -1 for j in order]
    got = ps.feature_joints(renamed, parents, motion["rest"][order])
    assert {joint: order[i] for joint, i in got.items()} == found
    # A bone map takes precedence, as --map does.
    mapped = ps.feature_joints(renamed, parents, motion["rest"][order], mapping={"left_hand": "lMid1"})
    assert renamed[mapped["left_hand"]] == "lMid1"


def test_feature_joints_of_a_non_humanoid_raise_the_programs_error():
    with pytest.raises(ps.Error, match="not a humanoid.*no joint for neck"):
        ps.feature_joints(["a", "b", "c"], [-1, 0, 1], [[0, 0, 0], [0, 1, 0], [0, 2, 0]], source="chain")
    with pytest.raises(ps.Error, match=r"pose must have shape \(3, 3\)"):
        ps.feature_joints(["a", "b", "c"], [-1, 0, 1], [[0, 0, 0]])
