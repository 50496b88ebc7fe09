"""What ``piezocrawl optimize`` writes: the best design as files it can be re-solved from.

In the output directory (:data:`FILES`):

- ``best_robot.toml``: the base robot file with the best design's robot-file fields
  written in (in the spec's units), with ``n_actuators`` the counted robot's segments,
  payloads and ``[drive]`` (SI numbers) in place of the base's, the fixed residual
  curvature on every segment, and the fixed ``masses`` and ``end_mass`` as ``[[payloads]]``, so that
  :func:`~piezocrawl.config.load_robot` gives the robot the optimiser evaluated;
- ``best_gait.toml``: the gait it ran, written out (physical voltages; a gait file);
- ``trials.csv``: one row per trial (parameters, objective, margin, energy, the motion
  at each robust point, feasible, state, message);
- ``summary.json``: the best values, objective, margin, evaluations, the optimiser and
  its settings, the base design's figures, and how to re-solve the best design (the
  settings :func:`~piezocrawl.gait.simulate_gait` is given beside the two files).

An existing file is replaced only with ``force``.
"""

from __future__ import annotations

import copy
import csv
import json
import math
from pathlib import Path

from ..errors import PiezocrawlError
from .count import COUNT
from .parameters import build_case, build_robot, case_settings, set_path

FILES = ("best_robot.toml", "best_gait.toml", "trials.csv", "summary.json")


def check_out_dir(out_dir: str | Path, force: bool) -> Path:
    """The output directory, refused when it holds any of :data:`FILES` and not ``force``."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise PiezocrawlError(f"--out: {out} is a file, not a directory")
    existing = [name for name in FILES if (out / name).exists()]
    if existing and not force:
        raise PiezocrawlError(f"--out: {out} already holds {', '.join(existing)}; pass "
                              "--force to overwrite them")
    return out


def best_robot_data(spec, params: dict) -> dict:
    """The base robot file's data with ``params`` written in (see the module docstring)."""
    names, values = tuple(params), tuple(float(v) for v in params.values())
    settings, paths, _, _ = case_settings(spec.study.fixed, names, values)
    case = build_case(spec.study, names, values)
    data = copy.deepcopy(spec.study.robot_data)
    units = {p.name: p.unit for p in spec.study.parameters}
    for name, value in paths.items():
        set_path(data, name, value if units.get(name) is None else f"{value!r} {units[name]}")
    if settings[COUNT] is not None:
        _write_count(data, build_robot(spec.study, paths, {**settings, "mass_factor": 1.0,
                                                           "residual_curvature": None}))
    if settings["residual_curvature"] is not None:
        for segment in data.get("segments", []):
            segment["residual_curvature"] = settings["residual_curvature"]
    payloads = data.setdefault("payloads", [])
    for k, (x, m) in enumerate(case.masses):
        payloads.append({"label": f"optimize mass {k + 1}", "position": x, "mass": m})
    if not payloads:
        del data["payloads"]
    shown = ", ".join(f"{n} = {v:.6g}" for n, v in params.items())
    data["description"] = (f"{data.get('description', '')} -- best design of piezocrawl "
                           f"optimize: {shown}").lstrip(" -")
    return data


def _write_count(data: dict, robot) -> None:
    """The counted robot's segments, payloads and drive (:mod:`.count`) in place of the
    base file's, in SI numbers as the robot holds them (so the file gives that robot)."""
    data["segments"] = [s.model_dump(exclude_defaults=True) for s in robot.segments]
    data["payloads"] = [p.model_dump() for p in robot.payloads]
    if robot.drive is not None:
        data["drive"] = robot.drive.model_dump()
    data["name"] = robot.name


def _gait_toml(gait) -> str:
    import tomlkit

    doc = tomlkit.document()
    doc["name"] = f"{gait.name} (best design of piezocrawl optimize)"
    steps = tomlkit.aot()
    for label, state in zip(gait.labels, gait.states, strict=True):
        steps.append({"label": label, "voltages": [float(v) for v in state]})
    doc["steps"] = steps
    return tomlkit.dumps(doc)


