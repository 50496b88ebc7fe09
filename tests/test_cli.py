import json

import pytest

from piezocrawl.cli import main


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
