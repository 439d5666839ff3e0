"""The paper's plant: the analytic Newton-Euler model integrated with RK4.

Flying a scenario on this plant reproduces the paper's setting (controller model = plant, up
to the deliberate mismatch the scenario asks for). It shares allocation, saturation, motor lag,
wind and noise with the MuJoCo plant, so the two differ only in the physics engine.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from controllers.attitude import euler_zyx_to_quat_wxyz
from controllers.base import State
from controllers.estimation.measurements import SensorKind
from controllers.model import casadi_rk4_function, dynamics, rotation_body_to_world
from quadsim.plants.base import PlantOptions
from quadsim.plants.disturbances import Gusts, MotorLag, SensorNoise
from quadsim.plants.sensors import SensorSuite
from quadsim.plants.stepping import HeldCommandStepping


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

    def _ideal_readings(self) -> dict[SensorKind, np.ndarray]:
        """What ideal sensors at the centre of mass read now (the MuJoCo sensors' definitions)."""
        x = self._x
        wrench = self._true.mixer @ (self._true.kf * self._lag.speeds**2)
        x_dot = dynamics(
            x, wrench, params=self._true, drag=self.options.plant_drag, wind_w=self._gusts.current_w
        )
        rot = np.array(rotation_body_to_world(x[6], x[7], x[8]))
        gravity_w = np.array([0.0, 0.0, self._true.gravity_m_s2])
        return {
            SensorKind.GYRO: x[9:12].copy(),
            SensorKind.ACCEL: rot.T @ (x_dot[3:6] + gravity_w),
            SensorKind.TRACKER_POS: x[0:3].copy(),
            SensorKind.TRACKER_QUAT: euler_zyx_to_quat_wxyz(x[6:9]),
        }

    def _integrate(self, n_steps: int) -> None:
        if self._held_input and n_steps > 1:
            self._x = self._advance_held(n_steps)
        else:
            mixer = self._true.mixer
            kf = self._true.kf
            x = self._x
            for _ in range(n_steps):
                speeds = self._lag.advance(self._cmd_speeds)
                wrench = mixer @ (kf * speeds**2)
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
        wrench = self._true.mixer @ (self._true.kf * speeds**2)
        return np.asarray(fold(self._x, wrench, wind)).ravel()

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
