"""Motion per cycle and speed against driving frequency (issue #12; paper Fig. 21b).

:func:`frequency_sweep` runs :func:`piezocrawl.dynamics.simulate_dynamics` of one
robot and gait at every driving frequency, for every factor of a damping range
(``robot.damping.scaled(factor)``), on a pool of processes, and returns a
:class:`DynamicsSweep`: one :class:`DynamicsRun` row per (damping factor, frequency),
in frequency order, beside the two numbers the curve is read against, the
quasi-static Coulomb gait's motion per cycle (same friction, incline and ground: the
low-frequency limit) and the first two natural frequencies of one actuator clamped
at one end (where the quasi-static picture must fail).

A frequency whose run raises is kept as a row with ``success`` False, its error as
``message`` and NaN numbers: a sweep is never lost to one bad frequency. A worker
process that dies (a crash, not an exception) fails the rows it had not returned.
Only a :class:`~piezocrawl.errors.ConfigError` that fails every run with the same
message is raised: that is a bad setting (a negative ``cycles``), not a frequency.

The pool uses the ``spawn`` start method on every platform (a forked child of a
process whose compiled kernels run threads can deadlock), so the robot, the gait
and every keyword must pickle; the simulations in the children are the same
function on the same arguments as in-process (``workers=1``), hence the same numbers.

>>> from piezocrawl.dynamics_sweep import checked_frequencies
>>> checked_frequencies([14, 1, 14.0]).tolist()
[1.0, 14.0]
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ._dynamics_runs import DynamicsRun, finite_or_none, run_all
from .errors import ConfigError

__all__ = [
    "DynamicsRun",
    "DynamicsSweep",
    "checked_damping_factors",
    "checked_frequencies",
    "frequency_sweep",
]

QUASI_STATIC_CYCLES = 3
"""Cycles of the quasi-static gait behind :attr:`DynamicsSweep.quasi_static_per_cycle_m`:
the first starts at rest, the steady cycle (the one compared) repeats from the second."""


@dataclass(frozen=True)
class DynamicsSweep:
    """What :func:`frequency_sweep` found (SI units)."""

    robot_name: str
    gait: str
    frequencies_Hz: np.ndarray
    """The frequencies run, ascending."""
    damping_factors: tuple[float, ...]
    runs: tuple[DynamicsRun, ...]
    """One row per damping factor (in the order given) and frequency (ascending)."""
    quasi_static_per_cycle_m: float | None
    """The quasi-static Coulomb gait's steady motion per cycle (None if it slid down
    or failed: :attr:`quasi_static_message` says why)."""
    quasi_static_message: str
    clamped_actuator_modes_Hz: tuple[float, ...]
    """First two natural frequencies of one actuator clamped at one end, Hz."""
    settings: dict = field(default_factory=dict)
    """Every setting of the runs (the simulation's defaults filled in)."""
    wall_s: float = math.nan
    """Wall-clock time of the dynamic runs, s."""

    @property
    def success(self) -> bool:
        """Every run succeeded."""
        return all(r.success for r in self.runs)

    @property
    def failed(self) -> tuple[DynamicsRun, ...]:
        return tuple(r for r in self.runs if not r.success)

    def curve(self, damping_factor: float = 1.0) -> dict[str, np.ndarray]:
        """One damping factor's rows as arrays: ``frequency_Hz``, ``per_cycle_m``,
        ``speed_m_s``, ``airborne_fraction``, ``max_height_m``, ``per_cycle_se_m``,
        ``success``."""
        rows = [r for r in self.runs if r.damping_factor == damping_factor]
        if not rows:
            raise ConfigError(
                f"damping_factor: allowed one of {list(self.damping_factors)}, "
                f"got {damping_factor!r}"
            )
        keys = ("frequency_Hz", "per_cycle_m", "speed_m_s", "airborne_fraction", "max_height_m",
                "per_cycle_se_m")
        out = {k: np.array([getattr(r, k) for r in rows], dtype=float) for k in keys}
        out["success"] = np.array([r.success for r in rows], dtype=bool)
        return out

    @property
    def motion_verified(self) -> bool:
        """False while a run carries a note that says "unverified"
        (:data:`piezocrawl.dynamics.UNVERIFIED_MOTION` on the rigid ground: the motion per
        cycle does not converge with the time step at 10 Hz; true on a Winkler
        foundation at its automatic step), and where no run succeeded (no motion, nothing
        verified)."""
        from .dynamics import motion_verified

        return (any(r.success for r in self.runs)
                and all(motion_verified(r.notes) for r in self.runs))

    @property
    def unverified_notes(self) -> list[str]:
        """The runs' "unverified" notes, each once."""
        seen = []
        for r in self.runs:
            seen += [n for n in r.notes if n.startswith("unverified") and n not in seen]
        return seen

    def summary(self) -> dict:
        """JSON-ready: ``runs`` (one object per run), the quasi-static line, the clamped
        actuator's modes and the settings."""
        return {
            "motion_verified": self.motion_verified,
            "robot": self.robot_name,
            "gait": self.gait,
            "frequencies_Hz": [float(f) for f in self.frequencies_Hz],
            "damping_factors": list(self.damping_factors),
            "runs": [r.summary() for r in self.runs],
            "success": self.success,
            "quasi_static_per_cycle_m": finite_or_none(self.quasi_static_per_cycle_m),
            "quasi_static_message": self.quasi_static_message,
            "clamped_actuator_modes_Hz": [float(f) for f in self.clamped_actuator_modes_Hz],
            "settings": self.settings,
            "wall_s": finite_or_none(self.wall_s),
        }


def checked_frequencies(frequencies: Iterable[float]) -> np.ndarray:
    """The driving frequencies as a sorted array without repeats; each must be a finite
    number > 0 Hz (:class:`~piezocrawl.errors.ConfigError` naming the first that is not)."""
    values = []
    for k, f in enumerate(frequencies):
        try:
            value = float(f)
        except (TypeError, ValueError):
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"frequencies[{k}]: allowed a finite frequency > 0 Hz, got {f!r}")
        values.append(value)
    if not values:
        raise ConfigError("frequencies: allowed one or more frequencies > 0 Hz, got none")
    return np.unique(np.array(values, dtype=float))


