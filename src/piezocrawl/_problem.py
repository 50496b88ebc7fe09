"""One solve's inputs, checked and converted: the piece table, clamps, masses, tolerances.

Private module behind :func:`piezocrawl.solve`: bad input raises
:class:`~piezocrawl.errors.ConfigError` naming the field and its allowed range. What
does not depend on the voltages is checked and built once per robot and loads
(:class:`Loads`). A :class:`Start` says where one start topology of the search comes
from; :func:`start_list` orders them (the warm starts that may fit first,
:func:`warm_start` the continuation's guess).

Why this module is long: it holds everything a solve starts from, in the order the
driver uses it: the checked inputs (:class:`Problem`, the piece layout), the loads a
continuation shares (:class:`Loads`) and the start topologies (:class:`Start`, the warm
starts that fit, the extrapolation, the cold starts). Each part is small and they are
read together; the piece layout and the starts were here before the loads joined them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ._beam import END_KINDS, FLAT, NEWTON_GAP, POINT, Feature, PieceTable
from ._cache import ObjectCache
from ._tolerances import Tolerances
from ._voltages import converted, voltage_map
from .equilibrium import ClampSpec, Equilibrium, new_frozen, strip_mass, weight_sums
from .errors import ConfigError
from .robot import Payload, Robot


def clamp_flags(clamp: ClampSpec) -> tuple[bool, bool]:
    """(left clamped, right clamped) of a ``clamp`` argument."""
    if clamp is None:
        return False, False
    if clamp not in ("left", "right", "both"):
        raise ConfigError(f"clamp: allowed None, 'left', 'right' or 'both', got {clamp!r}")
    return clamp in ("left", "both"), clamp in ("right", "both")


def point_masses(robot: Robot, masses) -> list[tuple[float, float]]:
    """The robot's payloads and the extra ``masses``, checked against the strip's ends.

    The ends are the segment table's edges (what the solver uses), compared with a
    tolerance of 1e-9 of the length: summed segment lengths and the table's centred
    edges differ in the last bits (a 9-actuator strip: 0.44999999999999996 vs
    0.4499999999999999). A mass within the tolerance of an end is put on that end.
    """
    edges = robot.table.edges
    lo, hi = float(edges[0]), float(edges[-1])
    tol = 1e-9 * (hi - lo)

    def on_strip(pos: float) -> float:
        if abs(pos - lo) <= tol:
            return lo
        if abs(pos - hi) <= tol:
            return hi
        return pos

    out = [(on_strip(p.position), p.mass) for p in robot.payloads]
    for k, m in enumerate(masses):
        if isinstance(m, Payload):
            pos, kg = m.position, m.mass
        else:
            try:
                pos, kg = (float(v) for v in m)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"masses[{k}]: expected (position_m, mass_kg), got {m!r}"
                ) from None
        if not (math.isfinite(pos) and lo - tol <= pos <= hi + tol):
            raise ConfigError(
                f"masses[{k}].position: out of range: allowed {lo:.6g} m .. "
                f"{hi:.6g} m (from the centre), got {pos:.6g} m"
            )
        if not (math.isfinite(kg) and kg >= 0):
            raise ConfigError(f"masses[{k}].mass: out of range: allowed >= 0 kg, got {kg} kg")
        out.append((on_strip(pos), kg))
    return out


@dataclass(frozen=True)
class Problem:
    """One solve's inputs, checked and in SI units, with its tolerances. (No slots:
    :meth:`Loads.problem` builds one per solve through
    :func:`~piezocrawl.equilibrium.new_frozen`, ~3 us less than the constructor.)"""

    robot: Robot
    voltages: np.ndarray
    """Physical voltages, V."""
    model_voltages: np.ndarray
    """The paper's P2-equivalent model voltages, V."""
    g: float
    """Gravitational acceleration, m/s^2."""
    clamp: ClampSpec
    payloads: tuple[tuple[float, float], ...]
    """(position, mass) of every point mass, at the boundary where the beam carries it."""
    tab: PieceTable
    clamp_left: bool
    clamp_right: bool
    total_mass: float
    tol: Tolerances
    weight_sums: tuple[float, float, float] | None = None
    """(force, moment, magnitude) of the weights alone, where the balance sums start
    (:attr:`Loads.weight_sums`); None: computed from the robot and payloads."""
    certificate_data: np.ndarray | None = None
    """What the compiled certificate reads besides the solution
    (:func:`certificate_data`); None: built when asked (:meth:`certify_data`)."""

    def certify_data(self) -> np.ndarray:
        """:attr:`certificate_data`, built from the inputs where not given."""
        if self.certificate_data is not None:
            return self.certificate_data
        weights = self.weight_sums or weight_sums(self.robot.table, self.g, self.payloads)
        static = certificate_loads(self.robot, weights, self.payloads)
        return certificate_data(self.tol, static)

    def result_fields(self) -> dict:
        """The :class:`~piezocrawl.equilibrium.Equilibrium` fields every result of this
        solve shares (its inputs), as keywords."""
        return dict(
            robot=self.robot,
            voltages=self.voltages,
            model_voltages=self.model_voltages,
            g=self.g,
            clamp=self.clamp,
            payloads=self.payloads,
        )


