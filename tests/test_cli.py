import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from piezocrawl.cli import format_number, format_table, main
from piezocrawl.errors import PlausibilityWarning


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_laminate_json_keys(capsys):
    code, out, _ = run(capsys, "laminate", "--preset", "paper", "--json")
    assert code == 0
    data = json.loads(out)
    for key in (
        "EI_per_width_Nm",
        "mass_per_area_kg_m2",
        "gamma_per_V_m",
        "neutral_axis_m",
        "actuator_mass_kg",
    ):
        assert key in data
    assert data["EI_per_width_Nm"] == pytest.approx(0.41641, abs=5e-6)
    assert data["mass_per_area_kg_m2"] == pytest.approx(1.46362)
    assert len(data["gamma_per_V_m"]) == 5 and len(data["actuator_mass_kg"]) == 5
    assert data["gamma_per_V_m"][0] == pytest.approx(2.3294e-3, rel=5e-5)


def test_laminate_text_and_robot_file(capsys, tmp_path, paper_text):
    f = tmp_path / "r.toml"
    f.write_text(paper_text)
    code, out, _ = run(capsys, "laminate", "--robot", str(f))
    assert code == 0 and "0.41641 N*m" in out


def test_cli_reports_config_errors(capsys, tmp_path, paper_text):
    f = tmp_path / "r.toml"
    f.write_text(paper_text.replace('thickness = "93 um"', 'thickness = "-93 um"'))
    code, _, err = run(capsys, "laminate", "--robot", str(f))
    assert code == 2
    assert "laminates.mfc.layers[1].thickness" in err and "allowed > 0 m" in err


def test_shape_json(capsys):
    code, out, _ = run(
        capsys, "shape", "--preset", "paper", "--volts", "300,300,1000,300,300", "--json"
    )
    assert code == 0
    data = json.loads(out)
    for key in (
        "contacts",
        "actuator_contact_force_N",
        "max_height_m",
        "projected_length_m",
        "contraction_m",
        "end_clearance_m",
        "success",
    ):
        assert key in data
    assert [c["x_start_m"] * 1e3 for c in data["contacts"]] == pytest.approx(
        [-141.92, 141.92], abs=0.005
    )
    assert len(data["actuator_contact_force_N"]) == 5


def test_shape_model_volts_no_gravity_and_mass(capsys):
    code, out, _ = run(
        capsys, "shape", "--model-volts", "300,300,-588.2352941,300,300", "--no-gravity", "--json"
    )
    assert code == 0
    assert json.loads(out)["contacts"][1]["x_start_m"] * 1e3 == pytest.approx(148.04, abs=0.005)
    code, out, _ = run(
        capsys, "shape", "--volts", "300,50,120,50,0", "--mass=-250:5", "--mass", "250:5"
    )
    assert code == 0 and "contact force per actuator" in out


def test_shape_rating_error(capsys):
    code, _, err = run(capsys, "shape", "--volts", "400,0,0,0,0")
    assert code == 2 and "voltages[0]" in err and "-60 V .. 360 V" in err


def test_shape_plot_is_a_png_and_is_not_overwritten(capsys, tmp_path):
    f = tmp_path / "shape.png"
    code, _, _ = run(capsys, "shape", "--volts", "300,0,0,0,0", "--plot", str(f))
    assert code == 0
    assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run(capsys, "shape", "--volts", "300,0,0,0,0", "--plot", str(f))
    assert code == 2 and "--force" in err
    code, _, _ = run(capsys, "shape", "--volts", "300,0,0,0,0", "--plot", str(f), "--force")
    assert code == 0


def test_shape_reports_asymmetry_beside_the_seesaw(capsys):
    code, out, _ = run(
        capsys, "shape", "--volts", "300,50,120,50,0", "--mass=-250:5", "--mass", "250:5", "--json"
    )
    assert code == 0
    a = json.loads(out)["asymmetry"]
    assert a["raised_end"] == "left"
    assert a["formula_ratio_paper"] == pytest.approx(0.68, abs=0.005)
    assert a["left_half_N"] + a["right_half_N"] == pytest.approx(
        json.loads(out)["weight_N"], rel=1e-9
    )


