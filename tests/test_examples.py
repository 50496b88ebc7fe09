"""The scripts in examples/ run, print what they say, and their numbers are right.

Each script runs as a user would run it (``sys.executable``, from an empty temporary
directory, no display), and its printed numbers are checked against values derived
here without the library: closed forms worked out from the robot file's layer data or
from docs/model.md's constants, a symmetry, and the kinematics of a gait.
"""

import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from beam_checks import ideal_steps_from_equilibria
from piezocrawl import load_gait, load_robot

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
NUMBER = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


@pytest.fixture
def workdir(tmp_path):
    """An empty working directory (matplotlib's cache lives beside it, not in it)."""
    (tmp_path / "run").mkdir()
    return tmp_path / "run"


def run(script: str, cwd: Path, *args: str) -> str:
    # no display: the Agg backend, as on a CI machine
    env = dict(os.environ, MPLBACKEND="Agg", MPLCONFIGDIR=str(cwd.parent / "mplconfig"))
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def numbers(line_start: str, out: str) -> list[float]:
    """The numbers on the printed line that starts with ``line_start``."""
    for line in out.splitlines():
        if line.strip().startswith(line_start):
            return [float(v) for v in re.findall(NUMBER, line[len(line_start) :])]
    raise AssertionError(f"no line starting {line_start!r} in:\n{out}")


def test_examples_readme_lists_every_script():
    text = (EXAMPLES / "README.md").read_text()
    scripts = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert scripts == ["custom_robot.py", "gait_from_file.py", "voltage_sweep.py"]
    for name in scripts:
        assert name in text


# --------------------------------------------------------------------------- custom robot
def laminate_by_hand(layers):
    """Appendix B from the layer table (top to bottom): neutral axis, EI per width,
    mass per area, and curvature per unit free strain gamma / alpha = z_1 E_1 h_1 / EI."""
    E = [float(la["youngs_modulus"].split()[0]) * 1e9 for la in layers]  # GPa in the file
    h = [float(la["thickness"].split()[0]) * 1e-6 for la in layers]  # um
    rho = [float(la["density"].split()[0]) * 1e3 for la in layers]  # g/cm^3
    # heights of the layer mid-planes above the bottom face
    z, top = [], sum(h)
    for hi in h:
        z.append(top - hi / 2)
        top -= hi
    zn = sum(zi * Ei * hi for zi, Ei, hi in zip(z, E, h, strict=True)) / sum(
        Ei * hi for Ei, hi in zip(E, h, strict=True)
    )
    EI = sum(Ei * (hi**3 / 12 + hi * (zi - zn) ** 2) for zi, Ei, hi in zip(z, E, h, strict=True))
    k = next(i for i, la in enumerate(layers) if la.get("active"))
    per_strain = abs(z[k] - zn) * E[k] * h[k] / EI
    return EI, sum(r * hi for r, hi in zip(rho, h, strict=True)), per_strain


def test_custom_robot_matches_the_curled_strip_closed_form(workdir):
    """Three identical actuators at 40 V have one curvature kappa0 = gamma V. A flat
    region carries M = -EI kappa0 and a free end M = 0, so each end lifts off over
    d = sqrt(2 EI kappa0 / (q g)) and its tip rises to kappa0 d^2 / 2 - q g d^4 / (8 EI)
    = kappa0 d^2 / 4; the ground takes a point force q g d at each lift-off point and
    q g per length in between, plus the 2 g payload at the centre (inside the flat
    part, so the lifted ends do not feel it). The flat part lies inside the middle
    actuator (|x| < 30 mm), which therefore carries the whole weight."""
    robot = tomllib.loads((EXAMPLES / "custom_robot.toml").read_text())
    EI_w, q_a, per_strain = laminate_by_hand(robot["laminates"]["bimorph"]["layers"])
    width, g, volts = 0.020, 9.81, 40.0
    alpha = 1.0e-6
    L, payload = 0.18, 0.002
    kappa = per_strain * alpha * volts
    d = math.sqrt(2 * EI_w * kappa / (q_a * g))
    weight = (q_a * L * width + payload) * g

    out = run("custom_robot.py", workdir)
    assert list(workdir.iterdir()) == []  # nothing written without an output path
    assert numbers("EI per width:", out)[0] == pytest.approx(EI_w, rel=1e-6)
    assert numbers("mass per area:", out)[0] == pytest.approx(q_a, rel=1e-6)
    assert numbers("curvature at 40 V:", out)[0] == pytest.approx(kappa, rel=1e-6)
    assert numbers("weight:", out)[0] == pytest.approx(weight * 1e3, rel=1e-6)
    lo, hi, total, edge_l, edge_r = numbers("contact flat:", out)
    # the premise: a flat part exists (it carries the payload) inside the middle actuator
    assert 0 < L / 2 - d < 0.030
    assert lo == pytest.approx(-(L / 2 - d) * 1e3, abs=2e-4)
    assert hi == pytest.approx((L / 2 - d) * 1e3, abs=2e-4)
    assert total == pytest.approx(weight * 1e3, rel=1e-6)
    for edge in (edge_l, edge_r):
        assert edge == pytest.approx(q_a * g * d * width * 1e3, rel=1e-5)
    for tip in numbers("tip heights:", out):
        assert tip == pytest.approx(kappa * d**2 / 4 * 1e3, rel=1e-5)
    per_actuator = numbers("force per actuator (mN):", out)
    assert per_actuator == pytest.approx([0.0, weight * 1e3, 0.0], abs=1e-6)