class StartKind(StrEnum):
    """Where a start topology of the search comes from."""

    WARM = "warm"
    """Given by the caller: a nearby equilibrium's topology or an extrapolation."""
    QP = "qp"
    """Proposed by the discretised QP on a mesh of :attr:`Start.mesh_size`."""
    REST = "rest"
    """Where the free shape would rest (the clamps alone, when clamped)."""


@dataclass(frozen=True, slots=True)
class Start:
    """One start of the search: its kind, and the topology (warm) or mesh size (QP)."""

    kind: StartKind
    topology: tuple[Feature, ...] = ()
    mesh_size: float = 0.0
    """QP element size, m."""


@dataclass(frozen=True, slots=True)
class PieceLayout:
    """What a robot's piece table is, apart from the voltages and the masses' sizes:
    the boundaries (segment edges and payload positions), the segment of every piece
    and the boundary that carries every payload. Built once per robot and payload
    positions (:func:`piece_layout`); :meth:`table` gives the same table as
    :meth:`PieceTable.build` for those inputs, bit for bit."""

    x: tuple[float, ...]
    segment: tuple[int, ...]
    """Index (into the robot's segment table) of every piece."""
    EI: tuple[float, ...]
    q: tuple[float, ...]
    slot: tuple[int, ...]
    """Boundary index carrying each payload, in the payloads' order."""
    carried_at: tuple[float, ...]
    """Where each payload is carried, m (its boundary)."""
    strip_mass: float
    """The strip's own mass, kg."""

    @classmethod
    def build(cls, robot: Robot, positions: tuple[float, ...]) -> PieceLayout:
        t = robot.table
        probe = PieceTable.build(
            t.edges, t.EI, np.arange(len(t.EI), dtype=float), t.mass_per_length,
            [(p, 0.0) for p in positions], 0.0,
        )
        # the probe's kappa column carries each piece's segment index
        segment = tuple(int(k) for k in probe.kappa)
        slot = tuple(int(np.argmin([abs(p - e) for e in probe.x])) for p in positions)
        return cls(
            probe.x, segment, probe.EI, probe.q, slot,
            tuple(probe.x[k] for k in slot), strip_mass(t),
        )

    def table(self, kappa: np.ndarray | list[float], masses, g: float) -> PieceTable:
        """The piece table for the segment curvatures ``kappa`` (an array or a list of
        floats) and payload ``masses``."""
        kap = kappa.tolist() if isinstance(kappa, np.ndarray) else kappa
        return self.table_of(tuple([kap[s] for s in self.segment]), self.masses(masses), g)

    def masses(self, masses) -> tuple[float, ...]:
        """The point mass at every boundary, kg, for payload ``masses``."""
        mass = [0.0] * len(self.x)
        for k, m in zip(self.slot, masses, strict=True):
            mass[k] += float(m)
        return tuple(mass)

    def table_of(self, kappa: tuple, mass: tuple, g: float) -> PieceTable:
        """``PieceTable(x, EI, kappa, q, mass, g)`` of this layout for the piece
        curvatures ``kappa`` and boundary masses ``mass`` (:meth:`masses`), built through
        :func:`~piezocrawl.equilibrium.new_frozen` (its six fields at once)."""
        return new_frozen(
            PieceTable, x=self.x, EI=self.EI, kappa=kappa, q=self.q, mass=mass, g=float(g)
        )


