"""Design optimisation (issue #14): the fastest robust design of a spec's parameters.

:func:`optimize` maximises an objective over the ``[vary]`` ranges of an optimize spec
(:mod:`.optimize_spec`): the Coulomb gait's steady motion per cycle (``per_cycle_m``)
at the nominal point (the ``[fixed]`` settings), subject to a robustness constraint:
at every point of the ``[robust]`` set (each corner of the stated ranges of mu, the
floor's residual curvature, the Winkler ground modulus, ...) the motion stays forward,
> 0 and >= ``min_fraction`` times the nominal. The **margin** is the worst motion over
the nominal point and the robust set, m; a design is feasible when the margin is > 0
and >= ``min_fraction`` x nominal. Each parameter is applied to the robot exactly as
a sweep applies it (:func:`~piezocrawl.studies.parameters.build_case`), each gait run
as a sweep runs it (:func:`~piezocrawl.studies.outputs.gait_values`). The objective
``curvature_per_volt`` (the reference actuator type's |gamma| on the actuators'
laminates, no gait) is the check with a known optimum: the substrate thickness of
maximum curvature per volt (:func:`piezocrawl.laminate.substrate_sweep`, 49.7 um for
the paper's stack).

**The optimiser is Optuna's**, for four reasons: (1) its samplers take a constraint
per trial (``Trial.set_constraint``, c <= 0 feasible), so the robustness constraint steers
the search instead of being a penalty folded into the objective; (2) one interface
gives the single-objective TPE (``optimizer = "tpe"``, multivariate: gait voltages
interact) and NSGA-II for a Pareto front of motion against the margin or the energy
per cycle (``"nsga2"``), and a random baseline (``"random"``); (3) the ask-and-tell
loop keeps every evaluation, failed ones included, in our own records; (4) seeded
samplers in a sequential loop reproduce a run trial for trial. SciPy's
``differential_evolution`` handles constraints too, but needs ~15 x d evaluations per
generation before it learns anything, and a gait costs ~0.1-0.2 s, times every
robust point; its ``minimize_scalar`` is 1-D only.

Every trial's record (:class:`Trial`) and the best feasible trial are returned as an
:class:`OptimizeResult`; :mod:`.optimize_files` writes them (the best robot file, its
gait, the trials table, the JSON summary).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import PiezocrawlError
from .optimize_spec import OptimizeSpec
from .outputs import gait_values
from .parameters import build_case, build_robot, case_settings

INFEASIBLE = 1.0
"""The constraint value of a design with no margin at all (a robust point that failed or
slid down): 1 m, more than any real motion per cycle, so Optuna ranks it last."""
TINY = 1e-15
"""The constraint of a zero margin: a motion that is not forward is not feasible."""


@dataclass
class Trial:
    """One evaluated design: its parameter values, what they gave, and why it failed."""

    number: int
    params: dict
    state: str = "complete"
    """``complete`` or ``failed`` (the message says why)."""
    objective: float = math.nan
    margin: float = math.nan
    """Worst motion over the nominal point and the robust set, m (NaN: not a gait)."""
    energy_per_cycle_J: float = math.nan
    robust_motion: tuple[float, ...] = ()
    """Motion per cycle at each robust point, m, in the spec's order (NaN: failed)."""
    evaluations: int = 0
    """Gait runs (or robots built, for ``curvature_per_volt``)."""
    message: str = ""
    feasible: bool = False

    @property
    def failed(self) -> bool:
        return self.state != "complete"


