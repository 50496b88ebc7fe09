"""Robustness run of piezocrawl.solve over random configurations: failures, certificate
violations, time and topologies per solve, the worst cases to reproduce.

Run: python bench/stress_solve.py [--n 10000] [--seed 0] [--workers 2] [--small]

Each configuration is drawn from its own generator (seed, index), so a worker
rebuilds it from its index and any case can be re-run alone (``--only INDEX``):

- robot: the ``paper`` or ``datasheet`` preset, 5 actuators as shipped (40 %) or
  3-9 of its segments in a random order (``Robot.with_segments``; #3 is the P1
  actuator, the others P2);
- voltages per actuator: 25 % exactly zero, 25 % log-uniform in magnitude from 10 mV
  to 30 V (the sub-volt junction bumps), 50 % uniform over the rating; ``--small``:
  30 % zero, the rest log-uniform from 10 mV to 30 V with either sign;
- loads: no extra mass (40 %), 0-20 g at each end (30 %), or 1-3 masses of 0-20 g
  anywhere on the strip, ends included (30 %);
- clamp: none (80 %), left, right or both; gravity: the robot's (90 %) or zero.

The certificate is checked apart from the solver's own ``success`` flag: the height
on a grid of 4001 points and at every contact edge >= -HEIGHT_FLOOR, every contact
force and edge force >= -FORCE_FLOOR x the weight scale, and the force and moment
balance errors (recomputed by the result from its forces) <= BALANCE_LIMIT. An
exception other than NoEquilibriumError is a defect: counted as an error, with its
case, and the run goes on. The summary counts the time by cause (zero gravity,
clamps, masses, sub-volt voltages, 8-9 actuators: :func:`by_cause`). ``--dump FILE``
writes index, ms, topologies, Newton iterations (-1: not certified, -2: error) and
the ms of garbage collection inside the solve per case; ``--indices FILE`` re-runs a
list of cases. Times are process CPU time of ``solve`` alone, per solve. Chunks of
CHUNK configurations go to the worker processes (2 by default: the machines have 2
cores).

What to run for the issue's figure: ``--n 100000`` (781 s wall at load 4-6; 236 s quieter, 24 Dec).
Measured, ``--n 2000 --seed 0`` (2 busy cores), CPU ms per solve p50 / p90 / p99 /
max, topologies p99 / max, failures: main at 5bb511c 2.26 / 7.32 / 49.6 / 24455 (the
kernels' load in each chunk's first case; 433 ms the slowest solve), 18 / 105, 1;
with the search changes of round 2 (one record of tried topologies over the cold
starts, flats over junctions cut after JUNCTION_PATIENCE rounds, FALLBACK_FAILURES)
and the load untimed 2.37 / 7.37 / 33.8 / 287, 8 / 81, 1 (#1464). ``--seed 1``:
2.59 / 7.69 / 65.2 / 1768, 23 / 96, 0 on main; 2.53 / 7.55 / 31.1 / 195, 8 / 85, 0
(with FALLBACK_FAILURES = 2). The targets (p99 <= 5 ms, max <= 50 ms, no failure)
are not met: the tail is the least-squares fallback (~20-80 ms a call; 71 % of the
CPU time of the 25 slowest solves at seed 0) and chains of touch points.

Measured, ``--n 20000 --seed 0 --workers 2`` (2 cores at load 6-7, so absolute times
are inflated), failures / limit cases / violations, CPU ms p50 / p90 / p99 / max,
solves over 50 ms: main at 719b6d6 1 / 15 / 0, 3.25 / 6.17 / 18.9 / 292, 30; with a
payload pinning its bump's edge (_repair.bump_reach) 1 / 5 / 0, 3.15 / 5.91 / 18.1 /
344, 20; with near-copy cycles cut too (_search.NEAR_DECIMALS) 1 / 4 / 0, 3.17 /
6.02 / 18.0 / 343, 19 (topologies p99 8 -> 7; solves of 48 topologies or more 24 ->
9). The failure is #8008 (clamped both ends); the max is #8041 (169 topologies, a
limit case whose exact solution LimitCase.exact_start finds in one Newton solve).

By cause, ``--n 2000 --seed 0`` on main at dfc5122 (CPU share, p99 ms, of the slowest
1 %): zero gravity 16 %, 39.9 ms, 12 of 20 (the rest position's ~95 Brent steps
through PPoly calls); 8-9 actuators 24 %, 36.4 ms, 8; sub-volt voltages 66 %, 30 ms,
18. With the rest position in Python floats (_rest._FreeShape) and the near-copy keys
telling an edge on an end from one off it (_search): zero gravity 4.8 %, 3.6 ms, 0
of 20; p50 / p90 / p99 / max 2.51 / 5.18 / 10.8 / 46.8 ms, 0 failures, 0 violations.
Interleaved against main (bench/stress_compare.py, 2 rounds): median 0.81, p99 0.48
(8.6 against 17.8 ms), max 0.83, total 0.82. What is left of the tail: searches whose
first Newton solves fail from the QP's flats (NoConvergence, the least-squares
fallback ~3 ms each: #1468) and chains of touch points (#441: 44 topologies).
"""