LAYOUT_CACHE_SIZE = 256
"""Piece layouts kept (robot, payload positions), and voltage maps (robots)."""
_LAYOUTS = ObjectCache(LAYOUT_CACHE_SIZE)


def piece_layout(robot: Robot, positions: tuple[float, ...]) -> PieceLayout:
    """The robot's :class:`PieceLayout` for payloads at ``positions`` (cached: a robot is
    frozen, so its table never changes)."""
    table = robot.table
    return _LAYOUTS.get(table, positions, lambda: PieceLayout.build(robot, positions))


def checked_gravity(robot: Robot, g) -> float:
    """``g`` in m/s^2, the robot's own gravity when None."""
    if g is None:
        return float(robot.gravity)
    if not (isinstance(g, int | float) and math.isfinite(g) and 0 <= g <= 100):
        raise ConfigError(
            f"g: out of range: allowed 0 .. 100 m/s^2 (gravitational acceleration, "
            f"not a factor; Earth 9.8), got {g!r}"
        )
    return float(g)


@dataclass(frozen=True, slots=True)
class Loads:
    """What a solve's inputs are apart from the voltages, checked and converted: gravity,
    clamps, the point masses where the beam carries them, the piece layout, the total
    mass, the weights' share of the balance sums and the tolerances of a strip whose
    natural curvature stays below the weight's moment scale. Built once per (robot,
    masses, clamp, g) (:func:`loads`) and turned into a :class:`Problem` per voltage set
    (:meth:`problem`): a continuation re-checks only its voltages."""

    g: float
    """Gravitational acceleration, m/s^2."""
    clamp: ClampSpec
    clamp_left: bool
    clamp_right: bool
    layout: PieceLayout
    masses: tuple[float, ...]
    """Every point mass, kg, in the order of :attr:`payloads`."""
    payloads: tuple[tuple[float, float], ...]
    """(position, mass) of every point mass, at the boundary where the beam carries it."""
    total_mass: float
    weight_sums: tuple[float, float, float]
    """(force, moment, magnitude) of the strip's and the payloads' weights
    (:func:`~piezocrawl.equilibrium.weight_sums`): where every balance sum starts."""
    gravity_tolerances: Tolerances
    """The tolerances of this layout and weight with zero natural curvature. Their moment
    scale is max(weight x length, 1e-12), so a table whose largest |EI kappa0| does not
    exceed it has the same tolerances (:meth:`problem` reuses them)."""
    boundary_masses: tuple[float, ...]
    """The piece table's point mass at every boundary, kg (:meth:`PieceLayout.masses`)."""
    certificate_loads: np.ndarray
    """The loads' part of the compiled certificate's data (:func:`certificate_loads`)."""
    gravity_certificate: np.ndarray
    """The certificate's data with :attr:`gravity_tolerances` (:func:`certificate_data`)."""
    kernel_template: np.ndarray
    """The piece table packed for the kernels (``_kernel.pack_table``'s layout: n, x, EI,
    kappa, q, mass, g) with zero curvatures: :meth:`problem` writes each table's
    curvatures into a copy instead of packing the table again."""

    @classmethod
    def build(cls, robot: Robot, masses, clamp: ClampSpec, g: float) -> Loads:
        """From checked ``g`` (m/s^2); checks ``clamp`` and ``masses`` (setup's order)."""
        cl, cr = clamp_flags(clamp)
        pm = point_masses(robot, masses)
        layout = piece_layout(robot, tuple(p for p, _ in pm))
        kg = tuple(m for _, m in pm)
        # report every mass where the beam carries it (the table merges those a hair apart)
        payloads = tuple((x, m) for x, m in zip(layout.carried_at, kg, strict=True))
        total_mass = layout.strip_mass + sum(m for _, m in payloads)
        flat = layout.table([0.0] * len(robot.table.EI), kg, g)
        weights = weight_sums(robot.table, g, payloads)
        tol = Tolerances.for_table(flat, g * total_mass)
        static = certificate_loads(robot, weights, payloads)
        n = len(flat.EI)
        template = np.array([n, *flat.x, *flat.EI, *flat.kappa, *flat.q, *flat.mass, flat.g],
                            dtype=np.float64)
        return cls(
            g, clamp, cl, cr, layout, kg, payloads, total_mass, weights, tol, flat.mass,
            static, certificate_data(tol, static), template,
        )

    def problem(self, robot: Robot, kappa, v_phys: np.ndarray, v_model: np.ndarray) -> Problem:
        """The :class:`Problem` of these loads for the piece curvatures ``kappa`` (from
        the voltages ``v_phys`` and ``v_model``, :func:`converted`)."""
        layout = self.layout
        kap = kappa.tolist() if isinstance(kappa, np.ndarray) else kappa
        piece_kappa = tuple([kap[s] for s in layout.segment])
        tab = layout.table_of(piece_kappa, self.boundary_masses, self.g)
        packed = self.kernel_template.copy()
        n = len(piece_kappa)
        packed[2 * n + 2 : 3 * n + 2] = piece_kappa
        tab.__dict__["kernel_table"] = packed  # what its lazy attribute would pack
        tol, cert = self.gravity_tolerances, self.gravity_certificate
        if max(tab.flat_moment_magnitudes) > tol.moment_scale:
            tol = Tolerances.for_table(tab, self.g * self.total_mass)
            cert = certificate_data(tol, self.certificate_loads)
        return new_frozen(
            Problem,
            robot=robot,
            voltages=v_phys,
            model_voltages=v_model,
            g=self.g,
            clamp=self.clamp,
            payloads=self.payloads,
            tab=tab,
            clamp_left=self.clamp_left,
            clamp_right=self.clamp_right,
            total_mass=self.total_mass,
            tol=tol,
            weight_sums=self.weight_sums,
            certificate_data=cert,
        )


