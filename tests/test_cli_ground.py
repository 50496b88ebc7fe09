"""``piezocrawl shape --platforms ... / --ground FILE``: the ground options, their JSON
and their errors (the numbers themselves: tests/test_platforms.py, test_profile.py)."""

import json

import pytest

from piezocrawl import load_robot, solve
from piezocrawl.cli import main
from piezocrawl.ground import paper_rig

RIG = "-245:-155,-145:-55,-45:45,55:145,155:245"
V = ("--volts", "0,100,0,0,50")


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_platforms_json_has_each_scale_reading(capsys):
    code, out, err = run(capsys, "shape", *V, "--platforms", RIG, "--json")
    assert code == 0, err
    data = json.loads(out)
    expected = solve(load_robot("paper"), [0, 100, 0, 0, 50], ground=paper_rig())
    assert data["platform_forces_N"] == pytest.approx(list(expected.platform_forces), abs=1e-15)
    assert data["ground"] == "Platforms" and data["spring_residual_N"] is None
    assert sum(data["platform_forces_N"]) == pytest.approx(data["weight_N"], rel=1e-12)


def test_platforms_text_and_springs(capsys):
    code, out, err = run(capsys, "shape", *V, "--platforms", RIG)
    assert code == 0, err
    assert "force on each platform (mN):" in out
    springs = ",".join(f"{item}:1000" for item in RIG.split(","))
    code, out, err = run(capsys, "shape", *V, "--platforms", springs, "--json")
    assert code == 0, err
    data = json.loads(out)
    for h, f in zip(data["platform_heights_m"], data["platform_forces_N"], strict=True):
        assert -1000 * h == pytest.approx(f, abs=1e-9 * data["weight_N"])


def test_ground_file(capsys, tmp_path):
    path = tmp_path / "step.csv"
    path.write_text("x_mm,height_mm\n-300,0\n20,0\n20,0.5\n300,0.5\n")
    code, out, err = run(capsys, "shape", "--volts", "0,0,0,0,0", "--ground", str(path), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["ground"] == "Profile" and "platform_forces_N" not in data
    assert [c["x_start_m"] for c in data["contacts"]][1] == pytest.approx(0.02, abs=1e-15)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--platforms", "-245:-100,-150:0"), "must not overlap"),
        (("--platforms", "0:100"), "do not carry the strip"),
        (("--platforms", "300:400"), "no platform lies under the strip"),
        (("--platforms", "0:x"), "--platforms item 1"),
        (("--platforms", "0:100:-5"), "stiffness"),
        (("--ground", "nope.csv"), "--ground: no such file"),
        (("--platforms", RIG, "--clamp", "left"), "clamp"),
    ],
)
def test_ground_errors_say_what_is_wrong(capsys, args, message):
    code, out, err = run(capsys, "shape", *V, *args)
    assert code == 2 and out == ""
    assert message in err


def test_a_profile_short_of_the_strip(capsys, tmp_path):
    path = tmp_path / "short.csv"
    path.write_text("x_mm,height_mm\n-200,0\n300,0.5\n")
    code, _, err = run(capsys, "shape", *V, "--ground", str(path))
    assert code == 2 and "covers -200 .. 300 mm" in err and "extend it past both ends" in err


def test_platforms_and_ground_exclude_each_other(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["shape", *V, "--platforms", RIG, "--ground", str(tmp_path / "g.csv")])


def test_ground_modulus_solves_on_a_foundation(capsys):
    """--ground-modulus K: the pressure carries the weight, and a stiffer bed presses
    in less (the penetration of a uniformly loaded strip is q g / k: a hundredfold
    stiffer bed, a hundredth of the depth, to the error bound)."""
    depths = []
    for k in (1e7, 1e9):
        code, out, err = run(capsys, "shape", "--volts", "0,0,0,0,0", "--ground-modulus",
                             f"{k:g}", "--json")
        assert code == 0, err
        data = json.loads(out)
        assert data["foundation"]["modulus_N_m3"] == k
        assert data["total_contact_force_N"] == pytest.approx(data["weight_N"], rel=1e-9)
        depths.append(-data["certificate"]["min_height_m"])
    assert depths[0] / depths[1] == pytest.approx(100, rel=1e-6)
    code, out, err = run(capsys, "shape", "--volts", "0,0,0,0,0", "--ground-modulus", "-1")
    assert code != 0 and "--ground-modulus -1" in err and "> 0 N/m^3" in err


def test_sensitivity_on_a_foundation_is_taken_on_that_foundation(capsys):
    """shape --ground-modulus K --sensitivity: the derivatives are the foundation's (its
    modulus is a parameter; a ground step is not), not the rigid ground's."""
    code, out, err = run(capsys, "shape", "--volts", "300,300,1000,300,0",
                         "--ground-modulus", "1e8", "--sensitivity", "--json")
    assert code == 0, err
    names = [r["name"] for r in json.loads(out)["sensitivity"]["parameters"]]
    assert "foundation_modulus" in names and not any(n.startswith("ground_step") for n in names)


@pytest.mark.parametrize("bad", ["-5", "0", "nan"])
def test_dynamics_ground_modulus_error_names_the_flag(capsys, bad):
    """dynamics --ground-modulus K with K <= 0 or NaN: an error naming the flag and the
    allowed range, before any simulation."""
    code, out, err = run(capsys, "dynamics", "--freq", "10",
                         "--ground-modulus", bad)
    assert code != 0 and f"--ground-modulus {bad}" in err
    assert "N/m^3" in err or "finite" in err
