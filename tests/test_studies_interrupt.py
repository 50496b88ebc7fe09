"""An interrupted ``piezocrawl sweep`` (SIGTERM, as a batch system or ``timeout``
sends it) stops its pool workers instead of leaving them idle, keeps the chunks it
wrote, and ``--resume`` finishes the table with every row once (slow: two sweeps in
subprocesses, ~40 s under load)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

SPEC = """robot = "paper"
design = "grid"
outputs = ["max_height_m"]
[vary]
"voltages[1]" = { min = 0, max = 300, n = 60 }
"voltages[3]" = { min = 0, max = 300, n = 60 }
"""
ROWS = 3600
"""Enough rows that the sweep is still running well after its first part is written
(with 400 rows it once finished, and removed its parts, within one 0.2 s poll)."""


def _children(pid: int) -> list[int]:
    """Live child processes of ``pid`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and _parent_and_state(int(entry.name))[0] == pid:
            found.append(int(entry.name))
    return found


def _parent_and_state(pid: int) -> tuple[int, str]:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return -1, "gone"
    return int(fields[1]), fields[0]


def _alive(pid: int) -> bool:
    return _parent_and_state(pid)[1] not in ("gone", "Z", "X")


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_sigterm_stops_the_workers_and_resume_finishes_the_table(tmp_path):
    (tmp_path / "s.toml").write_text(SPEC)
    out = tmp_path / "t.parquet"
    src = Path(__file__).resolve().parents[1] / "src"
    env = dict(os.environ, PYTHONPATH=f"{src}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    command = [sys.executable, "-m", "piezocrawl", "sweep", "s.toml", "--out", str(out),
               "--workers", "2", "--chunk", "20", "--quiet"]
    sweep = subprocess.Popen(command, cwd=tmp_path, env=env, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    parts = tmp_path / "t.parquet.parts"
    # a fresh install compiles the kernels in each worker first: ~30 s quiet, but it
    # took over 240 s once on a machine at load 10
    deadline = time.monotonic() + 900
    while not list(parts.glob("part-*.parquet")) and time.monotonic() < deadline:
        assert sweep.poll() is None, sweep.communicate()
        time.sleep(0.2)
    workers = _children(sweep.pid)
    assert list(parts.glob("part-*.parquet")), "no part written within 900 s"
    assert len(workers) == 2
    sweep.send_signal(signal.SIGTERM)
    stdout, stderr = sweep.communicate(timeout=60)
    assert sweep.returncode == 130, stderr
    assert "--resume" in stdout
    time.sleep(0.5)
    assert [w for w in workers if _alive(w)] == []
    assert not out.exists()  # an interrupted sweep writes no table, only its parts

    done = subprocess.run(command + ["--resume"], cwd=tmp_path, env=env, text=True,
                          capture_output=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "resumed" in done.stdout
    rows = pq.read_table(out).column("row").to_pylist()
    assert sorted(rows) == list(range(ROWS))