def certificate_loads(robot: Robot, weights, payloads) -> np.ndarray:
    """The loads' part of :func:`certificate_data`: the width, the weights' sums
    (force, moment, magnitude), the segments (count, then mass per length, start and
    end of each) and the payloads (count, then position and mass of each)."""
    spans = robot.table.piece_spans
    row = [robot.width, *weights, len(spans), *[v for s in spans for v in s], len(payloads)]
    row += [v for p in payloads for v in p]
    return np.array(row, dtype=np.float64)


def certificate_data(tol: Tolerances, loads_part: np.ndarray) -> np.ndarray:
    """What :func:`piezocrawl._warm.certify` reads besides the solution: the tolerances
    below, close, pull and moment, then :func:`certificate_loads`."""
    head = np.array([tol.below, tol.close, tol.pull, tol.moment], dtype=np.float64)
    return np.concatenate([head, loads_part])


_LOADS = ObjectCache(LAYOUT_CACHE_SIZE)


def loads(robot: Robot, masses, clamp: ClampSpec, g) -> Loads:
    """The robot's :class:`Loads` for ``masses``, ``clamp`` and ``g`` (None: the robot's
    gravity), checked (:class:`~piezocrawl.errors.ConfigError`, in setup's order: g,
    clamp, masses). Kept per robot when the masses are plain numbers or payloads, so a
    loop of solves with the same loads checks and builds them once."""
    g = checked_gravity(robot, g)
    key = _loads_key(masses, clamp, g)
    if key is None:
        return Loads.build(robot, masses, clamp, g)
    return _LOADS.get(robot, key, lambda: Loads.build(robot, masses, clamp, g))


