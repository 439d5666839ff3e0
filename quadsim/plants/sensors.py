"""Sensor errors on top of ideal readings: rate, white noise, bias random walk, latency.

Both plants hand ``SensorSuite`` ideal readings (MuJoCo's ``sensordata`` or the analytic state)
at the physics steps where a sensor is due; the suite adds the errors of ``SensorsSpec`` and
delivers each sample ``latency_samples`` periods later. Every channel draws from its own child
stream of the plant seed, so changing one sensor's settings leaves the others' numbers alone.
The error model and the default values are in ``docs/estimation.md``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterator, Mapping

import numpy as np

from controllers.estimation.measurements import SensorKind, SensorSample
from quadsim.plants.base import SensorChannel, SensorsSpec

_SENSOR_STREAM = 3


class _Channel:
    """One sensor: sampling period in physics steps, bias state, delivery queue."""

    def __init__(self, kind: SensorKind, spec: SensorChannel, dt_s: float, seed: int) -> None:
        self.kind, self.spec = kind, spec
        self.period_steps = max(1, int(round(1.0 / (spec.rate_hz * dt_s))))
        self._period_s = self.period_steps * dt_s
        self._stream = [seed, _SENSOR_STREAM, list(SensorKind).index(kind)]
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng(self._stream)
        self._bias = np.zeros(3)
        self._queue: deque[tuple[int, SensorSample]] = deque()

    def take(self, step: int, t_s: float, ideal: np.ndarray) -> None:
        """Sample ``ideal`` (taken at physics step ``step``) and queue it for delivery."""
        spec = self.spec
        if spec.bias_walk_std > 0.0:
            self._bias += spec.bias_walk_std * math.sqrt(self._period_s) * self._rng.normal(size=3)
        noise = spec.noise_std * self._rng.normal(size=3) if spec.noise_std > 0.0 else 0.0
        error = self._bias + noise
        if self.kind is SensorKind.TRACKER_QUAT:
            value = _rotate_quat(ideal, error)
        else:
            value = np.asarray(ideal, dtype=float) + error
        due = step + spec.latency_samples * self.period_steps
        self._queue.append((due, SensorSample(self.kind, t_s, value)))

    def deliver(self, step: int) -> list[SensorSample]:
        """Samples whose delivery step is at or before ``step``."""
        out = []
        while self._queue and self._queue[0][0] <= step:
            out.append(self._queue.popleft()[1])
        return out


def _rotate_quat(q_wxyz: np.ndarray, small_b: np.ndarray) -> np.ndarray:
    """``q`` followed by a small body-axis rotation ``small_b`` (rad), normalised."""
    dq = np.array([1.0, *(0.5 * small_b)])
    w1, x1, y1, z1 = q_wxyz
    w2, x2, y2, z2 = dq
    out = np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    return out / np.linalg.norm(out)


class SensorSuite:
    """All sensors of a plant; ``enabled`` False makes every method a no-op."""

    def __init__(self, spec: SensorsSpec, dt_s: float, seed: int) -> None:
        self.enabled = spec.enabled
        self._dt_s = dt_s
        self._channels = [
            _Channel(kind, sub, dt_s, seed)
            for kind, sub in (
                (SensorKind.GYRO, spec.gyro),
                (SensorKind.ACCEL, spec.accel),
                (SensorKind.TRACKER_POS, spec.tracker_pos),
                (SensorKind.TRACKER_QUAT, spec.tracker_att),
            )
        ]
        self.step = 0

    def reset(self) -> None:
        """Back to step 0 with fresh biases, queues and random streams."""
        self.step = 0
        for channel in self._channels:
            channel.reset()

    def due(self) -> bool:
        """Whether any sensor samples at the current step."""
        return self.enabled and any(self.step % c.period_steps == 0 for c in self._channels)

    def schedule(self, n_steps: int) -> Iterator[tuple[int, bool]]:
        """Split ``n_steps`` into ``(steps, sample_after)`` chunks ending where a sensor is due.

        Without sensors this is one chunk of ``n_steps``, so the plant integrates exactly as
        it would with no sensor code at all.
        """
        if not self.enabled:
            self.step += n_steps
            yield n_steps, False
            return
        done = 0
        while done < n_steps:
            chunk = min(self._steps_to_next(), n_steps - done)
            done += chunk
            self.step += chunk
            yield chunk, self.due()

    def _steps_to_next(self) -> int:
        return min(c.period_steps - self.step % c.period_steps for c in self._channels)

    def sample(self, ideal: Mapping[SensorKind, np.ndarray]) -> None:
        """Take the due channels' samples from the ideal readings at the current step."""
        t_s = self.step * self._dt_s
        for channel in self._channels:
            if self.step % channel.period_steps == 0:
                channel.take(self.step, t_s, ideal[channel.kind])

    def read(self) -> list[SensorSample]:
        """Samples delivered up to the current step, in time order."""
        if not self.enabled:
            return []
        out = [s for c in self._channels for s in c.deliver(self.step)]
        return sorted(out, key=lambda s: s.t_s)
