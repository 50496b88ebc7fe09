"""Sweeps (issue #14): rows checked against direct solves and gait runs, failures kept
as rows with their message, chunks resumed exactly, the command line."""

import copy
import math
import tomllib
import warnings

import numpy as np
import pyarrow.parquet as pq
import pytest

from piezocrawl import load_robot, paper_gait, simulate_gait, solve
from piezocrawl.cli import main
from piezocrawl.config import preset_path, robot_from_dict
from piezocrawl.errors import ConfigError
from piezocrawl.studies import design_values, evaluate, load_spec, spec_from_dict
from piezocrawl.studies.outputs import INVALID
from piezocrawl.studies.runner import run_sweep
from piezocrawl.studies.writer import read_table
from test_studies_spec import ISSUE_EXAMPLE


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    """The issue's example swept into Parquet (chunks of 4, this process)."""
    d = tmp_path_factory.mktemp("example")
    (d / "spec.toml").write_text(ISSUE_EXAMPLE)
    spec = load_spec(d / "spec.toml")
    run_sweep(spec, d / "t.parquet", chunk=4, workers=1, progress=False)
    return spec, pq.read_table(d / "t.parquet").to_pylist()


def test_the_example_table_is_one_row_per_configuration_in_order(example):
    _, rows = example
    assert [r["row"] for r in rows] == list(range(9))
    assert list(rows[0]) == ["row", "voltages[3]", "mu", "max_height_m", "asymmetry",
                             "per_cycle_m", "success", "status", "message"]
    assert [(r["voltages[3]"], r["mu"]) for r in rows] == [
        (v, m) for v in (0.0, 500.0, 1000.0) for m in (0.2, 0.4, 0.6)]
    assert all(r["success"] and r["status"] == 0 and r["message"] == "" for r in rows)


def test_the_example_rows_match_direct_solves_and_gaits(example):
    """Each row against ``solve`` and ``simulate_gait`` called directly (cold, one at a
    time): the sweep's grouping, warm starts and table change nothing but round-off."""
    _, rows = example
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        steady = {mu: simulate_gait(robot, paper_gait(robot), cycles=2, mu=mu).steady_per_cycle
                  for mu in (0.2, 0.6)}
    for r in rows:
        eq = solve(robot, [0, 0, r["voltages[3]"], 0, 0])
        left, right = eq.half_contact_force
        assert r["max_height_m"] == pytest.approx(eq.max_height, rel=1e-9, abs=1e-15)
        assert r["asymmetry"] == pytest.approx((left - right) / right, abs=1e-12)
        if r["mu"] in steady:
            assert r["per_cycle_m"] == pytest.approx(steady[r["mu"]], rel=1e-9)


def _spec(vary, outputs, **top):
    return spec_from_dict({"outputs": outputs, "vary": vary, **top})


def test_robot_fields_settings_and_failures_are_rows():
    """A robot-file field (with a unit), an end mass and the voltages of two actuators:
    each row matches a robot built by hand; the configurations outside a range (a
    negative thickness, a voltage over the P1 rating) are rows with their message."""
    spec = _spec(
        {"laminates.mfc.layers[3].thickness": {"values": [30.0, -5.0], "unit": "um"},
         "end_mass": {"values": [0.0, 0.005]},
         "voltages[3]": {"values": [1000.0, 2000.0]}, "voltages[5]": {"values": [300.0]}},
        ["actuator_force_N", "half_force_N", "end_clearance_m", "n_contacts", "topology"],
    )
    cols = evaluate.evaluate_chunk(spec, range(8), design_values(spec), 5)
    rows = [dict(zip(cols, vals, strict=True)) for vals in zip(*cols.values(), strict=True)]
    data = tomllib.loads(preset_path("paper").read_text())
    data["laminates"]["mfc"]["layers"][2]["thickness"] = "30 um"
    robot = robot_from_dict(copy.deepcopy(data))
    for r in rows:
        if r["laminates.mfc.layers[3].thickness"] < 0:
            assert not r["success"] and r["status"] == INVALID
            assert "layers[2].thickness" in r["message"] or "thickness" in r["message"]
            continue
        if r["voltages[3]"] > 1500:
            assert not r["success"] and r["status"] == INVALID
            assert r["message"].startswith("voltages[3] (actuator #3): 2000 V is outside")
            assert np.isnan(r["actuator_force_N[1]"]) and r["topology"] == ""
            continue
        m = r["end_mass"]
        masses = [(-0.25, m), (0.25, m)] if m else []
        eq = solve(robot, [0, 0, r["voltages[3]"], 0, 300], masses=masses)
        assert r["success"] and r["n_contacts"] == len(eq.contacts)
        forces = [r[f"actuator_force_N[{k}]"] for k in range(1, 6)]
        assert forces == pytest.approx(eq.actuator_contact_force, abs=1e-12)
        assert (r["half_force_N[left]"], r["half_force_N[right]"]) == pytest.approx(
            eq.half_contact_force, abs=1e-12)
        assert r["end_clearance_m[right]"] == pytest.approx(eq.end_clearance[1], abs=1e-12)
        kinds = [part.split("#")[0] for part in r["topology"].split()]
        assert kinds == [str(c.kind) for c in eq.contacts]
    assert sum(not r["success"] for r in rows) == 6


class _Interrupt(Exception):
    pass