from __future__ import annotations

import argparse
import functools
import gc
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from piezocrawl import NoEquilibriumError, load_robot, solve

HEIGHT_FLOOR = 1e-12
"""m, absolute: a height below -HEIGHT_FLOOR is a penetration (a picometre, far above
the quartics' round-off of ~1e-16 m and far below anything physical)."""

FORCE_FLOOR = 1e-9
"""Relative to the weight (or, clamped without gravity, to 1 N): a contact force below
-FORCE_FLOOR of it is a pull."""

BALANCE_LIMIT = 1e-9
"""The force and moment balance errors of a certified solution (relative, as the
result defines them) may not exceed this."""

CHUNK = 200
"""Configurations per task sent to a worker."""

WORST = 8
"""How many of the slowest cases are printed to reproduce."""

ROBOTS_KEPT = 64
"""Robots kept between configurations. Unbounded (before 2026-12-24), a worker kept
all (17,000 by #80747 of a 10^5 run): a full collection took 0.6 s instead of 0.1, and
the 683, 552, 344, 240 ms of #80747, #42652, #33039, #18378 were such collections."""


@functools.lru_cache(maxsize=ROBOTS_KEPT)
def _robot(preset: str, segments: tuple | None):
    base = load_robot(preset)
    return base if segments is None else base.with_segments(list(segments))


@functools.cache
def _ratings(preset: str, segments: tuple | None) -> tuple:
    # (voltage minima, maxima, length), kept (the summary redraws every configuration):
    # tuples of floats, which the collector does not track
    robot = _robot(preset, segments)
    types = [robot.actuator_type(k) for k in range(robot.n_actuators)]
    return (tuple(t.voltage_min for t in types), tuple(t.voltage_max for t in types),
            float(robot.total_length))


def configuration(seed: int, index: int, small: bool) -> dict:
    """The keyword arguments of solve for configuration ``index`` (module docstring)."""
    rng = np.random.default_rng([seed, index])
    preset = ("paper", "datasheet")[int(rng.integers(2))]
    segments = None
    if rng.random() >= 0.4:
        segments = tuple(int(k) for k in rng.integers(0, 5, int(rng.integers(3, 10))))
    lo, hi, length = _ratings(preset, segments)
    lo, hi, n = np.array(lo), np.array(hi), len(lo)
    sub_volt = rng.choice([-1.0, 1.0], n) * 10 ** rng.uniform(-2, np.log10(30), n)
    if small:
        v = np.where(rng.random(n) < 0.3, 0.0, sub_volt)
    else:
        kind = rng.random(n)
        full = lo + (hi - lo) * rng.random(n)
        v = np.where(kind < 0.25, 0.0, np.where(kind < 0.5, sub_volt, full))
    v = np.clip(v, lo, hi)
    half = length / 2
    load = rng.random()
    if load < 0.4:
        masses = []
    elif load < 0.7:
        masses = [(-half, 0.02 * rng.random()), (half, 0.02 * rng.random())]
    else:
        pos = rng.uniform(-half, half, int(rng.integers(1, 4)))
        pos[rng.random(pos.size) < 0.2] = half  # a mass exactly at an end now and then
        masses = [(float(p), 0.02 * rng.random()) for p in pos]
    clamp = None
    if rng.random() < 0.2:
        clamp = ("left", "right", "both")[int(rng.integers(3))]
    g = 0.0 if rng.random() < 0.1 else None
    return dict(
        preset=preset,
        segments=segments,
        voltages=[float(x) for x in v],
        masses=masses,
        clamp=clamp,
        g=g,
    )


