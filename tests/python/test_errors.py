# Bad input raises the documented exception, carrying the command line's message
# (file, line, problem) and its parts.
import numpy as np
import pytest

from conftest import CMU, SAMPLE_TAKE, cli_message, ps


def bad_take(tmp_path):
    lines = SAMPLE_TAKE.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time_s"))
    fields = lines[header + 3].split(",")
    fields[6] = "elbow"  # not a number, in the fourth sample
    lines[header + 3] = ",".join(fields)
    path = tmp_path / "bad.take.csv"
    path.write_text("\n".join(lines) + "\n")
    return path, header + 4  # 1-based line of the bad sample


def test_a_malformed_take_raises_bad_input_with_file_and_line(db, index, tmp_path):
    path, line = bad_take(tmp_path)
    with pytest.raises(ps.BadInputError) as raised:
        index.query_take(str(path))
    error = raised.value
    assert str(error) == cli_message("query", "--db", db, "--take", path, expect=3)
    assert error.file == str(path) and error.line == line and error.column > 0
    assert error.kind == "bad_input" and error.exit_code == 3
    assert isinstance(error, ps.Error) and isinstance(error, ValueError)
    with pytest.raises(ps.BadInputError) as again:
        ps.read_take(str(path))
    assert str(again.value) == str(error)


def test_a_missing_file_raises_a_file_error(db, index, tmp_path):
    missing = tmp_path / "absent.take.csv"
    with pytest.raises(ps.FileError) as raised:
        index.query_take(str(missing))
    assert str(raised.value) == cli_message("query", "--db", db, "--take", missing, expect=4)
    assert isinstance(raised.value, OSError) and ps.NotFoundError is ps.FileError
    with pytest.raises(ps.Error) as no_index:
        ps.Index(str(tmp_path / "absent.db"))
    assert str(no_index.value) == cli_message("behaviors", "--db", tmp_path / "absent.db",
                                              expect=no_index.value.exit_code)
    with pytest.raises(ps.FileError):
        ps.read_motion(str(tmp_path / "absent.bvh"))


def test_a_malformed_bvh_names_its_line(db, index, tmp_path):
    text = (CMU / "bvh-daz" / "02" / "02_01.bvh").read_text().splitlines()
    text[5] = "  CHANNELS three Zrotation Xrotation Yrotation"
    path = tmp_path / "broken.bvh"
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ps.BadInputError) as raised:
        index.query_example(str(path))
    assert str(raised.value) == cli_message("query", "--db", db, "--example", path, expect=3)
    assert raised.value.line == 6
    with pytest.raises(ps.BadInputError) as read:
        ps.read_motion(str(path))
    assert read.value.line == 6


def test_a_range_outside_the_clip_is_the_clis_usage_error(db, index):
    clip = CMU / "bvh-daz" / "14" / "14_07.bvh"
    with pytest.raises(ps.UsageError) as raised:
        index.query_example(str(clip), 10, 100000)
    assert str(raised.value) == cli_message("query", "--db", db, "--example", clip, "--range", "10:100000",
                                            expect=2)


def test_positions_of_bad_shape_or_no_humanoid(index):
    names, parents = ["hips", "spine", "head"], [-1, 0, 1]
    with pytest.raises(ps.UsageError, match=r"shape \(frames, 3, 3\)"):
        index.query_positions(np.zeros((40, 2, 3)), names, parents, 30.0)
    with pytest.raises(ps.UsageError, match="3 joint names but 2 parents"):
        index.query_positions(np.zeros((40, 3, 3)), names, [-1, 0], 30.0)
    with pytest.raises(ps.UsageError, match="a query needs at least"):
        index.query_positions(np.zeros((3, 3, 3)), names, parents, 30.0)
    with pytest.raises(ps.UsageError, match="up must be"):
        index.query_positions(np.zeros((40, 3, 3)), names, parents, 30.0, up="w")
    stick = np.zeros((40, 3, 3))
    stick[:, 1, 1], stick[:, 2, 1] = 0.5, 1.0
    with pytest.raises(ps.UnsupportedError) as raised:
        index.query_positions(stick, names, parents, 30.0, source="stick")
    assert raised.value.file == "stick" and "left_hand" in str(raised.value)


def test_take_arrays_are_checked_as_a_take_file(index):
    times = np.array([0.0, 0.5, 0.4])
    quaternions = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    with pytest.raises(ps.UsageError, match=r"angles must have shape \(n, 14\)"):
        index.query_take_arrays(times, quaternions, np.zeros((3, 13)))
    with pytest.raises(ps.BadInputError, match="time 0.4 does not follow 0.5") as raised:
        index.query_take_arrays(times, quaternions, np.zeros((3, 14)), source="mine")
    assert raised.value.file == "mine"
