"""NMPC building blocks: configuration, reference layout, sensitivities, solvers, fallback, cache.

Every solve here is a real CasADi/daqp/IPOPT solve of the paper's OCP; nothing is mocked. The
compiled RTI code comes from the on-disk cache (compiled on first use, ~2 s).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from controllers.base import CommandKind, SolverStatus, State
from controllers.model import casadi_rk4_function
from controllers.nmpc import NMPC, NMPCConfig
from controllers.nmpc_codegen import CompileWarning
from controllers.nmpc_problem import reference_matrix, shift_plan
from quadsim.trajectories.helix import Helix

pytestmark = pytest.mark.nmpc


@pytest.fixture(scope="module")
def rti() -> NMPC:
    return NMPC(NMPCConfig())


@pytest.fixture(scope="module")
def ipopt() -> NMPC:
    return NMPC(NMPCConfig(solver="ipopt"))


def _step_problem() -> tuple[np.ndarray, np.ndarray]:
    """The paper's helical start: vehicle at the origin, reference 3 m away."""
    s = Helix().sample(0.01 * np.arange(51))
    return np.zeros(12), reference_matrix(s.pos_w, s.vel_w, s.yaw_rad, 0.0)


def test_config_defaults_are_table_ii_with_tz_sign_fixed():
    cfg = NMPCConfig()
    assert cfg.q_pos_vel == (16.0, 16.0, 10.0, 2.0, 1.2, 0.09)
    assert cfg.q_euler == (3.0, 3.0, 3.0) and cfg.r_input == (0.1,) * 4
    assert (cfg.ts_s, cfg.horizon, cfg.control_horizon) == (0.01, 50, 20)
    assert cfg.u_min == (0.0, -2.0, -2.0, -1.0) and cfg.u_max == (20.93, 2.0, 2.0, 1.0)
    assert cfg.solver == "rti"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"q_euler": (1.0, 2.0)}, "q_euler"),
        ({"control_horizon": 60}, "control_horizon"),
        ({"u_min": (0.0, 3.0, -2.0, -1.0)}, "u_min"),
        ({"solver": "mpc"}, "mpc"),
    ],
)
def test_config_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        NMPCConfig(**kwargs)


def test_reference_matrix_wraps_yaw_to_the_measured_branch():
    yaw = np.full(51, math.pi - 0.05)
    ref = reference_matrix(np.zeros((51, 3)), np.zeros((51, 3)), yaw, -math.pi + 0.05)
    assert ref[:, 8] == pytest.approx(np.full(51, -math.pi - 0.05))  # error 0.1 rad, not 2pi
    assert np.all(ref[:, 6:8] == 0.0)  # roll/pitch references are zero (eq. 14)


def test_reference_matrix_unwraps_a_reference_crossing_pi():
    yaw = np.array([math.pi - 0.01, -math.pi + 0.01])
    ref = reference_matrix(np.zeros((2, 3)), np.zeros((2, 3)), yaw, math.pi - 0.01)
    assert ref[1, 8] - ref[0, 8] == pytest.approx(0.02)


def test_shift_plan_drops_first_block_and_repeats_last():
    plan = np.arange(12.0).reshape(3, 4)
    assert np.array_equal(shift_plan(plan), plan[[1, 2, 2]])


