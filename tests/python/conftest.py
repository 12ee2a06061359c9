# Shared set-up of the Python module's tests: the module and the program of one build
# (ctest sets PUPPETSEARCH_PYTHON_DIR, PUPPETSEARCH_CLI and PUPPETSEARCH_DATA; run by
# hand they default to the release build beside this checkout), and one small index
# of staged CMU clips made by the program, shared by every test.
import json
import os
import pathlib
import subprocess
import sys

import pytest

SOURCE = pathlib.Path(os.environ.get("PUPPETSEARCH_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BUILD = SOURCE / "build" / "release"
sys.path.insert(0, os.environ.get("PUPPETSEARCH_PYTHON_DIR", str(BUILD / "python")))
CLI = os.environ.get("PUPPETSEARCH_CLI", str(BUILD / "src" / "cli" / "puppetsearch"))
CMU = pathlib.Path(os.environ.get("PUPPETSEARCH_DATA", SOURCE.parent / "shared" / "mocap")) / "cmu"
SAMPLE_TAKE = SOURCE / "examples" / "jumping-jacks.take.csv"
# Under AddressSanitizer (the dev preset) resident memory says nothing about leaks.
SANITIZED = os.environ.get("PUPPETSEARCH_SANITIZED") == "1"

import puppetsearch as ps  # noqa: E402  (after the path is set)

# Subject 2's walks and runs, subject 14's BVH clips and its jumping jacks as AMC:
# two skeletons, so takes are retargeted onto more than one skeleton group.
INDEX_INPUTS = [CMU / "bvh-daz" / "02", CMU / "bvh-daz" / "14", CMU / "asf-amc" / "14" / "14_06.amc"]


def run_cli(*args, expect=0):
    """The program's result; its exit status must be `expect`."""
    done = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=120)
    assert done.returncode == expect, done.stderr
    return done


def cli_json(*args):
    return json.loads(run_cli(*args, "--json").stdout)


def cli_message(*args, expect):
    """The program's error message, without its "puppetsearch: " prefix."""
    err = run_cli(*args, expect=expect).stderr.strip().splitlines()[-1]
    assert err.startswith("puppetsearch: "), err
    return err[len("puppetsearch: "):]


@pytest.fixture(scope="session")
def db(tmp_path_factory):
    if not CMU.is_dir():
        pytest.skip(f"the staged CMU data is not at {CMU}")
    path = tmp_path_factory.mktemp("index") / "index.db"
    run_cli("import", "--db", path, "-q", "-j", "2", "--descriptions", CMU / "index.tsv", *INDEX_INPUTS)
    return path


@pytest.fixture(scope="session")
def index(db):
    with ps.Index(str(db)) as idx:
        yield idx
