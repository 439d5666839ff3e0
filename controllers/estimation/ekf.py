"""Extended Kalman filter on the analytic model, fusing the IMU with the tracker.

State ``z = [x (12, the paper's ordering), d (3, optional)]``, ``d`` a constant world-frame
force disturbance. Prediction: ``x+ = F_RK4(x, u, d; dt)`` with the wrench ``u`` the plant was
commanded, ``d+ = d``, ``P+ = A P A^T + Q dt``. Updates, one per sample, in time order:

- gyro: ``h = omega``;
- accelerometer: ``h = R^T (v_dot(x, u, d) + g e_z)``, the specific force of the model, which
  is what makes the force disturbance observable within a few samples;
- tracker position: ``h = p - delta v``, tracker attitude: ``h = eta - delta eta_dot(x)``, with
  ``delta`` the sample's age (latency compensation, first order); the attitude innovation is
  wrapped to [-pi, pi).

Jacobians come from CasADi (one function each, built once, optionally compiled to C). The
covariance update uses the Joseph form. Equations and tuning: ``docs/estimation.md``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from controllers.base import State, wrap_angle_rad
from controllers.estimation.config import EKFConfig
from controllers.estimation.measurements import SensorKind, SensorSample, quat_to_euler_zyx
from controllers.model import NU, NX, dynamics, rk4_step, rotation_body_to_world
from controllers.params import DragParams, QuadParams


def _functions(params: QuadParams, drag: DragParams, nd: int) -> dict[str, ca.Function]:
    """The prediction and the nonlinear measurement models with their Jacobians."""
    nz = NX + nd
    z = ca.SX.sym("z", nz)
    u = ca.SX.sym("u", NU)
    dt = ca.SX.sym("dt")
    delta = ca.SX.sym("delta")
    x, force = z[:NX], (z[NX:] if nd else None)

    def f(xx: ca.SX, uu: ca.SX) -> ca.SX:
        return dynamics(xx, uu, params=params, drag=drag, force_w=force)

    z_next = ca.vertcat(rk4_step(f, x, u, dt), force) if nd else rk4_step(f, x, u, dt)
    rot = ca.SX(3, 3)
    for i, row in enumerate(rotation_body_to_world(x[6], x[7], x[8])):
        for j, v in enumerate(row):
            rot[i, j] = v
    x_dot = f(x, u)
    accel = ca.mtimes(rot.T, x_dot[3:6] + ca.DM([0.0, 0.0, params.gravity_m_s2]))
    att = x[6:9] - delta * x_dot[6:9]
    pos = x[0:3] - delta * x[3:6]
    return {
        "predict": ca.Function(
            "ekf_predict",
            [z, u, dt],
            [z_next, ca.jacobian(z_next, z)],
            ["z", "u", "dt"],
            ["z_next", "A"],
        ),
        "accel": ca.Function(
            "ekf_accel", [z, u], [accel, ca.jacobian(accel, z)], ["z", "u"], ["h", "H"]
        ),
        "att": ca.Function(
            "ekf_att", [z, delta], [att, ca.jacobian(att, z)], ["z", "delta"], ["h", "H"]
        ),
        "pos": ca.Function(
            "ekf_pos", [z, delta], [pos, ca.jacobian(pos, z)], ["z", "delta"], ["h", "H"]
        ),
    }


class EKF:
    """The filter; ``update`` is called once per control step with the new samples."""

    name = "ekf"

    def __init__(
        self,
        config: EKFConfig | None = None,
        params: QuadParams | None = None,
        drag: DragParams | None = None,
    ) -> None:
        self.config = cfg = config or EKFConfig()
        self.params = params or QuadParams()
        self.nd = 3 if cfg.estimate_force else 0
        self.nz = NX + self.nd
        fns = _functions(self.params, drag or DragParams(), self.nd)
        if cfg.compile:
            from controllers.nmpc.codegen import compiled

            fns = {k: compiled(fn, directory=cfg.cache_dir)[0] for k, fn in fns.items()}
        self._fns = fns
        rates = [cfg.pos_process_std] * 3 + [cfg.accel_process_std] * 3
        rates += [cfg.euler_process_std] * 3 + [cfg.angular_accel_process_std] * 3
        rates += [cfg.force_process_std] * self.nd
        self._q_rate = np.square(rates)
        self._r = {
            SensorKind.GYRO: cfg.gyro_std**2 * np.eye(3),
            SensorKind.ACCEL: cfg.accel_std**2 * np.eye(3),
            SensorKind.TRACKER_POS: cfg.tracker_pos_std**2 * np.eye(3),
            SensorKind.TRACKER_QUAT: cfg.tracker_att_std**2 * np.eye(3),
        }
        self._h_gyro = np.zeros((3, self.nz))
        self._h_gyro[:, 9:12] = np.eye(3)
        self.reset(State.zero())

    def reset(self, x0: State, t_s: float = 0.0) -> None:
        """Start from ``x0`` (force estimate 0) with the configured initial uncertainty."""
        cfg = self.config
        self.z = np.concatenate([x0.to_vector(), np.zeros(self.nd)])
        std = [cfg.initial_pos_std] * 3 + [cfg.initial_vel_std] * 3
        std += [cfg.initial_euler_std] * 3 + [cfg.initial_omega_std] * 3
        std += [cfg.initial_force_std] * self.nd
        self.P = np.diag(np.square(std))
        self.t_s = t_s
        self.updates = 0

    def update(self, t_s: float, samples: list[SensorSample], wrench: np.ndarray | None) -> State:
        """Fuse ``samples`` (time order) taken while ``wrench`` was held; predict to ``t_s``.

        Args:
            t_s: Time of the estimate, s (the current control step).
            samples: Samples delivered since the last call.
            wrench: [Fz Tx Ty Tz] the vehicle was commanded since the last call; None means
                the hover wrench (before the first command).

        Returns:
            The estimate at ``t_s``; ``force_w`` is the disturbance estimate when estimated.
        """
        u = self.params.hover_wrench if wrench is None else np.asarray(wrench, dtype=float)
        for sample in samples:
            self._predict_to(sample.t_s, u)
            self._correct(sample, u)
        self._predict_to(t_s, u)
        return self.estimate()

    def estimate(self) -> State:
        """The current estimate as a ``State``."""
        state = State.from_vector(self.z[:NX])
        if not self.nd:
            return state
        return State(state.pos_w, state.vel_w, state.euler_rad, state.omega_b, self.z[NX:].copy())

    def _predict_to(self, t_s: float, u: np.ndarray) -> None:
        dt = t_s - self.t_s
        if dt <= 1e-12:
            return
        z_next, a = self._fns["predict"](self.z, u, dt)
        a = np.asarray(a)
        self.z = np.asarray(z_next).ravel()
        self.P = a @ self.P @ a.T + np.diag(self._q_rate * dt)
        self.t_s = t_s

    def _correct(self, sample: SensorSample, u: np.ndarray) -> None:
        kind = sample.kind
        delta = max(self.t_s - sample.t_s, 0.0) if self.config.compensate_latency else 0.0
        if kind is SensorKind.GYRO:
            h, jac = self.z[9:12], self._h_gyro
            innovation = sample.value - h
        elif kind is SensorKind.ACCEL:
            h, jac = self._fns["accel"](self.z, u)
            innovation = sample.value - np.asarray(h).ravel()
        elif kind is SensorKind.TRACKER_POS:
            h, jac = self._fns["pos"](self.z, delta)
            innovation = sample.value - np.asarray(h).ravel()
        else:
            h, jac = self._fns["att"](self.z, delta)
            euler = quat_to_euler_zyx(sample.value)
            innovation = np.asarray(wrap_angle_rad(euler - np.asarray(h).ravel()))
        self._kalman(np.asarray(jac), innovation, self._r[kind])

    def _kalman(self, jac: np.ndarray, innovation: np.ndarray, r: np.ndarray) -> None:
        ph = self.P @ jac.T
        s = jac @ ph + r
        gain = np.linalg.solve(s, ph.T).T
        self.z = self.z + gain @ innovation
        ikh = np.eye(self.nz) - gain @ jac
        self.P = ikh @ self.P @ ikh.T + gain @ r @ gain.T
        self.updates += 1
