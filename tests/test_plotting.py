"""Shape plots (plotting.plot_equilibrium): what a reader needs is drawn and legible."""

import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from piezocrawl import load_robot, solve  # noqa: E402
from piezocrawl.plotting import plot_equilibrium  # noqa: E402

ON = tuple(load_robot("paper").drive.on_voltages)  # the experiment's voltages


@pytest.fixture(scope="module")
def robot():
    return load_robot("paper")


def _force_axes(fig):
    """(distributed-force axis, point-force axis): the two axes below the shape."""
    return fig.axes[1], fig.axes[2]


def _texts(ax):
    return [t.get_text() for t in ax.texts]


def test_a_clamp_is_drawn_with_its_force_and_couple(robot):
    """Left clamp: the clamp's force is what vertical balance leaves for it, the weight
    minus the ground's forces (both summed independently of the clamp reaction)."""
    eq = solve(robot, ON, clamp="left")
    fig = plot_equilibrium(eq)
    ax, ax2 = _force_axes(fig)
    labels = [t for t in _texts(ax2) if t.startswith("clamp")]
    assert len(labels) == 1
    force_mN, couple_mNm = (float(v) for v in re.findall(r"[-\d.]+(?:e[-+]\d+)?", labels[0]))
    balance_mN = (eq.weight - sum(c.force for c in eq.contacts)) * 1e3
    assert force_mN == pytest.approx(balance_mN, abs=0.01 + 1e-3 * abs(balance_mN))
    # the couple is drawn (nonzero: the clamp holds the curled #1 flat, EI kappa0)
    assert couple_mNm > 0
    shape_ax = fig.axes[0]
    assert any(isinstance(p, Rectangle) and p.get_hatch() for p in shape_ax.patches)
    assert "clamp" in [t.get_text() for t in shape_ax.get_legend().get_texts()]
    assert "clamped left" in fig._suptitle.get_text()
    plt.close(fig)


def test_zero_gravity_marks_unloaded_contacts_and_has_no_stray_scale(robot):
    """g = 0: the strip touches the ground at two symmetric points (paper: +-148.1 mm)
    without pressing on it. The force panel says so, shows the contacts and has no
    axis scale of round-off size ('1e-9')."""
    eq = solve(robot, ON, g=0.0)
    fig = plot_equilibrium(eq)
    fig.canvas.draw()
    ax, ax2 = _force_axes(fig)
    for a in (ax, ax2):
        assert a.yaxis.get_offset_text().get_text() == ""
    assert any("no ground force" in t for t in _texts(ax))
    unloaded = [line for line in ax2.get_lines() if line.get_label() == "contact, no force"]
    assert len(unloaded) == 1
    xs = sorted(unloaded[0].get_xdata())
    assert len(xs) == 2
    assert xs[0] == pytest.approx(-148.1, abs=0.5) and xs[1] == pytest.approx(148.1, abs=0.5)
    plt.close(fig)


@pytest.mark.parametrize(
    "volts",
    [
        (300, 300, 1000, 0, 0),  # flat right end: its edge force and the end mass, 29 mm apart
        (300, 300, 0, 300, 0),  # two point forces 1.5 mm apart
    ],
)
def test_force_labels_do_not_overlap_and_stay_inside(robot, volts):
    eq = solve(robot, volts, masses=[(-0.25, 0.005), (0.25, 0.005)])
    fig = plot_equilibrium(eq)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax, ax2 = _force_axes(fig)
    boxes = [t.get_window_extent(renderer) for t in ax2.texts]
    assert len(boxes) == len(eq.point_forces())
    for i, a in enumerate(boxes):
        assert ax2.bbox.x0 <= a.x0 and a.x1 <= ax2.bbox.x1, ax2.texts[i].get_text()
        assert a.y1 <= ax2.bbox.y1, ax2.texts[i].get_text()
        for b in boxes[i + 1 :]:
            assert not a.overlaps(b)
    # the payloads are explained: a legend entry and their masses
    shape_ax = fig.axes[0]
    assert "point mass" in [t.get_text() for t in shape_ax.get_legend().get_texts()]
    assert _texts(shape_ax).count("5 g") == 2
    assert "masses 5 g at -250 mm, 5 g at 250 mm" in fig._suptitle.get_text()
    plt.close(fig)