def test_resume_runs_only_the_missing_chunks(tmp_path, monkeypatch):
    """An interrupted sweep leaves its finished chunks; ``resume`` evaluates only the
    others, and the table has every row id once, equal to an uninterrupted sweep's."""
    spec = _spec({"voltages[3]": {"min": 0, "max": 1000, "n": 11},
                  "voltages[1]": {"values": [0, 300]}}, ["max_height_m", "half_force_N"])
    run_sweep(spec, tmp_path / "full.parquet", chunk=5, workers=1, progress=False)
    full = pq.read_table(tmp_path / "full.parquet").to_pylist()
    real, calls, interrupt = evaluate.evaluate_chunk, [], [True]

    def flaky(spec, ids, values, n):
        calls.append(int(ids[0]))
        if len(calls) == 3 and interrupt.pop():
            raise _Interrupt
        return real(spec, ids, values, n)

    monkeypatch.setattr("piezocrawl.studies.runner.evaluate_chunk", flaky)
    out = tmp_path / "t.csv"
    with pytest.raises(_Interrupt):
        run_sweep(spec, out, chunk=5, workers=1, progress=False)
    assert not out.exists() and len(list((tmp_path / "t.csv.parts").glob("part-*"))) == 2
    with pytest.raises(ConfigError, match="pass --resume"):
        run_sweep(spec, out, chunk=5, workers=1, progress=False)
    with pytest.raises(ConfigError, match="another spec"):
        run_sweep(spec, out, chunk=4, workers=1, progress=False, resume=True)
    calls.clear()
    interrupt.append(False)
    done = run_sweep(spec, out, chunk=5, workers=1, progress=False, resume=True)
    assert done.resumed_chunks == 2 and calls == [10, 15, 20]
    rows = read_table(out).to_pylist()
    assert [r["row"] for r in rows] == list(range(22))
    for a, b in zip(rows, full, strict=True):
        assert a["max_height_m"] == b["max_height_m"]  # CSV keeps 17 digits
        assert a["half_force_N[left]"] == b["half_force_N[left]"]


def test_a_local_pool_gives_the_single_process_table(tmp_path):
    spec = _spec({"voltages[5]": {"min": 0, "max": 300, "n": 8}}, ["max_height_m"])
    run_sweep(spec, tmp_path / "a.parquet", chunk=3, workers=1, progress=False)
    run_sweep(spec, tmp_path / "b.parquet", chunk=3, workers=2, progress=False)
    assert pq.read_table(tmp_path / "a.parquet").equals(pq.read_table(tmp_path / "b.parquet"))


def test_the_command_line_writes_and_refuses_to_overwrite(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('outputs = ["max_height_m"]\n[vary]\n"voltages[3]" = { values = [0, 2000] }\n')
    out = tmp_path / "t.csv"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    assert "2 configurations in 1 chunks; 1 failed" in capsys.readouterr().out
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--out", str(tmp_path / "t.xlsx"), "--quiet"]) == 2
    assert "allowed a .parquet or .csv" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--out", str(out), "--force", "--chunk", "0"]) == 2


def test_the_table_is_the_one_main_wrote_before_the_compiled_readout():
    """``tests/data/studies_main_table.json`` is ``evaluate_chunk``'s table of its spec
    as written by main at dacc9b2 (before the rows were read out together, compiled):
    the same rows, types, statuses and messages, and the same numbers (bit for bit on
    that commit; to 1e-12 of each column's scale here, so that a solver change of
    round-off alone does not fail it: the regression set's tolerance)."""
    import json
    from pathlib import Path

    data = json.loads((Path(__file__).parent / "data" / "studies_main_table.json").read_text())
    spec = spec_from_dict(data["spec"])
    cols = evaluate.evaluate_chunk(spec, range(48), design_values(spec), 5)
    want = data["columns"]
    assert list(cols) == list(want)
    for c, values in want.items():
        got = cols[c]
        assert [type(v) for v in got] == [type(v) for v in values], c
        # round-off is relative to the column's scale: a symmetric state's asymmetry
        # (L - R) / (L + R) is 0 or a few 1e-15 depending on the last bits of L and R
        floats = [abs(v) for v in values if isinstance(v, float) and math.isfinite(v)]
        scale = max(floats, default=0.0)
        for a, b in zip(got, values, strict=True):
            if isinstance(b, float) and math.isnan(b):
                assert math.isnan(a), c
            elif isinstance(b, float):
                assert a == pytest.approx(b, rel=1e-12, abs=1e-12 * scale + 1e-300), c
            else:
                assert a == b, c


def test_a_sweep_on_the_force_rig_is_solved_row_by_row():
    """On the paper's five-platform rig every row is ``solve(..., ground=paper_rig())``
    of its voltages (the ground's solver takes no warm start; building one from two
    platform results of one layout raised an AttributeError and lost the sweep)."""
    from piezocrawl.ground import paper_rig

    spec = _spec({"voltages[3]": {"values": [900, 1200, 1500]}, "voltages[1]": {"values": [0]}},
                 ["n_contacts", "half_force_N", "max_height_m"], fixed={"ground": "rig"})
    values = design_values(spec)
    cols = evaluate.evaluate_chunk(spec, range(len(values)), values, 5)
    robot = load_robot("paper")
    for k, (v3, v1) in enumerate(values):
        eq = solve(robot, [v1, 0, v3, 0, 0], ground=paper_rig(), raise_on_failure=False)
        assert cols["success"][k] == eq.success and cols["status"][k] == int(eq.status)
        if not eq.success:
            assert cols["message"][k] == eq.message and math.isnan(cols["max_height_m"][k])
            continue
        assert cols["max_height_m"][k] == eq.max_height
        assert cols["half_force_N[left]"][k] == eq.half_contact_force[0]
        assert cols["n_contacts"][k] == len(eq.contacts)
    assert sum(cols["success"]) == 3
