"""The hypotheses section of ``reproduce`` (issue #11 item 5): predictions, the evidence
table and verdict, the report's section and figures.

Expected values come from elsewhere: the mirror symmetry of the robot and the gaits,
force balance (the scales read the whole weight off the rig), the rigid flat ground
as residual curvature's zero, hand-made tables for the counting rules, and the
paper's own words for the measurements."""

import json
import math

import pytest

from piezocrawl import load_robot
from piezocrawl.reproduce import evidence, report_hypotheses
from piezocrawl.reproduce import hypotheses as h
from piezocrawl.reproduce.paper_numbers import MEASUREMENTS
from piezocrawl.solver import solve


@pytest.fixture(scope="module")
def quick():
    return evidence.section("quick", idealisations=(h.RIGID_FLAT, h.RESIDUAL_CURVATURE))


# ------------------------------------------------------------------ the measurements
def test_measurements_quote_the_paper_and_say_what_they_are():
    """The numbers and their kinds as the paper's text gives them (Sec. IV-B, Sec. V,
    Fig. 19(c)'s 0.2 mm error): 30 % measured (with the model said to match), 70 % the
    model's (restated in Sec. VI beside the seesaw's 14 % example), 0.78 and 0.66 mm
    measured."""
    m = MEASUREMENTS
    assert (m["asymmetry"].value, m["asymmetry"].kind) == (0.30, "experiment")
    assert (m["asymmetry_5g"].value, m["asymmetry_5g"].kind) == (0.70, "model")
    assert (m["forward"].value, m["backward"].value) == (0.78e-3, 0.66e-3)
    assert m["forward"].band == m["backward"].band == 0.2e-3
    assert "as much as 30%" in m["asymmetry"].quote
    assert evidence.SCORED == ("asymmetry", "forward", "backward")
    for x in m.values():
        assert x.cites and x.band_source and x.band > 0


def test_band_edges_and_nan():
    m = MEASUREMENTS["forward"]
    assert m.holds(0.58e-3 + 1e-12) and m.holds(0.98e-3 - 1e-12)
    assert not m.holds(0.57e-3) and not m.holds(math.nan)


# ------------------------------------------------------------------ the predictions
def test_asymmetry_of_five_readings():
    """left = 1 + 1 + 2/2 = 3, right = 1 + 0.5 + 2/2 = 2.5: (3 - 2.5)/2.5 = 0.2."""
    assert h.left_right_asymmetry([1.0, 1.0, 2.0, 1.0, 0.5]) == pytest.approx(0.2)
    assert h.left_right_asymmetry([1.0, 0.0, 0.0, 0.0, 0.0]) == math.inf


def test_scale_cells_are_the_actuators():
    """Five 9 cm platforms centred under 10 cm actuators: the gaps' middles are the
    junctions at -150, -50, 50, 150 mm."""
    robot = load_robot("paper")
    cells = h.scale_cells(robot, h.platform_edges(robot))
    assert cells == pytest.approx([-0.25, -0.15, -0.05, 0.05, 0.15, 0.25], abs=1e-15)


@pytest.mark.parametrize("preset", h.HYPOTHESIS_PRESETS)
def test_scales_read_the_whole_weight_and_a_symmetric_state_reads_symmetric(preset):
    """Off the rig the five cells cover the strip: their readings add up to the weight
    (force balance). With V1 = V5 = 0 the robot and its voltages are mirror symmetric,
    so the asymmetry is 0."""
    robot = load_robot(preset)
    edges = h.platform_edges(robot)
    r = h._reading(robot, None, edges, "i", 0.0, 0.0)
    weight = solve(robot, h.voltages(robot, "i", 0.0), allow_out_of_rating=True).weight
    assert sum(r.forces) == pytest.approx(weight, rel=1e-9)
    assert r.asymmetry == pytest.approx(0.0, abs=1e-9)
    assert r.forces[0] == pytest.approx(r.forces[4], rel=1e-9, abs=1e-12)


def test_rigid_flat_is_residual_curvature_zero_and_gaits_mirror(quick):
    """Residual curvature 0 is the rigid flat ground (the section reuses its row): a robot
    given zero residual curvature explicitly reads and walks the same. The backward gait
    is the forward one mirrored on a symmetric robot, so both move alike in their own
    directions, to the gaits' substep tolerance (0.5 um per cycle each: the mirrored
    ramps are refined independently)."""
    rows = {(r["preset"], r["idealisation"], r["parameter"]): r for r in quick["rows"]}
    robot = load_robot("paper")
    zero = robot.with_residual_curvature([0.0] * len(robot.segments))
    flat = rows["paper", "rigid_flat", None]
    reading = h._reading(zero, None, h.platform_edges(zero), "i", 0.0, 300.0)
    same = next(
        x for x in flat["readings"] if (x["v_set"], x["end_mass_kg"], x["v1_V"]) == ("i", 0, 300)
    )
    assert reading.forces == pytest.approx(same["forces_N"], abs=1e-12)
    assert h._gait(zero, None, "forward") == pytest.approx(flat["values"]["forward"], abs=1e-12)
    assert rows["paper", "residual_curvature", 0.0]["values"] == flat["values"]
    for preset in h.HYPOTHESIS_PRESETS:
        for r in (rows[preset, "rigid_flat", None], rows[preset, "residual_curvature", -0.5]):
            assert r["values"]["forward"] == pytest.approx(r["values"]["backward"], abs=1e-6)