@dataclass
class OptimizeResult:
    """All trials, the best feasible one (None if none is), the base design's figures."""

    spec: OptimizeSpec
    trials: list[Trial]
    best: Trial | None
    baseline: Trial
    seconds: float
    """Process CPU time of the whole run, s."""
    settings: dict = field(default_factory=dict)

    @property
    def evaluations(self) -> int:
        return sum(t.evaluations for t in self.trials) + self.baseline.evaluations

    @property
    def success(self) -> bool:
        return self.best is not None

    @property
    def message(self) -> str:
        if self.best is not None:
            return ""
        failed = sum(t.failed for t in self.trials)
        return (f"no feasible design in {len(self.trials)} trials ({failed} failed): widen "
                "the ranges, lower robust.min_fraction or run more trials")

    def pareto_front(self) -> list[Trial]:
        """Completed trials no other completed trial beats in the objective and the second
        axis (margin: higher is better; energy: lower), in order of objective."""
        pts = [t for t in self.trials if not t.failed and math.isfinite(second(self.spec, t))]

        def beats(a, b):
            fa, fb = (a.objective, -_sign(self.spec) * second(self.spec, a)), (
                b.objective, -_sign(self.spec) * second(self.spec, b))
            return fa[0] >= fb[0] and fa[1] >= fb[1] and fa != fb

        front = [t for t in pts if not any(beats(o, t) for o in pts)]
        return sorted(front, key=lambda t: t.objective)


def _sign(spec: OptimizeSpec) -> float:
    """+1 where the second axis is minimised (energy), -1 where maximised (margin)."""
    return 1.0 if spec.pareto == "energy_per_cycle_J" else -1.0


def second(spec: OptimizeSpec, trial: Trial) -> float:
    """A trial's value on the Pareto plot's second axis (its margin or energy)."""
    return trial.energy_per_cycle_J if spec.pareto == "energy_per_cycle_J" else trial.margin


def curvature_per_volt(robot) -> float:
    """The objective ``curvature_per_volt``: the mean over actuators of |gamma| of the
    reference type on each actuator's laminate, 1/(m V)."""
    return float(np.mean(np.abs(robot.reference_curvature_per_volt_array)))


def _motion(spec: OptimizeSpec, names, values) -> tuple[float, float]:
    """(motion per cycle, energy per cycle) of one configuration; NaN motion if it slides."""
    case = build_case(spec.study, names, values)
    out = gait_values(case, spec.study.outputs, "coulomb")
    return out["per_cycle_m"], out.get("energy_per_cycle_J", math.nan)


def evaluate_design(spec: OptimizeSpec, params: dict, number: int = -1) -> Trial:
    """One design (``params`` by name; missing names: the base robot's own) evaluated at
    the nominal point and at every robust point."""
    trial = Trial(number, dict(params))
    names, values = tuple(params), tuple(float(v) for v in params.values())
    try:
        if spec.objective == "curvature_per_volt":
            settings, paths, _, _ = case_settings(spec.study.fixed, names, values)
            trial.evaluations = 1
            trial.objective = curvature_per_volt(build_robot(spec.study, paths, settings))
            trial.feasible = True
            return trial
        trial.evaluations = 1
        nominal, trial.energy_per_cycle_J = _motion(spec, names, values)
        if not math.isfinite(nominal):
            raise PiezocrawlError("the nominal gait slides down the incline")
        trial.objective = nominal
        motions = []
        for point in spec.robust.points:
            trial.evaluations += 1
            try:
                motions.append(_motion(spec, names + spec.robust.names, values + point)[0])
            except (PiezocrawlError, ValueError, ArithmeticError) as exc:
                motions.append(math.nan)  # every failed point said, not only the last
                trial.message = "; ".join(filter(None, [
                    trial.message, f"robust point {spec.robust.label(point)}: {exc}"]))
    except (PiezocrawlError, ValueError, ArithmeticError) as exc:
        trial.state, trial.message = "failed", str(exc)
        return trial
    trial.robust_motion = tuple(motions)
    worst = min([nominal, *motions])  # a NaN (failed, slid down) is no margin at all
    trial.margin = -math.inf if any(math.isnan(m) for m in motions) else worst
    trial.feasible = trial.margin > 0 and trial.margin >= spec.robust.min_fraction * nominal
    return trial


def constraint(spec: OptimizeSpec, trial: Trial) -> float:
    """The robustness constraint as Optuna reads it (<= 0 feasible): the margin's
    shortfall below max(min_fraction x nominal, 0), m (a zero margin counts as short)."""
    if spec.objective == "curvature_per_volt":
        return 0.0
    if not math.isfinite(trial.margin):
        return INFEASIBLE
    short = max(spec.robust.min_fraction * trial.objective, 0.0) - trial.margin
    return max(short, TINY) if trial.margin <= 0 else short


