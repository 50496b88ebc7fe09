"""The hypotheses section of the report (issue #11 item 5), as Markdown and HTML.

Rendering only: the section's data (:func:`.evidence.section`) becomes a list of
blocks (headings, paragraphs, tables), written out by :func:`markdown` and
:func:`html`, so both files say the same; nothing here computes.
"""

from __future__ import annotations

import html as _html
import math

from .figures_common import mm

HEADING = "Which hypothesis explains the experiment?"


def _percent(value) -> str:
    if value is None:
        return "failed"
    return "inf" if math.isinf(value) else f"{value * 100:.1f} %"


def _motion(value) -> str:
    return "failed" if value is None else f"{mm(value, 3)} mm"


def _mark(row: dict, key: str) -> str:
    return " (in band)" if row["within"].get(key) else ""


def _measured(m: dict, key: str = "value") -> str:
    if m["unit"] == "m":
        return f"{mm(m[key], 2)} mm"
    return f"{m[key] * 100:.0f} %"


def _forces(reading: dict | None) -> str:
    if reading is None or not reading["forces_N"]:
        return "failed"
    return " / ".join(f"{f * 1e3:.1f}" for f in reading["forces_N"])


def _steepest(row: dict) -> str:
    s = row["steepest_climbed_deg"]
    if s is None:
        return "failed"
    return "none" if s == 0 else f"{s:g} deg"


def _reading(row: dict, v_set: str, end_mass: float, v1: float) -> dict | None:
    return next(
        (
            x
            for x in row["readings"]
            if (x["v_set"], x["v1_V"]) == (v_set, v1) and math.isclose(x["end_mass_kg"], end_mass)
        ),
        None,
    )


def blocks(section: dict) -> list[tuple]:
    """The section as ("h2"|"h3", text), ("p", text) and ("table", header, rows)."""
    v = section["verdict"]
    out: list[tuple] = [
        ("h2", HEADING),
        (
            "p",
            "For each preset (" + ", ".join(section["presets"]) + ") and each idealisation, "
            "the held-out measurements predicted side by side; no parameter is fitted to "
            "them: each idealisation's range is fixed beforehand, with its reason below. "
            "The five scales: on the force rig its platform forces; on any other ground "
            "each scale reads the ground force on its actuator's 10 cm (its platform "
            "widened to the middle of the 1 cm gaps, where the rigid ground's right-hand "
            "contact sits). Asymmetry: (left - right) / right, the middle scale counting "
            "half on each side, the largest over V1 = "
            + ", ".join(f"{x:g}" for x in section["v1_V"])
            + " V and Fig. 17's two voltage sets (V5 = 0). Motion: the paper's gaits "
            "with Coulomb friction on the exact contact forces (mu = 0.3). Grid: "
            f"'{section['level']}'. Residual curvature 0 is the rigid flat ground. "
            "On the compliant ground the contacts are pressed stretches whose friction "
            "the gait treats as flat regions: its motion rows are not yet validated "
            "against an independent computation (forward and backward can differ in "
            "sign there), so read them as unverified.",
        ),
        ("h3", "Verdict (counted from the table)"),
        ("p", v["text"]),
        ("h3", "Idealisations and their ranges"),
        (
            "table",
            ["idealisation", "parameter", "values", "why this range"],
            [
                [
                    i["label"],
                    f"{i['parameter']} ({i['unit']})" if i["parameter"] else "",
                    ", ".join(f"{x:g}" for x in i["values"]) if i["parameter"] else "",
                    i["why"],
                ]
                for i in section["idealisations"]
            ],
        ),
        ("h3", "The measurements (held out, never fitted)"),
        (
            "table",
            ["quantity", "paper", "band", "kind", "where", "band from", "the paper's words"],
            [
                [
                    m["what"],
                    _measured(m),
                    f"{_measured(m, 'low')} .. {_measured(m, 'high')}",
                    m["kind"] + ("" if m["scored"] else " (shown, not scored)"),
                    m["cites"],
                    m["band_source"],
                    m["quote"],
                ]
                for m in section["measurements"]
            ],
        ),
        ("p", section["incline_note"]),
        ("h3", "Predictions: which combinations fall within the bands"),
        (
            "table",
            [
                "preset",
                "idealisation",
                "parameter",
                "asymmetry, no masses",
                "asymmetry, 5 g",
                "forward",
                "backward",
                "within bands",
                "steepest slope climbed (of "
                + ", ".join(f"{x:g}" for x in section["slopes_deg"])
                + " deg)",
            ],
            [
                [
                    r["preset"],
                    r["label"],
                    r["parameter_text"],
                    _percent(r["values"]["asymmetry"]) + _mark(r, "asymmetry"),
                    _percent(r["values"]["asymmetry_5g"]),
                    _motion(r["values"]["forward"]) + _mark(r, "forward"),
                    _motion(r["values"]["backward"]) + _mark(r, "backward"),
                    f"{r['count']} of {len(r['within'])}",
                    _steepest(r),
                ]
                for r in section["rows"]
            ],
        ),
    ]
    v1 = max(section["v1_V"])
    cases = [(v_set, mass) for mass in (0.0, 0.005) for v_set in ("i", "ii")]
    out += [
        ("h3", f"What the five scales would read at V1 = {v1:g} V (mN, actuators #1 to #5)"),
        (
            "table",
            ["preset", "idealisation", "parameter"]
            + [f"set ({v_set}){', 5 g at each end' if mass else ''}" for v_set, mass in cases],
            [
                [r["preset"], r["label"], r["parameter_text"]]
                + [_forces(_reading(r, v_set, mass, v1)) for v_set, mass in cases]
                for r in section["rows"]
            ],
        ),
    ]
    failed = [r for r in section["rows"] if r["failures"]]
    if failed:
        out.append(
            (
                "p",
                "Failed solves: "
                + "; ".join(
                    f"{r['preset']}, {r['label']} {r['parameter_text']}: "
                    + ", ".join(r["failures"])
                    for r in failed
                ),
            )
        )
    return out


def _md_cell(text) -> str:
    return str(text).replace("|", "\\|")


def markdown(section: dict) -> str:
    lines: list[str] = []
    for block in blocks(section):
        kind = block[0]
        if kind in ("h2", "h3"):
            lines += [f"{'#' * int(kind[1])} {block[1]}", ""]
        elif kind == "p":
            lines += [block[1], ""]
        else:
            _, header, rows = block
            lines.append("| " + " | ".join(header) + " |")
            lines.append("|" + "---|" * len(header))
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
            lines.append("")
    return "\n".join(lines) + "\n"


def html(section: dict) -> str:
    e = _html.escape
    parts = []
    for block in blocks(section):
        kind = block[0]
        if kind in ("h2", "h3"):
            parts.append(f"<{kind}>{e(block[1])}</{kind}>")
        elif kind == "p":
            parts.append(f"<p>{e(block[1])}</p>")
        else:
            _, header, rows = block
            parts.append(
                "<table><tr>"
                + "".join(f"<th>{e(h)}</th>" for h in header)
                + "</tr>"
                + "".join(
                    "<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in row) + "</tr>" for row in rows
                )
                + "</table>"
            )
    return "\n".join(parts)
