"""The paper's plant: the analytic Newton-Euler model integrated with RK4.

Flying a scenario on this plant reproduces the paper's setting (controller model = plant, up
to the deliberate mismatch the scenario asks for). It shares allocation, saturation, motor lag,
wind and noise with the MuJoCo plant, so the two differ only in the physics engine.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from controllers.base import State
from controllers.model import NU, NX, casadi_rk4_function, dynamics, rotation_body_to_world
from controllers.nmpc.sensitivities import BoundFunction
from controllers.params import DragParams, QuadParams
from quadsim.plants.base import PlantOptions
from quadsim.plants.disturbances import Gusts, MotorLag, SensorNoise
from quadsim.plants.sensors import Chunk, SensorSuite
from quadsim.plants.stepping import HeldCommandStepping


def _quat_wxyz(euler: Any) -> list[Any]:
    """``controllers.attitude.euler_zyx_to_quat_wxyz`` on CasADi symbols (same formula)."""
    half = [0.5 * euler[i] for i in range(3)]
    cr, cp, cy = (ca.cos(h) for h in half)
    sr, sp, sy = (ca.sin(h) for h in half)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def readings_function(params: QuadParams, drag: DragParams) -> ca.Function:
    """SX function ``(x, u, wind_w) -> readings``: ideal sensors at the centre of mass.

    The MuJoCo sensors' definitions, in ``sensors.READINGS`` order: gyro (body rates),
    accelerometer (specific force ``R^T (v_dot + g e_z)`` from the model's acceleration under
    the wrench ``u`` and wind), tracker position, tracker quaternion (w, x, y, z).
    """
    x, u, wind = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("wind_w", 3)
    x_dot = dynamics(x, u, params=params, drag=drag, wind_w=wind)
    rot = rotation_body_to_world(x[6], x[7], x[8])
    force_w = [x_dot[3], x_dot[4], x_dot[5] + params.gravity_m_s2]
    accel_b = [sum(rot[i][j] * force_w[i] for i in range(3)) for j in range(3)]
    out = ca.vertcat(x[9:12], *accel_b, x[0:3], *_quat_wxyz(x[6:9]))
    return ca.Function("analytic_readings", [x, u, wind], [out], ["x", "u", "wind_w"], ["r"])


def advance_function(step: ca.Function, readings: ca.Function, plan: tuple[Chunk, ...]) -> Any:
    """MX function ``(x, u, wind_w) -> (x_next, r)`` over one advance with the input held.

    Each chunk of ``plan`` is the step function folded over its steps, so the state is the
    one step function's arithmetic repeated, bit for bit as without sensors; ``r`` holds the
    readings at the end of every chunk with a sensor due, one column each.
    """
    x, u, wind = ca.MX.sym("x", NX), ca.MX.sym("u", NU), ca.MX.sym("wind_w", 3)
    xk, cols = x, []
    for chunk, due in plan:
        xk = (step if chunk == 1 else step.fold(chunk))(xk, u, wind)
        if due:
            cols.append(readings(xk, u, wind))
    return ca.Function(
        "analytic_advance", [x, u, wind], [xk, ca.horzcat(*cols)], ["x", "u", "wind_w"],
        ["x_next", "r"],
    )  # fmt: skip


class AnalyticPlant(HeldCommandStepping):
    """Integrates ``controllers.model.dynamics`` (compiled once with CasADi) at ``dt_s``."""

    name = "analytic"

    def __init__(self, options: PlantOptions) -> None:
        self.options = options
        self.dt_s = options.dt_s
        self.time_s = 0.0
        self._true = options.plant_params
        self._step = casadi_rk4_function(
            options.dt_s, params=self._true, drag=options.plant_drag, with_wind=True
        )
        self._gusts = Gusts(options.wind, options.dt_s, options.seed)
        self._lag = MotorLag(options.motor_time_constant_s, options.dt_s)
        self._noise = SensorNoise(options.noise, options.seed)
        self._sensors = SensorSuite(options.sensors, options.dt_s, options.seed)
        self._x = np.zeros(12)
        self._cmd_speeds = np.zeros(4)
        # Without lag or gusts the input is constant over an advance: one CasADi call runs all
        # n steps (same SX step function, so the same arithmetic), cached per n.
        self._held_input = options.motor_time_constant_s <= 0.0 and not any(
            s > 0.0 for s in options.wind.gust_std_m_s
        )
        self._folds: dict[int, ca.Function] = {}
        # With sensors: the readings (and, input held, whole advances) are CasADi functions
        # wired to these arrays, so no numpy model and no DM conversion per sample.
        self._in = (np.zeros(NX), np.zeros(NU), np.zeros(3))
        self._readings_fn = readings_function(self._true, options.plant_drag)
        self._readings = BoundFunction(self._readings_fn, self._in)
        self._advances: dict[tuple[Chunk, ...], BoundFunction] = {}

    def reset(self, x0: State) -> State:
        """Place the vehicle at ``x0`` with rotors spinning at the nominal hover speed."""
        self.time_s = 0.0
        self._x = x0.to_vector().astype(float)
        hover = np.full(4, self.options.params.hover_rotor_speed_rad_s)
        self._lag.reset(hover)
        self._cmd_speeds = hover
        self._gusts.reset()
        self._noise.reset()
        self._sensors.reset()
        if self._sensors.due():
            self._sensors.sample(self._ideal_readings())
        return State.from_vector(self._x)

    def advance(self, n_steps: int) -> State:
        """Integrate ``n_steps`` physics steps; rotors, wind and lag update once per step."""
        if not (self._sensors.enabled and self._held_input):
            return super().advance(n_steps)
        plan = self._sensors.plan(n_steps)
        if not any(due for _, due in plan):
            return super().advance(n_steps)
        fn = self._advances.get(plan)
        if fn is None:
            fn = advance_function(self._step, self._readings_fn, plan)
            fn = self._advances[plan] = BoundFunction(fn, self._in)
        # Lag and gusts are advanced once, as in _advance_held: both off, they hold still.
        self._set_inputs(self._wrench(self._lag.advance(self._cmd_speeds)), self._gusts.advance())
        fn.trigger()
        self._x = fn.out["x_next"].copy()
        self._sensors.record(n_steps, fn.out["r"])
        self.time_s += n_steps * self.dt_s
        return self._state()

    def _wrench(self, speeds: np.ndarray) -> np.ndarray:
        return self._true.mixer @ (self._true.kf * speeds**2)

    def _set_inputs(self, wrench: np.ndarray, wind_w: np.ndarray) -> None:
        x, u, wind = self._in
        x[:], u[:], wind[:] = self._x, wrench, wind_w

    def _ideal_readings(self) -> np.ndarray:
        """What ideal sensors at the centre of mass read now (the MuJoCo sensors' definitions)."""
        self._set_inputs(self._wrench(self._lag.speeds), self._gusts.current_w)
        self._readings.trigger()
        return self._readings.out["r"].copy()

    def _integrate(self, n_steps: int) -> None:
        if self._held_input and n_steps > 1:
            self._x = self._advance_held(n_steps)
        else:
            x = self._x
            for _ in range(n_steps):
                wrench = self._wrench(self._lag.advance(self._cmd_speeds))
                wind = self._gusts.advance()
                x = np.asarray(self._step(x, wrench, wind)).ravel()
            self._x = x
        self.time_s += n_steps * self.dt_s

    def _advance_held(self, n_steps: int) -> np.ndarray:
        # Lag and gusts are advanced once: with both off they return the same values every step.
        speeds = self._lag.advance(self._cmd_speeds)
        wind = self._gusts.advance()
        fold = self._folds.get(n_steps)
        if fold is None:
            fold = self._folds[n_steps] = self._step.fold(n_steps)
        return np.asarray(fold(self._x, self._wrench(speeds), wind)).ravel()

    def _state(self) -> State:
        return State.from_vector(self._x)

    @property
    def fault(self) -> str:
        """Always ``""``: the analytic plant has no floor to crash into."""
        return ""

    @property
    def wind_w(self) -> np.ndarray:
        """Wind the vehicle feels during the current physics step, m/s (world frame)."""
        return self._gusts.current_w.copy()

    def measure(self) -> State:
        """True state plus sensor noise."""
        return self._noise.apply(State.from_vector(self._x))

    def rotor_speeds_rad_s(self) -> np.ndarray:
        """Actual rotor speeds now."""
        return self._lag.speeds.copy()

    def close(self) -> None:
        """Nothing global to release."""
