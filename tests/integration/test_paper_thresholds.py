"""The paper's two 80 s scenarios on MuJoCo, guarded by the thresholds in their YAML files.

Each limit sits in the scenario file with the measured value beside it (docs: the scenario's
``thresholds:`` comments). Beyond the file's thresholds this checks the paper's comparison as far
as it holds on our bench: the NMPC beats the Table I PD on ISE and ITAE on both trajectories.
Against our own re-tuned PD there is no ranking to keep: each is held to its own measured value
(the last test), so an improvement of either passes and a regression of either fails.
"""

import numpy as np
import pytest

from quadsim.analysis.results import check_thresholds, results_document
from quadsim.scenario.loading import load_scenario
from quadsim.sim.runner import run_scenario

pytestmark = [pytest.mark.slow, pytest.mark.nmpc]

STUDIES = ("helical", "lissajous")


@pytest.fixture(scope="module", params=STUDIES)
def flown(request):
    scenario = load_scenario(request.param)
    assert scenario.plant.kind.value == "mujoco" and scenario.duration_s == 80.0
    results = run_scenario(scenario)
    return scenario, {r.spec.name: r for r in results}, results_document(scenario, results)


def test_paper_scenario_meets_every_threshold_in_its_file(flown):
    scenario, _, doc = flown
    assert len(scenario.thresholds) >= 8
    failures = check_thresholds(doc, scenario.thresholds)
    assert not failures, f"{scenario.source}:\n" + "\n".join(failures)


def test_paper_scenario_has_no_divergence(flown):
    _, runs, _ = flown
    assert {name: r.status for name, r in runs.items()} == dict.fromkeys(runs, "ok")


def test_nmpc_beats_table1_pd_on_ise_and_itae(flown):
    scenario, runs, _ = flown
    nmpc, pd = runs["nmpc"].metrics, runs["pd"].metrics
    assert nmpc.ise < pd.ise, f"{scenario.name}: ISE nmpc {nmpc.ise:.4g} vs pd {pd.ise:.4g}"
    assert nmpc.itae < pd.itae, f"{scenario.name}: ITAE nmpc {nmpc.itae:.4g} vs pd {pd.itae:.4g}"


def test_nmpc_commands_stay_within_table2_bounds(flown):
    _, runs, _ = flown
    nmpc = runs["nmpc"]
    config = nmpc.spec.config
    command = nmpc.log.command
    assert np.all(command >= np.array(config.u_min) - 1e-9)
    assert np.all(command <= np.array(config.u_max) + 1e-9)
    assert np.max(np.abs(nmpc.log.x[:, 6:8])) <= config.max_tilt_rad + 1e-4  # measured 0.6000001


def test_nmpc_solver_never_fails_and_stays_real_time(flown):
    _, runs, _ = flown
    metrics = runs["nmpc"].metrics
    assert metrics.solver_failures == 0 and metrics.solver_not_converged == 0
    # A generous functional bound, not a benchmark: 8001 calls must average well under the 10 ms
    # control period (measured median ~0.95 ms; timing belongs to `quadsim bench`).
    assert metrics.solve_ms["median"] < 10.0


# Measured on MuJoCo, this repository as shipped (2026-12-13; see the scenario files' comments).
# Each controller is held to its own value, never to the other's: an NMPC that improves, or a
# re-tuned PD that does, keeps passing; either one regressing fails.
MEASURED = {
    "helical": {
        "nmpc": {"ise": 5.8227, "itae": 48.464},
        "pd_tuned": {"ise": 5.9898, "itae": 46.211},
    },
    "lissajous": {
        "nmpc": {"ise": 5.987e-4, "itae": 0.8316},
        "pd_tuned": {"ise": 1.3473e-4, "itae": 1.1508},
    },
}
MARGIN = 1.05  # the regression margin of the scenario files' thresholds


@pytest.mark.parametrize("controller", ["nmpc", "pd_tuned"])
def test_nmpc_and_retuned_pd_each_stay_within_their_measured_values(flown, controller):
    scenario, runs, _ = flown
    metrics = runs[controller].metrics
    for name, measured in MEASURED[scenario.name][controller].items():
        value = getattr(metrics, name)
        assert 0.0 < value <= measured * MARGIN, (
            f"{scenario.name} {controller}.{name} = {value:.5g}"
        )
        # The file's own threshold guards the same number, so a CI run checks it either way.
        assert scenario.thresholds[f"{controller}.{name}"] == pytest.approx(
            measured * MARGIN, rel=0.01
        )
