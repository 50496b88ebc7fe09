"""What a gait run found: the step table and the run's result (paper Sec. V).

:class:`StepMotion` is one row of the step table (tips, feet, centre, the slip of
every contact, the side that holds); :class:`GaitResult` is what
:func:`piezocrawl.gait.simulate_gait` returns. :class:`ContactTrack` follows one
contact through the substeps of a step to give its slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._gait_file import Gait
from .equilibrium import Equilibrium
from .friction import contact_middles
from .friction_rules import SAME_CONTACT_FRACTION

# a foot holds if it slid less than this fraction of the step's largest slip
HOLD_FRACTION = 0.05


# ============================================================================ tracks
@dataclass
class ContactTrack:
    """One ground contact followed through the substeps of a step."""

    position: float
    """Strip position of the contact's middle, m from the centre (the latest)."""
    net: float = 0.0
    """Net slip so far, m (+x)."""
    path: float = 0.0
    """Sliding distance so far, m."""
    lifted: bool = False


def start_tracks(eq: Equilibrium) -> list[ContactTrack]:
    """One track per contact of ``eq``, nothing slid yet."""
    return [ContactTrack(x) for x in contact_middles(eq)]


def update_tracks(tracks: list[ContactTrack], eq: Equilibrium, slip, owner, length: float):
    """Add one substep's slip of every contact to the track it continues.

    ``slip`` are the contact points' slips and ``owner`` their contacts' indices in
    ``eq.contacts`` (arrays or lists); a contact continues the nearest live track within
    :data:`~piezocrawl.friction_rules.SAME_CONTACT_FRACTION` of the strip's ``length``. A
    track no contact continues has lifted off; a contact no track reaches is new.
    """
    # each contact's largest slip (the first of equal ones, as numpy's argmax), in floats
    largest: dict[int, float] = {}
    for k, v in zip(_floats(owner), _floats(slip), strict=True):
        if k not in largest or abs(v) > abs(largest[k]):
            largest[k] = v
    advance_tracks(  # the middles from a lean result's rows: its contacts are not built
        tracks, [(x, largest[k]) for k, x in enumerate(contact_middles(eq))], length)


def advance_tracks(tracks: list[ContactTrack], pieces: list, length: float) -> None:
    """:func:`update_tracks` from each contact's (middle, largest slip), m, in order."""
    alive = [t for t in tracks if not t.lifted]
    reach = SAME_CONTACT_FRACTION * length
    matched = _unique_matches(pieces, alive, reach)
    if matched is None:
        matched = _greedy_matches(pieces, alive, reach)
    used_t = set()
    for i, j in matched:
        used_t.add(j)
        t, (pos, v) = alive[j], pieces[i]
        t.position, t.net, t.path = pos, t.net + v, t.path + abs(v)
    for j, t in enumerate(alive):
        if j not in used_t:
            t.lifted = True
    used_p = {i for i, _ in matched}
    for i, (pos, v) in enumerate(pieces):
        if i not in used_p:
            tracks.append(ContactTrack(pos, v, abs(v)))


def _floats(values) -> list:
    """``values`` as a list of Python numbers (a list as it is)."""
    return values if isinstance(values, list) else np.asarray(values).tolist()


def _unique_matches(pieces, alive, reach: float) -> list[tuple[int, int]] | None:
    """The (contact, track) pairs within ``reach`` of each other where no contact and no
    track has two of them (the usual substep: contacts are ~10 cm apart, ``reach`` a
    centimetre or two), else None. Then every greedy choice of
    :func:`_greedy_matches` is forced, so both give these pairs."""
    pairs, seen = [], set()
    for i, (x, _) in enumerate(pieces):
        near = [j for j, t in enumerate(alive) if not abs(x - t.position) > reach]
        if len(near) > 1:
            return None
        if near:
            if near[0] in seen:
                return None
            seen.add(near[0])
            pairs.append((i, near[0]))
    return pairs


def _greedy_matches(pieces, alive, reach: float) -> list[tuple[int, int]]:
    """Contacts matched to tracks nearest first, each at most once, within ``reach``."""
    pairs = sorted(
        (abs(p[0] - t.position), i, j) for i, p in enumerate(pieces) for j, t in enumerate(alive)
    )
    used_p, used_t, out = set(), set(), []
    for dist, i, j in pairs:
        if dist > reach or i in used_p or j in used_t:
            continue
        used_p.add(i)
        used_t.add(j)
        out.append((i, j))
    return out


def _anchor(tracks, foot_slip, still: float) -> tuple[str, float | None, float]:
    """The side whose foot did not slip, the largest slip on that side, the largest slip.

    A foot holds if it slid less than ``still`` (m) or than a small fraction of the
    other foot's slip; a foot that rolls on or off the ground does not slip.
    """
    paths = [t.path for t in tracks]
    largest = max(paths, default=0.0)
    left, right = foot_slip
    bound = max(still, HOLD_FRACTION * max(left, right))
    hold_l, hold_r = left <= bound, right <= bound
    name = "both" if hold_l and hold_r else "left" if hold_l else "right" if hold_r else "none"
    if name in ("left", "right"):
        side = [t.path for t in tracks if (t.position < 0) == (name == "left")]
        return name, max(side, default=0.0), largest
    return name, (largest if name == "both" else None), largest


