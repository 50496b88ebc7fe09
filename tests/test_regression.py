"""Issue #9's "behaviour unchanged" check: the regression set recorded before the move.

Issue #9 restructures the solver, friction and report code and must leave behaviour
unchanged: every configuration of ``tests/data/regression.json`` (presets and custom
robots, voltages over the ratings, masses, clamps, g = 9.8, 1.62 and 0 m/s^2) and every
recorded gait must come out as recorded, to 1e-12. The file was written by
``bench/record_regression.py`` on main before the restructure (its header says the
commit, date and numpy/scipy versions). The expected values are the earlier code's
answers, not physics: this test guards against change, the other test files against
error.

Re-recording (``python bench/record_regression.py --force``) is allowed only for a
listed, deliberate behaviour change: the commit that re-records names the change and
why every difference it makes is intended. Never re-record to make this test pass.

Tolerances: success, contact kinds and clamp sides exactly; lengths and positions (m)
to 1e-12 m + 1e-12 relative; forces (N) to 1e-12 of the configuration's weight scale
(strip and masses at max(g, the robot's gravity), so near-zero forces need no relative
precision), moments (N m) to 1e-12 of that scale times the robot's length; gait motion
to 1e-12 m.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from beam_checks import regression_recorder
from piezocrawl import load_robot

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "regression.json"
LENGTH_ABS, LENGTH_REL = 1e-12, 1e-12
FORCE_REL = 1e-12
GAIT_ABS = 1e-12


REC = regression_recorder()
RECORD = json.loads(DATA.read_text())
CUSTOMS = RECORD["custom_robots"]
CONFIGS = RECORD["configurations"]
_ROBOTS: dict = {}


def _robot(name: str):
    if name not in _ROBOTS:
        _ROBOTS[name] = REC.robot_for(name, CUSTOMS)
    return _ROBOTS[name]


def compare_equilibrium(
    recorded: dict, now: dict, force_scale: float, length: float, height_at=None
) -> list:
    """Every difference beyond the tolerances, as readable strings (empty: unchanged).

    ``height_at`` (the new equilibrium's height function) lets a tied maximum be
    recognised: the recorded maximiser reaching the same maximum height is no change.
    """
    bad = []

    def exact(name, a, b):
        if a != b:
            bad.append(f"{name}: recorded {a!r}, now {b!r}")

    def close(name, a, b, abs_tol, rel_tol=0.0):
        if len(a) != len(b):
            bad.append(f"{name}: recorded {len(a)} values, now {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if not abs(x - y) <= abs_tol + rel_tol * abs(x):
                bad.append(f"{name}[{i}]: recorded {x!r}, now {y!r} (diff {y - x:.3g})")

    def lengths(name, a, b):
        close(name, a, b, LENGTH_ABS, LENGTH_REL)

    def forces(name, a, b):
        close(name, a, b, FORCE_REL * force_scale)

    def moments(name, a, b):
        close(name, a, b, FORCE_REL * force_scale * length)

    exact("success", recorded["success"], now["success"])
    exact("contact kinds", [c["kind"] for c in recorded["contacts"]],
          [c["kind"] for c in now["contacts"]])
    exact("clamp sides", [r["side"] for r in recorded["clamp_reactions"]],
          [r["side"] for r in now["clamp_reactions"]])
    if bad:
        return bad  # a different topology: the numbers below would not pair up
    for k, (c0, c1) in enumerate(zip(recorded["contacts"], now["contacts"], strict=True)):
        lengths(f"contacts[{k}].x", [c0["x_start"], c0["x_end"]], [c1["x_start"], c1["x_end"]])
        forces(f"contacts[{k}].forces", [c0["force"], c0["distributed_force"], *c0["edge_forces"]],
               [c1["force"], c1["distributed_force"], *c1["edge_forces"]])
    for k, (r0, r1) in enumerate(
        zip(recorded["clamp_reactions"], now["clamp_reactions"], strict=True)
    ):
        forces(f"clamp[{k}].force", [r0["force"]], [r1["force"]])
        moments(f"clamp[{k}].moments", [r0["moment"], r0["bending_moment"]],
                [r1["moment"], r1["bending_moment"]])
        lengths(f"clamp[{k}].position", [r0["position"]], [r1["position"]])
    for key in ("actuator_contact_force", "half_contact_force"):
        forces(key, recorded[key], now[key])
    for key in ("end_clearance", "height_points", "heights"):
        lengths(key, recorded[key], now[key])
    for key in ("max_height", "contraction"):
        lengths(key, [recorded[key]], [now[key]])
    x_old, x_new = recorded["max_height_position"], now["max_height_position"]
    if not abs(x_new - x_old) <= LENGTH_ABS + LENGTH_REL * abs(x_old):
        # Where the maximum is tied (a flat strip: all heights 0; a symmetric shape),
        # which maximiser argmax picks turns on round-off; the recorded position is
        # still right if the strip now reaches the same maximum there.
        tied = height_at is not None and abs(float(height_at(x_old)) - now["max_height"]) <= (
            LENGTH_ABS + LENGTH_REL * abs(now["max_height"])
        )
        if not tied:
            bad.append(f"max_height_position: recorded {x_old!r}, now {x_new!r}")
    return bad


# The equilibria take about 8 s in all (idle two-core machine), under the ~20 s the
# default run allows, so they all run by default; the gaits (about 20 s) are slow.
EQUILIBRIUM_IDS = [f"{i:03d}-{c['robot']}-{c['clamp']}-g{c['g']}" for i, c in enumerate(CONFIGS)]


def test_set_is_big_and_varied():
    """Issue #9 asks for >= 200 configurations covering presets, masses, clamps, g = 0."""
    assert len(CONFIGS) >= 200
    assert {c["robot"] for c in CONFIGS} >= {"paper", "datasheet", *CUSTOMS}
    assert {c["clamp"] for c in CONFIGS} == {None, "left", "right", "both"}
    assert {c["g"] for c in CONFIGS} >= {0.0, 9.8}
    assert any(c["masses"] for c in CONFIGS) and any(not c["masses"] for c in CONFIGS)
    assert len(RECORD["gaits"]) >= 4


@pytest.mark.parametrize("index", range(len(CONFIGS)), ids=EQUILIBRIUM_IDS)
def test_equilibrium_unchanged(index):
    cfg = CONFIGS[index]
    robot = _robot(cfg["robot"])
    eq = REC.solve_configuration(robot, cfg)
    now = REC.observe(eq)
    bad = compare_equilibrium(
        cfg["result"], now, cfg["force_scale"], robot.total_length, eq.height
    )
    assert not bad, f"configuration {index} ({cfg['robot']}, {cfg['voltages']} V, masses " \
        f"{cfg['masses']}, clamp {cfg['clamp']}, g {cfg['g']}) changed:\n" + "\n".join(bad)


@pytest.mark.slow
@pytest.mark.parametrize(
    "index", range(len(RECORD["gaits"])),
    ids=[f"{g['robot']}-{g['direction']}-{g['mode']}" for g in RECORD["gaits"]],
)
def test_gait_unchanged(index):
    rec = RECORD["gaits"][index]
    now = REC.observe_gait(load_robot(rec["robot"]), rec["direction"], rec["mode"])
    old = rec["result"]
    pairs = [("steady_per_cycle", old["steady_per_cycle"], now["steady_per_cycle"]),
             ("per_cycle", old["per_cycle"], now["per_cycle"])]
    assert [s["label"] for s in old["steps"]] == [s["label"] for s in now["steps"]]
    for k, (s0, s1) in enumerate(zip(old["steps"], now["steps"], strict=True)):
        for key in ("left_tip", "centre", "right_tip", "left_foot", "right_foot"):
            pairs.append((f"steps[{k}].{key}", s0[key], s1[key]))
    bad = [f"{n}: recorded {a!r}, now {b!r}" for n, a, b in pairs if not abs(a - b) <= GAIT_ABS]
    assert not bad, "\n".join(bad)


def test_comparison_catches_a_change():
    """A recorded value moved by more than its tolerance is reported, within it is not."""
    cfg = CONFIGS[0]
    rec = cfg["result"]
    assert compare_equilibrium(rec, rec, cfg["force_scale"], 0.5) == []
    moved = json.loads(json.dumps(rec))
    moved["heights"][10] += 1e-11  # ten times the length tolerance
    assert any(s.startswith("heights[10]") for s in
               compare_equilibrium(rec, moved, cfg["force_scale"], 0.5))
    moved = json.loads(json.dumps(rec))
    moved["actuator_contact_force"][0] += 1e-11 * cfg["force_scale"]
    assert compare_equilibrium(rec, moved, cfg["force_scale"], 0.5)
    moved = json.loads(json.dumps(rec))
    moved["max_height_position"] += 1e-3
    assert compare_equilibrium(rec, moved, cfg["force_scale"], 0.5)  # no height_at: a change
    moved = json.loads(json.dumps(rec))
    moved["contacts"][0]["kind"] = "tip" if rec["contacts"][0]["kind"] != "tip" else "flat"
    assert compare_equilibrium(rec, moved, cfg["force_scale"], 0.5)


def test_tied_maximum_is_no_change_but_a_moved_one_is():
    """A flat strip (all heights 0) has every point as maximiser; a hump has one.

    Moving the recorded maximiser of the flat strip by 1 cm is no change (it still
    reaches the maximum height 0); moving the hump's maximiser by 1 cm lowers the height
    there by about y'' (1 cm)^2 / 2, far above 1e-12 m, so it is reported.
    """
    flat = next(i for i, c in enumerate(CONFIGS) if c["result"]["max_height"] == 0.0)
    hump = next(i for i, c in enumerate(CONFIGS) if c["result"]["max_height"] > 1e-3)
    for index, expect_change in ((flat, False), (hump, True)):
        cfg = CONFIGS[index]
        robot = _robot(cfg["robot"])
        eq = REC.solve_configuration(robot, cfg)
        moved = json.loads(json.dumps(cfg["result"]))
        moved["max_height_position"] += 0.01
        bad = compare_equilibrium(moved, REC.observe(eq), cfg["force_scale"],
                                  robot.total_length, eq.height)
        assert bool(bad) == expect_change, (index, bad)
