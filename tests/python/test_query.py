# Every kind of query gives what `puppetsearch query --json` gives for the same query.
import numpy as np
import pytest

from conftest import CMU, SAMPLE_TAKE, cli_json, cli_message, ps


def test_behaviors_equal_the_cli(db, index):
    behaviors = index.behaviors()
    assert behaviors == cli_json("behaviors", "--db", db)
    assert len(behaviors) > 10
    assert any(b["stem"] == "14_06" and "jumping" in b["description"] for b in behaviors)


@pytest.mark.parametrize("settings, flags", [
    ({}, []),
    ({"method": "dspm-pca", "top": 3, "limbs": ["left_arm", "right_arm"]},
     ["--method", "dspm-pca", "--top", "3", "--limbs", "left_arm,right_arm"]),
    ({"one_skeleton": True, "jvh": False, "threads": 1}, ["--one-skeleton", "--no-jvh", "-j", "1"]),
    ({"candidates": 0, "top": 4}, ["--candidates", "0", "--top", "4"]),
])
def test_a_take_file_ranks_as_the_cli(db, index, settings, flags):
    hits = index.query_take(str(SAMPLE_TAKE), **settings)
    assert hits == cli_json("query", "--db", db, "--take", SAMPLE_TAKE, *flags)
    assert len(hits) == settings.get("top", 10)
    if not settings:  # the sample take is CMU 14_06's jumping jacks
        assert hits[0]["stem"] == "14_06"


def test_take_arrays_rank_as_the_take_file(db, index):
    take = ps.read_take(str(SAMPLE_TAKE))
    assert take["times"].shape[0] == take["quaternions"].shape[0] == take["angles"].shape[0] > 100
    assert take["quaternions"].shape[1] == 4 and take["angles"].shape[1] == 14
    hits = index.query_take_arrays(take["times"], take["quaternions"], take["angles"], top=5)
    assert hits == cli_json("query", "--db", db, "--take", SAMPLE_TAKE, "--top", "5")


def test_an_example_clip_and_range_rank_as_the_cli(db, index):
    clip = CMU / "bvh-daz" / "14" / "14_07.bvh"
    hits = index.query_example(str(clip), 100, 500, method="dtw", top=8)
    assert hits == cli_json("query", "--db", db, "--example", clip, "--range", "100:500", "--top", "8",
                            "--method", "dtw")
    assert hits[0]["stem"] == "14_07"
    whole = index.query_example(str(clip))
    assert whole == cli_json("query", "--db", db, "--example", clip)


def test_an_amc_example_with_its_asf_ranks_as_the_cli(db, index):
    clip = CMU / "asf-amc" / "14" / "14_06.amc"
    hits = index.query_example(str(clip), end=300, asf=str(CMU / "asf-amc" / "14" / "14.asf"))
    assert hits == cli_json("query", "--db", db, "--example", clip, "--range", ":300")


def test_joint_positions_rank_as_the_clip_they_come_from(db, index):
    clip = CMU / "bvh-daz" / "14" / "14_07.bvh"
    motion = ps.read_motion(str(clip))
    positions = motion["positions"][100:500].astype(np.float64)
    hits = index.query_positions(positions, motion["joint_names"], motion["parents"], motion["fps"],
                                 up=motion["up"], end_sites=motion["end_sites"], top=8)
    expected = cli_json("query", "--db", db, "--example", clip, "--range", "100:500", "--top", "8")
    # The same behaviours in the same order; scores within the float32 positions' rounding.
    assert [h["id"] for h in hits] == [e["id"] for e in expected]
    for got, want in zip(hits, expected):
        assert {k: v for k, v in got.items() if k not in ("score", "distance")} == \
               {k: v for k, v in want.items() if k not in ("score", "distance")}
        assert got["score"] == pytest.approx(want["score"], rel=1e-4, abs=1e-6)
        assert got["distance"] == pytest.approx(want["distance"], rel=1e-4, abs=1e-6)