def reproduce_line(cfg: dict) -> str:
    """The line of Python that repeats one solve."""
    robot = f'load_robot("{cfg["preset"]}")'
    if cfg["segments"] is not None:
        robot += f".with_segments({list(cfg['segments'])})"
    # every digit (repr): the search can take another path for the sixth digit
    v = "[" + ", ".join(repr(x) for x in cfg["voltages"]) + "]"
    m = "[" + ", ".join(f"({p!r}, {w!r})" for p, w in cfg["masses"]) + "]"
    return f"solve({robot}, {v}, masses={m}, clamp={cfg['clamp']!r}, g={cfg['g']!r})"


def violations(eq) -> list[str]:
    """The parts of the certificate a solved equilibrium breaks (module docstring)."""
    out = []
    x = np.concatenate([eq.grid(4001), [c.x_start for c in eq.contacts]])
    x = np.concatenate([x, [c.x_end for c in eq.contacts]])
    low = float(np.min(eq.height(x)))
    if low < -HEIGHT_FLOOR:
        out.append(f"height {low:.3g} m")
    scale = eq.weight if eq.weight > 0 else 1.0
    forces = [c.force for c in eq.contacts] + [f for c in eq.contacts for f in c.edge_forces]
    if forces and min(forces) < -FORCE_FLOOR * scale:
        out.append(f"force {min(forces):.3g} N")
    if max(eq.force_balance_error, eq.moment_balance_error) > BALANCE_LIMIT:
        out.append(f"balance {eq.force_balance_error:.2e}/{eq.moment_balance_error:.2e}")
    return out


_FIRST_CALL: list[tuple] = []  # this process's warm-up: (s, ms, ms), first_call()
_GC = [0.0, 0, 0.0, 0.0]  # CPU s in collections, full ones, the longest full one (s), start


def _gc_timer(phase: str, info: dict) -> None:
    # gc.callbacks: the CPU time of every collection, full (generation 2) ones counted
    if phase == "start":
        _GC[3] = time.process_time()
        return
    dt = time.process_time() - _GC[3]
    _GC[0] += dt
    if info["generation"] == 2:
        _GC[1] += 1
        _GC[2] = max(_GC[2], dt)


def _full_collection_ms() -> float:
    t0 = time.process_time()
    gc.collect()
    return (time.process_time() - t0) * 1e3


def first_call(freeze: bool = True) -> tuple:
    """The warm-up of a process, once, untimed: (CPU seconds of its two solves, ms of a
    full garbage collection after them, ms of one after ``gc.freeze()`` if ``freeze``).

    The two solves (the paper robot; a sub-volt strip that needs the least-squares
    fallback) load the compiled kernels (numba's disk cache, or the compile when cold),
    which were counted in the chunk's first solve before (0.34 s, 24 s cold). They load
    every path the stress set takes: over 32,000 solves of seed 0 after them (a worker's
    share of chunks up to #80747) no compiled kernel gained a signature and no module
    was imported (2026-12-24, numba 0.68, checked per solve); 0.45-0.55 s, 40 s cold.

    A full collection scans the process's ~170,000 objects (numba, scipy, the kernels):
    0.1 s of whichever solve it falls in. ``gc.freeze()`` takes them out of its scans;
    the collections inside timed solves are reported apart (:func:`run_chunk`)."""
    if not _FIRST_CALL:
        t0 = time.process_time()
        solve(_robot("paper", None), [150.0, 0.0, -30.0, 0.0, 150.0])
        # a sub-volt strip whose search runs the least-squares fallback, which has
        # kernels of its own: with numba's cache cold (a new checkout) their compile
        # was counted as the 2.5 s of configuration #2 at seed 0
        solve(_robot("datasheet", (1, 3, 4)), [-0.137026796868, -0.0257922000811, -0.20429684671])
        seconds = time.process_time() - t0
        full = _full_collection_ms()
        if freeze:
            gc.freeze()
        _FIRST_CALL.append((seconds, full, _full_collection_ms() if freeze else full))
        gc.callbacks.append(_gc_timer)
    return _FIRST_CALL[0]