def checked_damping_factors(factors: Iterable[float]) -> tuple[float, ...]:
    """The damping factors in the order given, repeats dropped; each finite and >= 0."""
    out: list[float] = []
    for k, f in enumerate(factors):
        try:
            value = float(f)
        except (TypeError, ValueError):
            value = math.nan
        if not (math.isfinite(value) and value >= 0):
            raise ConfigError(f"damping_factors[{k}]: allowed a finite number >= 0, got {f!r}")
        if value not in out:
            out.append(value)
    if not out:
        raise ConfigError("damping_factors: allowed one or more factors >= 0, got none")
    return tuple(out)


def _checked_workers(workers, n_jobs: int) -> int:
    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers: allowed an integer >= 1, got {workers!r}")
    return max(1, min(workers, n_jobs))


def _jsonable(value):
    """A setting as JSON (numbers, strings, lists), anything else as its repr."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple | np.ndarray):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if hasattr(value, "model_dump"):
        return _jsonable(value.model_dump())
    return repr(value)


def _settings(simulate, kwargs: dict, base_damping, factors, workers: int) -> dict:
    """The settings of the runs: the keywords given over the simulation's defaults."""
    import inspect

    out = {}
    try:
        params = inspect.signature(simulate).parameters.values()
    except (TypeError, ValueError):
        params = ()
    for p in params:
        if p.kind is p.KEYWORD_ONLY and p.default is not p.empty:
            out[p.name] = _jsonable(p.default)
    out.update({k: _jsonable(v) for k, v in kwargs.items()})
    out["damping"] = _jsonable(base_damping)
    out["damping_factors"] = list(factors)
    out["workers"] = workers
    return out