# ============================================================================ step table
@dataclass(frozen=True)
class ContactSlip:
    """How far one ground contact slid during a step."""

    position: float
    """Strip position of the contact (its middle), m from the centre, at the end of the
    step or when it lifted off."""
    side: str
    """'left' or 'right' of the centre."""
    slip: float
    """Net horizontal slip of the contact's material point over the step, m (+x)."""
    path: float
    """Sliding distance, the sum of |slip| over the substeps, m."""
    lifted: bool
    """True if the contact lifted off during the step."""


@dataclass(frozen=True)
class StepMotion:
    """Motion during one step of the gait (m, +x forward), from the start of the step.

    Tips are the strip's ends (in the air when raised); feet are the material points
    at the outermost ground contact on each side at the end of the step.
    """

    label: str
    left_tip: float
    centre: float
    right_tip: float
    left_foot: float
    right_foot: float
    left_foot_position: float
    """Strip position of the left foot, m from the centre."""
    right_foot_position: float
    left_foot_slip: float
    """Sliding distance of the outermost left contact over the step, m."""
    right_foot_slip: float
    contact_slips: tuple[ContactSlip, ...]
    anchor: str
    """The side whose outermost contact does not slip: 'left', 'right', 'both' (no
    contact slips) or 'none'."""
    anchor_slip: float | None
    """Largest sliding distance of a contact on the anchored side, m (None: no anchor)."""
    max_slip: float
    """Largest sliding distance of any contact, m."""
    substeps: int
    """Voltage-ramp substeps the step converged with."""
    substep_change: float
    """Change of the step's motion from half as many substeps, m (nan: not refined)."""
    note: str = ""
    """Why the friction rule could not decide the anchor, if it could not."""

    @classmethod
    def from_run(
        cls,
        label: str,
        motion,
        feet_at: tuple[float, float],
        foot_slip: tuple[float, float],
        tracks: list[ContactTrack],
        substeps: int,
        change: float,
        note: str,
        still: float,
    ) -> StepMotion:
        """The row of a step: ``motion`` is the displacement of the centre, left tip,
        right tip, left foot and right foot (m); a foot holds if it slid less than
        ``still`` (m) or than a small fraction of the other foot's slip."""
        anchor, anchor_slip, largest = _anchor(tracks, foot_slip, still)
        centre, lt, rt, lf, rf = (float(v) for v in motion)
        slips = tuple(
            ContactSlip(
                position=float(t.position),
                side="left" if t.position < 0 else "right",
                slip=float(t.net),
                path=float(t.path),
                lifted=bool(t.lifted),
            )
            for t in sorted(tracks, key=lambda t: t.position)
        )
        return cls(
            label=label,
            left_tip=lt,
            centre=centre,
            right_tip=rt,
            left_foot=lf,
            right_foot=rf,
            left_foot_position=float(feet_at[0]),
            right_foot_position=float(feet_at[1]),
            left_foot_slip=float(foot_slip[0]),
            right_foot_slip=float(foot_slip[1]),
            contact_slips=slips,
            anchor=anchor,
            anchor_slip=anchor_slip,
            max_slip=float(largest),
            substeps=substeps,
            substep_change=float(change),
            note=note,
        )

    @property
    def left_end(self) -> float:
        """Deprecated alias of :attr:`left_tip` (the tip, not the foot)."""
        return self.left_tip

    @property
    def right_end(self) -> float:
        """Deprecated alias of :attr:`right_tip`."""
        return self.right_tip

    def summary(self) -> dict:
        return {
            "label": self.label,
            "tips_m": [self.left_tip, self.right_tip],
            "feet_m": [self.left_foot, self.right_foot],
            "centre_m": self.centre,
            "foot_positions_m": [self.left_foot_position, self.right_foot_position],
            "foot_slips_m": [self.left_foot_slip, self.right_foot_slip],
            "anchor": self.anchor,
            "anchor_slip_m": self.anchor_slip,
            "max_slip_m": self.max_slip,
            "contact_slips": [
                {
                    "position_m": c.position,
                    "side": c.side,
                    "slip_m": c.slip,
                    "sliding_distance_m": c.path,
                    "lifted": c.lifted,
                }
                for c in self.contact_slips
            ],
            "substeps": self.substeps,
            "note": self.note,
        }