def test_the_ranges_are_fixed_and_nested():
    """The grids are stated beforehand and each level refines the one below (a coarse
    point is also a full one), so a finer run cannot move the band hits elsewhere."""
    for i in h.IDEALISATIONS:
        quick, coarse, full = (set(i.values[level]) for level in h.LEVELS)
        assert quick <= coarse <= full and i.why
    for grid in (h.V1_SWEEP, h.SLOPES_DEG):
        assert set(grid["quick"]) <= set(grid["coarse"]) <= set(grid["full"])


# ------------------------------------------------------------------ the counting
def _row(key, preset, value, hits):
    within = dict(zip(evidence.SCORED, hits, strict=True))
    return {"idealisation": key, "label": key, "preset": preset, "parameter": value,
            "parameter_text": "" if value is None else str(value),
            "within": within, "count": sum(hits)}  # fmt: skip


def test_verdict_counts_support_and_margin():
    rows = [
        _row("a", "p", None, (False, False, False)),
        _row("b", "p", -1.0, (True, True, True)),
        _row("b", "p", 0.0, (True, False, False)),
        _row("b", "p", 1.0, (False, False, False)),
    ]
    v = evidence.verdict(rows)
    assert (v["favoured"], v["strength"], v["margin"]) == ("b", "strongly", 3)
    assert v["supports"][0]["at_edge"] and v["supports"][0]["all_within"] == 1
    assert "1 of its 3 combinations, one at an end of its range" in v["text"]
    rows[0] = _row("a", "p", None, (True, True, False))
    v = evidence.verdict(rows)
    assert (v["favoured"], v["strength"]) == ("b", "weakly")
    rows[1] = _row("b", "p", -1.0, (True, True, False))
    v = evidence.verdict(rows)
    assert v["favoured"] is None and "does not separate" in v["headline"]
    none = evidence.verdict([_row("a", "p", None, (False,) * 3)])
    assert none["favoured"] is None and "favours none" in none["headline"]


def test_section_table_follows_the_bands(quick):
    """Every 'within' mark is the band test of the row's value, recomputed here."""
    for r in quick["rows"]:
        for key in evidence.SCORED:
            v = r["values"][key]
            m = MEASUREMENTS[key]
            assert r["within"][key] == (v is not None and m.low <= v <= m.high)
        assert r["count"] == sum(r["within"].values())
    json.dumps(quick)  # report.json holds it


# ------------------------------------------------------------------ report and figures
def test_report_section_renders_the_table_and_verdict(quick):
    md = report_hypotheses.markdown(quick)
    assert md.startswith("## " + report_hypotheses.HEADING)
    assert quick["verdict"]["text"] in md
    assert "The paper measured no motion on an incline" in md
    n_rows = len(quick["rows"])
    table_rows = [line for line in md.splitlines() if line.startswith("| ") and " of 3 |" in line]
    assert len(table_rows) == n_rows
    md_tables = sum(line.startswith("|---|") for line in md.splitlines())
    assert md_tables == 4 and report_hypotheses.html(quick).count("<table>") == md_tables


def test_figures_draw_from_the_section_alone(quick, tmp_path, monkeypatch):
    """The figures read only the section's data: with the prediction function replaced
    by a trap they still draw."""
    import matplotlib

    matplotlib.use("Agg")
    from piezocrawl.reproduce import figures_hypotheses as fh
    from piezocrawl.reproduce.figures import render, write_png

    def trap(*a, **k):
        raise AssertionError("a figure computed a prediction")

    monkeypatch.setattr(h, "predict", trap)
    for spec in fh.HYPOTHESIS_FIGURES:
        path = tmp_path / spec.file_name
        figure = render(fh.figure_spec(spec, quick), fh.stamp(quick))
        labels = {ax.get_title() for ax in figure.axes}
        assert {"no parameter", "residual curvature"} <= labels
        write_png(figure, path, fh.stamp(quick))
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------------ grounds (at merge)
def test_force_rig_reads_the_platform_forces():
    """On the rig the scales are its platforms: their forces carry the whole weight
    (nothing touches in the gaps) and the mirror-symmetric state reads symmetric."""
    robot = load_robot("paper")
    r, ground = h.FORCE_RIG.make(robot, None)
    reading = h._reading(r, ground, h.platform_edges(r), "i", 0.0, 0.0)
    weight = solve(r, h.voltages(r, "i", 0.0), allow_out_of_rating=True).weight
    assert sum(reading.forces) == pytest.approx(weight, rel=1e-6)
    assert reading.asymmetry == pytest.approx(0.0, abs=1e-6)


def test_stiff_foundation_approaches_the_rigid_ground():
    """As the Winkler modulus grows the readings tend to the rigid flat ground's: at
    1e10 N/m^3 closer than at 1e8."""
    robot = load_robot("paper")
    edges = h.platform_edges(robot)
    rigid = h._reading(robot, None, edges, "i", 0.0, 300.0).forces
    errors = []
    for k in (1e8, 1e10):
        r, ground = h.FOUNDATION.make(robot, k)
        soft = h._reading(r, ground, edges, "i", 0.0, 300.0).forces
        errors.append(max(abs(a - b) for a, b in zip(soft, rigid, strict=True)))
    assert errors[1] < errors[0]