def _robot_toml(data: dict, spec) -> str:
    import tomlkit

    header = ("# Written by piezocrawl optimize: the best design of the spec's [vary] ranges,\n"
              f"# base robot {spec.study.robot_label}. Load it with piezocrawl.load_robot.\n")
    return header + tomlkit.dumps(data)


def _number(x):
    return None if isinstance(x, float) and not math.isfinite(x) else x


def trial_row(spec, trial) -> dict:
    """One row of the trials table."""
    row = {"trial": trial.number, **{n: trial.params.get(n) for n in spec.names},
           "objective": trial.objective, "margin_m": trial.margin,
           "energy_per_cycle_J": trial.energy_per_cycle_J}
    for point, m in zip(spec.robust.points, trial.robust_motion or
                        [math.nan] * len(spec.robust.points), strict=True):
        row[f"per_cycle_m@{spec.robust.label(point)}"] = m
    row.update(feasible=trial.feasible, state=trial.state, message=trial.message)
    return row


def trial_summary(spec, trial) -> dict | None:
    if trial is None:
        return None
    return {"trial": trial.number, "params": trial.params, "objective": _number(trial.objective),
            "margin_m": _number(trial.margin),
            "energy_per_cycle_J": _number(trial.energy_per_cycle_J),
            "robust_motion_m": [_number(m) for m in trial.robust_motion],
            "feasible": trial.feasible, "state": trial.state, "message": trial.message}


def summary(result) -> dict:
    """The JSON summary of an :class:`~piezocrawl.studies.optimize.OptimizeResult`."""
    spec, fixed = result.spec, result.spec.study.fixed
    return {
        "objective": spec.objective, "robot": spec.study.robot_label,
        "success": result.success, "message": result.message,
        "best": trial_summary(spec, result.best),
        "baseline": trial_summary(spec, result.baseline),
        "trials": len(result.trials),
        "failed_trials": sum(t.failed for t in result.trials),
        "feasible_trials": sum(t.feasible for t in result.trials),
        "evaluations": result.evaluations, "cpu_seconds": result.seconds,
        "optimizer": spec.optimizer, "settings": {**spec.settings(), **result.settings},
        "pareto_front": [t.number for t in result.pareto_front()],
        "resolve": {k: fixed[k] for k in ("mu", "mu_static", "incline_deg", "cycles", "ground",
                                         "ground_modulus", "ground_step",
                                         "allow_out_of_rating")},
    }


def write_results(result, out_dir: str | Path, force: bool = False) -> dict[str, Path]:
    """Write :data:`FILES` (the best design's two only if there is one); their paths."""
    out = check_out_dir(out_dir, force)
    out.mkdir(parents=True, exist_ok=True)
    spec, written = result.spec, {}
    if result.best is not None:
        written["robot"] = out / "best_robot.toml"
        written["robot"].write_text(_robot_toml(best_robot_data(spec, result.best.params),
                                                spec), encoding="utf-8")
        if spec.gait_objective:
            names = tuple(result.best.params)
            case = build_case(spec.study, names, tuple(result.best.params.values()))
            written["gait"] = out / "best_gait.toml"
            written["gait"].write_text(_gait_toml(case.gait), encoding="utf-8")
    rows = [trial_row(spec, t) for t in result.trials]
    written["trials"] = out / "trials.csv"
    with written["trials"].open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["trial"])
        writer.writeheader()
        writer.writerows(rows)
    written["summary"] = out / "summary.json"
    text = json.dumps(summary(result), indent=2, allow_nan=False, default=str)
    written["summary"].write_text(text + "\n", encoding="utf-8")
    # an earlier run's best files beside this run's summary would read as this run's:
    # gone (only with force can they exist here, check_out_dir refuses otherwise)
    for stale in ("best_robot.toml", "best_gait.toml"):
        if out / stale not in written.values() and (out / stale).is_file():
            (out / stale).unlink()
    return written


__all__ = ["FILES", "best_robot_data", "check_out_dir", "summary", "trial_row",
           "trial_summary", "write_results"]
