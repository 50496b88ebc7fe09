"""`piezocrawl reproduce --quick`: files, HTML, and every claim recomputed independently."""

import functools
import json
import math
import re
import tomllib
import warnings
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from piezocrawl import closed_forms as cf
from piezocrawl import load_robot, solve
from piezocrawl.cli import main
from piezocrawl.config import preset_path, robot_from_dict
from piezocrawl.gait import paper_gait, simulate_gait


class _Counter:
    def __init__(self, fn):
        self.fn, self.calls = fn, []

    def __call__(self, *args, **kw):
        self.calls.append(args[:1])
        return self.fn(*args, **kw)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """One quick run, counting the gait simulations and preset loads it makes."""
    from piezocrawl.reproduce import scenarios

    out = tmp_path_factory.mktemp("rep") / "out"
    with pytest.MonkeyPatch.context() as mp:
        gaits = _Counter(scenarios.simulate_gait)
        loads = _Counter(scenarios.load_robot)
        mp.setattr(scenarios, "simulate_gait", gaits)
        mp.setattr(scenarios, "load_robot", loads)
        assert main(["reproduce", "--out", str(out), "--quick", "--no-progress"]) == 0
    data = json.loads((out / "report.json").read_text())
    data["_counts"] = {"gaits": len(gaits.calls), "loads": len(loads.calls)}
    return out, data


def test_every_figure_is_a_valid_png(report):
    out, data = report
    assert len(data["figures"]) >= 14
    for name in data["figures"]:
        raw = (out / name).read_bytes()
        assert raw[:8] == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(out / name)
        assert img.shape[0] > 200 and img.shape[1] > 300


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.stack, self.errors = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag not in ("meta", "img", "br", "link"):
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(tag)
        else:
            self.stack.pop()


def test_html_parses_and_is_self_contained(report):
    out, data = report
    p = _Collect()
    p.feed((out / "report.html").read_text())
    p.close()
    assert not p.errors and not p.stack
    imgs = [a for t, a in p.tags if t == "img"]
    assert len(imgs) == len(data["figures"])
    assert all(a["src"].startswith("data:image/png;base64,") for a in imgs)
    rows = [t for t, _ in p.tags if t == "tr"]
    assert len(rows) >= len(data["claims"]) + len(data["errata"])
    md = (out / "report.md").read_text()
    for name in data["figures"]:
        assert f"({name})" in md


