"""``quadsim validate-model`` through ``quadsim.cli.main.main``."""

from __future__ import annotations

import json

import pytest

from quadsim.cli.main import main
from quadsim.paths import default_model_path

REQUIRED_KEYS = {
    "mass_kg",
    "inertia_kgm2",
    "hover_rotor_speed_rad_s",
    "max_position_error_m",
    "max_velocity_error_m_s",
    "max_attitude_error_rad",
    "pass",
    "tolerances",
    "sequences",
}


def test_validate_model_passes_and_writes_json_when_shipped_model(tmp_path, capsys):
    out = tmp_path / "sub" / "check.json"
    assert main(["validate-model", "--json", str(out)]) == 0
    assert "PASS" in capsys.readouterr().out
    result = json.loads(out.read_text())
    assert REQUIRED_KEYS <= result.keys()
    assert result["pass"] is True
    assert result["mass_kg"] == 1.587
    assert result["inertia_kgm2"] == [0.0153, 0.0153, 0.0307]
    assert result["hover_rotor_speed_rad_s"] == pytest.approx(1293.688, abs=1e-3)
    assert result["max_position_error_m"] <= result["tolerances"]["position_m"]
    names = [s["name"] for s in result["sequences"]]
    assert names == ["hover", "thrust_step", "roll_pulse", "pitch_pulse", "yaw_pulse", "random"]


def test_validate_model_fails_with_exit_1_when_integrator_is_first_order(tmp_path, capsys):
    path = tmp_path / "euler.xml"
    path.write_text(
        default_model_path().read_text().replace('integrator="RK4"', 'integrator="Euler"')
    )
    assert main(["validate-model", "--model", str(path)]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_validate_model_exits_2_naming_file_when_path_missing(tmp_path, capsys):
    path = tmp_path / "nope.xml"
    assert main(["validate-model", "--model", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "not found" in err and len(err.strip().splitlines()) == 1


def test_validate_model_exits_2_naming_file_when_xml_malformed(tmp_path, capsys):
    path = tmp_path / "broken.xml"
    path.write_text("<mujoco><worldbody>")
    assert main(["validate-model", "--model", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "does not compile" in err and len(err.strip().splitlines()) == 1


def test_validate_model_exits_2_when_model_is_not_a_quadrotor(tmp_path, capsys):
    path = tmp_path / "arm.xml"
    path.write_text(
        '<mujoco><worldbody><body><joint type="hinge"/><geom size="0.1"/></body></worldbody>'
        "</mujoco>"
    )
    assert main(["validate-model", "--model", str(path)]) == 2
    assert "free joint" in capsys.readouterr().err