def _distributions(spec: OptimizeSpec) -> dict:
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    out = {}
    for p in spec.study.parameters:
        if p.kind == "count" and p.low is not None:  # an ordered integer: TPE models it so
            out[p.name] = IntDistribution(int(p.low), int(p.high))
        elif p.values is not None:
            out[p.name] = CategoricalDistribution(tuple(dict.fromkeys(p.values)))
        else:
            out[p.name] = FloatDistribution(p.low, p.high, log=p.log)
    return out


def make_sampler(spec: OptimizeSpec):
    """The seeded Optuna sampler of the spec, and its settings (for the summary)."""
    import optuna

    if spec.optimizer == "random":
        return optuna.samplers.RandomSampler(seed=spec.seed), {"sampler": "RandomSampler"}
    if spec.optimizer == "nsga2":
        settings = {"sampler": "NSGAIISampler", "population_size": spec.population}
        return optuna.samplers.NSGAIISampler(
            population_size=spec.population, seed=spec.seed), settings
    startup = max(2, min(10, spec.trials // 4))
    settings = {"sampler": "TPESampler", "multivariate": True, "n_startup_trials": startup,
                "constraints": spec.gait_objective}
    return optuna.samplers.TPESampler(
        seed=spec.seed, multivariate=True, n_startup_trials=startup), settings


def _directions(spec: OptimizeSpec) -> list[str]:
    if spec.optimizer != "nsga2":
        return ["maximize"]
    return ["maximize", "minimize" if spec.pareto == "energy_per_cycle_J" else "maximize"]


def _told(spec: OptimizeSpec, trial: Trial):
    if spec.optimizer != "nsga2":
        return trial.objective
    other = second(spec, trial)
    # a margin of -inf (a robust point failed) is no number Optuna ranks
    return [trial.objective, other if math.isfinite(other) else -INFEASIBLE]


def optimize(spec: OptimizeSpec, trials: int | None = None, progress=None) -> OptimizeResult:
    """Run the spec's optimiser for ``trials`` (default the spec's) evaluations.

    ``progress``: called as ``progress(trial)`` after each trial (the command line's
    counter). Failed trials are kept (state ``failed``, with their message) and told to
    Optuna as failed, so its model does not see them.
    """
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    n = spec.trials if trials is None else int(trials)
    if n < 1:
        raise PiezocrawlError(f"trials: allowed an integer >= 1, got {n}")
    start = time.process_time()
    baseline = evaluate_design(spec, {}, number=-1)
    sampler, settings = make_sampler(spec)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Optuna's ExperimentalWarning, PlausibilityWarning
        study = optuna.create_study(directions=_directions(spec), sampler=sampler)
        distributions = _distributions(spec)
        records = []
        for _ in range(n):
            asked = study.ask(distributions)
            trial = evaluate_design(spec, {k: asked.params[k] for k in spec.names},
                                    number=asked.number)
            if spec.gait_objective:  # the samplers read it from the trial (Optuna >= 5)
                asked.set_constraint("robustness", INFEASIBLE if trial.failed else
                                     constraint(spec, trial))
            if trial.failed:
                study.tell(asked, state=TrialState.FAIL)
            else:
                study.tell(asked, _told(spec, trial))
            records.append(trial)
            if progress is not None:
                progress(trial)
    # the base design is a candidate too (review: a feasible base beat a short run's
    # best); it is the best only when no trial beats it
    feasible = [t for t in (baseline, *records) if t.feasible]
    best = max(feasible, key=lambda t: t.objective) if feasible else None
    settings.update(seed=spec.seed, trials=n, optuna=optuna.__version__)
    return OptimizeResult(spec, records, best, baseline, time.process_time() - start, settings)


__all__ = ["INFEASIBLE", "OptimizeResult", "Trial", "constraint", "curvature_per_volt",
           "evaluate_design", "make_sampler", "optimize", "second"]