def test_amc_joint_positions_with_their_rest_pose_rank_as_the_clip(db, index):
    # CMU's ASF pelvis leans at rest: its rest pose says which way it faces.
    clip = CMU / "asf-amc" / "14" / "14_06.amc"
    motion = ps.read_motion(str(clip), asf=str(CMU / "asf-amc" / "14" / "14.asf"))
    assert motion["rest"].shape == (len(motion["joint_names"]), 3)
    positions = motion["positions"][:300].astype(np.float64)
    hits = index.query_positions(positions, motion["joint_names"], motion["parents"], motion["fps"],
                                 end_sites=motion["end_sites"], rest=motion["rest"].astype(np.float64), top=8)
    expected = cli_json("query", "--db", db, "--example", clip, "--range", ":300", "--top", "8")
    assert [h["id"] for h in hits] == [e["id"] for e in expected]
    for got, want in zip(hits, expected):
        assert got["score"] == pytest.approx(want["score"], rel=1e-3, abs=1e-5)
    with pytest.raises(ps.UsageError):
        index.query_positions(positions, motion["joint_names"], motion["parents"], motion["fps"],
                              rest=np.zeros((2, 3)))


def test_a_rig_in_another_joint_order_and_z_up_ranks_the_same(index):
    # The same motion as a Z-up rig listed leaves first: the features do not change.
    motion = ps.read_motion(str(CMU / "bvh-daz" / "02" / "02_01.bvh"))
    positions = motion["positions"].astype(np.float64)
    order = list(range(len(motion["joint_names"])))[::-1]
    where = {j: i for i, j in enumerate(order)}
    z_up = positions[:, order][:, :, [0, 2, 1]] * np.array([1.0, -1.0, 1.0])
    names = [motion["joint_names"][j] for j in order]
    parents = [-1 if motion["parents"][j] < 0 else where[motion["parents"][j]] for j in order]
    ends = [motion["end_sites"][j] for j in order]
    plain = index.query_positions(positions, motion["joint_names"], motion["parents"], motion["fps"],
                                  end_sites=motion["end_sites"])
    turned = index.query_positions(z_up, names, parents, motion["fps"], up="z", end_sites=ends)
    assert [h["id"] for h in turned] == [h["id"] for h in plain]
    assert [h["score"] for h in turned] == pytest.approx([h["score"] for h in plain], rel=1e-4)
    assert plain[0]["stem"] == "02_01"


def test_bad_settings_raise_the_clis_usage_error(db, index):
    with pytest.raises(ps.UsageError) as raised:
        index.query_take(str(SAMPLE_TAKE), top=0)
    assert str(raised.value) == cli_message("query", "--db", db, "--take", SAMPLE_TAKE, "--top", "0", expect=2)
    assert raised.value.exit_code == 2 and raised.value.kind == "usage"
    with pytest.raises(ps.UsageError) as raised:
        index.query_take(str(SAMPLE_TAKE), method="nearest")
    assert str(raised.value) == cli_message("query", "--db", db, "--take", SAMPLE_TAKE, "--method", "nearest",
                                            expect=2)
    with pytest.raises(TypeError):
        index.query_take(str(SAMPLE_TAKE), colour="red")
    with pytest.raises(ps.UsageError) as raised:
        index.query_take(str(SAMPLE_TAKE), candidates=-2)
    assert "candidates" in str(raised.value)


def test_other_subspace_settings_reload_and_still_match(db, index):
    hits = index.query_take(str(SAMPLE_TAKE), method="sm-pca", dims=3, samples=20, top=4)
    assert hits == cli_json("query", "--db", db, "--take", SAMPLE_TAKE, "--method", "sm-pca", "--dims", "3",
                            "--samples", "20", "--top", "4")
    assert index.query_take(str(SAMPLE_TAKE), top=4) == cli_json("query", "--db", db, "--take", SAMPLE_TAKE,
                                                                 "--top", "4")


def test_every_hit_carries_a_plain_match_quality(db, index):
    # A behaviour's own frames as the example: the best match is itself, nearly perfect,
    # and the list's qualities say how far the others are.
    own = next(b for b in index.behaviors() if b["stem"] == "02_01" and b["format"] == "bvh")
    hits = index.query_example(own["clip"], own["start_frame"], own["end_frame"], top=10)
    assert hits[0]["id"] == own["id"]
    assert hits[0]["quality"] >= 95 and hits[0]["mean_error_m"] < 0.01
    for hit in hits:
        assert 0 <= hit["quality"] <= 100
        assert [limb["name"] for limb in hit["limbs"]] == ["left_arm", "right_arm", "left_leg", "right_leg", "torso"]
    assert hits[-1]["quality"] < hits[0]["quality"]
    # The same figures as the command line's.
    assert hits == cli_json("query", "--db", db, "--example", own["clip"], "--range",
                            f"{own['start_frame']}:{own['end_frame']}")
