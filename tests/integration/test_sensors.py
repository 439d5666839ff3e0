"""plant.sensors: MuJoCo's sensors and the analytic plant's readings agree; errors are as stated."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.attitude import quat_wxyz_to_euler_zyx
from controllers.base import Command, CommandKind, State
from controllers.estimation.measurements import SensorKind
from quadsim.plants.analytic import AnalyticPlant
from quadsim.plants.base import (
    AccelSpec,
    GyroSpec,
    PlantOptions,
    SensorsSpec,
    TrackerAttSpec,
    TrackerPosSpec,
)
from quadsim.plants.mujoco import MujocoPlant

IDEAL = SensorsSpec(
    enabled=True,
    gyro=GyroSpec(noise_std=0.0, bias_walk_std=0.0),
    accel=AccelSpec(noise_std=0.0, bias_walk_std=0.0),
    tracker_pos=TrackerPosSpec(noise_std=0.0, latency_samples=0),
    tracker_att=TrackerAttSpec(noise_std=0.0, latency_samples=0),
)
X0 = State.from_vector(np.array([0.3, -0.2, 1.0, 0.5, -0.3, 0.2, 0.1, -0.15, 0.4, 0.3, -0.2, 0.1]))


def _fly(plant, steps=20):
    plant.reset(X0)
    samples = plant.read_sensors()
    wrench = plant.options.params.hover_wrench + np.array([1.0, 0.05, -0.03, 0.01])
    for _ in range(steps):
        plant.apply(Command(CommandKind.WRENCH, wrench))
        plant.advance(10)
        samples += plant.read_sensors()
    return samples


def _by_kind(samples, kind):
    return np.array([s.value for s in samples if s.kind is kind])


def test_mujoco_sensors_match_the_analytic_readings():
    options = PlantOptions(sensors=IDEAL, drag_scale=1.5, mass_scale=1.1)
    with MujocoPlant(options) as mj:
        a = _fly(mj)
    b = _fly(AnalyticPlant(options))
    for kind in SensorKind:
        va, vb = _by_kind(a, kind), _by_kind(b, kind)
        assert va.shape == vb.shape and va.shape[0] > 10
        # Measured agreement: 4e-14 (accel; both plants are RK4 at 1 ms); margin x1e4.
        np.testing.assert_allclose(va, vb, rtol=0, atol=1e-9, err_msg=str(kind))
    quats = _by_kind(a, SensorKind.TRACKER_QUAT)
    np.testing.assert_allclose(quat_wxyz_to_euler_zyx(quats[0]), X0.euler_rad, atol=1e-12)


def test_rates_and_latency_follow_the_spec():
    spec = SensorsSpec(enabled=True)  # defaults: IMU 500 Hz, tracker 200 Hz one sample late
    plant = AnalyticPlant(PlantOptions(sensors=spec))
    samples = _fly(plant, steps=10)  # 0.1 s
    gyro_t = [s.t_s for s in samples if s.kind is SensorKind.GYRO]
    pos_t = [s.t_s for s in samples if s.kind is SensorKind.TRACKER_POS]
    np.testing.assert_allclose(np.diff(gyro_t), 0.002, atol=1e-12)
    np.testing.assert_allclose(np.diff(pos_t), 0.005, atol=1e-12)
    assert gyro_t[-1] == pytest.approx(0.1) and pos_t[-1] == pytest.approx(0.095)


def test_white_noise_has_the_stated_standard_deviation():
    spec = SensorsSpec(enabled=True, gyro=GyroSpec(noise_std=0.01, bias_walk_std=0.0))
    plant = AnalyticPlant(PlantOptions(sensors=spec))
    plant.reset(State.zero())
    plant.read_sensors()
    plant.apply(Command(CommandKind.WRENCH, plant.options.params.hover_wrench))
    plant.advance(2000)  # hover, 1000 gyro samples, true rate 0
    gyro = _by_kind(plant.read_sensors(), SensorKind.GYRO)
    # 3000 draws: the sample std is within 5 % of 0.01 with probability > 99.9 %.
    assert np.std(gyro) == pytest.approx(0.01, rel=0.05)


def test_sensors_off_reads_nothing_and_same_seed_same_samples():
    assert _fly(AnalyticPlant(PlantOptions())) == []
    opts = PlantOptions(sensors=SensorsSpec(enabled=True), seed=4)
    a, b = _fly(AnalyticPlant(opts)), _fly(AnalyticPlant(opts))
    assert all(np.array_equal(x.value, y.value) for x, y in zip(a, b, strict=True))


def test_model_without_the_sensors_is_a_one_line_model_error(tmp_path):
    import re

    from quadsim.errors import ModelError
    from quadsim.paths import default_model_path

    text = re.sub(r"<sensor>.*?</sensor>", "", default_model_path().read_text(), flags=re.S)
    path = tmp_path / "no_sensors.xml"
    path.write_text(text)
    with MujocoPlant(PlantOptions(), model_path=path):  # sensors off: the file is fine
        pass
    with pytest.raises(ModelError, match="needs a sensor named 'imu_gyro'"):
        MujocoPlant(PlantOptions(sensors=SensorsSpec(enabled=True)), model_path=path)