def test_rti_jacobian_matches_finite_differences(rti):
    solver = rti._solver
    x0, ref = _step_problem()
    plan = rti.ocp.hover_plan() + np.random.default_rng(0).normal(0.0, 0.05, (20, 4))
    solver._x0[:], solver._ref[:] = x0, ref.ravel()

    def residual(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        solver._u[:] = u.ravel()
        solver._jac.trigger()
        return solver._jac.out[0].copy(), solver._jac.out[1].T.copy()

    r, jac = residual(plan)
    for i in (0, 7, 41, 79):  # first block, mid block, held last block
        bumped = plan.ravel().copy()
        bumped[i] += 1e-6
        fd = (residual(bumped)[0] - r) / 1e-6
        assert np.max(np.abs(fd - jac[:, i])) < 1e-6 * max(1.0, np.max(np.abs(jac[:, i])))
    # The residual is the weighted prediction error of the model's own RK4 step.
    step = casadi_rk4_function(0.01, params=rti.params, drag=rti.drag)
    xk = x0
    for k in range(1, 3):
        xk = np.asarray(step(xk, plan[k - 1])).ravel()
        assert r[9 * (k - 1) : 9 * k] == pytest.approx(rti.ocp.sqrt_q * (xk[:9] - ref[k]))


def test_rti_cold_start_converges_to_the_ipopt_optimum(rti, ipopt):
    x0, ref = _step_problem()
    guess = rti.ocp.hover_plan()
    fast = rti._solver.solve(x0, ref, guess, cold=True)
    ipopt._solver.reset()
    slow = ipopt._solver.solve(x0, ref, guess, cold=True)
    assert fast.status == slow.status == SolverStatus.OK
    # measured: 6597.6321 both, relative gap 4e-10
    assert fast.cost == pytest.approx(slow.cost, rel=1e-6)
    assert np.max(np.abs(fast.plan - slow.plan)) < 1e-2  # measured 4e-4


@pytest.mark.parametrize("mode", ["rti", "ipopt"])
def test_commands_stay_within_bounds_on_the_3m_step(mode, rti, ipopt):
    ctrl = rti if mode == "rti" else ipopt
    cfg = ctrl.config
    ctrl.reset(State.zero())
    x0, _ = _step_problem()
    ref = Helix()
    for k in range(5):
        cmd = ctrl(0.01 * k, State.from_vector(x0), ref)
        assert cmd.kind is CommandKind.WRENCH
        assert np.all(cmd.values >= np.array(cfg.u_min)) and np.all(cmd.values <= cfg.u_max)
        assert np.all(ctrl.plan >= np.array(cfg.u_min)) and np.all(ctrl.plan <= cfg.u_max)
        assert cmd.info["status"] == SolverStatus.OK
        assert {"iterations", "cost", "fallback"} <= set(cmd.info)
    assert np.any(np.isclose(ctrl.plan, cfg.u_max)), "bounds were expected to be active"


def test_injected_failure_falls_back_to_the_shifted_plan_and_counts():
    ctrl = NMPC(NMPCConfig(inject_failures_at=(0, 3, 4)))
    x, ref = State.zero(), Helix()
    first = ctrl(0.0, x, ref)  # no previous plan: hover
    assert first.info["status"] == SolverStatus.FAILED and first.info["fallback"] == 1.0
    assert np.array_equal(first.values, ctrl.params.hover_wrench)
    for k in (1, 2):
        ctrl(0.01 * k, x, ref)
    planned = ctrl.plan
    for k in (3, 4):
        cmd = ctrl(0.01 * k, x, ref)
        assert cmd.info["status"] == SolverStatus.FAILED
        assert np.array_equal(cmd.values, planned[k - 2])  # shifted by one block per call
    assert ctrl(0.05, x, ref).info["status"] == SolverStatus.OK
    assert (ctrl.failures, ctrl.fallbacks) == (3, 3)


def test_ipopt_iteration_limit_is_not_converged_and_counted():
    ctrl = NMPC(NMPCConfig(solver="ipopt", ipopt_max_iter=2))
    cmd = ctrl(0.0, State.zero(), Helix())
    assert cmd.info["status"] == SolverStatus.NOT_CONVERGED
    assert cmd.info["fallback"] == 0.0  # bound-feasible iterate applied (accept_not_converged)
    assert ctrl.not_converged == 1
    strict = NMPC(NMPCConfig(solver="ipopt", ipopt_max_iter=2, accept_not_converged=False))
    cmd = strict(0.0, State.zero(), Helix())
    assert cmd.info["fallback"] == 1.0
    assert np.array_equal(cmd.values, strict.params.hover_wrench)


def test_ipopt_injected_failure_is_failed_not_raised():
    ctrl = NMPC(NMPCConfig(solver="ipopt", inject_failures_at=(0,)))
    cmd = ctrl(0.0, State.zero(), Helix())
    assert cmd.info["status"] == SolverStatus.FAILED and ctrl.failures == 1


def test_reset_clears_the_warm_start(rti):
    ref = Helix()

    def run() -> np.ndarray:
        rti.reset(State.zero())
        x = State.from_vector(np.r_[0.1, 0.0, 0.0, np.zeros(9)])
        return np.array([rti(0.01 * k, x, ref).values for k in range(4)])

    assert np.array_equal(run(), run())
    rti.reset(State.zero())
    assert rti.plan is None and rti.calls == 0


def test_compiled_code_is_cached_on_disk(tmp_path):
    first = NMPC(NMPCConfig(cache_dir=str(tmp_path)))
    second = NMPC(NMPCConfig(cache_dir=str(tmp_path)))
    assert first.code_origin == "compiled" and second.code_origin == "cache"
    assert len(list(tmp_path.glob("nmpc_rti*.so"))) == 2  # sensitivities + residual


def test_missing_compiler_falls_back_to_the_interpreter(monkeypatch, tmp_path, rti):
    monkeypatch.setenv("CC", "no-such-compiler-quadsim")
    with pytest.warns(CompileWarning, match="interpreted"):
        slow = NMPC(NMPCConfig(cache_dir=str(tmp_path)))
    assert slow.code_origin == "interpreted"
    x, ref = State.from_vector(np.r_[0.2, 0.0, 0.0, np.zeros(9)]), Helix()
    rti.reset(x)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert slow(0.0, x, ref).values == pytest.approx(rti(0.0, x, ref).values, abs=1e-9)