def _loads_key(masses, clamp, g: float):
    """A hashable key that determines :meth:`Loads.build`'s result, or None (not kept:
    anything but plain (position, mass) numbers or payloads, or a clamp it would reject,
    which the build reports)."""
    if clamp not in (None, "left", "right", "both"):
        return None
    if not isinstance(masses, list | tuple | np.ndarray):
        return None  # an iterator: read once, by the build
    if len(masses) == 0:
        return ((), clamp, g)
    key = []
    for m in masses:
        if isinstance(m, Payload):
            key.append(("payload", m.position, m.mass))
        elif isinstance(m, list | tuple | np.ndarray) and len(m) == 2:
            try:
                key.append(tuple(float(v) for v in m))  # point_masses converts the same way
            except (TypeError, ValueError):
                return None
        else:
            return None
    return (tuple(key), clamp, g)


def setup(robot, voltages, model_voltages, masses, clamp, g, allow_out_of_rating) -> Problem:
    """Validate the inputs (g, voltages, clamp, masses, in that order: the first wrong
    one is reported) and build the piece table and the tolerances."""
    g = checked_gravity(robot, g)
    kappa, v_phys, v_model = converted(robot, voltages, model_voltages, allow_out_of_rating)
    return loads(robot, masses, clamp, g).problem(robot, kappa, v_phys, v_model)


WARM_FIT_FRACTION = 0.25
"""A warm start from an equilibrium whose voltages differ from the new ones by more
than this fraction of an actuator's rated span (any actuator) is not tried: it costs
more than it saves (bench/warm_start.py, unrelated solutions: warm / cold median 1.32
without the bound, 1.02 / 1.02 / 1.01 with 0.5 / 0.35 / 0.25, p90 1.5 / 1.09 / 1.03).
A gait substep moves a voltage by at most a sixth of a step, under a sixth of a rating."""


def fitting(problem: Problem, initial):
    """The warm starts in ``initial`` that may fit (:data:`WARM_FIT_FRACTION`): an
    equilibrium of the same robot whose voltages are near, and the predicted
    topologies (extrapolations) unless every equilibrium given is far."""
    return fitting_for(problem.robot, problem.g, problem.payloads, problem.voltages, initial)


def fitting_for(robot: Robot, g: float, payloads, voltages: np.ndarray, initial):
    """:func:`fitting` of a problem of ``robot`` with gravity ``g``, ``payloads`` and
    physical ``voltages`` (what it reads of the problem), before the problem is built."""
    if initial is None:
        return None
    starts = initial if isinstance(initial, list | tuple) else [initial]
    n_eqs, far = 0, set()
    for s in starts:
        if isinstance(s, Equilibrium):
            n_eqs += 1
            if distance_for(robot, g, payloads, voltages, s) > WARM_FIT_FRACTION:
                far.add(id(s))
    if not far:
        return list(starts)
    if len(far) == n_eqs:
        return []  # a prediction made from far equilibria is no better than they are
    return [s for s in starts if id(s) not in far]


def voltage_distance(problem: Problem, eq: Equilibrium) -> float:
    """Largest voltage change from ``eq`` to ``problem``, as a fraction of each
    actuator's rated span (0 when not comparable: another robot's equilibrium or
    other loads, which the voltages do not measure)."""
    return distance_for(problem.robot, problem.g, problem.payloads, problem.voltages, eq)


def distance_for(robot: Robot, g: float, payloads, voltages: np.ndarray, eq: Equilibrium):
    """:func:`voltage_distance` from what it reads of the problem."""
    return _distance(robot, g, payloads, voltages.tolist(), voltage_map(robot).span, eq)