def run_chunk(seed: int, start: int, stop: int, small: bool, freeze: bool = True) -> list[tuple]:
    """(index, seconds, topologies, newton iterations, failure or '', violations,
    seconds of garbage collection inside the solve, full collections inside it) per
    configuration of one chunk, after :func:`first_call`."""
    first_call(freeze)
    rows = []
    for i in range(start, stop):
        cfg = configuration(seed, i, small)
        robot = _robot(cfg["preset"], cfg["segments"])
        gc0, full0 = _GC[0], _GC[1]
        t0 = time.process_time()
        try:
            eq = solve(robot, cfg["voltages"], masses=cfg["masses"], clamp=cfg["clamp"], g=cfg["g"])
        except NoEquilibriumError as exc:
            dt = time.process_time() - t0
            rows.append((i, dt, -1, -1, str(exc)[:160], [], _GC[0] - gc0, _GC[1] - full0))
            continue
        except Exception as exc:  # a defect, not a failure to certify: count it apart
            dt = time.process_time() - t0
            rows.append((i, dt, -2, -2, f"ERROR {exc!r}"[:160], [], _GC[0] - gc0, _GC[1] - full0))
            continue
        dt = time.process_time() - t0
        collected = (_GC[0] - gc0, _GC[1] - full0)
        # a certified limit case (piezocrawl._limit) is a success; it is counted apart
        limit = "limit" if "limit case:" in eq.message else ""
        rows.append((i, dt, eq.topologies_tried, eq.iterations, limit, violations(eq), *collected))
    return rows


def causes(cfg: dict) -> list[str]:
    """The labels of a configuration :func:`by_cause` counts it under (several may apply)."""
    labels = []
    if cfg["g"] == 0.0:
        labels.append("zero gravity" + (", clamped" if cfg["clamp"] else ""))
    elif cfg["clamp"]:
        labels.append("clamped")
    if cfg["masses"]:
        labels.append("masses")
    if any(0.0 < abs(v) < 1.0 for v in cfg["voltages"]):
        labels.append("a sub-volt voltage")
    if len(cfg["voltages"]) >= 8:
        labels.append("8-9 actuators")
    return labels or ["none of these"]


def by_cause(rows: list[tuple], seed: int, small: bool) -> None:
    """Per cause (:func:`causes`): configurations, share of all CPU time, p50 / p99 / max
    ms, how many of the slowest 1 % it has, topologies and Newton iterations per solve."""
    ms = np.array([r[1] for r in rows]) * 1e3
    slow = ms >= np.percentile(ms, 99)
    labels = [causes(configuration(seed, r[0], small)) for r in rows]
    print("by cause: n, CPU share, ms p50 / p99 / max, of the slowest 1 %, topologies, "
          "Newton iterations (mean, certified ones)")
    for cause in sorted({c for ls in labels for c in ls}):
        sel = np.array([cause in ls for ls in labels])
        ok = [r for r, on in zip(rows, sel, strict=True) if on and r[2] >= 0]
        q = np.percentile(ms[sel], [50, 99, 100])
        tops = np.mean([r[2] for r in ok]) if ok else float("nan")
        nits = np.mean([r[3] for r in ok]) if ok else float("nan")
        print(f"  {cause:22s} {int(sel.sum()):6d} {ms[sel].sum() / ms.sum():6.1%}  "
              f"{q[0]:.3g} / {q[1]:.3g} / {q[2]:.3g}  {int((sel & slow).sum()):4d}  "
              f"{tops:.2f}  {nits:.1f}")


