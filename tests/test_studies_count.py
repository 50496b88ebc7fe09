"""The actuator count as a design parameter (``n_actuators``, :mod:`piezocrawl.studies.count`).

Expected values come from elsewhere: segment lists, types, lengths and payload
positions written out by hand from the rule in the module's docstring; the counted
robots' equilibria and gaits against robots built directly with ``Robot.with_segments``
from hand-written segment lists (the paper's three-actuator set-up is ``[1, 2, 3]``);
the 5-actuator count against the unchanged path (no count), bit for bit; the
optimiser's best count against a brute-force run of every count.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from piezocrawl import load_robot, solve
from piezocrawl.errors import ConfigError
from piezocrawl.gait import Gait, load_gait, paper_gait, simulate_gait
from piezocrawl.robot import Payload
from piezocrawl.studies import spec_from_dict
from piezocrawl.studies.count import MAX_ACTUATORS, count_sources, with_count
from piezocrawl.studies.optimize import optimize
from piezocrawl.studies.optimize_files import write_results
from piezocrawl.studies.optimize_spec import optimize_spec_from_dict
from piezocrawl.studies.outputs import gait_values
from piezocrawl.studies.parameters import build_case
from piezocrawl.studies.runner import run_sweep
from piezocrawl.studies.writer import read_table

# the base segments (0-based) each count copies, by hand from the rule: ends #1 and #5,
# the middle #2 #3 #4 repeated periodically and cut centred
SOURCES = {1: [0], 2: [0, 4], 3: [0, 2, 4], 4: [0, 1, 2, 4], 5: [0, 1, 2, 3, 4],
           7: [0, 3, 1, 2, 3, 1, 4], 9: [0, 2, 3, 1, 2, 3, 1, 2, 4]}
TYPES = {1: "P2", 3: "P2 P1 P2", 5: "P2 P2 P1 P2 P2", 7: "P2 P2 P2 P1 P2 P2 P2"}


@pytest.fixture(scope="module")
def paper():
    return load_robot("paper")


@pytest.fixture(scope="module")
def loaded(paper):
    """The paper robot with a mass at each end and one at the centre."""
    half = paper.total_length / 2
    return paper.model_copy(update={"payloads": [
        Payload(position=-half, mass=0.002, label="left"), Payload(position=0.0, mass=0.001),
        Payload(position=half, mass=0.003, label="right")]})


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 9])
def test_sources_are_the_hand_written_lists(n):
    assert count_sources(5, n) == SOURCES[n]


@pytest.mark.parametrize("n", [1, 3, 5, 7])
def test_builder_holds_the_actuator_length(loaded, n):
    robot = with_count(loaded, n)
    assert len(robot.segments) == robot.n_actuators == n
    assert " ".join(s.type for s in robot.segments) == TYPES[n]
    assert [s.label for s in robot.segments] == [f"#{k + 1}" for k in range(n)]
    assert all(s.length == 0.1 for s in robot.segments)
    assert robot.total_length == pytest.approx(0.1 * n, rel=1e-12)  # the strip grows
    assert robot.laminates == loaded.laminates and {s.laminate for s in robot.segments} == {"mfc"}
    assert robot.actuator_types == loaded.actuator_types
    # the end masses at the new ends, the central one at the centre
    half = robot.total_length / 2
    assert [(p.position, p.mass) for p in robot.payloads] == [
        pytest.approx((-half, 0.002)), (0.0, 0.001), pytest.approx((half, 0.003))]
    # the drive follows the types: 300 V on a P2, 1000 V on the P1
    assert robot.drive.on_voltages == [1000.0 if s.type == "P1" else 300.0
                                       for s in robot.segments]
    assert robot.drive.step_time == loaded.drive.step_time


@pytest.mark.parametrize("n", [1, 3, 5, 7])
def test_builder_holding_the_total_length(loaded, n):
    robot = with_count(loaded, n, "total_length")
    assert len(robot.segments) == n
    assert robot.total_length == pytest.approx(0.5, rel=1e-12)  # the actuators shrink
    assert all(s.length == pytest.approx(0.5 / n, rel=1e-12) for s in robot.segments)
    assert robot.payloads[-1].position == pytest.approx(0.25, rel=1e-12)


def test_five_actuators_is_the_base_robot_and_its_gait_bit_for_bit(paper):
    """The rule's identity: the count 5 builds the base robot (its name aside), and the
    gait of roles is the paper's gait; the motion per cycle equals the unchanged path's
    (no count) exactly, with an on-voltage designed too."""
    assert with_count(paper, 5).model_dump(exclude={"name"}) == paper.model_dump(exclude={"name"})
    fixed = {"mu": 0.3}
    plain = spec_from_dict({"outputs": ["per_cycle_m"], "fixed": fixed,
                            "vary": {"drive.on_voltages[3]": {"values": [1200.0]}}})
    counted = spec_from_dict({"outputs": ["per_cycle_m"], "fixed": fixed, "vary": {
        "drive.on_voltages[3]": {"values": [1200.0]}, "n_actuators": {"values": [5]}}})
    a = build_case(plain, plain.names, (1200.0,))
    b = build_case(counted, counted.names, (1200.0, 5.0))
    assert np.array_equal(a.gait.states, b.gait.states) and a.gait.labels == b.gait.labels
    assert a.robot.segments == b.robot.segments and a.robot.drive == b.robot.drive
    ma = gait_values(a, ("per_cycle_m",), "coulomb")["per_cycle_m"]
    mb = gait_values(b, ("per_cycle_m",), "coulomb")["per_cycle_m"]
    assert ma == mb and ma > 0


def test_counted_state_and_gait_follow_the_copies(paper):
    """Base-indexed voltages copied by role: the 7-actuator robot's middle-on step has the
    P1 voltage on its P1 (#4) and the P2 one on the five P2 middles' neighbours."""
    spec = spec_from_dict({"outputs": ["max_height_m"], "fixed": {"n_actuators": 7},
                           "vary": {"voltages[3]": {"values": [900.0]},
                                    "gait[2][2]": {"values": [250.0]}}})
    case = build_case(spec, spec.names, (900.0, 250.0))
    assert case.voltages.tolist() == [0, 0, 0, 900, 0, 0, 0]
    g = paper_gait(paper).states
    assert case.gait.states[0].tolist() == [0, 0, 0, 0, 0, 0, 300]
    assert case.gait.states[1].tolist() == [0, 300, 250, 1000, 300, 250, 300]
    assert case.gait.states[3].tolist() == g[3, [0, 3, 1, 2, 3, 1, 4]].tolist()


@pytest.mark.parametrize("bad", [0, -3, 2.5, MAX_ACTUATORS + 1, True, math.nan, "5"])
@pytest.mark.parametrize("where", ["values", "min", "fixed"])
def test_bad_counts_name_the_field_and_range(bad, where):
    if where == "values":
        data = {"vary": {"n_actuators": {"values": [3, bad]}}}
        field = "vary.'n_actuators'.values[2]"
    elif where == "min":
        data = {"vary": {"n_actuators": {"min": bad, "max": 7}}}
        field = "vary.'n_actuators'.min"
    else:
        data = {"fixed": {"n_actuators": bad}, "vary": {"mu": {"values": [0.3]}}}
        field = "fixed.n_actuators"
    with pytest.raises(ConfigError) as err:
        spec_from_dict({"outputs": ["max_height_m"], **data})
    assert field in str(err.value) and f"1 .. {MAX_ACTUATORS}" in str(err.value)


@pytest.mark.parametrize("vary, fixed, words", [
    ({"n_actuators": {"min": 3, "max": 7, "n": 5}}, {}, ["'n_actuators'", "['n']"]),
    ({"n_actuators": {"values": [3]}, "gait[1][6]": {"values": [0.0]}}, {},
     ["gait[1][6]", "allowed 1..5"]),
    ({"n_actuators": {"values": [7]}, "voltages[6]": {"values": [0.0]}}, {},
     ["voltages[6]", "allowed 1..5"]),
    ({"mu": {"values": [0.3]}}, {"count_holds": "mass"}, ["fixed.count_holds",
                                                          "actuator_length | total_length"]),
])
def test_bad_count_specs_name_the_field(vary, fixed, words):
    with pytest.raises(ConfigError) as err:
        spec_from_dict({"outputs": ["max_height_m"], "fixed": fixed, "vary": vary})
    assert all(w in str(err.value) for w in words), str(err.value)


def test_per_actuator_outputs_and_passive_segments_are_refused(paper):
    with pytest.raises(ConfigError, match="actuator_force_N"):
        spec_from_dict({"outputs": ["actuator_force_N"],
                        "vary": {"n_actuators": {"values": [3, 5]}}})
    strip = {"kind": "passive", "length": 0.1, "laminate": "mfc", "label": "strip"}
    with pytest.raises(ConfigError, match="passive segments .strip."):
        with_count(paper.with_segments([0, 1, strip, 3, 4]), 3)


def test_sweep_over_the_count_writes_its_column(tmp_path, paper):
    """The rows against direct solves of robots built by ``with_segments`` from the
    hand-written lists: N = 3 is the paper's three-actuator set-up."""
    spec = spec_from_dict({"outputs": ["max_height_m", "half_force_N"],
                           "fixed": {"voltages": [300, 300, 1000, 300, 300]},
                           "vary": {"n_actuators": {"min": 1, "max": 3}}})
    run_sweep(spec, tmp_path / "t.csv", workers=1, progress=False)
    rows = read_table(tmp_path / "t.csv").to_pylist()
    assert [r["n_actuators"] for r in rows] == [1, 2, 3]
    assert all(r["success"] for r in rows)
    for r, segments, volts in ((rows[0], [0], [300]), (rows[2], [1, 2, 3], [300, 1000, 300])):
        eq = solve(paper.with_segments(segments), volts)
        assert r["max_height_m"] == pytest.approx(eq.max_height, rel=1e-9)
        assert r["half_force_N[left]"] == pytest.approx(eq.half_contact_force[0], rel=1e-9)


def _brute_force(paper, n, end_mass, mu):
    """The motion of count n, built without the studies code."""
    robot = paper.with_segments(SOURCES[n])
    g = paper_gait(paper)
    gait = Gait(g.name, g.states[:, SOURCES[n]], g.labels)
    half = robot.total_length / 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_gait(robot, gait, cycles=2, mu=mu,
                            masses=[(-half, end_mass), (half, end_mass)])
    return res.steady_per_cycle


def test_optimiser_finds_the_brute_force_count_and_its_files_reproduce(tmp_path, paper):
    """Counts 1..4 (the base design: 2 actuators, which cannot crawl); every count run
    directly says 3 is best; the optimiser's best is 3, and its written robot (three
    segments, end masses at its ends) and gait re-run to its numbers to 1e-9."""
    mu, end_mass = 0.3, 0.001
    brute = {n: _brute_force(paper, n, end_mass, mu) for n in (1, 2, 3, 4)}
    best_n = max(brute, key=brute.get)
    assert best_n == 3 and brute[3] > 50e-6
    spec = optimize_spec_from_dict({"trials": 6, "seed": 0, "fixed": {
        "n_actuators": 2, "mu": mu, "end_mass": end_mass},
        "vary": {"n_actuators": {"min": 1, "max": 4}}})
    result = optimize(spec)
    assert result.best.params["n_actuators"] == best_n
    assert result.best.objective == pytest.approx(brute[best_n], rel=1e-9)
    files = write_results(result, tmp_path)
    summary = json.loads(files["summary"].read_text())
    robot = load_robot(files["robot"])
    assert robot.n_actuators == 3 and robot.total_length == pytest.approx(0.3, rel=1e-12)
    assert [p.position for p in robot.payloads] == pytest.approx([-0.15, 0.15], rel=1e-12)
    gait = load_gait(robot, files["gait"])
    r = summary["resolve"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_gait(robot, gait, cycles=r["cycles"], mu=r["mu"],
                            mu_static=r["mu_static"], incline_deg=r["incline_deg"])
    assert res.steady_per_cycle == pytest.approx(summary["best"]["objective"], rel=1e-9)


@pytest.mark.slow
def test_ideal_motion_grows_with_the_humps(paper):
    """docs/optimize.md's hand check: under ideal anchoring each P1 copy's hump adds about
    the five-actuator robot's motion per cycle (one P1): N = 8 has two, N = 9 three, so
    2x and 3x N = 5's motion estimate theirs within 15 %."""
    spec = spec_from_dict({"outputs": ["per_cycle_ideal_m"],
                           "vary": {"n_actuators": {"values": [5, 8, 9]}}})
    motion = {}
    for n in (5, 8, 9):
        case = build_case(spec, spec.names, (float(n),))
        motion[n] = gait_values(case, spec.outputs, "ideal")["per_cycle_ideal_m"]
        humps = sum(s.type == "P1" for s in case.robot.segments)
        assert humps == {5: 1, 8: 2, 9: 3}[n]
    # the estimates are 13 % and 5 % below the solved motion (docs: 337 vs 387.5 um,
    # 505 vs 532.4 um)
    assert abs(2 * motion[5] / motion[8] - 1) < 0.15
    assert abs(3 * motion[5] / motion[9] - 1) < 0.15


def test_fixed_masses_are_placed_as_fractions_of_the_base_length(paper):
    """``fixed.masses`` at the base robot's right end (0.25 m of 0.5 m) lands at the
    counted strip's right end: 0.45 m for 9 actuators of 10 cm, 0.05 m for one."""
    for n, end in ((9, 0.45), (1, 0.05)):
        spec = spec_from_dict({"outputs": ["max_height_m"],
                               "fixed": {"n_actuators": n, "masses": [[0.25, 0.005]]},
                               "vary": {"voltages[1]": {"values": [0.0]}}})
        case = build_case(spec, spec.names, (0.0,))
        assert case.masses == ((pytest.approx(end, rel=1e-15), 0.005),)
        assert solve(case.robot, case.voltages, masses=case.masses).success


def test_a_gait_file_the_base_robot_cannot_read_is_the_rows_error(tmp_path, paper):
    """A 3-column gait file (a counted design's best_gait.toml) with the 5-actuator base:
    the file's own error, not 'the robot has no [drive]' (found by review)."""
    gait = tmp_path / "g.toml"
    gait.write_text("".join(f'[[steps]]\nlabel = "s{k}"\nvoltages = [0.0, 300.0, 0.0]\n'
                            for k in range(4)))
    spec = spec_from_dict({"outputs": ["per_cycle_m"],
                           "fixed": {"n_actuators": 3, "gait": str(gait)},
                           "vary": {"voltages[1]": {"values": [0.0]}}}, base_dir=tmp_path)
    with pytest.raises(ConfigError) as info:
        build_case(spec, spec.names, (0.0,))
    assert "no [drive]" not in str(info.value) and "5" in str(info.value)
