"""The lean warm path's compiled certificate and its lazily built result (issue #10).

A warm-started solve whose start fits runs Newton, the complementarity checks and the
certificate's numbers (balance errors, smallest force, contacts' forces) in one
compiled call (``_warm.solve_certified``) and builds ``contacts``, ``clamp_reactions``
and the point forces on first access. The expected values here come another way: the
same solve through the Python check and ``checked_result`` (the eager path, forced by
answering None from ``solve_certified`` and ``solver._lean_fit``), over every
equilibrium of the regression set, warm-started from itself; and a hand-built force
balance.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

from beam_checks import regression_recorder
from piezocrawl import load_robot, solve
from piezocrawl import solver as solver_module
from piezocrawl._beam import NOT_FITTED, compiled, solve_certified
from test_warm import FIELDS, assert_same_result

RECORD = json.loads((Path(__file__).parent / "data" / "regression.json").read_text())
REC = regression_recorder()
LEAN_FIT = solver_module._lean_fit
"""The lean try that builds no problem, as shipped."""
_ROBOTS: dict = {}

pytestmark = pytest.mark.skipif(not compiled(), reason="the lean certificate is compiled only")


def _robot(name: str):
    if name not in _ROBOTS:
        _ROBOTS[name] = REC.robot_for(name, RECORD["custom_robots"])
    return _ROBOTS[name]


def _warm_pair(robot, cfg, prev, monkeypatch):
    """(lean, eager) results of ``cfg`` warm-started from ``prev``, and whether the lean
    path's compiled certificate answered."""
    answered = []

    def counting(*args, **kwargs):
        out = solve_certified(*args, **kwargs)
        answered.append(out is not None and out is not NOT_FITTED)
        return out

    def counting_lean(*args):
        out = LEAN_FIT(*args)
        if out is not None:  # else the full path decides, through solve_certified
            answered.append(out is not NOT_FITTED)
        return out

    kw = {"masses": [tuple(m) for m in cfg["masses"]], "clamp": cfg["clamp"], "g": cfg["g"]}
    monkeypatch.setattr(solver_module, "solve_certified", counting)
    monkeypatch.setattr(solver_module, "_lean_fit", counting_lean)
    lean = solve(robot, cfg["voltages"], initial=prev, raise_on_failure=False, **kw)
    monkeypatch.setattr(solver_module, "solve_certified", lambda *a, **k: None)
    monkeypatch.setattr(solver_module, "_lean_fit", lambda *a: None)
    eager = solve(robot, cfg["voltages"], initial=prev, raise_on_failure=False, **kw)
    return lean, eager, any(answered)


def test_lean_results_are_the_eager_ones_over_the_regression_set(monkeypatch):
    """Every configuration of the regression set with gravity, solved cold, then again
    warm-started from its own equilibrium (its topology fits at once): the lean
    result against the eager one, every field bit for bit, the point forces, the
    certificate, the pickled copy; the compiled certificate answered on 185 of them when written."""
    answered = 0
    for k, cfg in enumerate(RECORD["configurations"]):
        if cfg["g"] == 0:
            continue  # the rest without gravity takes no warm start
        robot = _robot(cfg["robot"])
        prev = REC.solve_configuration(robot, cfg)
        if not prev.success:
            continue
        lean, eager, took = _warm_pair(robot, cfg, prev, monkeypatch)
        answered += took
        if took:  # built lazily: nothing built before it is read
            assert "contacts" not in vars(lean) and "_lazy" in vars(lean)
        copied = pickle.loads(pickle.dumps(lean))
        if k % 2:  # the point forces read first, then from the kernel's rows too
            assert lean.point_forces() == eager.point_forces()
        assert_same_result(lean, eager)
        assert lean.point_forces() == eager.point_forces()
        assert lean.certificate == eager.certificate
        assert "_lazy" not in vars(lean)  # built once, on first access
        # the copy's robot is a new object (a model with arrays: no ==); the rest equal
        copied.__dict__["robot"] = eager.robot
        assert_same_result(copied, eager)
        assert {k for k in vars(lean) if not k.startswith("_")} == set(FIELDS)
    assert answered >= 150  # 185 of the set when written


def test_a_lean_result_balances_by_hand():
    """The lean result's contacts, clamp reactions and payloads against the strip's
    weight summed by hand (its segments' q g times their lengths): the vertical forces
    balance to 1e-12 of the weight, unclamped and clamped."""
    paper = load_robot("paper")
    masses = [(-0.25, 0.004), (0.1, 0.006)]
    for clamp, volts in ((None, [300.0, 0.0, 1000.0, 0.0, 300.0]), ("left", [0, 0, 0, 300, 300])):
        prev = solve(paper, volts, masses=masses, clamp=clamp)
        eq = solve(paper, np.array(volts) * 0.99, masses=masses, clamp=clamp, initial=prev)
        t = paper.table
        strip = sum(q * 9.8 * (b - a) for q, a, b in zip(t.mass_per_length, t.edges[:-1],
                                                           t.edges[1:], strict=True))
        weight = strip + 9.8 * (sum(m for _, m in masses) + paper.payload_mass)
        up = sum(c.force for c in eq.contacts) + sum(r.force for r in eq.clamp_reactions)
        assert abs(up - weight) <= 1e-12 * weight
        assert eq.certificate.force_balance_error <= 1e-12


def test_the_certificates_reference_status_hands_over_to_the_python_check(monkeypatch):
    """Where the compiled certificate answers REFERENCE (a flat over no piece, which
    the Python check raises on), the lean path runs the Python check and
    ``checked_result``: forced here on every call, the same bits as without it."""
    from piezocrawl import _beam, _kernel, _lean_call, _warm
    from piezocrawl._lean_call import pack_answers

    robot = load_robot("paper")
    ramp = [[0.3 * v, 0.3 * v, v, 0.3 * v, 0.3 * v] for v in np.linspace(500, 1000, 8)]
    plain = list(solver_module.iter_solutions(robot, ramp))
    real, real_lean = _warm.solve_certified, _warm.solve_lean
    calls = []

    def reference(cert):
        if cert.size:
            cert = cert.copy()
            cert[0] = _kernel.REFERENCE
            calls.append(1)
        return cert

    def referenced(*args):
        out, cert = real(*args)
        return out, reference(cert)

    def referenced_lean(*args):  # the lean path's call from voltages
        status, model, out, cert = real_lean(*args)
        return status, model, out, reference(cert)

    _beam._kernel_module()
    monkeypatch.setattr(_beam._WARM, "solve_certified", referenced)
    monkeypatch.setattr(_lean_call, "solve_lean_one",  # the lean path's one array of them
                        lambda *args: pack_answers(*referenced_lean(*args), args[4][1]))
    forced = list(solver_module.iter_solutions(robot, ramp))
    assert len(calls) >= 4
    for a, b in zip(plain, forced, strict=True):
        assert_same_result(a, b)
