"""NMPC in closed loop on the analytic plant (1 ms RK4, controller every 10 ms, ZOH).

Thresholds are measured values with margin; the measured value sits beside each one. Timing is
not tested here (``quadsim bench`` measures it).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from controllers.base import SolverStatus, State
from controllers.nmpc import NMPCConfig
from quadsim.bench import run_mode
from quadsim.cli import main
from quadsim.trajectories.helix import Helix
from quadsim.trajectories.setpoint import Hover

pytestmark = pytest.mark.nmpc


def _on_helix() -> State:
    """On the helix's start point with its velocity: tracking without the 3 m initial step."""
    r0 = Helix().sample(np.array([0.0]))
    return State.from_vector(np.r_[r0.pos_w[0], r0.vel_w[0], np.zeros(6)])


def _err_norm(run) -> np.ndarray:
    return np.linalg.norm(run.pos_err_m, axis=1)


def test_nmpc_holds_hover():
    x0 = State.from_vector(np.r_[0.0, 0.0, 1.0, np.zeros(9)])
    run = run_mode("rti", Hover(position_w=(0.0, 0.0, 1.0)), 2.0, x0=x0)
    assert np.max(_err_norm(run)) < 1e-6  # measured 0.0 (the model is the plant)
    assert np.all(run.status == SolverStatus.OK)


def test_nmpc_settles_on_an_offset_hover_point():
    x0 = State.from_vector(np.r_[0.0, 0.0, 1.0, np.zeros(9)])
    run = run_mode("rti", Hover(position_w=(0.5, -0.3, 1.2)), 4.0, x0=x0)
    assert _err_norm(run)[-1] < 0.03  # measured 0.0161 m after 4 s


def test_nmpc_tracks_a_helical_segment_from_on_the_reference():
    run = run_mode("rti", Helix(), 10.0, x0=_on_helix())
    err = _err_norm(run)
    assert run.ise_m2s < 3e-3  # measured 2.08e-3 m^2 s
    assert np.max(err) < 0.03  # measured 0.0186 m
    assert err[-1] < 0.03  # measured 0.0146 m
    assert not run.fallback.any()


def test_nmpc_recovers_from_the_papers_helical_start():
    # x0 = 0 with the reference 3 m away: the transient nears pitch pi/2 (docs/nmpc.md).
    run = run_mode("rti", Helix(), 10.0)
    assert _err_norm(run)[-1] < 0.02  # measured 0.0045 m at 10 s
    assert run.ise_m2s < 80.0  # measured 55.2 m^2 s (IPOPT: 26.6; see docs/nmpc.md)
    assert not run.fallback.any()


def test_commands_stay_within_bounds_in_closed_loop():
    cfg = NMPCConfig()
    run = run_mode("rti", Helix(), 3.0, config=cfg)
    assert np.all(run.command >= np.array(cfg.u_min))
    assert np.all(run.command <= np.array(cfg.u_max))
    assert run.saturated.any()  # the 3 m step saturates the rotors; reported, not hidden


def test_forced_failures_are_counted_and_the_run_completes():
    cfg = NMPCConfig(inject_failures_at=tuple(range(100, 105)))
    run = run_mode("rti", Helix(), 3.0, config=cfg, x0=_on_helix())
    assert int(np.sum(run.status == SolverStatus.FAILED)) == 5
    assert int(run.fallback.sum()) == 5
    assert run.status.size == 300
    assert np.max(_err_norm(run)) < 0.03  # measured 0.0187 m: 50 ms on the shifted plan


def test_two_runs_from_reset_give_identical_logs():
    first = run_mode("rti", Helix(), 1.0)
    second = run_mode("rti", Helix(), 1.0)
    assert np.array_equal(first.command, second.command)
    assert np.array_equal(first.pos_err_m, second.pos_err_m)


@pytest.mark.slow
def test_rti_and_ipopt_agree_on_a_helical_segment():
    fast = run_mode("rti", Helix(), 3.0, x0=_on_helix())
    slow = run_mode("ipopt", Helix(), 3.0, x0=_on_helix())
    assert np.all(slow.status == SolverStatus.OK)
    rel = abs(fast.ise_m2s - slow.ise_m2s) / slow.ise_m2s
    assert rel < 1e-4  # measured 2.5e-8 (ISE 6.0876e-4 m^2 s both)


def test_bench_command_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    code = main(["bench", "--modes", "rti", "--duration", "0.3", "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    rti = data["trajectories"]["helix"]["rti"]
    assert set(rti["controller_call_ms"]) == {"median", "p95", "p99", "max"}
    assert rti["steps"] == 30 and rti["failed"] == 0
    assert "helix" in capsys.readouterr().out


def test_bench_command_rejects_unknown_mode():
    assert main(["bench", "--modes", "mpc"]) == 2