def _distance(robot: Robot, g: float, payloads, volts: list, spans, eq: Equilibrium) -> float:
    # distance_for on the voltages as floats and the rated spans (VoltageMap.span)
    same = eq.robot is robot and eq.g == g and eq.payloads == payloads
    if not same or len(eq.voltages) != len(volts):
        return 0.0
    # plain floats and a loop: numpy's max with an initial value was ~8 us of a
    # warm-started solve, max over a generator half of that
    worst = 0.0
    old = np.asarray(eq.voltages, dtype=float).tolist()  # an Equilibrium built by hand
    for v, u, s in zip(volts, old, spans, strict=True):
        d = abs(v - u) / s
        if d > worst:
            worst = d
    return worst


class _Far:
    """The type of :data:`FAR` (false, as "nothing to try" is)."""

    __slots__ = ()

    def __bool__(self) -> bool:
        return False

    def __repr__(self) -> str:
        return "FAR"


FAR = _Far()
"""What :func:`first_fitting` (and ``_lean.lean_start``) answer where every equilibrium
in ``initial`` is far (:func:`fitting_for`'s list is empty because of
:data:`WARM_FIT_FRACTION`): no warm start is tried on any path, so the solve is the
cold one, and the solver drops ``initial`` rather than measure the distances again
(``solver._run``)."""


def first_fitting(robot: Robot, g: float, payloads, volts: list, spans, initial):
    """``fitting_for(robot, g, payloads, volts, initial)[0]`` (the voltages as floats,
    ``spans`` the robot's rated ones), or where that list is empty :data:`FAR` (every
    equilibrium given is far) or None: what the lean warm path tries, without building
    the list."""
    starts = initial if isinstance(initial, list | tuple) else [initial]
    first, found, n_eqs, far = None, False, 0, set()
    for s in starts:
        if isinstance(s, Equilibrium):
            n_eqs += 1
            if _distance(robot, g, payloads, volts, spans, s) > WARM_FIT_FRACTION:
                far.add(id(s))
                continue
        if not found:
            first, found = s, True
    # empty where every equilibrium is far, or every start is (one far given twice)
    return FAR if far and (len(far) == n_eqs or not found) else first


def start_list(problem: Problem, initial, mesh_size: float | None) -> list[Start]:
    """The starts of the search, in order: warm starts, then the QP's."""
    candidates = []
    starts = initial if isinstance(initial, list | tuple) else [initial]
    for start in starts:
        if isinstance(start, Equilibrium):
            if start.topology and start.clamp == problem.clamp:
                candidates.append(Start(StartKind.WARM, tuple(start.topology)))
        elif start:  # a contact topology (a list of features), e.g. an extrapolation
            candidates.append(Start(StartKind.WARM, tuple(start)))
    return [*candidates, *cold_starts(mesh_size or problem.tol.length / 50)]


def is_normal(tab: PieceTable, features: list[Feature], merge_gap: float) -> bool:
    """True only if :func:`~piezocrawl._topology.normalize` would return ``features``
    unchanged (equal features, same order): at most one end feature (tip or clamp) at
    each end, first and last, no other feature within ``merge_gap`` of it; between
    them touch points and flats in increasing order, each at least ``merge_gap`` after
    the one before, every flat edge on an end or at least NEWTON_GAP x length from it.
    False says nothing (normalize decides): a cheap test that lets a warm start that is
    normal already (a continuation's usually is) skip it."""
    return is_normal_on(tab.x0, tab.x1, features, merge_gap)


def is_normal_on(x0: float, x1: float, features: list[Feature], merge_gap: float) -> bool:
    """:func:`is_normal` on a strip from ``x0`` to ``x1`` (all it reads of the table)."""
    at_end = NEWTON_GAP * (x1 - x0)
    first, last = 0, len(features)
    if last and features[0].kind in END_KINDS:
        first = 1
        if features[0].a != x0:
            return False
    if last > first and features[-1].kind in END_KINDS:
        last -= 1
        if features[-1].a != x1:
            return False
    ends = [x for x, on in ((x0, first == 1), (x1, last < len(features))) if on]
    prev_a = prev_b = -math.inf
    for f in features[first:last]:
        a, b = f.a, f.b
        if f.kind in END_KINDS or not (a > prev_a and a - prev_b >= merge_gap):
            return False  # (written so that a NaN position fails)
        if f.kind == FLAT and not ((a == x0 or a - x0 >= at_end) and (b == x1 or x1 - b >= at_end)):
            return False
        for x in ends:
            if not (abs(a - x) >= merge_gap and abs(b - x) >= merge_gap):
                return False
        prev_a, prev_b = a, b
    return True


