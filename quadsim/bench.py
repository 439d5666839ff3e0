"""NMPC benchmark: closed-loop runs per solver mode, timing distributions and tracking error.

Each mode flies the same trajectory from the paper's x0 = 0 on a plant stepped at 1 ms with the
controller every 10 plant steps (zero-order hold). Timed: every controller call as seen from
Python (reference sampling, solve, fallback logic), every plant advance, and the whole run.
ISE is the integral of ||p_ref - p||^2 (m^2 s) by the rectangle rule at the control period.
Timing is not a test; this module is what ``quadsim bench`` runs (``docs/nmpc.md``).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from controllers.base import SolverStatus, State, Trajectory
from controllers.nmpc import NMPC, NMPCConfig
from quadsim.analytic_plant import AnalyticPlant
from quadsim.errors import ScenarioError
from quadsim.plant import PlantOptions
from quadsim.trajectories import TRAJECTORIES

PLANTS = ("analytic", "mujoco")


@dataclass(frozen=True, slots=True, kw_only=True)
class ModeRun:
    """Per-step records of one closed-loop run.

    Attributes:
        mode: Solver mode (``rti`` or ``ipopt``).
        call_ms: Controller call time, ms, (n,).
        plant_ms: Plant advance time per control period (10 physics steps), ms, (n,).
        iterations: Solver iterations, (n,).
        status: ``SolverStatus`` codes, (n,).
        fallback: Whether the controller fell back, (n,) bool.
        saturated: Whether the allocation clipped any rotor, (n,) bool.
        pos_err_m: ``p_ref - p``, (n, 3).
        command: Wrench commands, (n, 4).
        wall_s: Whole-run wall time, s.
        build_s: Controller construction time (includes compiling or loading code), s.
        code_origin: How the solver's code was obtained (cache, compiled, interpreted).
        max_tilt_rad: Largest |roll| or |pitch| flown.
    """

    mode: str
    call_ms: np.ndarray
    plant_ms: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    fallback: np.ndarray
    saturated: np.ndarray
    pos_err_m: np.ndarray
    command: np.ndarray
    wall_s: float
    build_s: float
    code_origin: str
    max_tilt_rad: float
    control_dt_s: float = 0.01
    extras: dict[str, float] = field(default_factory=dict)

    @property
    def ise_m2s(self) -> float:
        """Integral of the squared position error, rectangle rule."""
        return float(np.sum(self.pos_err_m**2) * self.control_dt_s)


def make_plant(kind: str, options: PlantOptions) -> object:
    """Build the analytic plant, or the MuJoCo plant if that module exists (imported lazily)."""
    if kind == "analytic":
        return AnalyticPlant(options)
    if kind == "mujoco":
        try:
            module = importlib.import_module("quadsim.mujoco_plant")
        except ModuleNotFoundError as exc:
            raise ScenarioError("--plant mujoco: quadsim.mujoco_plant is not available") from exc
        return module.MujocoPlant(options)
    raise ScenarioError(f"unknown plant '{kind}'; expected one of: {', '.join(PLANTS)}")


def make_trajectory(name: str) -> Trajectory:
    """The registered trajectory ``name`` with its (paper) defaults."""
    if name not in TRAJECTORIES:
        known = ", ".join(sorted(TRAJECTORIES))
        raise ScenarioError(f"unknown trajectory '{name}'; expected one of: {known}")
    return TRAJECTORIES[name]()


def run_mode(
    mode: str,
    trajectory: Trajectory,
    duration_s: float,
    *,
    plant_kind: str = "analytic",
    config: NMPCConfig | None = None,
    substeps: int = 10,
    x0: State | None = None,
) -> ModeRun:
    """Fly ``trajectory`` for ``duration_s`` with the NMPC in ``mode`` and record everything.

    Args:
        mode: ``rti`` or ``ipopt`` (ignored when ``config`` is given).
        trajectory: Reference.
        duration_s: Simulated time, s.
        plant_kind: ``analytic`` or ``mujoco``.
        config: Full controller configuration; default ``NMPCConfig(solver=mode)``.
        substeps: Plant steps per control period (plant step = ts_s / substeps).
        x0: Initial state; default the paper's x0 = 0.

    Returns:
        Per-step records of the run.
    """
    cfg = config or NMPCConfig(solver=mode)
    options = PlantOptions(dt_s=cfg.ts_s / substeps)
    t0 = time.perf_counter()
    ctrl = NMPC(cfg, options.params, options.drag)
    build_s = time.perf_counter() - t0
    plant = make_plant(plant_kind, options)
    try:
        rec = _closed_loop(ctrl, plant, trajectory, duration_s, substeps, x0 or State.zero())
    finally:
        plant.close()
    return ModeRun(
        mode=mode, build_s=build_s, code_origin=ctrl.code_origin, control_dt_s=cfg.ts_s, **rec
    )


def _closed_loop(
    ctrl: NMPC, plant: object, ref: Trajectory, duration_s: float, substeps: int, x0: State
) -> dict:
    n = int(round(duration_s / ctrl.config.ts_s))
    clock = time.perf_counter
    call_ms, plant_ms = np.zeros(n), np.zeros(n)
    iters, status = np.zeros(n, dtype=int), np.zeros(n, dtype=int)
    fallback, saturated = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    err, command = np.zeros((n, 3)), np.zeros((n, 4))
    ref_pos = ref.sample(ctrl.config.ts_s * np.arange(n)).pos_w
    start = clock()
    plant.reset(x0)
    ctrl.reset(x0)
    max_tilt = 0.0
    for k in range(n):
        x = plant.measure()
        err[k] = ref_pos[k] - x.pos_w
        max_tilt = max(max_tilt, float(np.max(np.abs(x.euler_rad[:2]))))
        a = clock()
        cmd = ctrl(k * ctrl.config.ts_s, x, ref)
        b = clock()
        command[k] = cmd.values
        act = plant.apply(cmd)
        plant.advance(substeps)
        c = clock()
        call_ms[k], plant_ms[k] = 1e3 * (b - a), 1e3 * (c - b)
        iters[k], status[k] = int(cmd.info["iterations"]), int(cmd.info["status"])
        fallback[k], saturated[k] = bool(cmd.info["fallback"]), bool(np.any(act.saturated))
    return {
        "call_ms": call_ms,
        "plant_ms": plant_ms,
        "iterations": iters,
        "status": status,
        "fallback": fallback,
        "saturated": saturated,
        "pos_err_m": err,
        "command": command,
        "wall_s": clock() - start,
        "max_tilt_rad": max_tilt,
    }


def _dist(values: np.ndarray) -> dict[str, float]:
    return {
        "median": float(np.median(values)),
        "p95": float(np.percentile(values, 95)),
        "p99": float(np.percentile(values, 99)),
        "max": float(np.max(values)),
    }


def summarize(run: ModeRun, duration_s: float) -> dict:
    """JSON-ready figures of one run."""
    return {
        "controller_call_ms": _dist(run.call_ms),
        "plant_step_ms_per_control_period": _dist(run.plant_ms),
        "iterations": {"mean": float(run.iterations.mean()), "max": int(run.iterations.max())},
        "failed": int(np.sum(run.status == SolverStatus.FAILED)),
        "not_converged": int(np.sum(run.status == SolverStatus.NOT_CONVERGED)),
        "fallbacks": int(run.fallback.sum()),
        "saturated_steps": int(run.saturated.sum()),
        "steps": int(run.call_ms.size),
        "ise_m2s": run.ise_m2s,
        "max_tilt_rad": run.max_tilt_rad,
        "real_time_factor": duration_s / run.wall_s,
        "wall_s": run.wall_s,
        "build_s": run.build_s,
        "code_origin": run.code_origin,
    }


def bench(
    modes: Sequence[str],
    trajectories: Sequence[str],
    duration_s: float,
    plant_kind: str,
    *,
    overrides: dict | None = None,
    progress: Callable[[str], None] = lambda _: None,
) -> dict:
    """Run every (trajectory, mode) pair; add the RTI-vs-IPOPT ISE difference per trajectory.

    Args:
        modes: Solver modes to run.
        trajectories: Registered trajectory names (paper defaults).
        duration_s: Simulated time per run, s.
        plant_kind: ``analytic`` or ``mujoco``.
        overrides: ``NMPCConfig`` fields to change from the defaults, for every mode.
        progress: Called with a line before each run.

    Returns:
        JSON-ready nested dict: trajectory -> mode -> ``summarize`` output.
    """
    overrides = overrides or {}
    out: dict = {
        "duration_s": duration_s,
        "plant": plant_kind,
        "config_overrides": overrides,
        "trajectories": {},
    }
    for name in trajectories:
        traj = make_trajectory(name)
        per_mode = {}
        for mode in modes:
            progress(f"{name} / {mode} ...")
            cfg = NMPCConfig(solver=mode, **overrides)
            run = run_mode(mode, traj, duration_s, plant_kind=plant_kind, config=cfg)
            per_mode[mode] = summarize(run, duration_s)
        if "rti" in per_mode and "ipopt" in per_mode:
            ref_ise = per_mode["ipopt"]["ise_m2s"]
            per_mode["ise_rel_diff_rti_vs_ipopt"] = (per_mode["rti"]["ise_m2s"] - ref_ise) / ref_ise
        out["trajectories"][name] = per_mode
    return out
