"""The ground types: their values checked at construction, the CLI's and CSV's forms."""

import numpy as np
import pytest

from piezocrawl.errors import ConfigError
from piezocrawl.ground import (
    Foundation,
    Platform,
    Platforms,
    Profile,
    load_profile,
    paper_rig,
    parse_platforms,
)


def test_profile_heights_are_linear_between_vertices_and_the_higher_at_a_step():
    # by hand: a flat run to 0, a 1 mm step up, then a 1 mm rise over 0.3 m
    profile = Profile((-0.3, 0.0, 0.0, 0.3), (0.0, 0.0, 1e-3, 2e-3))
    got = profile(np.array([-0.3, -0.1, 0.0, 0.15, 0.3]))
    assert got == pytest.approx([0.0, 0.0, 1e-3, 1.5e-3, 2e-3], abs=1e-15)


def test_paper_rig_centres_a_platform_under_each_actuator():
    rig = paper_rig()
    assert len(rig) == 5 and rig.rigid
    centres = [(p.start + p.end) / 2 for p in rig]
    assert centres == pytest.approx([-0.2, -0.1, 0.0, 0.1, 0.2], abs=1e-15)
    assert all(p.end - p.start == pytest.approx(0.09) for p in rig)


def test_parse_platforms_reads_millimetres_and_optional_stiffness():
    rig = parse_platforms("-250:-160:5000, -150:-60")
    assert rig.platforms[0] == Platform(-0.25, -0.16, 5000.0)
    assert rig.platforms[1].stiffness is None and not rig.rigid


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: Foundation(-1.0), "ground modulus"),
        (lambda: Foundation(float("nan")), "ground modulus"),
        (lambda: Platform(0.1, 0.0), "platform end"),
        (lambda: Platform(0.0, 0.1, stiffness=0.0), "platform stiffness"),
        (lambda: Platforms((Platform(0.0, 0.2), Platform(0.1, 0.3))), "platforms[1]"),
        (lambda: Profile((0.0, 1.0), (0.0, float("inf"))), "profile height[1]"),
        (lambda: Profile((0.0, -1.0), (0.0, 0.0)), "profile x[1]"),
        (lambda: parse_platforms("1:2:3:4"), "--platforms item 1"),
    ],
)
def test_bad_values_name_their_field(make, field):
    with pytest.raises(ConfigError, match=field.replace("[", r"\[").replace("]", r"\]")):
        make()


def test_load_profile_reads_the_csv_and_names_missing_columns(tmp_path):
    good = tmp_path / "ground.csv"
    good.write_text("x_mm,height_mm\n-300,0\n300,1.5\n")
    profile = load_profile(good)
    assert profile.x == (-0.3, 0.3) and profile.height == pytest.approx((0.0, 1.5e-3))
    profile.check_covers(-0.25, 0.25)
    with pytest.raises(ConfigError, match="covers"):
        profile.check_covers(-0.35, 0.25)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,height_mm\n0,0\n")
    with pytest.raises(ConfigError, match="x_mm"):
        load_profile(bad)