def test_existing_directory_is_not_overwritten(tmp_path, capsys):
    out = tmp_path / "keep"
    out.mkdir()
    (out / "mine.txt").write_text("user data")
    assert main(["reproduce", "--out", str(out), "--quick", "--no-progress"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "user data"
    # --force replaces the report, and still leaves the user's own files alone
    (out / "report.md").write_text("stale")
    (out / "fig07_single_actuator.png").write_text("an earlier version's mislabelled figure")
    assert main(["reproduce", "--out", str(out), "--quick", "--no-progress", "--force"]) == 0
    assert (out / "mine.txt").read_text() == "user data"
    assert (out / "report.md").read_text() != "stale"
    assert not (out / "fig07_single_actuator.png").exists()


# ------------------------------------------------------------------ claims, recomputed
# Each claim's value is recomputed here another way than the claim computes it: a
# closed form written out below (derived in its docstring), a limit case, a symmetry,
# or a similarity the physics guarantees. The preset's numbers are read from the
# preset robot; the paper's numbers are quoted as the paper prints them.
OTHER = {"paper": "datasheet", "datasheet": "paper"}
ON = tuple(float(v) for v in load_robot("paper").drive.on_voltages)
L = load_robot("paper").segments[0].length
"""The actuators' length, m (both presets)."""


def _p(preset, factor=1.0):
    return cf.UniformParameters.from_robot(load_robot(preset).scaled(mass_factor=factor))


def _one(preset, segs, factor=1.0):
    d = tomllib.loads(preset_path(preset).read_text())
    d["segments"] = [d["segments"][i] for i in segs]
    del d["drive"]
    r = robot_from_dict(d)
    return r.scaled(mass_factor=factor) if factor != 1.0 else r


def _model(preset, physical, segs=range(5)):
    """Model voltages written out: V alpha_type/alpha_P2, negative for a type that curls
    down (P1), so that every actuator is a P2 of that voltage (docs/model.md)."""
    r = load_robot(preset)
    ref = r.actuator_types[r.reference_type].free_strain_per_volt
    out = []
    for i, v in zip(segs, physical, strict=True):
        t = r.actuator_types[r.segments[i].type]
        out.append((1 if t.curl == "up" else -1) * v * t.free_strain_per_volt / ref)
    return out


def _twin(preset):
    """(robot, g) of the *other* preset that has this preset's shapes.

    Only kappa0 / w enters the shape (w = q g / EI, kappa0 = gamma V_model): the other
    preset has the same laminate (same EI, q) and segments but its own gamma, so at the
    same model voltages and g' = g gamma_other / gamma_this = c g its w'/kappa0' equals
    ours. EI y^(4) = -q g with y'' = kappa0 at the free ends is linear in (kappa0, w):
    its solution is c times ours. Contact points and ratios of heights or of forces are
    the same; heights and slopes are c times ours (:func:`_twin_height`,
    :func:`_twin_contraction`)."""
    this, other = _p(preset), _p(OTHER[preset])
    assert other.w == pytest.approx(this.w, rel=1e-12)  # same stack: the twin is exact
    return OTHER[preset], load_robot(preset).gravity * other.gamma / this.gamma


def _twin_solve(preset, model_voltages, g_factor=1.0, factor=1.0, segs=None, **kw):
    other, g = _twin(preset)
    r = load_robot(other) if segs is None else _one(other, segs)
    r = r.scaled(mass_factor=factor) if factor != 1.0 else r
    return solve(r, model_voltages=model_voltages, g=g * g_factor, allow_out_of_rating=True, **kw)


def _twin_scale(preset):
    """c = gamma_other / gamma_this: the twin's heights over ours."""
    return _p(OTHER[preset]).gamma / _p(preset).gamma


def _twin_height(preset, eq):
    return eq.max_height / _twin_scale(preset)


def _twin_contraction(preset, eq):
    """The strip's length minus its horizontal projection, int (1 - cos(atan y')) dx,
    with our slope y' = (the twin's slope) / c, by the trapezoidal rule on a 25 um grid
    (the slope is continuous, so the error is of order h^2, ~1e-9 relative)."""
    x = eq.grid(20001)
    yp = eq.slope(x) / _twin_scale(preset)
    f = 1 - 1 / np.sqrt(1 + yp**2)
    return float(np.sum((f[1:] + f[:-1]) / 2 * np.diff(x)))


def _contact(eq):
    return max(c.x_start for c in eq.contacts)


def _contact_without_gravity(preset):
    """No load, so no moment: y'' = kappa0 everywhere and the strip rests on the lowest
    points of its natural shape. By symmetry y'(0) = 0; y' = gamma(V3 x) on #3 and
    gamma(V3 L/2 + V4 (x - L/2)) on #4, zero at x = L/2 + |V3| (L/2) / V4 (model volts):
    0.05 + 588.2 x 0.05 / 300 = 148.04 mm for the paper preset (paper: 148.1)."""
    v = _model(preset, ON)
    half = 0.5 * load_robot(preset).segments[2].length
    return half + abs(v[2]) * half / v[3]


def _junction(preset):
    r = load_robot(preset)
    return sum(s.length for s in r.segments[:4]) - r.total_length / 2


def _lift(kappa, w):
    """Eq. 2: the moment of the lifted part's weight at lift-off, w L^2/2, equals kappa."""
    return math.sqrt(2 * kappa / w)


def _tip(kappa, w, length):
    """Tip of a clamped actuator. A cantilever with natural curvature kappa under its own
    weight: y = kappa x^2/2 - (w/24) x^2 (x^2 - 4 l x + 6 l^2), tip kappa l^2/2 - w l^4/8.
    Fully lifted (L_SUS >= L): l = L. Else l = L_SUS with kappa = w L_SUS^2/2 (Eq. 2):
    tip w L_SUS^4/4 - w L_SUS^4/8 = w L_SUS^4/8."""
    ls = _lift(kappa, w)
    return w * ls**4 / 8 if ls < length else kappa * length**2 / 2 - w * length**4 / 8


def _tip_ratio(preset):
    p1, p4 = _p(preset), _p(preset, 4)
    k = p1.gamma * ON[0]
    return _tip(k, p1.w, L) / _tip(k, p4.w, L)


def _tip_ratio_exact(preset):
    v = _model(preset, ON[:1], segs=[0])
    tips = [
        _twin_solve(preset, v, factor=f, segs=[0], clamp="left").end_clearance[1]
        for f in (1.0, 4.0)
    ]
    return tips[0] / tips[1]


def _hump_height_closed(s, w, length):
    """Eq. 11: y(0) = -(1/384) w L_SUS^4 + (1/8) S L (L_SUS - L), S = gamma(|V3|+|V4|),
    L_SUS = cbrt(12 S L / w) (Eq. 10: moment balance of the hump's weight) capped at 3L
    (the hump cannot be longer than the three actuators)."""
    ls = min((12 * s * length / w) ** (1 / 3), 3 * length)
    return -w * ls**4 / 384 + s * length * (ls - length) / 8


def _hump_s(preset, physical):
    v = _model(preset, physical)
    return _p(preset).gamma * (abs(v[2]) + abs(v[3]))


def _hump_ratio(preset):
    side = 0.3 * ON[2]  # Fig. 10: V2 = V4 = 0.3 V3
    s = _hump_s(preset, [0, side, ON[2], side, 0])
    return _hump_height_closed(s, _p(preset).w, L) / _hump_height_closed(s, _p(preset, 4).w, L)


def _hump_ratio_exact(preset):
    side = 0.3 * ON[2]
    v = _model(preset, [side, ON[2], side], segs=[1, 2, 3])
    h = [
        float(_twin_solve(preset, v, factor=f, segs=[1, 2, 3], clamp="both").height(0.0))
        for f in (1.0, 4.0)
    ]
    return h[0] / h[1]


def _contraction(kappa3, kappa4, w, length=L):
    """L_x = int_0^{L_SUS/2} y'^2 dx (Eq. 15: half the slope-squared integral over the
    hump, both halves) by quadrature of the closed-form hump's slope, a different route
    from the claims' polynomial Eqs. 16/17."""
    x = np.linspace(0.0, 1.5 * length, 200001)
    yp = cf.hump_slope(x, kappa3, kappa4, w, length)
    return float(np.sum((yp[1:] ** 2 + yp[:-1] ** 2) / 2 * np.diff(x)))


def _fig14(preset, v, factor=1.0, gravity=True):
    """Fig. 14's voltages, model: V3 = -v, V2 = V4 = v/2: kappa3 = gamma v, kappa4 = gamma v/2."""
    p = _p(preset, factor)
    return _contraction(p.gamma * v, p.gamma * v / 2, p.w if gravity else 0.0)


def _fig14_exact(preset, v, factor=1.0, gravity=True):
    eq = _twin_solve(preset, [0, v / 2, -v, v / 2, 0], 1.0 if gravity else 0.0, factor)
    return _twin_contraction(preset, eq)


def _on_contraction(preset):
    v, p = _model(preset, ON), _p(preset)
    return _contraction(p.gamma * abs(v[2]), p.gamma * abs(v[3]), p.w)


def _travel(preset, v1):
    """Projected length with #2-#4 off minus with them on: the change in contraction."""
    on = _twin_contraction(preset, _twin_solve(preset, _model(preset, [v1, *ON[1:4], 0])))
    off = _twin_contraction(preset, _twin_solve(preset, _model(preset, [v1, 0, 0, 0, 0])))
    return on - off


def _ratio(preset, v1, m=0.0):
    """Eqs. 32/35 with erratum 8: the seesaw's F_Asymm / F_g,R =
    2(a^2 + 2 mu a) / (l^2 + 2 L l + 2 mu l - a^2 - 2 mu a), mu = m/q, with the lifted
    end a = -mu + sqrt(mu^2 + 2 kappa1/w) (moment balance w a^2/2 + (m g/EI) a = kappa1,
    capped at L) and the hump l = cbrt(12 S L / w) capped at 3L (Eq. 10)."""
    p = _p(preset)
    v = _model(preset, [v1, 50, 120, 50, 0])
    mu = m / p.mass_per_length
    a = min(-mu + math.sqrt(mu**2 + 2 * p.gamma * v[0] / p.w), L)
    s = p.gamma * (abs(v[2]) + abs(v[3]))
    hump = min((12 * s * L / p.w) ** (1 / 3), 3 * L)
    return 2 * (a**2 + 2 * mu * a) / (hump**2 + 2 * L * hump + 2 * mu * hump - a**2 - 2 * mu * a)


def _ratio_exact(preset, v1, m=0.0):
    masses = [(-0.25, m), (0.25, m)] if m else []
    eq = _twin_solve(preset, _model(preset, [v1, 50, 120, 50, 0]), masses=masses)
    left, right = eq.half_contact_force
    return (left - right) / right


def _free_tip(preset, typ, volts):
    """kappa L^2/2 - q g L^4/(8 EI), with kappa from the laminate's own gamma."""
    r = load_robot(preset)
    lam = r.laminates[r.segments[0].laminate]
    gamma = lam.curvature_per_volt(r.actuator_types[typ].free_strain_per_volt)
    sign = 1 if r.actuator_types[typ].curl == "up" else -1
    return sign * abs(gamma) * volts * L**2 / 2 - _p(preset).w * L**4 / 8


def _energy(preset):
    """sum C_i V_i^2 (Eq. 36): the paper's gait switches every actuator once per cycle to
    its ON voltage; None without capacitances."""
    r = load_robot(preset)
    caps = [r.actuator_type(k).capacitance for k in range(5)]
    if any(c is None for c in caps):
        return None
    return sum(c * v**2 for c, v in zip(caps, ON, strict=True))


def _substrate(preset):
    """Appendix B written out and searched by brute force over the foil's thickness:
    z_N = sum z_i E_i h_i / sum E_i h_i, EI = sum E_i (h_i^3/12 + h_i (z_i - z_N)^2),
    gamma = alpha (z_1 - z_N) E_1 h_1 / EI; the optimum to 0.01 um."""
    r = load_robot(preset)
    layers = r.laminates[r.segments[0].laminate].layers
    alpha = r.actuator_types["P2"].free_strain_per_volt
    E = np.array([lay.youngs_modulus for lay in layers])
    best = None
    for h3 in np.arange(20e-6, 120e-6, 0.01e-6):
        h = np.array([layers[0].thickness, layers[1].thickness, h3])
        z = np.cumsum(h) - h / 2
        zn = np.sum(z * E * h) / np.sum(E * h)
        ei = np.sum(E * (h**3 / 12 + h * (z - zn) ** 2))
        gamma = abs(alpha * (z[0] - zn) * E[0] * h[0] / ei)
        if best is None or gamma > best[0]:
            best = (gamma, h3)
    return best[1]


def _resonance(preset):
    """First mode of a uniform clamped-free beam: f = (1.8751^2 / (2 pi L^2)) sqrt(EI/q)
    (beta L = 1.8751 solves cos(beta L) cosh(beta L) = -1)."""
    t = load_robot(preset).table
    return 1.87510407**2 / (2 * math.pi * L**2) * math.sqrt(t.EI[0] / t.mass_per_length[0])


@functools.cache
def _gait(preset, mode, direction="forward"):
    """The gait as the report runs it: 5 cycles, substeps refined from 12 per step."""
    r = load_robot(preset)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate_gait(r, paper_gait(r, direction), cycles=5, substeps=12, mode=mode)


def _mirrored(preset, mode, direction):
    """The robot and its gait are left-right symmetric: a gait's steady motion per
    cycle is minus that of the opposite direction, to the substeps' tolerance."""
    other = {"forward": "backward", "backward": "forward"}[direction]
    return -_gait(preset, mode, other).steady_per_cycle


SUBSTEP_TOLERANCE_MM = 0.5e-3
"""simulate_gait's default per-cycle tolerance, 0.5 um, in mm (see test_studies)."""

# key: (closed form, exact model), each in the claim's unit; the tolerance if not 1e-9 rel
INDEPENDENT = {
    "contact_points": (None, lambda p: _contact(_twin_solve(p, _model(p, ON))) * 1e3),
    "contact_points_580": (
        None,
        lambda p: _contact(_twin_solve(p, [*_model(p, ON)[:2], -580, *_model(p, ON)[3:]])) * 1e3,
    ),
    "contact_points_no_g": (None, lambda p: _contact_without_gravity(p) * 1e3),
    "inside_junction": (
        None,
        lambda p: (_junction(p) - _contact(_twin_solve(p, _model(p, ON)))) * 1e3,
    ),
    "hump_threshold": (lambda p: 16 * _p(p).w * L**2 / 81 / _p(p).gamma, None),
    "single_4x_factor": (_tip_ratio, _tip_ratio_exact),
    "hump_4x_factor": (_hump_ratio, _hump_ratio_exact),
    "gravity_loss": (
        lambda p: 100 * (1 - _fig14(p, 600) / _fig14(p, 600, gravity=False)),
        lambda p: 100 * (1 - _fig14_exact(p, 600) / _fig14_exact(p, 600, gravity=False)),
    ),
    "mass4_motion": (
        lambda p: _fig14(p, 600) / _fig14(p, 600, 4.0),
        lambda p: _fig14_exact(p, 600) / _fig14_exact(p, 600, 4.0),
    ),
    "motion_fig14": (lambda p: _fig14(p, 600) * 1e3, lambda p: _fig14_exact(p, 600) * 1e3),
    # 2 L_left^2 / (L_mid^2 + 2 L L_mid - L_left^2) = 0.02 / 0.14
    "worked_14": (lambda p: 100 * 0.02 / 0.14, None),
    "asym_30": (lambda p: 100 * _ratio(p, ON[0]), lambda p: 100 * _ratio_exact(p, ON[0])),
    "asym_70": (
        lambda p: 100 * _ratio(p, ON[0], 0.005),
        lambda p: 100 * _ratio_exact(p, ON[0], 0.005),
    ),
    "hump_height_2_5cm": (
        lambda p: _hump_height_closed(_hump_s(p, [0, *ON[1:4], 0]), _p(p).w, L) * 1e3,
        lambda p: _twin_height(p, _twin_solve(p, _model(p, [0, *ON[1:4], 0]))) * 1e3,
    ),
    "free_p1_2cm": (lambda p: _free_tip(p, "P1", 1000) * 1e3, None),
    "free_p2_1cm": (lambda p: _free_tip(p, "P2", 300) * 1e3, None),
    "fig18a_half_cycle": (
        lambda p: _on_contraction(p) / 2 * 1e3,
        lambda p: _travel(p, 0.0) / 2 * 1e3,
    ),
    "fig18b_left_raised": (lambda p: _on_contraction(p) * 1e3, lambda p: _travel(p, ON[0]) * 1e3),
    "model_per_cycle": (
        lambda p: _on_contraction(p) * 1e3,
        lambda p: _mirrored(p, "ideal", "forward") * 1e3,
    ),
    "measured_forward": (None, lambda p: _mirrored(p, "coulomb", "forward") * 1e3),
    "measured_backward": (None, lambda p: _gait(p, "coulomb", "forward").steady_per_cycle * 1e3),
    # one cycle per second: the speed in mm/s is the forward motion per cycle in mm
    "speed_0_8": (None, lambda p: _mirrored(p, "coulomb", "forward") * 1e3),
    "energy_17mJ": (_energy, None),
    "resonance_23Hz": (_resonance, None),
    "substrate_65": (lambda p: _substrate(p) * 1e6, None),
    "incline_35": (lambda p: math.degrees(math.atan(0.7)), None),
    "scaling_1mm_s": (lambda p: 0.1**3 / (0.1**1.5) ** 2, None),
    "model_v3": (lambda p: _model(p, ON)[2], None),
}
TOLERANCE = {
    # similarity solves: the solver's own convergence, not round-off
    **dict.fromkeys(
        [
            "contact_points",
            "contact_points_580",
            "inside_junction",
            "single_4x_factor",
            "hump_4x_factor",
            "gravity_loss",
            "mass4_motion",
            "motion_fig14",
            "asym_30",
            "asym_70",
            "hump_height_2_5cm",
            "fig18a_half_cycle",
            "fig18b_left_raised",
        ],
        {"rel": 1e-7},
    ),
    "model_per_cycle": {"abs": SUBSTEP_TOLERANCE_MM},
    "measured_forward": {"abs": SUBSTEP_TOLERANCE_MM},
    "measured_backward": {"abs": SUBSTEP_TOLERANCE_MM},
    "speed_0_8": {"abs": SUBSTEP_TOLERANCE_MM},
}
QUADRATURE = {"rel": 1e-5}
"""The slope-squared quadrature (0.75 um grid) against the polynomial Eqs. 16/17."""
CLOSED_FORM_TOLERANCE = dict.fromkeys(
    [
        "gravity_loss",
        "mass4_motion",
        "motion_fig14",
        "fig18a_half_cycle",
        "fig18b_left_raised",
        "model_per_cycle",
    ],
    QUADRATURE,
)
CLOSED_FORM_TOLERANCE["resonance_23Hz"] = {"rel": 1e-6}  # beta L = 1.87510407 to 9 digits
CLOSED_FORM_TOLERANCE["substrate_65"] = {"abs": 0.01}  # um: the brute-force grid step


def _same(reported, expected, key, tolerance):
    if expected is None:
        assert reported is None, key
    else:
        assert reported == pytest.approx(expected, **tolerance), key


def test_every_claim_equals_an_independent_computation(report):
    _, data = report
    keys = {row["key"] for row in data["claims"]}
    assert keys == set(INDEPENDENT), "a claim without an independent check"
    for row in data["claims"]:
        key = row["key"]
        closed, exact = INDEPENDENT[key]
        for preset in ("paper", "datasheet"):
            c = closed(preset) if closed else None
            if key == "energy_17mJ" and c is not None:
                c *= 1e3  # J -> mJ
            _same(row["closed_form"][preset], c, key, CLOSED_FORM_TOLERANCE.get(key, {"rel": 1e-9}))
            e = exact(preset) if exact else None
            _same(row["exact"][preset], e, key, TOLERANCE.get(key, {"rel": 1e-9}))
        assert row["reason"]
        assert row["verdict"] == row["verdicts"][data["preset"]]


def test_claims_against_the_papers_printed_numbers(report):
    """Where the exact model reproduces the paper, against the printed number and its
    printed precision: contact points +-141.9 mm (+-0.05) at the experiment's voltages,
    the ~30 V hump threshold (erratum 4: 29.2 V), the 14 % worked example."""
    _, data = report
    rows = {r["key"]: r for r in data["claims"]}
    assert rows["contact_points"]["exact"]["paper"] == pytest.approx(141.9, abs=0.05)
    assert rows["hump_threshold"]["closed_form"]["paper"] == pytest.approx(30, rel=0.1)
    assert rows["worked_14"]["closed_form"]["paper"] == pytest.approx(14, abs=0.5)
    assert rows["model_v3"]["closed_form"]["paper"] == pytest.approx(-1000 / 1.7, abs=0.05)


def test_headline_numbers(report):
    _, data = report
    rows = {r["key"]: r for r in data["claims"]}
    assert rows["contact_points"]["exact"]["paper"] == pytest.approx(141.92, abs=0.005)
    assert rows["hump_threshold"]["closed_form"]["paper"] == pytest.approx(29.2, abs=0.05)
    assert rows["asym_70"]["closed_form"]["paper"] == pytest.approx(68, abs=0.5)
    assert rows["asym_70"]["exact"]["paper"] == pytest.approx(4, abs=1)
    assert rows["asym_70"]["verdicts"]["paper"] == "formula reproduces, exact model disagrees"
    assert rows["substrate_65"]["closed_form"]["paper"] == pytest.approx(49.7, abs=0.05)
    assert rows["energy_17mJ"]["unit"] == "mJ"
    # Appendix C and the 2.5 cm hump: neither preset reaches the measurements (3-12 mm)
    for key in ("free_p1_2cm", "free_p2_1cm", "hump_height_2_5cm"):
        assert rows[key]["paper_kind"] == "experiment"
        for p in ("paper", "datasheet"):
            assert 3 <= abs(rows[key]["ours"][p]) <= 12.5
            assert rows[key]["verdicts"][p] == "model disagrees with experiment"


# ------------------------------------------------------------------ verdicts (item 15)
def test_printed_tolerance():
    from piezocrawl.reproduce.verdicts import printed_tolerance

    assert printed_tolerance("141.9") == pytest.approx(0.05)
    assert printed_tolerance("0.78") == pytest.approx(0.005)
    assert printed_tolerance("70") == pytest.approx(5)
    assert printed_tolerance("-580") == pytest.approx(5)
    assert printed_tolerance("65") == pytest.approx(0.5)


def test_verdicts_follow_the_stated_thresholds():
    from piezocrawl.reproduce.verdicts import APPROXIMATE, PRINTED, Claim, verdict

    def claim(value, kind="model", approx=False):
        return Claim(
            key="k",
            claim="c",
            paper="~p" if approx else "p",
            paper_value=value,
            paper_kind=kind,
            cites=(),
            unit="",
            threshold=APPROXIMATE if approx else PRINTED,
        )

    seventy = claim("70")  # +-5 (printed precision); partly within 25 % = 17.5
    assert verdict(seventy, 68.0, 4.2) == "formula reproduces, exact model disagrees"
    assert verdict(seventy, 68.0, 66.0) == "reproduced"
    assert verdict(seventy, 68.0, 60.0) == "formula reproduces, exact model partly"
    assert verdict(seventy, None, 60.0) == "partly reproduced"
    assert verdict(seventy, 40.0, 50.0) == "not reproduced"
    assert verdict(seventy, None, None) == "not computable"
    approx = claim("22", approx=True)  # ~: 10 % = 2.2; partly 5.5
    assert verdict(approx, 24.0, None) == "reproduced"
    assert verdict(approx, 26.0, None) == "partly reproduced"
    assert verdict(approx, 28.0, None) == "not reproduced"
    band = claim(("1.1", "1.3"))
    assert verdict(band, None, 1.2) == "reproduced"
    assert verdict(band, None, 1.0) == "partly reproduced"
    assert verdict(band, None, 0.6) == "not reproduced"
    measured = claim("0.78", kind="experiment")
    assert verdict(measured, None, 0.16) == "model disagrees with experiment"
    assert verdict(measured, None, 0.781) == "model agrees with experiment"
    assert verdict(claim("30", "experiment"), 25.5, 0.1) == (
        "formula agrees with experiment, exact model disagrees"
    )


def test_one_column_per_kind_of_value(report):
    """The paper's value sits in the model or the experiment column, never both; an
    experiment row's judged value is the exact model's (Coulomb for the gait)."""
    out, data = report
    md = (out / "report.md").read_text()
    assert "paper's model | experiment | closed form" in md
    rows = {r["key"]: r for r in data["claims"]}
    assert rows["model_per_cycle"]["exact_note"] == "ideal anchoring"
    assert "Coulomb" in rows["measured_forward"]["exact_note"]
    assert rows["substrate_65"]["exact"] == {"paper": None, "datasheet": None}
    assert "hypothesis" in rows["model_per_cycle"]["reason"]
    assert "Against it" in rows["model_per_cycle"]["reason"]
    assert [e["number"] for e in data["errata"]] == list(range(1, 10))


# ------------------------------------------------- paper numbering (item 13)
# the paper's .tex beside the repository (../shared/paper), looked for above each parent
# directory because a git worktree sits deeper than the main checkout
_TEX_NAME = Path("shared") / "paper" / "inchworm-quasistatic-model.tex"
TEX = next(
    (d / _TEX_NAME for d in Path(__file__).resolve().parents if (d / _TEX_NAME).exists()),
    Path("/nonexistent") / _TEX_NAME,
)


def _count_tex(text):
    """Figures in the order of their figure/figure* environments, numbered equations
    (``equation``, not ``equation*``) in order of appearance, as IEEEtran numbers them."""
    text = re.sub(r"(?<!\\)%.*", "", text)
    figs, eqs = [], []
    for m in re.finditer(r"\\begin\{(figure\*?|equation)\}(.*?)\\end\{\1\}", text, re.S):
        body = re.sub(r"\s+", "", m.group(2))
        (figs if m.group(1).startswith("figure") else eqs).append(body)
    return figs, eqs


def _where(signature, bodies):
    sig = re.sub(r"\s+", "", signature)
    if not sig.startswith("\\") and ":" in sig:
        sig = "\\label{" + sig + "}"
    return [i + 1 for i, b in enumerate(bodies) if sig in b]


@pytest.mark.skipif(not TEX.exists(), reason="the paper's .tex is not shipped with the package")
def test_cited_numbers_are_the_shipped_papers():
    from piezocrawl.reproduce.paper_numbers import EQUATIONS, FIGURES

    figs, eqs = _count_tex(TEX.read_text())
    assert len(figs) == 25 and len(eqs) == 41
    for key, f in FIGURES.items():
        assert _where(f.tex_signature, figs) == [f.number], key
    for key, e in EQUATIONS.items():
        assert _where(e.tex_signature, eqs) == [e.number], key


def test_report_cites_only_listed_numbers(report):
    """Every 'Fig. N' and 'Eq. N' in the report is one of paper_numbers' (so the test
    above covers it); the old report's Fig. 7/11/14c/20 numbering is gone."""
    from piezocrawl.reproduce.paper_numbers import EQUATIONS, FIGURES

    out, data = report
    md = (out / "report.md").read_text()
    fig_numbers = {f.number for f in FIGURES.values()}
    eq_numbers = {e.number for e in EQUATIONS.values()}
    eq_numbers |= {e.last for e in EQUATIONS.values() if e.last}
    cited_figs = {int(n) for n in re.findall(r"Figs?\. (\d+)", md)}
    cited_eqs = {int(n) for n in re.findall(r"Eqs?\. (\d+)", md)}
    cited_eqs |= {int(n) for n in re.findall(r"Eqs\. \d+-(\d+)", md)}
    assert cited_figs and cited_figs <= fig_numbers
    assert cited_eqs and cited_eqs <= eq_numbers
    assert "Fig. 8: Suspended length" in md  # the single-actuator L_SUS figure
    assert "Fig. 19(c)" in md and "Fig. 25" in md and "Eq. 32" in md
    assert not {"fig07_single_actuator.png", "fig20_substrate.png"} & set(data["figures"])


# ------------------------------------------------------------ figures (items 14, 16)
def test_model_figures_of_the_paper_are_all_there(report):
    _, data = report
    for name in (
        "fig06_trial_shapes.png",
        "fig07_derivatives.png",
        "fig08_single_actuator.png",
        "fig15_single_contact_force.png",
        "fig19c_step_table.png",
        "fig23_free_cantilever.png",
        "fig25_substrate.png",
    ):
        assert name in data["figures"]


def _texts(figure):
    out = [t.get_text() for t in figure.texts]
    for ax in figure.axes:
        out += [ax.get_title()] + [t.get_text() for t in ax.texts]
    if figure._suptitle is not None:
        out.append(figure._suptitle.get_text())
    return out


@pytest.mark.parametrize("preset", ["paper", "datasheet"])
def test_single_contact_force_figure_shows_a_ground_force(preset):
    """The old figure used 50 V, which lifts the whole datasheet actuator (L_SUS =
    sqrt(2 gamma V/w) = sqrt(2 * 4.04e-3 * 50 / 34.45) = 0.108 m > L): no ground force.
    The voltage now lifts half of it, so panel (a) has a flat part and a point force
    q g L/2 (paper: 1.4636 kg/m^2 x 25 mm x 9.8 m/s^2 x 50 mm = 17.93 mN)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure = _figure("fig15_single_contact_force.png", preset)
    p = _p(preset)
    texts = " ".join(_texts(figure))
    assert "point force" in texts
    expected_mN = p.weight_per_length * 0.05 * 1e3
    assert f"point force {expected_mN:.2f} mN" in texts
    plt.close(figure)


def test_every_figure_names_its_preset(report):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from piezocrawl.reproduce.figures import FIGURES, render

    for spec in FIGURES:
        figure = render(spec, "paper", True)
        assert any("preset 'paper'" in t for t in _texts(figure)), spec.file_name
        plt.close(figure)


def test_figures_draw_only(monkeypatch):
    """Every figure draws from its data alone: with the data computed first, the
    scenario caches emptied and the solver, the gait and the closed forms' module
    replaced by traps, every draw function still runs (one that solved or recomputed
    a scenario would spring a trap)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from piezocrawl.reproduce import figure_data, scenarios
    from piezocrawl.reproduce.figures import FIGURES

    computed = [(spec, spec.data("paper", True)) for spec in FIGURES]
    scenarios.clear()

    def trap(*args, **kwargs):
        raise AssertionError("a figure computed instead of drawing")

    monkeypatch.setattr(scenarios, "solve", trap)
    monkeypatch.setattr(scenarios, "simulate_gait", trap)
    monkeypatch.setattr(scenarios, "load_robot", trap)
    monkeypatch.setattr(figure_data, "cf", None)
    for spec, data in computed:
        figure = plt.figure(figsize=spec.size)
        spec.draw(figure, data, "paper")
        assert figure.axes, spec.file_name
        plt.close(figure)


def test_scaling_figure_stops_where_the_small_slope_assumption_fails():
    """The hump's slope scales as gamma L ~ S_L / S_t; past SMALL_SLOPE_LIMIT the solid
    curves stop (the old figure ran on to 10 m per cycle)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from piezocrawl.reproduce.figure_data import SMALL_SLOPE_LIMIT, scaling_validity

    # base slope: finite differences of the closed-form hump at the experiment's voltages
    p = _p("paper")
    vm = load_robot("paper").physical_to_model(ON)
    x = np.linspace(0, 0.15, 30001)
    y = cf.hump_shape(x, p.gamma * abs(vm[2]), p.gamma * abs(vm[3]), p.w, 0.1)
    base = np.max(np.abs(np.gradient(y, x)))
    slope, ok = scaling_validity("paper", np.array([1.0, 2.0]), np.array([1.0, 0.1]))
    assert slope == pytest.approx([base, 20 * base], rel=1e-3)
    assert ok[0] == (base <= SMALL_SLOPE_LIMIT) and not ok[1]
    figure = _figure("scaling.png")
    solid = [ln for ln in figure.axes[0].lines if ln.get_linestyle() == "-"]
    assert solid
    top = max(np.nanmax(ln.get_ydata()) for ln in solid)
    assert top < 1e3  # mm: well below the old 10 m
    plt.close(figure)


def test_step_table_and_claims_use_the_same_gait(report):
    """The centre's motion summed over the step table's steps is the claims' per-cycle
    motion (the old quick run's table used 6 substeps, the claims 12)."""
    _, data = report
    rows = {r["key"]: r for r in data["claims"]}
    for mode, key in (("ideal", "model_per_cycle"), ("coulomb", "measured_forward")):
        centre = sum(s["centre_m"] for s in data["gait_steps"][f"forward/{mode}"])
        assert centre * 1e3 == pytest.approx(rows[key]["exact"][data["preset"]], rel=1e-9)


# ------------------------------------------------------------------ speed (item 17)
def test_each_scenario_is_computed_once(report):
    """Seven gait runs (4 for the figures' preset, 3 more for the other preset's claims)
    and one preset load per preset; the old quick run made 14 and 135."""
    _, data = report
    assert data["_counts"]["gaits"] == 7
    assert data["_counts"]["loads"] <= 2


def _judge(value, lo, hi, tol):
    """The stated rule (THRESHOLDS), re-implemented: distance to the paper's interval
    against its printed tolerance, then against 25 % of the paper's value."""
    off = 0.0 if lo <= value <= hi else min(abs(value - lo), abs(value - hi))
    if off <= tol:
        return "reproduced"
    return "partly" if off <= 0.25 * max(abs(lo), abs(hi)) else "not"


def _md_claim_cells(out):
    """{claim text: (closed form cell, exact cell)} from report.md's claims table."""
    cells = {}
    for line in (out / "report.md").read_text().splitlines():
        if line.startswith("| ") and not line.startswith("| claim |"):
            parts = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            if len(parts) == 8:
                cells[parts[0].replace("\\|", "|")] = (parts[3], parts[4])
    return cells


def test_shown_digits_give_the_shown_verdict(report):
    """Re-judging the printed digits reaches the report's verdict, and every value has a
    digit more than the paper prints: 148.04 against 148.1 is 'partly' (0.06 > 0.05),
    which '148 mm' hid; 2.24999 against 3 is 'not' (off by 0.75001 > 25 % of 3), which
    '2.25' (exactly 25 % off, 'partly') contradicted."""
    out, data = report
    cells = _md_claim_cells(out)
    checked = 0
    for r in data["claims"]:
        lo, hi = r["paper_value"] if isinstance(r["paper_value"], list) else [r["paper_value"]] * 2
        printed = re.findall(r"[-+]?\d+(?:\.(\d+))?", r["paper"].replace("+-", ""))
        paper_decimals = max(len(d) for d in printed) if printed else 0
        for column, cell in zip(("closed_form", "exact"), cells[r["claim"]], strict=True):
            if not cell:
                assert all(v is None for v in r[column].values())
                continue
            shown = [part.split()[0] for part in cell.split(" (")[0].split(" / ")]
            for preset, text in zip(("paper", "datasheet"), shown, strict=True):
                value = r[column][preset]
                if value is None:
                    assert text == "n/a"
                    continue
                decimals = len(text.split(".")[1]) if "." in text else 0
                assert decimals > paper_decimals, (r["key"], text, r["paper"])
                tol = r["tolerance"]
                assert _judge(float(text), lo, hi, tol) == _judge(value, lo, hi, tol), (
                    r["key"],
                    text,
                    value,
                )
                checked += 1
    assert checked > 30


def test_a_claims_threshold_follows_the_papers_wording():
    """'~' in the paper's statement means the 10 % threshold, and only then: a row that
    says otherwise, or a unit without a conversion, is refused (not judged silently
    against the wrong tolerance). Every row of the table passes: ~8 mm is judged at
    +-0.8 mm (10 %), 141.9 mm at +-0.05 mm (half its last digit)."""
    from piezocrawl.errors import ConfigError
    from piezocrawl.reproduce.claims import CLAIMS
    from piezocrawl.reproduce.verdicts import APPROXIMATE, PRINTED, Claim

    base = dict(key="k", claim="c", paper_value="8", paper_kind="model", cites=(), unit="mm")
    with pytest.raises(ConfigError, match="'k'.*APPROXIMATE"):
        Claim(paper="~8 mm", threshold=PRINTED, **base)
    with pytest.raises(ConfigError, match="'k'.*APPROXIMATE"):
        Claim(paper="8 mm", threshold=APPROXIMATE, **base)
    with pytest.raises(ConfigError, match="unit 'inch'.*allowed"):
        Claim(paper="8 mm", **{**base, "unit": "inch"})
    rows = {c.key: c for c in CLAIMS}
    assert rows["inside_junction"].interval() == pytest.approx((8.0, 8.0, 0.8))
    assert rows["contact_points"].interval() == pytest.approx((141.9, 141.9, 0.05))
    assert rows["motion_fig14"].interval() == pytest.approx((1.1, 1.3, 0.05))


def test_shown_value_at_a_verdict_boundary():
    from piezocrawl.reproduce.verdicts import Claim, shown_value

    factor_3 = Claim(
        key="k", claim="c", paper="3", paper_value="3", paper_kind="model", cites=(), unit=""
    )
    text = shown_value(factor_3, 2.2499913)
    assert _judge(float(text), 3, 3, 0.5) == "not"  # 2.25 would be 'partly'
    zero = shown_value(factor_3, -1e-17)  # round-off: no minus sign, no e-17
    assert float(zero) == 0.0 and not zero.startswith("-") and "e" not in zero


def test_summary_counts_both_presets_and_names_them(report):
    """The summary the CLI prints: one line per preset, the run's first, verdicts
    separated by ';' (verdict names contain commas), counts that add up to the claims."""
    _, data = report
    lines = data["summary"].splitlines()
    assert [line.split("'")[1] for line in lines] == ["paper", "datasheet"]
    for preset, line in zip(("paper", "datasheet"), lines, strict=True):
        items = line.split(": ", 1)[1].split("; ")
        counts = {item.split(" ", 1)[1]: int(item.split(" ", 1)[0]) for item in items}
        expected = {}
        for r in data["claims"]:
            expected[r["verdicts"][preset]] = expected.get(r["verdicts"][preset], 0) + 1
        assert counts == expected
        assert sum(counts.values()) == len(data["claims"])


def test_report_does_not_claim_a_shipped_paper(report):
    out, _ = report
    text = (out / "report.md").read_text()
    assert "shipped paper" not in text
    assert "published paper's .tex" in text


def _figure(name, preset="paper"):
    import matplotlib

    matplotlib.use("Agg")
    from piezocrawl.reproduce.figures import FIGURES, render

    figure = render(next(s for s in FIGURES if s.file_name == name), preset, True)
    figure.canvas.draw()
    return figure


def _close(figure):
    import matplotlib.pyplot as plt

    plt.close(figure)


def test_five_shape_legend_matches_the_curves_and_contacts_are_marked():
    """No black legend line for a curve drawn in the actuators' colours; the contact
    points are marked where the paper puts them (+-141.9 mm with gravity, +-148.1 mm
    without; the exact solver is within 0.1 mm of both, see the claims)."""
    figure = _figure("fig12_five_actuator_shape.png")
    ax = figure.axes[0]
    legend = ax.get_legend()
    for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=True):
        if text.get_text().startswith("with gravity"):
            assert handle.get_linestyle() in ("None", "none", " ", "") or handle.get_alpha() == 0
    marked = {
        line.get_label(): sorted(line.get_xdata())
        for line in ax.get_lines()
        if line.get_label().startswith("contacts")
    }
    assert marked["contacts with gravity"] == pytest.approx([-141.9, 141.9], abs=0.1)
    assert marked["contacts without gravity"] == pytest.approx([-148.1, 148.1], abs=0.1)
    _close(figure)


def test_step_table_has_no_negative_zero_and_quotes_the_papers_table():
    """Round-off prints as 0.000; the paper's model and experiment columns are the
    .tex's Fig. 19(c) table, read from the .tex here (when it is there)."""
    from piezocrawl.reproduce.paper_numbers import GAIT_STEP_TABLE

    figure = _figure("fig19c_step_table.png")
    cells = [c.get_text().get_text() for c in figure.axes[0].tables[0].get_celld().values()]
    assert not any(re.fullmatch(r"-0\.0+", c) for c in cells)
    assert "1.2 / 0.6 / 0" in cells and "0 / 0.5 / 1.0" in cells
    _close(figure)
    if TEX.exists():
        tex = TEX.read_text()
        table = tex[tex.index("Step & Left end & Center & Right end") :]
        rows = re.findall(r"(Experiment|Model) & (\S+) mm & (\S+) mm & (\S+) mm", table)[:8]
        model = [r[1:] for r in rows if r[0] == "Model"]
        measured = [r[1:] for r in rows if r[0] == "Experiment"]
        assert model == [m for _, m, _ in GAIT_STEP_TABLE]
        assert measured == [e for _, _, e in GAIT_STEP_TABLE]


def test_scaling_figure_shows_every_curve_and_explains_its_markers():
    figure = _figure("scaling.png")
    ax = figure.axes[0]
    bottom, top = ax.get_ylim()
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        if np.isfinite(y).any():
            assert np.nanmin(y) >= bottom, line.get_label()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("slope reaches" in t for t in labels)
    assert "from 0." not in ax.get_title()
    _close(figure)


def test_free_cantilever_title_names_both_presets():
    figure = _figure("fig23_free_cantilever.png")
    title = figure.axes[0].get_title()
    assert "'paper'" in title and "'datasheet'" in title
    _close(figure)


def test_substrate_figure_labels_are_not_crossed_and_use_micrometres():
    """The optima's labels (49.7, 62.4 um) are clear of the paper's 65 um line and of
    the dotted lines at the optima."""
    figure = _figure("fig25_substrate.png")
    ax = figure.axes[0]
    texts = _texts(figure) + [ax.get_xlabel(), ax.get_ylabel()]
    assert not any(re.search(r"\bum\b", t) for t in texts)
    assert "km V" not in ax.get_ylabel()
    renderer = figure.canvas.get_renderer()
    vertical = [line.get_xdata()[0] for line in ax.get_lines() if len(set(line.get_xdata())) == 1]
    assert len(vertical) == 3
    for t in ax.texts:
        if "\u00b5m" in t.get_text() and "paper" not in t.get_text():
            box = t.get_window_extent(renderer)
            for x in vertical:
                x_px = ax.transData.transform((x, 0.0))[0]
                assert not box.x0 < x_px < box.x1, (t.get_text(), x)
    _close(figure)


def test_gait_shapes_and_contact_force_figures_label_their_axes():
    shapes = _figure("fig19a_gait_shapes.png")
    assert all(ax.get_ylabel() == "height (mm)" for ax in shapes.axes)
    legend = shapes.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [f"actuator #{k}" for k in range(1, 6)]
    _close(shapes)
    force = _figure("fig15_single_contact_force.png")
    assert "force" in force.axes[0].get_ylabel()
    assert "preset 'paper'" in force._suptitle.get_text()
    _close(force)
