"""One chunk of a study's configurations evaluated: the rows of its table.

:func:`evaluate_chunk` is what a worker runs (a local process or a Dask worker): it
takes the spec, the chunk's row ids and their parameter values and returns the
chunk's columns, in row order. Configurations that differ only in ``voltages[N]``
share a robot, its loads and its gait: they are solved together along
:func:`~piezocrawl.sweep.serpentine_order`, each warm-started from the one before
(:func:`~piezocrawl.solver.iter_solutions`, the batching of
:func:`~piezocrawl.sweep.sweep`), and their gait is run once.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import PiezocrawlError
from ..ground import Foundation
from ..solver import Prepared, iter_solutions, solve
from ..sweep import serpentine_order
from .outputs import (
    GAIT_FAILED,
    INVALID,
    OUTPUTS,
    SENSITIVITY_FAILED,
    EquilibriumColumns,
    blank_value,
    gait_values,
    margin_values,
    output_columns,
)
from .parameters import build_case, row_voltages


def table_columns(spec, n_actuators: int) -> list[str]:
    """The table's columns in order: ``row``, the parameters, the outputs, ``success``,
    ``status``, ``message``."""
    outs = [c for name in spec.outputs for c in output_columns(name, n_actuators)]
    return ["row", *spec.names, *outs, "success", "status", "message"]


def column_type(column: str) -> str:
    """``int``, ``float``, ``str`` or ``bool`` for a table column."""
    if column in ("row", "status"):
        return "int"
    if column == "success":
        return "bool"
    if column == "message":
        return "str"
    stem = column.split("[", 1)[0]
    return OUTPUTS[stem].dtype if stem in OUTPUTS else "float"


def new_columns(out_cols, n: int) -> dict:
    """A chunk's output columns, blank (:func:`~.outputs.blank_value`), with ``success``
    False: NumPy arrays, lists for the text columns."""
    table = {}
    for c in out_cols:
        kind = column_type(c)
        table[c] = [""] * n if kind == "str" else np.full(n, blank_value(kind), dtype={
            "float": float, "int": np.int64, "bool": bool}[kind])
    table["success"] = np.zeros(n, dtype=bool)
    table["status"] = np.full(n, INVALID, dtype=np.int64)
    table["message"] = [""] * n
    return table


def evaluate_chunk(spec, row_ids, values, n_actuators: int) -> dict:
    """The chunk's table columns (lists, one entry per row, in the order given)."""
    row_ids = np.asarray(row_ids, dtype=np.int64)
    values = np.asarray(values, dtype=float).reshape(len(row_ids), len(spec.names))
    columns = table_columns(spec, n_actuators)
    out_cols = columns[1 + len(spec.names):-3]
    table = new_columns(out_cols, len(row_ids))
    voltage = np.array([p.kind == "voltage" for p in spec.parameters], dtype=bool)
    groups: dict[tuple, list[int]] = {}
    for i, v in enumerate(values[:, ~voltage].tolist()):
        groups.setdefault(tuple(v), []).append(i)
    for members in groups.values():
        rows = np.asarray(members, dtype=np.int64)
        _group(spec, values[rows], table, rows)
    out = {"row": row_ids.tolist()}
    for j, name in enumerate(spec.names):
        out[name] = values[:, j].tolist()
    for c in [*out_cols, "success", "status", "message"]:
        out[c] = table[c] if isinstance(table[c], list) else table[c].tolist()
    return out


def _fail(table: dict, rows, status: int, message: str) -> None:
    """Mark ``rows`` failed; the outputs they already have are kept."""
    for i in np.asarray(rows, dtype=np.int64).tolist():
        table["success"][i] = False
        table["status"][i] = int(status)
        table["message"][i] = message


def _put(table: dict, rows: np.ndarray, values: dict) -> None:
    for c, v in values.items():
        if isinstance(table[c], list):
            for i in rows.tolist():
                table[c][i] = v
        else:
            table[c][rows] = v