# ------------------------------------------------------------------ passive strips (#8 item 10)
STEEL_STRIP = """
name = "steel strip"
width = "25 mm"
[laminates.steel]
[[laminates.steel.layers]]
name = "steel foil"
youngs_modulus = "203 GPa"
thickness = "50.8 um"
density = "7.9 g/cm^3"
[[segments]]
kind = "passive"
length = "20 cm"
laminate = "steel"
"""


def test_a_robot_of_passive_strips_only(capsys, tmp_path):
    """One steel layer, no actuator type at all (so no reference type P2 either).

    By hand: EI per width = E h^3 / 12 = 203e9 * (50.8e-6)^3 / 12 = 2.2177e-3 N*m;
    with nothing to curl it the strip lies flat, so one flat contact carries the
    whole weight rho h w L g = 7900 * 50.8e-6 * 0.025 * 0.2 * 9.80665 N = 19.678 mN.
    """
    f = tmp_path / "strip.toml"
    f.write_text(STEEL_STRIP)
    code, out, err = run(capsys, "laminate", "--robot", str(f), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["EI_per_width_Nm"] == pytest.approx(203e9 * 50.8e-6**3 / 12, rel=1e-12)
    assert data["gamma_per_V_m"] == [] and data["model_voltage_per_volt"] == []
    code, out, err = run(capsys, "laminate", "--robot", str(f))
    assert code == 0 and "no actuators" in out
    weight = 7900 * 50.8e-6 * 0.025 * 0.2 * 9.80665
    for volts in ([], ["--volts", ""]):
        code, out, err = run(capsys, "shape", "--robot", str(f), *volts, "--json")
        assert code == 0, err
        data = json.loads(out)
        [contact] = data["contacts"]
        assert contact["kind"] == "flat"
        assert (contact["x_start_m"], contact["x_end_m"]) == pytest.approx((-0.1, 0.1))
        assert data["total_contact_force_N"] == pytest.approx(weight, rel=1e-9)
        assert data["asymmetry"] is None
    code, out, err = run(capsys, "shape", "--robot", str(f), "--model-volts", "")
    assert code == 0, err
    code, out, err = run(capsys, "shape", "--robot", str(f))
    assert code == 0 and "flat" in out
    code, out, err = run(capsys, "shape", "--robot", str(f), "--volts", "300")
    assert code == 2 and "--volts" in err and "no actuators" in err


# ------------------------------------------------------------------ negative values (item 18)
def test_negative_values_follow_their_option(capsys):
    """``--volts -50,...`` and ``--mass -250:5`` as users type them.

    A strip with every actuator off lies flat; a point mass on a flat strip is
    carried by a point force right under it (the moment is constant on a flat
    region, so the distributed force is q g there). So the left half carries
    (m_strip / 2 + 5 g) g and the right half m_strip / 2 g, with m_strip =
    q w 5 L = 1.46362 * 0.025 * 0.5 kg and g = 9.8 m/s^2 (the paper preset).
    """
    m_strip = 1.46362 * 0.025 * 0.5
    code, out, err = run(capsys, "shape", "--volts", "0,0,0,0,0", "--mass", "-250:5", "--json")
    assert code == 0, err
    left, right = json.loads(out)["half_contact_force_N"]
    assert left == pytest.approx((m_strip / 2 + 0.005) * 9.8, rel=1e-5)
    assert right == pytest.approx(m_strip / 2 * 9.8, rel=1e-5)

    # -50 V is inside the P2 rating (-60 .. 360 V); an abbreviated option too
    for option in ("--volts", "--vol"):
        code, out, err = run(capsys, "shape", option, "-50,300,0,0,0", "--json")
        assert code == 0, err
        assert json.loads(out)["voltages_V"] == [-50, 300, 0, 0, 0]
    # outside the rating: the rating error, not argparse's "expected one argument"
    code, out, err = run(capsys, "shape", "--volts", "-100,300,0,0,0")
    assert code == 2 and "voltages[0]" in err and "-60 V .. 360 V" in err
    code, out, err = run(capsys, "shape", "--model-volts", "-50,0,0,0,0", "--json")
    assert code == 0, err
    assert json.loads(out)["model_voltages_V"][0] == pytest.approx(-50)


def test_a_value_that_is_an_option_is_still_an_option(capsys):
    """Only number-like tokens are joined: ``--volts --json`` stays a missing value."""
    with pytest.raises(SystemExit):
        main(["shape", "--volts", "--json"])
    assert "expected one argument" in capsys.readouterr().err


# ------------------------------------------------------------------ paths (item 19)
def _no_solve(*args, **kwargs):
    raise AssertionError("the command computed before checking its output path")


@pytest.mark.parametrize(
    ("plot", "message"),
    [
        ("nodir/x.png", "does not exist"),
        ("x.xyz", "unsupported file type '.xyz'"),
        ("x", "unsupported file type '(none)'"),
    ],
)
def test_bad_plot_path_is_one_line_before_solving(capsys, tmp_path, monkeypatch, plot, message):
    monkeypatch.setattr("piezocrawl.solver.solve", _no_solve)
    code, out, err = run(capsys, "shape", "--volts", "300,0,0,0,0", "--plot", str(tmp_path / plot))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err and err.startswith("piezocrawl: error: --plot")


def test_plot_formats_from_the_extension(capsys, tmp_path):
    f = tmp_path / "shape.svg"
    code, _, err = run(capsys, "shape", "--volts", "300,0,0,0,0", "--plot", str(f))
    assert code == 0, err
    assert b"<svg" in f.read_bytes()[:2000]


def test_existing_plot_refused_before_solving(capsys, tmp_path, monkeypatch):
    f = tmp_path / "shape.png"
    f.write_bytes(b"user's file")
    monkeypatch.setattr("piezocrawl.solver.solve", _no_solve)
    code, _, err = run(capsys, "shape", "--volts", "300,0,0,0,0", "--plot", str(f))
    assert code == 2 and "--force" in err
    assert f.read_bytes() == b"user's file"


def test_out_dir_that_cannot_be_created(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("piezocrawl.reproduce.run", _no_solve)
    a_file = tmp_path / "file"
    a_file.write_text("")
    for out_dir, message in [
        (a_file, "is a file"),
        (a_file / "sub", "is not a directory"),
    ]:
        code, out, err = run(capsys, "reproduce", "--out", str(out_dir))
        assert code == 2 and out == "" and err.count("\n") == 1 and message in err


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_out_dir_on_a_virtual_file_system(capsys, monkeypatch):
    """/proc accepts no new entries even for root (os.access says it would)."""
    monkeypatch.setattr("piezocrawl.reproduce.run", _no_solve)
    code, _, err = run(capsys, "reproduce", "--out", "/proc/piezocrawl-out")
    assert code == 2 and "--out: cannot create" in err and err.count("\n") == 1


def test_closed_pipe_exits_quietly():
    """The reader is gone before the first write (``| head`` that already quit)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "piezocrawl", "laminate"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()
    err = proc.stderr.read()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 0
    assert err == b""


def test_binary_robot_file_is_not_toml_text(capsys, tmp_path):
    f = tmp_path / "robot.png"
    f.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    code, _, err = run(capsys, "laminate", "--robot", str(f))
    assert code == 2 and err.count("\n") == 1
    assert "--robot" in err and "not TOML text" in err and "0x89" in err


# ------------------------------------------------------------------ tables (item 20)
def _table_rows(out: str, header_start: str) -> tuple[list[str], list[list[str]]]:
    """Split a printed table into cells: columns are at least two spaces apart."""
    lines = out.splitlines()
    k = next(
        i
        for i, line in enumerate(lines)
        if re.split(r"\s{2,}", line.strip())[0] == header_start and "  " in line.strip()
    )
    header = re.split(r"\s{2,}", lines[k].strip())
    rows = []
    for line in lines[k + 1 :]:
        cells = re.split(r"\s{2,}", line.strip())
        if len(cells) != len(header):
            break
        rows.append(cells)
    return header, rows


def test_laminate_table_keeps_huge_masses_apart(capsys, tmp_path, paper_text):
    """A 10 km wide strip: each 10 cm actuator weighs q w L = 1.46362 * 1e4 * 0.1 kg
    = 1.46362e6 g, eleven characters at three decimals, wider than the old column.
    Long labels must not run into the type column either."""
    text = paper_text.replace('width = "25 mm"', 'width = "10 km"').replace(
        'label = "#1"', 'label = "left-end-actuator-number-one"'
    )
    f = tmp_path / "wide.toml"
    f.write_text(text)
    code, out, err = run(capsys, "laminate", "--robot", str(f))
    assert code == 0, err
    assert "warning: " in err and "width: 10000 m is implausible" in err
    header, rows = _table_rows(out, "actuator")
    assert len(rows) == 5 and len(header) == 5
    assert rows[0][0] == "left-end-actuator-number-one" and rows[0][1] == "P2"
    for cells in rows:
        assert float(cells[3]) == pytest.approx(1.46362e6, rel=1e-5)
        assert float(cells[2]) in (
            pytest.approx(2.3294e-3, rel=1e-4),
            pytest.approx(1.3702e-3, rel=1e-4),
        )


def test_shape_table_shows_tiny_forces(capsys, tmp_path, paper_text):
    """A 1 nm wide paper robot with every actuator off lies flat on one contact
    carrying its weight q w 5 L g = 1.46362 * 1e-9 * 0.5 * 9.8 N = 7.1717e-9 N,
    7.17e-6 mN: the old fixed four decimals printed it as 0.0000."""
    f = tmp_path / "thin.toml"
    f.write_text(paper_text.replace('width = "25 mm"', 'width = "1 nm"'))
    code, out, err = run(capsys, "shape", "--robot", str(f), "--volts", "0,0,0,0,0")
    assert code == 0, err
    assert "width: 1e-09 m is implausible" in err
    header, rows = _table_rows(out, "contact")
    assert header == ["contact", "from (mm)", "to (mm)", "force (mN)"]
    [(kind, start, end, force)] = rows
    assert kind == "flat" and float(start) == -250 and float(end) == 250
    assert float(force) == pytest.approx(1.46362e-9 * 0.5 * 9.8 * 1e3, rel=1e-4)


@pytest.mark.parametrize("value", [1e-12, 1234567.0, -1234567.0, 12345678.9, 0.0, -3e-9])
def test_format_number_keeps_the_value(value):
    """Whatever the magnitude, the printed text reads back as the value (to its digits)."""
    text = format_number(value, 3)
    assert " " not in text
    assert float(text) == pytest.approx(value, rel=1e-3, abs=0 if value else 1e-300)


def test_format_table_columns_never_touch():
    rows = [["a", format_number(1e-12, 3), format_number(1234567.0, 3)], ["bb", "1.000", "-2.000"]]
    text = format_table(["name", "x", "y"], rows)
    for line, expected in zip(text.splitlines(), [["name", "x", "y"], *rows], strict=True):
        assert re.split(r"\s{2,}", line.strip()) == expected


# ------------------------------------------------------------------ help, version (item 22)
def test_help_shows_defaults(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["gait", "--help"])
    assert exc.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "kinetic friction coefficient (default: 0.3)" in text
    assert "--cycles CYCLES (default: 5)" in text
    assert "(default: 0.0)" in text  # a zero default is still a default
    assert "(default: False)" not in text and "(default: None)" not in text


def test_version_is_the_installed_one(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"piezocrawl {version('piezocrawl')}"


def test_laminate_lists_every_laminate(capsys, tmp_path):
    """The robot-file example of the docs has an MFC stack and a bare steel foil.

    By hand for the foil: EI per width = E h^3 / 12 = 203e9 * (50.8e-6)^3 / 12
    = 2.2177e-3 N*m, q = rho h = 7900 * 50.8e-6 = 0.40132 kg/m^2, neutral axis
    at mid-thickness, 25.40 um.
    """
    docs = Path(__file__).resolve().parent.parent / "docs" / "robot-file.md"
    [block] = re.findall(r"```toml\n(.*?)```", docs.read_text(), re.S)
    f = tmp_path / "robot.toml"
    f.write_text(block)
    code, out, err = run(capsys, "laminate", "--robot", str(f))
    assert code == 0, err
    header, rows = _table_rows(out, "name")
    assert [r[0] for r in rows] == ["mfc", "foil"]
    foil = dict(zip(header, rows[1], strict=True))
    assert float(foil["EI per width (N*m)"]) == pytest.approx(203e9 * 50.8e-6**3 / 12, rel=1e-4)
    assert float(foil["mass per area (kg/m^2)"]) == pytest.approx(7900 * 50.8e-6, rel=1e-4)
    assert float(foil["neutral axis (um)"]) == pytest.approx(25.40)
    assert float(foil["thickness (um)"]) == pytest.approx(50.80)


def test_gait_plot_path_checked_before_simulating(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("piezocrawl.gait.simulate_gait", _no_solve)
    code, out, err = run(capsys, "gait", "--cycles", "1", "--plot", str(tmp_path / "gait.xyz"))
    assert code == 2 and out == "" and "unsupported file type '.xyz'" in err


def test_shape_clamp_and_g(capsys):
    """`--clamp left` with #1 at 300 V on the paper preset: the first actuator's root lies
    flat against the clamp, so the clamp carries no force and holds the couple
    EI kappa0 = (0.41641 N m x 0.025) x (2.3294e-3 x 300) /m = 7.2748e-3 N m (paper
    Sec. V-A: the flat part carries q g, the lift-off point q g L_SUS, the clamp the rest).
    `--g 39.2` is four times Earth's gravity: ground plus clamp carry the weight
    q w L g = 1.46362 x 0.025 x 0.5 x 39.2 N = 0.71717 N."""
    code, out, err = run(
        capsys, "shape", "--volts", "300,0,0,0,0", "--clamp", "left", "--g", "39.2", "--json"
    )
    assert code == 0, err
    data = json.loads(out)
    [reaction] = data["clamp_reactions"]
    assert reaction["side"] == "left"
    assert reaction["force_N"] == pytest.approx(0.0, abs=1e-9)
    assert reaction["moment_Nm"] == pytest.approx(0.41641 * 0.025 * 2.3294e-3 * 300, rel=1e-4)
    ground = sum(c["force_N"] for c in data["contacts"])
    assert ground + reaction["force_N"] == pytest.approx(1.46362 * 0.025 * 0.5 * 39.2, rel=1e-4)
    code, out, err = run(capsys, "shape", "--volts", "300,0,0,0,0", "--clamp", "left")
    assert code == 0 and "clamp left: force" in out
    code, out, err = run(capsys, "shape", "--volts", "0,0,0,0,0", "--g", "98000")
    assert code != 0 and "g: out of range" in err and "not a factor" in err


# ------------------------------------------------------------------ a newcomer's run
def test_mass_errors_name_the_option_and_its_units(capsys):
    """Five 100 mm actuators make a 500 mm strip: ``--mass`` positions lie in
    -250 .. 250 mm from the centre, and the message says so in the mm and g typed,
    under the option's name, not the API's ``masses[0].position`` in metres."""
    volts = ("--volts", "300,300,1000,300,300")
    code, out, err = run(capsys, "shape", *volts, "--mass", "300:5")
    assert code == 2 and out == ""
    assert "--mass 300:5" in err and "-250 .. 250 mm" in err and "got 300 mm" in err
    assert "masses[" not in err and " m " not in err
    code, _, err = run(capsys, "shape", *volts, "--mass", "0:-5")
    assert code == 2 and "--mass 0:-5" in err and "allowed >= 0 g, got -5 g" in err
    # the strip's ends themselves are on it
    for end in ("250:5", "-250:5"):
        code, _, err = run(capsys, "shape", *volts, "--mass", end)
        assert code == 0, err


def test_volts_take_units_as_robot_files_do(capsys):
    """``300V`` and ``1kV`` are 300 V and 1000 V (pint), so the physical voltages of
    the paper's gait read back as (300, 300, 1000, 300, 300) V."""
    code, out, err = run(capsys, "shape", "--volts", "300V,300 V,1kV,0.3kV,300", "--json")
    assert code == 0, err
    assert json.loads(out)["voltages_V"] == pytest.approx([300, 300, 1000, 300, 300])
    code, _, err = run(capsys, "shape", "--volts", "300,300,1000,300,300 s")
    assert code == 2 and "--volts: value 5 ('300 s')" in err and "with a unit" in err
    code, _, err = run(capsys, "shape", "--model-volts", "0,0,abc,0,0")
    assert code == 2 and "--model-volts: value 3 ('abc')" in err


def test_plausibility_warning_is_one_line_on_the_command_line(capsys, tmp_path, paper_text):
    """A plain ``width = 25`` is 25 m: the CLI says so in one ``warning:`` line, without
    Python's module path and source line; a Python caller still gets the warning."""
    f = tmp_path / "metres.toml"
    f.write_text(paper_text.replace('width = "25 mm"', "width = 25"))
    code, _, err = run(capsys, "laminate", "--robot", str(f))
    assert code == 0
    assert err.splitlines() == [
        f"warning: {f}: width: 25 m is implausible for a length (plausible 0.0001 .. 10 m); "
        'a plain number is in SI units (m): did you mean 25 mm? Write "25 mm"'
    ]
    from piezocrawl import load_robot

    with pytest.warns(PlausibilityWarning, match="width: 25 m is implausible"):
        load_robot(f)


@pytest.mark.parametrize(
    "argv, prog",
    [
        ([], "piezocrawl"),
        (["crawl"], "piezocrawl"),
        (["laminate", "--preset", "nope"], "piezocrawl laminate"),
        (["shape", "--g", "abc"], "piezocrawl shape"),
        (["shape", "--clamp", "middle"], "piezocrawl shape"),
        (["gait", "--cycles", "x"], "piezocrawl gait"),
        (["gait", "--mode", "exact"], "piezocrawl gait"),
        (["reproduce"], "piezocrawl reproduce"),
        (["shape", "--bogus"], "piezocrawl shape"),
        (["laminate", "--allow-out-of-rating"], "piezocrawl laminate"),
    ],
)
def test_usage_errors_are_one_line(capsys, argv, prog):
    """docs/cli.md: a usage error is one ``piezocrawl: error:`` line and a pointer to
    the help of the command concerned, not the usage block."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1, err
    assert err.startswith("piezocrawl: error: ") and f"(see '{prog} --help')" in err
    assert "usage:" not in err


@pytest.mark.parametrize(
    "value, decimals, round_off, text",
    [
        (-6.94e-15, 2, 5e-10, "0.00"),  # a position on a 500 mm strip, in mm
        (2.0329e-17, 4, 5e-10, "0.0000"),
        (-0.0, 4, 0.0, "0.0000"),
        (7.1717e-6, 4, 1e-13, "7.1717e-06"),  # small but real: kept
        (-0.056, 3, 5e-10, "-0.056"),
    ],
)
def test_round_off_prints_as_an_unsigned_zero(value, decimals, round_off, text):
    assert format_number(value, decimals, round_off) == text


def test_shape_text_prints_round_off_as_zero(capsys):
    """Both ends clamped at g = 0 with the paper's symmetric voltages: no weight and a
    mirror-symmetric strip, so the two clamp forces are equal, sum to zero and hence are
    0; the highest point is the centre, x = 0; a clamped end is at y = 0. Only the
    couples are non-zero."""
    code, out, err = run(
        capsys, "shape", "--volts", "300,300,1000,300,300", "--g", "0", "--clamp", "both"
    )
    assert code == 0, err
    assert "clamp left: force 0.0000 mN" in out and "clamp right: force 0.0000 mN" in out
    assert re.search(r"max height \d+\.\d{3} mm at 0\.00 mm", out)
    assert "end clearance 0.0000 / 0.0000 mm" in out
    assert "e-1" not in out and "-0.0" not in out


def test_mass_help_example_works_as_typed(capsys):
    """``shape --help`` shows a negative --mass as typed (no ``--mass=`` workaround),
    and that example runs."""
    with pytest.raises(SystemExit):
        main(["shape", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    [example] = re.findall(r"e\.g\. (--mass -?\d+:\d+)", text)
    code, _, err = run(capsys, "shape", "--volts", "0,0,0,0,0", *example.split())
    assert code == 0, err
    assert "--mass=" not in text


def test_robot_file_drive_out_of_rating_offers_no_flag(capsys, tmp_path, paper_text):
    """400 V on a P2 actuator (rated -60 .. 360 V) in a robot file's drive: every command
    refuses the file, and none accepts an override for it, so none is offered."""
    text = re.sub(r'on_voltages = \["300 V"', 'on_voltages = ["400 V"', paper_text)
    assert text != paper_text
    f = tmp_path / "hot.toml"
    f.write_text(text)
    for argv in (["laminate"], ["shape", "--volts", "0,0,0,0,0", "--allow-out-of-rating"]):
        code, out, err = run(capsys, *argv, "--robot", str(f))
        assert code == 2 and out == ""
        assert "drive.on_voltages[0]" in err and "-60 V .. 360 V" in err
        assert "--allow-out-of-rating" not in err and "must lie within the ratings" in err


@pytest.mark.parametrize("command", ["laminate", "shape", "gait", "reproduce"])
def test_command_options_are_the_ones_the_usage_shows(capsys, command):
    """``command_options()`` is the CLI's own record of its options (docs/cli.md's check
    walks it); argparse's usage line, which argparse renders from its own internals, must
    show exactly the same ones (``--help`` aside: the usage shows ``-h``). The options of a
    mutually exclusive group (``--preset | --robot``, ``--no-gravity | --g``) count: they
    are added through the group, not the parser."""
    from piezocrawl.cli import command_options

    with pytest.raises(SystemExit):
        main([command, "--help"])
    usage = capsys.readouterr().out.split("\n\n", 1)[0]
    shown = set(re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", usage))
    recorded = command_options()[command]
    assert len(recorded) == len(set(recorded))
    assert set(recorded) - {"--help"} == shown


# ------------------------------------------------------------------ the gait's text report
FAST_GAIT = ("gait", "--cycles", "1", "--fixed-substeps", "--substeps", "3", "--no-progress")


def test_gait_text_energy_known_and_unknown(capsys, tmp_path, paper_text):
    """The paper preset's M8514 capacitances drive (300, 300, 1000, 300, 300) V once
    on and off per cycle: 4 x 92.82 nF x (300 V)^2 + 3.57 nF x (1000 V)^2 = 36.985 mJ.
    Without capacitances in the robot file the energy is unknown, and the line names
    both actuator types and the tables where a capacitance would go."""
    code, out, err = run(capsys, *FAST_GAIT)
    assert code == 0, err
    energy = 4 * 92.82e-9 * 300**2 + 3.57e-9 * 1000**2
    assert f"  energy per cycle: {energy * 1e3:.3f} mJ\n" in out
    text = re.sub(r"(?m)^capacitance\w* = .*$", "", paper_text)
    assert text != paper_text
    f = tmp_path / "no-capacitance.toml"
    f.write_text(text)
    code, out, err = run(capsys, *FAST_GAIT, "--robot", str(f))
    assert code == 0, err
    assert (
        "  energy per cycle: unknown (actuator type P1, P2 has no capacitance: give "
        "capacitance, or capacitance_per_area and active_area, in [actuator_types.P1] and "
        "[actuator_types.P2] of the robot file)\n"
    ) in out


def test_gait_text_on_a_steep_incline(capsys):
    """40 deg: tan 40 deg = 0.839 is above mu = mu_static = 0.3, so Coulomb friction cannot
    hold the robot even at rest: it slides in the first step, and the report has no step
    table and no motion per cycle, only where it slid and the warning. 20 deg in ideal
    mode: tan 20 deg = 0.364 > 0.3 as well, but ideal anchoring holds a foot by
    assumption, so the motion is reported with the caveat next to it."""
    code, out, err = run(capsys, *FAST_GAIT, "--incline-deg", "40")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].endswith(", 40 deg incline")
    assert "  the robot slides down the incline in step 1 of the first cycle" in lines
    assert not any(line.lstrip().startswith(("step ", "per cycle")) for line in lines)
    assert lines[-1].startswith("  warning: the robot slides down the 40 deg incline")
    code, out, err = run(capsys, *FAST_GAIT, "--mode", "ideal", "--incline-deg", "20")
    assert code == 0, err
    lines = out.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("  per cycle "))
    assert lines[k + 1] == (
        "  (ideal anchoring assumes a foot holds, but static friction cannot hold the robot "
        "at rest on this 20 deg incline: see the warning below)"
    )
    assert "tan 20 deg = 0.364 > mu_static = 0.3" in lines[-1]


def test_gait_text_step_table_and_repeats(capsys):
    """A step table row per step of the gait (the paper's four), in its order; in ideal
    mode the robot's state at the start of a cycle is the same from the second on, so
    four cycles are simulated as two and the report says so."""
    code, out, err = run(
        capsys, "gait", "--mode", "ideal", "--cycles", "4", "--substeps", "3", "--no-progress"
    )
    assert code == 0, err
    labels = ["1: right end up", "2: middle on", "3: left end up", "4: middle off"]
    lines = out.splitlines()
    k = next(i for i, line in enumerate(lines) if line.split()[:3] == ["step", "left", "tip"])
    assert [line[2:24].rstrip() for line in lines[k + 1 : k + 5]] == labels
    assert lines[k + 5].startswith("  per cycle ")
    assert "(the steady cycle: repeats from cycle 2)" in out
    assert (
        "  simulated 2 cycle(s); the others repeat the last one (same shape and friction "
        "state at its start)"
    ) in out.splitlines()
    assert re.search(r"substeps per step 3, 3, 3, 3: per cycle converged to [\d.]+ um", out)
