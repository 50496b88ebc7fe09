"""piezocrawl serve's page in a real browser: headless Chromium from the system's
packages driven by Playwright (its own browser download is not used; the tests skip,
saying why, only when no ``chromium`` executable is installed).

What the page shows is compared with the package called directly: the scales with
``solve`` for the same voltages, the per-cycle motion with ``simulate_gait``, the
robot file's error with the CLI's wording. Screenshots of each state are saved (to
``$PIEZOCRAWL_ARTEFACTS`` if set, else a pytest temporary directory) and checked not
blank.
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
sync_api = pytest.importorskip("playwright.sync_api")

from piezocrawl import load_robot, solve  # noqa: E402
from piezocrawl.config import preset_path  # noqa: E402
from piezocrawl.gait import paper_gait, simulate_gait  # noqa: E402
from test_serve_api import server  # noqa: E402, F401  (the shared server fixture)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = [
    pytest.mark.skipif(
        CHROMIUM is None,
        reason="no system Chromium (apt-get install chromium; .ci/run installs it)",
    ),
    # one worker runs these and the API tests under pytest-xdist: one shared server
    pytest.mark.xdist_group("serve"),
]


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True)
        yield b
        b.close()


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    given = os.environ.get("PIEZOCRAWL_ARTEFACTS")
    if given:
        out = Path(given) / "serve-screenshots"
        out.mkdir(parents=True, exist_ok=True)
        return out
    return tmp_path_factory.mktemp("serve-screenshots")


@pytest.fixture
def page(browser, server):  # noqa: F811
    """A fresh page, loaded and drawn, collecting console errors and page errors."""
    pg = browser.new_page(viewport={"width": 1400, "height": 1000})
    pg.errors = []
    pg.on("console", lambda m: pg.errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.errors.append(str(e)))
    pg.goto(server + "/")
    pg.wait_for_function("Number(document.getElementById('shape').dataset.revision) >= 1")
    yield pg
    pg.close()


def screenshot(pg, shots: Path, name: str) -> Path:
    """Save a full-page screenshot and check it is not blank: many colours, and more
    than 2 % of the pixels not the background."""
    from PIL import Image

    path = shots / f"{name}.png"
    pg.screenshot(path=str(path), full_page=True)
    rgb = np.asarray(Image.open(path).convert("RGB")).astype(np.int32)
    packed = (rgb[..., 0] << 16 | rgb[..., 1] << 8 | rgb[..., 2]).ravel()
    background = 247 << 16 | 248 << 8 | 250
    assert len(np.unique(packed)) > 50, f"{path} has almost no colours"
    assert np.mean(packed != background) > 0.02, f"{path} looks blank"
    return path


def revision(pg) -> int:
    return int(pg.get_attribute("[data-testid=shape]", "data-revision"))


def scales(pg) -> list[float]:
    return [float(pg.get_attribute(f"[data-testid=scale-{n}]", "data-value")) for n in range(1, 6)]


def shape_points(pg) -> list[str]:
    return pg.eval_on_selector_all("#shape polyline", "ps => ps.map(p => p.getAttribute('points'))")


def test_page_loads_without_console_errors(page, shots):
    assert page.is_visible("[data-testid=voltage-3]")
    assert page.input_value("[data-testid=voltage-3]") == "1000"
    assert page.errors == []
    screenshot(page, shots, "01-loaded")


def test_slider_3_changes_the_shape_and_the_scales_as_solve_does(page, shots):
    before_points, before_scales, rev = shape_points(page), scales(page), revision(page)
    page.fill("[data-testid=slider-3]", "400")
    page.wait_for_function(f"Number(document.getElementById('shape').dataset.revision) > {rev}")
    page.wait_for_function("piezo.inflight === false && piezo.pending === false")
    after = scales(page)
    eq = solve(load_robot("paper"), [300, 300, 400, 300, 300])
    np.testing.assert_allclose(after, eq.actuator_contact_force, rtol=1e-9, atol=1e-12)
    height = float(page.get_attribute("[data-testid=shape]", "data-max-height"))
    assert height == pytest.approx(eq.max_height, rel=1e-9)
    assert shape_points(page) != before_points and after != before_scales
    assert page.input_value("[data-testid=voltage-3]") == "400"
    assert page.errors == []
    screenshot(page, shots, "02-slider-3-at-400V")


def test_out_of_rating_voltage_is_refused_with_the_rating(page, shots):
    rev, before = revision(page), scales(page)
    page.fill("[data-testid=voltage-3]", "2000")
    page.press("[data-testid=voltage-3]", "Enter")
    error = page.locator("[data-testid=voltage-error-3]")
    sync_api.expect(error).to_contain_text("-500 V .. 1500 V")
    page.wait_for_timeout(300)
    assert revision(page) == rev and scales(page) == before
    assert page.input_value("[data-testid=slider-3]") == "1000"
    screenshot(page, shots, "03-out-of-rating")


def test_robot_file_with_a_typo_shows_the_field_error(page, shots):
    text = preset_path("paper").read_text().replace("width =", "widht =")
    page.fill("[data-testid=robot-toml]", text)
    page.click("[data-testid=apply-robot]")
    item = page.locator("[data-testid=robot-errors] li[data-field=widht]")
    sync_api.expect(item).to_contain_text("widht: unknown field 'widht'")
    line = 1 + text.splitlines().index(next(t for t in text.splitlines() if t.startswith("widht")))
    assert item.get_attribute("data-line") == str(line)
    assert f"line {line}:" in item.inner_text()
    screenshot(page, shots, "04-robot-typo")


def test_an_uneven_floor_is_solved_and_drawn(page, shots):
    from piezocrawl.ground import Profile

    rev = revision(page)
    page.select_option("[data-testid=ground-kind]", "profile")
    # the field's default: a 0.5 mm step up at the centre, written as the solver's Profile
    assert page.input_value("[data-testid=ground-param]") == "-300:0,0:0,0:0.5,300:0.5"
    page.wait_for_function(f"Number(document.getElementById('shape').dataset.revision) > {rev}")
    page.wait_for_function("piezo.inflight === false && piezo.pending === false")
    eq = solve(load_robot("paper"), [300, 300, 1000, 300, 300],
               ground=Profile((-0.3, 0.0, 0.0, 0.3), (0.0, 0.0, 0.0005, 0.0005)))
    np.testing.assert_allclose(scales(page), eq.actuator_contact_force, rtol=1e-9, atol=1e-12)
    # the floor is drawn in the shape and the true-scale views, with its step
    for view in ("shape", "shape-true"):
        floor = page.locator(f"#{view} [data-testid=ground-profile]")
        assert floor.count() == 1
        ys = {p.split(",")[1] for p in floor.get_attribute("points").split()}
        assert len(ys) == 2  # two levels: 0 and the step's top
    # a ramp whose vertices lie beyond the strip is drawn with its own slope: from its
    # height at the strip's left end (0.5 mm) to that at the right end (5.5 mm)
    # (the outer vertices were moved in with their heights before: found by review)
    ends = page.evaluate("profileOver([[-0.3, 0], [0.3, 0.006]], -0.25, 0.25)")
    assert ends == [[-0.25, pytest.approx(0.0005, rel=1e-12)],
                    [0.25, pytest.approx(0.0055, rel=1e-12)]]
    assert page.evaluate("profileRange({profile: [[-0.3, 0], [0.3, 0.006]]})") == [
        0, pytest.approx(0.0055, rel=1e-12)]
    assert page.errors == []
    screenshot(page, shots, "05-uneven-floor")


def test_gait_animation_runs_and_per_cycle_is_simulate_gaits(page, shots):
    page.click("[data-testid=run-gait]")
    page.wait_for_function(
        "document.querySelector('[data-testid=per-cycle]').dataset.value !== ''", timeout=60_000)
    shown = float(page.get_attribute("[data-testid=per-cycle]", "data-value"))
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_gait(robot, paper_gait(robot), cycles=2, mu=0.3)
    assert shown == pytest.approx(res.steady_per_cycle, rel=1e-9)
    first = int(page.get_attribute("[data-testid=animation]", "data-frame"))
    page.wait_for_timeout(500)
    assert int(page.get_attribute("[data-testid=animation]", "data-frame")) > first + 5
    assert page.locator("[data-testid=steps] tr").count() == 1 + 4 + 1
    assert page.errors == []
    screenshot(page, shots, "06-gait")
