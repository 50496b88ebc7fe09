"""Which hypothesis explains the experiment? (issue #11 item 5): the table and the verdict.

The predictions of :mod:`.hypotheses` against the measured bands of
:data:`~.paper_numbers.MEASUREMENTS`: :func:`table` says for every (preset,
idealisation, parameter value) which measurements fall within their bands, and
:func:`verdict` which idealisation that table favours and how strongly. Only the
measurements whose ``kind`` is ``"experiment"`` score (:data:`SCORED`); the paper's
model numbers are shown beside them. Everything here is counting: no verdict is
written by hand, and nothing is fitted.

How the verdict is counted: an idealisation's *support* is the largest number of
scored measurements that one of its (preset, parameter) combinations puts within
their bands at once. The favoured idealisation has the largest support; the strength
is its margin over the next one (0: the table does not separate them, 1: weakly,
2 or more: strongly). A parametric idealisation has more chances than a fixed one, so
the verdict also says at how many of its combinations the support is reached.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .hypotheses import Prediction, idealisation
from .paper_numbers import MEASUREMENTS

SCORED = tuple(k for k, m in MEASUREMENTS.items() if m.kind == "experiment")
"""The measurements that score (asymmetry without masses, forward, backward)."""
SHOWN = tuple(MEASUREMENTS)
"""Every quantity of :data:`MEASUREMENTS`, scored or not, as the table shows them."""
STRENGTHS = {0: "not separated", 1: "weakly"}
"""Margin of support over the next idealisation -> strength (2 and more: strongly)."""


def parameter_text(key: str, value) -> str:
    """The parameter value as the tables print it ('' where there is none)."""
    if value is None:
        return ""
    i = idealisation(key)
    return f"{value:.0e} {i.unit}" if i.log else f"{value:+g} {i.unit}"


def table(predictions: tuple[Prediction, ...]) -> list[dict]:
    """One row per prediction: the predicted quantities (SI, the asymmetry as a
    fraction), which fall within their bands (``within``: scored ones only), the
    count, the steepest slope climbed and any failed solves."""
    rows = []
    for p in predictions:
        values = {k: p.quantity(k) for k in SHOWN}
        within = {k: MEASUREMENTS[k].holds(values[k]) for k in SCORED}
        rows.append(
            {
                "preset": p.preset,
                "idealisation": p.idealisation,
                "label": idealisation(p.idealisation).label,
                "parameter": p.value,
                "parameter_text": parameter_text(p.idealisation, p.value),
                "values": {k: (None if math.isnan(v) else v) for k, v in values.items()},
                "within": within,
                "count": sum(within.values()),
                "steepest_climbed_deg": p.steepest_climbed,
                "climb": [[s, None if math.isnan(m) else m] for s, m in p.climb],
                "readings": [
                    {
                        "v_set": x.v_set,
                        "end_mass_kg": x.end_mass,
                        "v1_V": x.v1,
                        "forces_N": list(x.forces),
                        "asymmetry": None if math.isnan(x.asymmetry) else x.asymmetry,
                    }
                    for x in p.readings
                ],
                "failures": list(p.failures),
            }
        )
    return rows


@dataclass(frozen=True)
class Support:
    """How far one idealisation's predictions reach the measured bands."""

    idealisation: str
    label: str
    support: int
    """Most scored measurements within their bands at one combination."""
    at: tuple[tuple[str, str], ...]
    """The (preset, parameter text) combinations that reach it."""
    combinations: int
    all_within: int
    """Combinations with every scored measurement within its band."""
    at_edge: bool
    """Whether a combination reaching the support sits at an end of the parameter's
    range (the band may go on beyond it)."""


def _at_edge(rows: list[dict], best: int) -> bool:
    values = [r["parameter"] for r in rows if r["parameter"] is not None]
    if len(set(values)) < 2:
        return False
    ends = (min(values), max(values))
    return any(r["count"] == best and r["parameter"] in ends for r in rows)