def _quasi_static(robot, gait, kwargs: dict) -> tuple[float | None, str]:
    """The quasi-static Coulomb gait's steady motion per cycle with the sweep's friction,
    incline, ground and masses."""
    from .gait import Gait, load_gait, simulate_gait

    names = ("mu", "mu_static", "incline_deg", "ground", "masses", "allow_out_of_rating")
    same = {k: kwargs[k] for k in names if k in kwargs}
    try:
        loaded = gait if isinstance(gait, Gait) else load_gait(
            robot, gait, allow_out_of_rating=same.get("allow_out_of_rating", False)
        )
        res = simulate_gait(robot, loaded, mode="coulomb", cycles=QUASI_STATIC_CYCLES, **same)
    except Exception as exc:  # the dynamic rows are still worth having
        return None, f"quasi-static gait failed: {type(exc).__name__}: {exc}"
    if res.slides_down:
        return None, "quasi-static gait slides down the incline"
    return float(res.steady_per_cycle), f"steady Coulomb gait cycle, {QUASI_STATIC_CYCLES} run"


def _raise_if_bad_input(runs: Sequence[DynamicsRun]) -> None:
    """A :class:`ConfigError` that failed every run alike is the input's, not a
    frequency's: raise it (its message names the field) instead of a table of failures."""
    messages = {r.message for r in runs}
    prefix = f"{ConfigError.__name__}: "
    if len(messages) == 1 and not any(r.success for r in runs):
        (message,) = messages
        if message.startswith(prefix):
            raise ConfigError(message[len(prefix) :])


def _gait_name(gait) -> str:
    return str(getattr(gait, "name", gait))


def frequency_sweep(
    robot,
    frequencies: Sequence[float],
    *,
    gait="forward",
    workers: int | None = None,
    progress: bool = True,
    damping_factors: Sequence[float] = (1.0,),
    simulate: Callable | None = None,
    **simulate_kwargs,
) -> DynamicsSweep:
    """Simulate ``gait`` at every frequency (Hz) and damping factor; see the module docstring.

    Parameters
    ----------
    robot
        The robot; its ``damping`` (or ``simulate_kwargs["damping"]``) is the base the
        factors scale.
    frequencies
        Driving frequencies, Hz (finite, > 0); run and returned in ascending order.
    gait
        ``"forward"``, ``"backward"``, a gait file's path or a
        :class:`~piezocrawl.gait.Gait`, as :func:`~piezocrawl.dynamics.simulate_dynamics`
        takes it.
    workers
        Processes (default ``min(2, os.cpu_count())``); 1 runs in this process.
    progress
        A progress bar (tqdm, on stderr) over the runs.
    damping_factors
        Factors on the damping (``Damping.scaled``): one curve each.
    simulate
        The simulation (default :func:`~piezocrawl.dynamics.simulate_dynamics`): any
        function of its signature, picklable for ``workers > 1``.
    **simulate_kwargs
        Passed to every simulation (``cycles``, ``settle_cycles``, ``waveform``,
        ``mu``, ``mu_static``, ``incline_deg``, ``ground``, ...); ``mu``,
        ``mu_static``, ``incline_deg``, ``ground``, ``masses`` and
        ``allow_out_of_rating`` also go to the quasi-static gait.
    """
    from .dynamics import clamped_actuator_modes

    if simulate is None:
        from .dynamics import simulate_dynamics as simulate
    freqs = checked_frequencies(frequencies)
    factors = checked_damping_factors(damping_factors)
    base = simulate_kwargs.pop("damping", None) or robot.damping
    jobs = [(f, float(freq)) for f in factors for freq in freqs]
    n_workers = _checked_workers(workers, len(jobs))
    start = time.perf_counter()
    runs = run_all(simulate, robot, gait, jobs, base, simulate_kwargs, n_workers, progress)
    wall = time.perf_counter() - start
    _raise_if_bad_input(runs)
    qs, qs_message = _quasi_static(robot, gait, simulate_kwargs)
    modes = tuple(float(m) for m in np.ravel(clamped_actuator_modes(robot, n=2)))
    return DynamicsSweep(
        robot_name=robot.name,
        gait=_gait_name(gait),
        frequencies_Hz=freqs,
        damping_factors=factors,
        runs=tuple(runs),
        quasi_static_per_cycle_m=qs,
        quasi_static_message=qs_message,
        clamped_actuator_modes_Hz=modes,
        settings=_settings(simulate, simulate_kwargs, base, factors, n_workers),
        wall_s=wall,
    )
