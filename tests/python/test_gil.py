# The module lets other Python threads run while it waits or works: here while a
# Recorder waits for a puppet's HELLO and while files are imported.
import threading
import time

from conftest import CMU, ps


def ticks_while(work):
    """How often this thread ran Python code while `work` ran on another thread."""
    worker = threading.Thread(target=work)
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    return ticks


def test_a_recorder_waiting_for_its_puppet_releases_the_gil(tmp_path):
    errors = []

    def wait_for_hello():
        try:
            ps.Recorder(str(tmp_path / "no-such-port"), timeout=0.5).start()
        except ps.FileError as error:
            errors.append(error)

    started = time.monotonic()
    ticks = ticks_while(wait_for_hello)
    assert time.monotonic() - started >= 0.5 and len(errors) == 1
    # Held, the wait would have let this thread run at most once or twice.
    assert ticks > 50


def test_an_import_releases_the_gil(tmp_path):
    started = time.monotonic()
    ticks = ticks_while(lambda: ps.import_files(str(tmp_path / "gil.db"), [str(CMU / "bvh-daz" / "14")], jobs=1))
    elapsed = time.monotonic() - started
    print(f"import of two clips: {elapsed:.2f} s, {ticks} ticks beside it")
    # One call of a second or so: held, the GIL would have let this thread in a few times.
    assert ticks > 100 * elapsed
