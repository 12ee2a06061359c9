# Recording a take from the emulated puppet (`puppetsearch emulate` on a
# pseudo-terminal) with puppetsearch.Recorder.
import os
import subprocess
import time

import numpy as np
import pytest

from conftest import CLI, SAMPLE_TAKE, cli_json, ps


@pytest.fixture
def puppet(tmp_path):
    """The sample take played in a loop by the emulator; yields its port."""
    link = tmp_path / "puppet-link"
    emulator = subprocess.Popen([CLI, "emulate", "--take", str(SAMPLE_TAKE), "--link", str(link), "--loop",
                                 "--duration", "60"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        for _ in range(200):
            if link.exists() or emulator.poll() is not None:
                break
            time.sleep(0.02)
        assert link.exists(), emulator.stderr.read() if emulator.poll() is not None else "no pty"
        yield str(link)
    finally:
        emulator.terminate()
        emulator.wait(timeout=10)


def test_a_recording_from_the_puppet_is_the_take_it_plays(db, index, puppet, tmp_path):
    recorder = ps.Recorder(puppet, timeout=5)
    assert recorder.status["state"] == "waiting"
    started = time.monotonic()
    recorder.start()
    time.sleep(1.5)
    status = recorder.status
    assert status["device"] == "connected" and status["state"] == "recording"
    assert status["samples"] > 0
    take = recorder.stop()
    elapsed = time.monotonic() - started
    times, angles = take["times"], take["angles"]
    assert np.all(np.diff(times) > 0) and times[0] == 0
    # The emulator streams at 60 Hz in real time.
    assert 1.2 < times[-1] < elapsed + 0.1
    assert times.size == pytest.approx(60 * times[-1], rel=0.15)
    # The poses are the sample take's, through a nominal calibration (within a
    # count's rounding): each recorded angle lies within the take's range of it.
    source = ps.read_take(str(SAMPLE_TAKE))["angles"]
    assert np.all(angles >= source.min(axis=0) - 0.5) and np.all(angles <= source.max(axis=0) + 0.5)
    assert np.ptp(angles, axis=0).max() > 30  # the jumping jacks moved
    np.testing.assert_allclose(np.linalg.norm(take["quaternions"], axis=1), 1.0, atol=1e-9)
    path = tmp_path / "recorded.take.csv"
    recorder.write(str(path))
    again = ps.read_take(str(path))
    for key in ("times", "quaternions", "angles"):
        np.testing.assert_allclose(again[key], take[key], rtol=0, atol=1e-12)
    # The recording queries as the same take file does with the program.
    assert index.query_take(str(path), top=5) == cli_json("query", "--db", db, "--take", path, "--top", "5")


def test_no_puppet_on_the_port_is_the_clis_io_error(tmp_path):
    recorder = ps.Recorder(str(tmp_path / "no-such-port"), timeout=0.3)
    with pytest.raises(ps.FileError, match="no HELLO from a puppet within 0.3 s"):
        recorder.start()
    with pytest.raises(ps.UsageError, match="call stop"):
        recorder.write(str(tmp_path / "x.take.csv"))


def test_a_missing_calibration_file_raises(tmp_path):
    with pytest.raises(ps.FileError, match="calib.json"):
        ps.Recorder("/dev/null", str(tmp_path / "calib.json"))
