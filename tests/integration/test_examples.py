"""Every file in examples/ runs; the SE(3) example controller tracks the paper's helix."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import quadsim
from quadsim.cli.main import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SCENARIOS = sorted(EXAMPLES.glob("*.yaml"))
SCRIPTS = sorted(p for p in EXAMPLES.glob("*.py") if "__main__" in p.read_text())


def modules_used_by_scenarios():
    used = set()
    for path in SCENARIOS:
        for entry in yaml.safe_load(path.read_text())["controllers"]:
            if entry["kind"] == "python":
                used.add(entry["class"].split(":")[0].split(".")[0] + ".py")
    return used


def test_every_example_file_is_exercised():
    covered = {p.name for p in SCENARIOS} | {p.name for p in SCRIPTS} | modules_used_by_scenarios()
    assert {p.name for p in EXAMPLES.iterdir() if p.suffix in (".py", ".yaml")} == covered


@pytest.mark.nmpc
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_example_scenario_flies_from_the_cli(path, capsys):
    assert main(["scenario", str(path), "--set", "duration_s=2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^se3: ok;", out, re.MULTILINE)


# Each script with short arguments and a check of what it printed.
SCRIPT_RUNS = {
    "gym_speed.py": (["--episodes", "1", "--duration", "0.5"], r"steps/s median \d+"),
}


# Scripts with a test of their own (which also checks what they print in detail).
OWN_TESTS = {"compare_se3.py"}


def test_every_script_has_a_short_run():
    assert {p.name for p in SCRIPTS} == set(SCRIPT_RUNS) | OWN_TESTS


@pytest.mark.nmpc
@pytest.mark.parametrize("name", sorted(SCRIPT_RUNS))
def test_example_script_runs(name):
    args, expected = SCRIPT_RUNS[name]
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert re.search(expected, done.stdout), done.stdout


def test_compare_script_flies_the_three_controllers_on_both_trajectories():
    done = subprocess.run(
        [
            sys.executable,
            str(EXAMPLES / "compare_se3.py"),
            "--duration",
            "1",
            "--plant",
            "analytic",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    rows = [line.split() for line in done.stdout.splitlines()[1:]]
    assert [(r[0], r[1], r[-1]) for r in rows] == [
        (s, c, "ok") for s in ("helical_se3", "lissajous_se3") for c in ("nmpc", "pd", "se3")
    ]


def fly_se3(duration_s):
    scenario = quadsim.load_scenario(EXAMPLES / "helical_se3.yaml", [f"duration_s={duration_s}"])
    return quadsim.run(scenario, controllers=["se3"])["se3"]


def test_se3_example_closes_the_helix_start_gap_on_mujoco():
    # The helix starts 3 m from the vehicle; measured (2026-12-15, MuJoCo, 10 s): final error
    # 1.28e-6 m, ISE 6.214 m^2 s (all of it in the first seconds). Limits: 10x the error,
    # ISE + 5 %.
    run = fly_se3(10.0)
    error = run.log.ref[-1, 0:3] - run.log.x[-1, 0:3]
    assert run.status == "ok"
    assert float((error**2).sum() ** 0.5) < 1.3e-5
    assert run.metrics["ise"] < 6.53


@pytest.mark.slow
def test_se3_example_tracks_the_helix_for_the_paper_80_s():
    # Measured on MuJoCo, 80 s (2026-12-15): ISE 6.214 m^2 s, ITAE 1.931 m s^2, RMSE 0.2797 m
    # (the NMPC: 5.823 / 48.46; the Table I PD: 13.37 / 103.1). Limits: measured + 5 %; the
    # run is deterministic to round-off.
    run = fly_se3(80.0)
    assert run.status == "ok"
    assert run.metrics["ise"] < 6.53
    assert run.metrics["itae"] < 2.03
    assert run.metrics["rmse_m"] < 0.294
    assert run.metrics["final_error_m"] < 1.3e-5  # measured 1.29e-6 m; limit 10x
