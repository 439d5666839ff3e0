"""The closed loop: plant at its step, controller at the control period, zero-order hold.

``simulate`` flies one controller and returns its ``Log``. It never raises for a flight that goes
wrong: a non-finite state, a runaway position error, an excessive tilt or a solver error stops
the run and marks it diverged, keeping every row computed up to that point.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controllers.base import Command, Controller, SolverStatus, State, Trajectory
from quadsim.errors import QuadsimError
from quadsim.log import Log
from quadsim.plants.base import Plant

ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopSettings:
    """Timing and stop rules of one closed-loop run.

    Attributes:
        duration_s: Flight time, s; the log has ``round(duration_s / control_period_s) + 1`` rows.
        control_period_s: Controller period, s (a multiple of the plant step).
        substeps: Plant steps per control period.
        max_position_error_m: Stop when ||p_ref - p|| exceeds this, m.
        max_tilt_rad: Stop when |roll| or |pitch| exceeds this, rad.
    """

    duration_s: float
    control_period_s: float
    substeps: int
    max_position_error_m: float = 50.0
    max_tilt_rad: float = 1.4


class _Buffers:
    """Preallocated log arrays, filled row by row and trimmed at the end."""

    def __init__(self, n: int) -> None:
        def nan(*shape: int) -> np.ndarray:
            return np.full((n, *shape), np.nan)

        self.x, self.x_measured, self.command = nan(12), nan(12), nan(4)
        self.wrench, self.speeds, self.speeds_actual = nan(4), nan(4), nan(4)
        self.wind = nan(3)
        self.payload = nan(3)
        self.has_payload = False
        self.saturated = np.zeros((n, 4), dtype=bool)
        self.solve_ms, self.cost = nan(), nan()
        self.iterations = np.zeros(n, dtype=np.int64)
        self.status = np.full(n, int(SolverStatus.NONE), dtype=np.int64)


def simulate(
    controller: Controller,
    plant: Plant,
    reference: Trajectory,
    x0: State,
    settings: LoopSettings,
    *,
    progress: ProgressFn | None = None,
    meta: dict | None = None,
) -> Log:
    """Fly ``controller`` on ``plant`` along ``reference`` from ``x0``.

    Args:
        controller: Any ``Controller``; it is reset first.
        plant: Any ``Plant``; it is reset to ``x0`` first.
        reference: The trajectory to track.
        x0: Initial state.
        settings: Timing and stop rules.
        progress: Called as ``progress(done_steps, total_steps)`` now and then.
        meta: Provenance stored in the log.

    Returns:
        The log, truncated at the stop if the run diverged.
    """
    n = int(round(settings.duration_s / settings.control_period_s)) + 1
    t_grid = np.arange(n) * settings.control_period_s
    ref = reference.sample(t_grid)
    ref_table = np.column_stack([ref.pos_w, ref.vel_w, ref.acc_w, ref.yaw_rad, ref.yaw_rate_rad_s])
    buf = _Buffers(n)
    plant.reset(x0)
    controller.reset(x0)
    x_true = x0
    stop_reason, rows, kind = "", n, "wrench"
    report_every = max(1, n // 100)
    for k in range(n):
        x_vec = x_true.to_vector()
        buf.x[k] = x_vec
        # A physical end of the flight (a floor crash) is reported like a divergence.
        stop_reason = _check(x_vec, ref_table[k, 0:3], settings) or getattr(plant, "fault", "")
        if stop_reason:
            rows = k  # the offending state is described in the reason, not logged
            break
        x_meas = _record_plant(buf, k, plant)
        try:
            started = time.perf_counter()
            cmd = controller(float(t_grid[k]), x_meas, reference)
            buf.solve_ms[k] = (time.perf_counter() - started) * 1e3
        except QuadsimError as exc:
            stop_reason, rows = f"controller error: {exc}", k
            break
        kind = cmd.kind.value
        _record_command(buf, k, cmd, plant)
        if k < n - 1:
            x_true = plant.advance(settings.substeps)
        if progress is not None and (k % report_every == 0 or k == n - 1):
            progress(k + 1, n)
    return _to_log(controller.name, t_grid, ref_table, buf, rows, kind, stop_reason, meta)


def _record_plant(buf: _Buffers, k: int, plant: Plant) -> State:
    """Log what the plant shows at row ``k``; return the measured state."""
    x_meas = plant.measure()
    buf.x_measured[k] = x_meas.to_vector()
    buf.speeds_actual[k] = plant.rotor_speeds_rad_s()
    buf.wind[k] = plant.wind_w
    payload = getattr(plant, "payload_pos_w", None)  # only a MuJoCo plant with a payload
    if payload is not None:
        buf.payload[k], buf.has_payload = payload, True
    return x_meas


def _record_command(buf: _Buffers, k: int, cmd: Command, plant: Plant) -> None:
    act = plant.apply(cmd)
    buf.command[k] = cmd.values
    buf.wrench[k] = act.wrench
    buf.speeds[k] = act.rotor_speeds_rad_s
    buf.saturated[k] = act.saturated
    info = cmd.info
    if "status" in info:
        buf.status[k] = int(info["status"])
        buf.iterations[k] = int(info.get("iterations", 0))
        buf.cost[k] = float(info.get("cost", math.nan))


def _check(x: np.ndarray, ref_pos: np.ndarray, settings: LoopSettings) -> str:
    if not np.all(np.isfinite(x)):
        return "non-finite state"
    error = float(np.linalg.norm(ref_pos - x[0:3]))
    if error > settings.max_position_error_m:
        return f"position error {error:.1f} m > {settings.max_position_error_m} m"
    tilt = float(max(abs(x[6]), abs(x[7])))
    if tilt > settings.max_tilt_rad:
        return f"tilt {tilt:.2f} rad > {settings.max_tilt_rad} rad"
    return ""


def _to_log(
    name: str,
    t_grid: np.ndarray,
    ref_table: np.ndarray,
    buf: _Buffers,
    rows: int,
    kind: str,
    stop_reason: str,
    meta: dict | None,
) -> Log:
    diverged_at = float(t_grid[rows]) if stop_reason else None
    r = slice(0, rows)
    return Log(
        controller=name,
        t_s=t_grid[r].copy(),
        x=buf.x[r],
        x_measured=buf.x_measured[r],
        ref=ref_table[r],
        command=buf.command[r],
        wrench=buf.wrench[r],
        rotor_speeds_rad_s=buf.speeds[r],
        rotor_speeds_actual_rad_s=buf.speeds_actual[r],
        saturated=buf.saturated[r],
        solve_ms=buf.solve_ms[r],
        solver_iterations=buf.iterations[r],
        solver_status=buf.status[r],
        solver_cost=buf.cost[r],
        wind_w=buf.wind[r],
        payload_pos_w=buf.payload[r] if buf.has_payload else np.zeros((0, 3)),
        command_kind=kind,
        diverged_at_s=diverged_at,
        divergence_reason=stop_reason,
        meta=dict(meta or {}),
    )