def supports(rows: list[dict]) -> list[Support]:
    """Every idealisation of ``rows``, in the order of their first row."""
    out = []
    for key in dict.fromkeys(r["idealisation"] for r in rows):
        mine = [r for r in rows if r["idealisation"] == key]
        best = max(r["count"] for r in mine)
        out.append(
            Support(
                key,
                mine[0]["label"],
                best,
                tuple((r["preset"], r["parameter_text"]) for r in mine if r["count"] == best),
                len(mine),
                sum(r["count"] == len(SCORED) for r in mine),
                _at_edge(mine, best),
            )
        )
    return out


def _reach(s: Support) -> str:
    where = "; ".join(f"{p}{', ' + t if t else ''}" for p, t in s.at[:4])
    more = f" and {len(s.at) - 4} more" if len(s.at) > 4 else ""
    edge = ", one at an end of its range" if s.at_edge and s.support else ""
    return (
        f"{s.label}: {s.support} of {len(SCORED)} measurements within their bands at best "
        f"({where}{more}; {len(s.at)} of its {s.combinations} combinations{edge})"
    )


def verdict(rows: list[dict]) -> dict:
    """Which idealisation the table favours, and how strongly (see the module)."""
    ranked = sorted(supports(rows), key=lambda s: (-s.support, -s.all_within / s.combinations))
    top = ranked[0]
    runner = ranked[1] if len(ranked) > 1 else None
    margin = top.support - (runner.support if runner else 0)
    strength = STRENGTHS.get(margin, "strongly")
    details = " ".join(_reach(s) + "." for s in ranked)
    favoured = None
    if top.support == 0:
        headline = "No idealisation puts any measurement within its band: the table favours none."
    elif runner is not None and margin == 0:
        tied = [s.label for s in ranked if s.support == top.support]
        headline = (
            f"The table does not separate {', '.join(tied)}: each reaches {top.support} of "
            f"{len(SCORED)} measurements at best."
        )
    else:
        headline = (
            f"The evidence favours {top.label}, {strength} (a margin of {margin} of "
            f"{len(SCORED)} measurements over the next)."
        )
        favoured = top.idealisation
    return {
        "favoured": favoured,
        "strength": strength if favoured else None,
        "margin": margin,
        "supports": [
            {
                "idealisation": s.idealisation,
                "support": s.support,
                "at": [list(a) for a in s.at],
                "combinations": s.combinations,
                "all_within": s.all_within,
                "at_edge": s.at_edge,
            }
            for s in ranked
        ],
        "headline": headline,
        "text": f"{headline} {details}",
    }


def _idealisation_info(i) -> dict:
    return {
        "key": i.key,
        "label": i.label,
        "parameter": i.parameter,
        "unit": i.unit,
        "log": i.log,
        "why": i.why,
    }


def section(level: str = "coarse", idealisations=None) -> dict:
    """The report's hypotheses section as data (what report.json holds under
    ``hypotheses``): the presets, idealisations and their ranges, the measurements
    with their bands and provenance, the table, the verdict and the incline note.
    ``idealisations``: a subset to run (default: all of :data:`.hypotheses.IDEALISATIONS`)."""
    from .hypotheses import (
        HYPOTHESIS_PRESETS,
        IDEALISATIONS,
        SLOPES_DEG,
        V1_SWEEP,
        predictions,
    )
    from .paper_numbers import INCLINE_NOTE

    idealisations = IDEALISATIONS if idealisations is None else tuple(idealisations)
    rows = table(predictions(level, idealisations))
    return {
        "level": level,
        "presets": list(HYPOTHESIS_PRESETS),
        "idealisations": [
            dict(_idealisation_info(i), values=list(i.values[level])) for i in idealisations
        ],
        "v1_V": list(V1_SWEEP[level]),
        "slopes_deg": list(SLOPES_DEG[level]),
        "measurements": [
            {
                "key": m.key,
                "what": m.what,
                "value": m.value,
                "unit": m.unit,
                "band": m.band,
                "low": m.low,
                "high": m.high,
                "band_source": m.band_source,
                "kind": m.kind,
                "scored": m.key in SCORED,
                "cites": m.cites,
                "quote": m.quote,
            }
            for m in MEASUREMENTS.values()
        ],
        "rows": rows,
        "verdict": verdict(rows),
        "incline_note": INCLINE_NOTE,
    }