def _group(spec, values: np.ndarray, table: dict, rows: np.ndarray) -> None:
    """Rows sharing everything but their voltages: one case (robot, loads, gait), their
    outputs written into ``table`` at ``rows``."""
    try:
        case = build_case(spec, spec.names, values[0])
        volts = row_voltages(spec, case.robot.n_actuators, values)
    except PiezocrawlError as exc:
        _fail(table, rows, INVALID, str(exc))
        return
    needs = {OUTPUTS[name].needs for name in spec.outputs}
    if "equilibrium" in needs:
        _equilibria(spec, case, volts, table, rows)
    else:
        table["success"][rows] = True
        table["status"][rows] = 0
    shared = {}
    for mode in ("coulomb", "ideal"):
        if mode in needs:
            try:
                shared.update(gait_values(case, spec.outputs, mode))
            except (PiezocrawlError, ValueError, ArithmeticError) as exc:
                shared = exc
                break
    good = np.flatnonzero(table["success"][rows])
    if isinstance(shared, Exception):
        _fail(table, rows[good], GAIT_FAILED, f"gait: {shared}")
        return
    _put(table, rows[good], shared)
    if "sensitivity" not in needs:
        return
    for j in good.tolist():
        try:
            margins = margin_values(dataclasses.replace(case, voltages=volts[j]), spec.outputs)
        except (PiezocrawlError, ValueError, ArithmeticError) as exc:
            _fail(table, rows[j:j + 1], SENSITIVITY_FAILED, f"anchoring margin: {exc}")
            continue
        _put(table, rows[j:j + 1], margins)


def _rating(robot, v: np.ndarray) -> str | None:
    """The first voltage outside its rating, named as the spec names it (1-based)."""
    lo, hi = robot.voltage_ratings
    bad = np.flatnonzero((v < lo) | (v > hi))
    if not len(bad):
        return None
    k = int(bad[0])
    return (f"voltages[{k + 1}] (actuator {robot.actuator_labels[k]}): {v[k]:g} V is outside "
            f"the rated range {lo[k]:g} V .. {hi[k]:g} V (fixed.allow_out_of_rating = true "
            "overrides)")


def _solutions(case, volts: np.ndarray):
    """The equilibria of ``volts`` in order: warm-started on the flat ground; one solve
    each on platforms, profiles (:class:`~piezocrawl.solver.Prepared`: the loads checked
    once) and a foundation, whose solvers take no start. (``iter_solutions`` with a
    ``ground`` builds warm starts it cannot use, and ``warm_start`` of two platform
    results of one layout raises an AttributeError: a whole rig sweep was lost.)"""
    if isinstance(case.ground, Foundation):
        for v in volts:
            yield solve(case.robot, v, masses=case.masses, g=case.g, ground=case.ground,
                        allow_out_of_rating=case.allow_out_of_rating, raise_on_failure=False)
        return
    if case.ground is not None:
        prepared = Prepared(case.robot, masses=case.masses, g=case.g)
        for v in volts:
            yield prepared.solve(v, ground=case.ground, raise_on_failure=False,
                                 allow_out_of_rating=case.allow_out_of_rating)
        return
    yield from iter_solutions(case.robot, volts, masses=case.masses, g=case.g,
                              allow_out_of_rating=case.allow_out_of_rating)


def _equilibria(spec, case, volts: np.ndarray, table: dict, rows: np.ndarray) -> None:
    """Solve ``case`` at each row of ``volts`` along a serpentine order, warm-started;
    success, status, message and the equilibrium outputs written at ``rows``."""
    robot = case.robot
    if case.allow_out_of_rating:
        rated = np.ones(len(volts), dtype=bool)
    else:
        lo, hi = robot.voltage_ratings
        rated = ~((volts < lo) | (volts > hi)).any(axis=1)
    for j in np.flatnonzero(~rated).tolist():
        _fail(table, rows[j:j + 1], INVALID, _rating(robot, volts[j]))
    ok = np.flatnonzero(rated)
    order = ok[serpentine_order(volts[ok])] if len(ok) else ok
    solved = EquilibriumColumns(robot, spec.outputs)
    done = np.zeros(len(volts), dtype=bool)
    try:
        for j, eq in zip(order.tolist(), _solutions(case, volts[order]), strict=False):
            done[j] = True
            i = int(rows[j])
            if eq.success:
                solved.add(i, eq)
                table["success"][i] = True
                table["status"][i] = int(eq.status)
            else:
                _fail(table, rows[j:j + 1], int(eq.status), eq.message)
    except PiezocrawlError as exc:
        _fail(table, rows[order[~done[order]]], INVALID, str(exc))
    solved.write(table)


__all__ = ["column_type", "evaluate_chunk", "table_columns"]