@dataclass(frozen=True)
class GaitResult:
    """What :func:`simulate_gait` found: the step table of the first cycle, the motion
    per cycle, trajectories after every step, and the run's warnings.

    The walking motion is the steady cycle's, :attr:`steady_per_cycle` and
    :attr:`speed`; :attr:`per_cycle` is the mean over the cycles run, which includes
    the first cycle's start from rest.
    """

    gait: Gait
    mode: str
    cycles: int
    step_time: float
    steps: tuple[StepMotion, ...]
    """Motion of every step of the first cycle."""
    per_cycle: float
    """Displacement of the centre per cycle, mean over the cycles run (the first one,
    which starts at rest, included), m. The walking motion per cycle is
    :attr:`steady_per_cycle`."""
    trajectory_time: np.ndarray
    trajectory_left_tip: np.ndarray
    trajectory_centre: np.ndarray
    trajectory_right_tip: np.ndarray
    trajectory_left_foot: np.ndarray
    """Horizontal position of the outermost left contact after each step, m. It jumps
    (by centimetres) when that contact moves to another place on the strip, e.g. a
    tip landing; the steps' ``left_foot`` say how its material point moved."""
    trajectory_right_foot: np.ndarray
    energy_per_cycle: float | None
    natural_frequencies: dict
    warnings: tuple[str, ...]
    equilibria: tuple[Equilibrium, ...] = field(repr=False, default=())
    """The equilibrium at the end of each step of the first cycle."""
    slides_down: bool = False
    substep_tolerance: float = math.nan
    """Requested bound on the substep error of the per-cycle motion, m (nan: fixed
    substeps)."""
    substep_error: float = math.nan
    """Reached: the change of the per-cycle motion at the last substep refinement, m."""
    simulated_cycles: int = 0
    """Cycles actually simulated; the rest repeat the last one (same shape and
    friction state at its start)."""
    robot_name: str = ""
    """Name of the robot (its preset or file's ``name``), for titles and reports."""
    incline_deg: float = 0.0
    """Ground slope the gait ran on, degrees (> 0: +x uphill)."""
    beyond_static_friction: bool = False
    """Ideal mode: the incline is steeper than static friction can hold the robot at
    rest (tan theta > the contact-force-weighted mu_static), which ideal anchoring
    assumes away (Coulomb mode slides down instead: :attr:`slides_down`)."""
    tie_decisions: int = 0
    """Coulomb mode: friction increments of the simulated cycles decided by the tie
    rule (the friction forces equal to the solver's certified accuracy, e.g. two feet
    carrying W/2 each; :data:`piezocrawl.friction.TIE_TOLERANCE`). When > 0 the motion
    rests on that stated rule rather than on a force difference; a warning says so."""

    @property
    def cycle_time(self) -> float:
        """Duration of one cycle, s."""
        return self.gait.n_steps * self.step_time

    @property
    def steady_per_cycle(self) -> float:
        """Displacement of the centre in the last cycle, m (nan if the robot slides down).

        After the first cycle (which starts at rest) the cycles repeat, so this is the
        walking motion per cycle; :attr:`repeats` says whether the run saw a cycle
        repeat. :attr:`per_cycle` is the mean over the cycles run, first included.
        """
        if self.slides_down:
            return math.nan
        n = self.gait.n_steps
        return float(self.trajectory_centre[-1] - self.trajectory_centre[-1 - n])

    @property
    def repeats(self) -> bool:
        """Whether the last cycle is known to repeat: a cycle started in the same shape
        and friction state as the one before it, so every later cycle is the same."""
        return not self.slides_down and self.simulated_cycles < self.cycles

    @property
    def speed(self) -> float:
        """Walking speed, m/s: the steady (last) cycle's motion over the cycle time.

        The mean over the cycles run would mix in the first cycle's start from rest;
        it is ``per_cycle / cycle_time``.
        """
        return self.steady_per_cycle / self.cycle_time

    @property
    def trajectory_left_end(self) -> np.ndarray:
        """Deprecated alias of :attr:`trajectory_left_tip`."""
        return self.trajectory_left_tip

    @property
    def trajectory_right_end(self) -> np.ndarray:
        """Deprecated alias of :attr:`trajectory_right_tip`."""
        return self.trajectory_right_tip

    def summary(self) -> dict:
        def finite(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {
            "gait": self.gait.name,
            "mode": self.mode,
            "cycles": self.cycles,
            "simulated_cycles": self.simulated_cycles,
            "step_time_s": self.step_time,
            "steps": [s.summary() for s in self.steps],
            "robot": self.robot_name,
            "incline_deg": self.incline_deg,
            "per_cycle_m": None if self.slides_down else self.per_cycle,
            "steady_per_cycle_m": None if self.slides_down else self.steady_per_cycle,
            "steady_cycle_repeats": self.repeats,
            "speed_m_s": None if self.slides_down else self.speed,
            "substep_tolerance_m": finite(self.substep_error),
            "substep_tolerance_requested_m": finite(self.substep_tolerance),
            "energy_per_cycle_J": self.energy_per_cycle,
            "natural_frequency_Hz": self.natural_frequencies,
            "slides_down": self.slides_down,
            "beyond_static_friction": self.beyond_static_friction,
            "tie_decisions": self.tie_decisions,
            "warnings": list(self.warnings),
        }