def _quantiles(values) -> str:
    q = np.percentile(values, [50, 90, 99, 100])
    return " / ".join(f"{v:.3g}" for v in q)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--small", action="store_true")
    parser.add_argument("--only", type=int, default=None, help="re-run one configuration")
    parser.add_argument("--indices", default=None, help="a file of indices to run alone")
    parser.add_argument("--dump", default=None, help="write index,ms,topologies,newton,gc ms")
    parser.add_argument("--no-freeze", action="store_true",
                        help="leave the warm-up's objects in the collector's scans")
    args = parser.parse_args()
    freeze = not args.no_freeze
    if args.only is not None:
        cfg = configuration(args.seed, args.only, args.small)
        print(reproduce_line(cfg))
        print(run_chunk(args.seed, args.only, args.only + 1, args.small, freeze))
        return
    bounds = [(a, min(a + CHUNK, args.n)) for a in range(0, args.n, CHUNK)]
    if args.indices:
        bounds = [(int(i), int(i) + 1) for i in open(args.indices).read().split()]
    t0 = time.perf_counter()
    rows: list[tuple] = []
    if args.workers <= 1:
        for a, b in bounds:
            rows += run_chunk(args.seed, a, b, args.small, freeze)
        firsts = [first_call(freeze)]
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            futures = [
                pool.submit(run_chunk, args.seed, a, b, args.small, freeze) for a, b in bounds
            ]
            for f in futures:
                rows += f.result()
            firsts = [pool.submit(first_call, freeze).result() for _ in range(args.workers)]
    wall = time.perf_counter() - t0
    if args.dump:
        with open(args.dump, "w") as out:
            out.writelines(
                f"{r[0]},{r[1] * 1e3:.3f},{r[2]},{r[3]},{r[6] * 1e3:.3f}\n" for r in rows
            )
    failed = [r for r in rows if r[4] and r[2] == -1]
    errors = [r for r in rows if r[2] == -2]
    broken = [r for r in rows if r[5]]
    ok = [r for r in rows if r[2] >= 0]
    times_ms = np.array([r[1] for r in rows]) * 1e3
    print(
        f"{len(rows)} configurations ({'--small' if args.small else 'mixed'}, seed "
        f"{args.seed}) in {wall:.1f} s wall on {args.workers} worker(s)"
    )
    print(
        f"first call per process (kernels loaded, untimed above), s: "
        f"{max(f[0] for f in firsts):.3g}; a full garbage collection after it "
        f"{max(f[1] for f in firsts):.3g} ms, "
        + (f"{max(f[2] for f in firsts):.3g} ms after gc.freeze()" if freeze else "not frozen")
    )
    in_solves = [r for r in rows if r[7]]
    print(
        f"garbage collection inside the timed solves: {sum(r[6] for r in rows) * 1e3:.3g} ms "
        f"in all; {sum(r[7] for r in rows)} full collections, in {len(in_solves)} solves, "
        f"the longest such solve's collections "
        f"{max((r[6] for r in in_solves), default=0.0) * 1e3:.3g} ms"
    )
    print(f"failures (NoEquilibriumError): {len(failed)}")
    print(f"errors (any other exception, a defect): {len(errors)}")
    print(f"certificate violations among the solved: {len(broken)}")
    limits = [r for r in rows if r[4] == "limit"]
    print(f"certified as a limit case (junction bumps below 1 nm dropped): {len(limits)}")
    print(f"CPU time per solve, ms, p50 / p90 / p99 / max: {_quantiles(times_ms)}")
    print(f"  mean {times_ms.mean():.3g} ms")
    if ok:
        print(f"topologies per solve, p50 / p90 / p99 / max: {_quantiles([r[2] for r in ok])}")
        print(
            f"Newton iterations per solve, p50 / p90 / p99 / max: {_quantiles([r[3] for r in ok])}"
        )
    for label, group in (
        ("error", [(r[0], r[4]) for r in errors]),
        ("failed", [(r[0], r[4]) for r in failed]),
        ("violates", [(r[0], r[5]) for r in broken]),
        ("limit case", [(r[0], "certified limit") for r in limits]),
    ):
        for i, why in group[:20]:
            line = reproduce_line(configuration(args.seed, i, args.small))
            print(f"  {label} #{i}: {why}\n    {line}")
    by_cause(rows, args.seed, args.small)
    print(f"slowest {WORST} (ms, topologies):")
    for r in sorted(rows, key=lambda r: -r[1])[:WORST]:
        line = reproduce_line(configuration(args.seed, r[0], args.small))
        print(f"  #{r[0]}: {r[1] * 1e3:.1f} ms ({r[6] * 1e3:.2g} ms of it garbage collection), "
              f"{r[2]} topologies\n    {line}")


if __name__ == "__main__":
    main()