def test_custom_robot_writes_a_figure_only_where_asked(workdir):
    out = run("custom_robot.py", workdir, "shape.png")
    assert "figure: shape.png" in out
    assert [p.name for p in workdir.iterdir()] == ["shape.png"]
    assert (workdir / "shape.png").read_bytes()[:4] == b"\x89PNG"


# --------------------------------------------------------------------------- sweep
# docs/model.md, "Parameter sets", as printed there (per unit width, paper preset)
QG_OVER_EI = 34.45  # m^-3, 4 figures
GAMMA_P2 = 2.3294e-3  # 1/(m V), alpha_P2 = 0.75 ppm/V
Q_AREA = 1.46362  # kg/m^2
WIDTH, G, LENGTH = 0.025, 9.8, 0.5


def test_voltage_sweep_follows_the_suspended_length_law(workdir):
    """One model voltage V on all five actuators is one curvature gamma V along the
    strip: each end lifts off over the paper's L_SUS = sqrt(2 EI gamma V / (q g)),
    evaluated here from docs/model.md's q g / EI and gamma (their printed precision,
    1.5e-4 relative, bounds the tolerances). The ground then carries a point force
    q g L_SUS at each lift-off point and q g (L - 2 L_SUS) in between, and the tips
    rise to gamma V L_SUS^2 / 4. Independent of those constants: the edge force grows
    as sqrt(V), so quadrupling V doubles it."""
    out = run("voltage_sweep.py", workdir)
    assert list(workdir.iterdir()) == []
    weight = Q_AREA * G * LENGTH * WIDTH
    assert numbers("weight:", out)[0] == pytest.approx(weight * 1e3, rel=1e-5)
    rows = [
        [float(v) for v in re.findall(NUMBER, line)]
        for line in out.splitlines()
        if re.match(r"\s*\d+\.\d \|", line)
    ]
    assert [r[0] for r in rows] == [25.0 * k for k in range(1, 11)]
    for volts, lift_off, edge, distributed, tip in rows:
        suspended = math.sqrt(2 * GAMMA_P2 * volts / QG_OVER_EI)
        assert lift_off == pytest.approx(-(LENGTH / 2 - suspended) * 1e3, abs=0.02)
        assert edge == pytest.approx(Q_AREA * G * suspended * WIDTH * 1e3, rel=2e-4)
        assert distributed == pytest.approx(
            Q_AREA * G * (LENGTH - 2 * suspended) * WIDTH * 1e3, rel=5e-4
        )
        assert tip == pytest.approx(GAMMA_P2 * volts * suspended**2 / 4 * 1e3, rel=5e-4)
        # the weight is carried by the two edges and the flat part between them
        assert 2 * edge + distributed == pytest.approx(weight * 1e3, rel=1e-5)
    by_volts = {r[0]: r for r in rows}
    assert by_volts[200.0][2] / by_volts[50.0][2] == pytest.approx(2.0, rel=1e-6)


# --------------------------------------------------------------------------- gait
def test_gait_from_file_walks_and_its_mirror_walks_back(workdir):
    """The paper robot (P2, P2, P1, P2, P2, one laminate) is its own mirror image, so
    the gait with every state mirrored is the same motion seen in a mirror: it walks
    exactly the other way. The step table adds up: the motion per cycle is the sum of
    the steps' centre motions, and the speed is the motion per cycle over four steps
    of the preset's 5 s step time (docs/robot-file.md, [drive]). The paper robot walks
    forward (+x) under this cycle, a fraction of a millimetre per cycle (the paper's
    model ~1.2 mm and measured 0.78 mm; docs/model.md says why they differ)."""
    out = run("gait_from_file.py", workdir)
    assert list(workdir.iterdir()) == []
    assert "gait: paper forward, from a file (4 steps)" in out
    ideal = numbers("ideal anchoring per cycle:", out)[0]
    mirrored = numbers("ideal anchoring, mirrored gait, per cycle:", out)[0]
    coulomb = numbers("Coulomb mu=0.3 per cycle:", out)[-1]
    assert mirrored == pytest.approx(-ideal, abs=2e-6)  # mm, the printed digits
    # the ideal motion derived from the gait's four equilibria (rolling held foot),
    # to the run's 0.5 um substep tolerance plus the printed digits
    robot = load_robot("paper")
    derived = sum(ideal_steps_from_equilibria(robot, load_gait(robot, EXAMPLES / "walk.toml")))
    assert ideal == pytest.approx(derived * 1e3, abs=0.5e-3 + 1e-6)
    # Coulomb friction lets the held foot slip back a little: less than the ideal
    # motion, but the same direction (0.162 vs 0.168 mm; Coulomb = ideal only if the
    # sliding foot carried no friction)
    assert 0.5 * ideal < coulomb < ideal
    cycle_time = numbers("cycle time:", out)[0]
    assert cycle_time == pytest.approx(4 * 5.0)
    speed = numbers("Coulomb speed:", out)[0]  # um/s
    assert speed == pytest.approx(coulomb * 1e3 / cycle_time, rel=1e-5)
    centres = [float(m.group(1)) for m in re.finditer(r"centre (" + NUMBER + r") mm", out)]
    assert len(centres) == 4
    assert sum(centres) == pytest.approx(coulomb, abs=4e-6)
