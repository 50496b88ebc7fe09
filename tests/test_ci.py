"""The README's test command on both cores (tests/conftest.py): with pytest-xdist
installed ``python -m pytest`` hands the tests to one worker per core, with
``-p no:xdist`` (or ``-n 0``, or without xdist) it runs them in its own process, and a
bad PIEZOCRAWL_TEST_WORKERS is refused, naming the variable and what it accepts.

Each case runs pytest as a user would, in a fresh interpreter from the project's root,
on the one probe test below, which writes down the worker it ran in."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROBE_OUT = "PIEZOCRAWL_TEST_PROBE_OUT"
# each case starts pytest (and under xdist its workers) afresh: ~10 s of CPU apiece
SLOW = pytest.mark.slow


def test_probe_writes_its_worker():
    """Passes on its own; run by the cases below, writes the xdist worker's name."""
    out = os.environ.get(PROBE_OUT)
    if out:
        Path(out).write_text(os.environ.get("PYTEST_XDIST_WORKER", "controller"))


def _pytest(tmp_path, *args, **env):
    out = tmp_path / "worker.txt"
    environ = {**os.environ, PROBE_OUT: str(out), **env}
    environ.pop("PYTEST_XDIST_WORKER", None)  # this test itself may run in a worker
    environ.pop("PYTEST_ADDOPTS", None)
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args,
         "tests/test_ci.py::test_probe_writes_its_worker"],
        cwd=ROOT, env=environ, capture_output=True, text=True, timeout=300,
    )
    return done, (out.read_text() if out.exists() else None)


@SLOW
def test_the_test_command_uses_the_workers_when_xdist_is_installed(tmp_path):
    pytest.importorskip("xdist")
    done, worker = _pytest(tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert worker is not None and worker.startswith("gw"), done.stdout


@SLOW
@pytest.mark.parametrize("args", [("-p", "no:xdist"), ("-n", "0")], ids=["no-xdist", "n0"])
def test_the_test_command_runs_serially_when_told(tmp_path, args):
    if args[0] == "-n":
        pytest.importorskip("xdist")
    done, worker = _pytest(tmp_path, *args)
    assert done.returncode == 0, done.stdout + done.stderr
    assert worker == "controller"


@SLOW
def test_a_bad_worker_count_is_refused_by_name(tmp_path):
    pytest.importorskip("xdist")
    done, worker = _pytest(tmp_path, PIEZOCRAWL_TEST_WORKERS="-1")
    assert done.returncode == 4 and worker is None
    assert "PIEZOCRAWL_TEST_WORKERS=-1" in done.stderr
    assert "'auto' or a whole number of workers >= 0" in done.stderr