COLD_STARTS: dict[float, tuple[Start, ...]] = {}


def cold_starts(h: float) -> tuple[Start, ...]:
    """The QP and rest starts for QP element size ``h`` (kept: a Start is frozen, and
    building four per solve was a few percent of a warm-started one)."""
    hit = COLD_STARTS.get(h)
    if hit is None:
        if len(COLD_STARTS) >= 64:
            COLD_STARTS.clear()
        # a coarse QP (1 cm elements on the paper robot) nearly always gets the
        # topology close enough for the repair loop; finer meshes are the fallbacks
        qp = [Start(StartKind.QP, mesh_size=h / d) for d in (1, 4, 16)]
        hit = COLD_STARTS[h] = (qp[0], Start(StartKind.REST), qp[1], qp[2])
    return hit


def warm_start(older: Equilibrium | None, prev: Equilibrium | None) -> list:
    """Starting topologies for the next solve of a continuation, best first.

    ``prev`` is the last solution and ``older`` the one before it (or None). When
    both have the same contact layout, its contact positions are extrapolated
    linearly one step ahead (a tip or a clamp stays at its end); ``prev`` itself
    follows. Pass the list as ``solve(..., initial=...)``: the one warm-start
    strategy of :func:`solve_many` and of the gait loop.
    """
    if prev is None:
        return []
    return [t for t in (extrapolate(older, prev), prev) if t is not None]


def extrapolate(older: Equilibrium | None, prev: Equilibrium):
    """Contact positions one step ahead (linear), when the topology did not change.

    A flat region whose edges would pass each other (it shrinks by more than its
    length in a step) is predicted as a touch point halfway between them: the layout
    it is shrinking to. A flat on an end of the strip predicted inverted, or features
    predicted out of order (passing a neighbour), give no prediction (None: ``prev``
    alone is tried). Newton cannot solve either (``ContactsCollide``): the compiled
    Newton and the search's repair round spent on them were wasted. In a Coulomb gait
    cycle of the paper robot (4 x 20, forward or backward) 5 of ~115 predictions had
    an inverted flat; 2 of them now certify from the touch point on the lean path
    (3 topologies tried, then 1), 1 falls back to ``prev``, and the certified results
    are the same (positions within 1e-14 m, every regression gait to 1e-12).
    """
    if older is None or len(older.topology) != len(prev.topology):
        return None
    out = []
    x_range = None
    last = -math.inf
    for f0, f1 in zip(older.topology, prev.topology, strict=True):
        kind = f1.kind
        if f0.kind != kind:
            return None
        if kind in END_KINDS:  # a tip or a clamp stays at its end: the feature itself
            out.append(f1)
            last = f1.b
            continue
        a, b = 2 * f1.a - f0.a, 2 * f1.b - f0.b
        if kind == FLAT:  # an end a flat region shares with the strip stays there
            lo, hi = x_range = x_range or prev.x_range
            a = lo if f1.a <= lo else a
            b = hi if f1.b >= hi else b
            if not a <= b:  # its edges passed each other (written so that NaN fails)
                if a == lo or b == hi:
                    return None
                a = b = 0.5 * (a + b)
                if not (a >= last and lo < a < hi):
                    return None
                out.append(Feature(POINT, a, b))
                last = b
                continue
        if not a >= last:  # it passed its neighbour
            return None
        last = b
        out.append(f1.moved(a, b))
    return out
