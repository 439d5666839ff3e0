"""Trajectory plug-ins: analytic derivatives, the paper's formulas, the quintic's boundaries."""

import numpy as np
import pytest

from quadsim.scenario.trajectories import TRAJECTORIES
from quadsim.scenario.trajectories.lissajous import quintic_rest_to_rest

T = np.linspace(0.05, 79.0, 2000)
H = 1e-6


@pytest.mark.parametrize("name", sorted(set(TRAJECTORIES) - {"step"}))
def test_trajectory_velocity_and_acceleration_are_derivatives(name):
    traj = TRAJECTORIES[name]()
    a, b = traj.sample(T - H), traj.sample(T + H)
    mid = traj.sample(T)
    assert np.max(np.abs((b.pos_w - a.pos_w) / (2 * H) - mid.vel_w)) < 1e-6
    assert np.max(np.abs((b.vel_w - a.vel_w) / (2 * H) - mid.acc_w)) < 1e-5


def test_helix_defaults_are_the_papers_helix():
    s = TRAJECTORIES["helix"]().sample(T)
    expected = np.column_stack([3 * np.cos(0.01 * T), 3 * np.sin(0.01 * T), 0.5 * T])
    np.testing.assert_allclose(s.pos_w, expected, atol=1e-12)
    assert np.all(s.yaw_rad == 0.0)


def test_lissajous_defaults_are_the_papers_curve():
    s = TRAJECTORIES["lissajous"]().sample(T)
    np.testing.assert_allclose(s.pos_w[:, 0], 3 * np.sin(0.02 * T), atol=1e-12)
    np.testing.assert_allclose(s.pos_w[:, 1], 3 * np.sin(0.01 * T), atol=1e-12)


def test_quintic_takeoff_meets_its_six_boundary_conditions():
    t = np.array([0.0, 20.0, 30.0])
    z, v, a = quintic_rest_to_rest(t, 0.0, 2.0, 20.0)
    np.testing.assert_allclose(z, [0.0, 2.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(a, 0.0, atol=1e-12)


def test_step_jumps_at_step_time():
    s = TRAJECTORIES["step"](start_w=(0, 0, 1), target_w=(2, 0, 1), step_time_s=1.0)
    x = s.sample(np.array([0.5, 1.0, 1.5])).pos_w[:, 0]
    np.testing.assert_array_equal(x, [0.0, 2.0, 2.0])


@pytest.mark.parametrize(
    ("name", "bad"),
    [
        ("helix", {"radius_m": 0.0}),
        ("circle", {"radius_m": -1.0}),
        ("lissajous", {"takeoff_duration_s": 0.0}),
    ],
)
def test_trajectory_rejects_out_of_range_parameters(name, bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        TRAJECTORIES[name](**bad)


def test_circle_is_the_helix_with_zero_climb():
    circle = TRAJECTORIES["circle"](radius_m=1.5, angular_rate_rad_s=0.7, altitude_m=2.0)
    helix = TRAJECTORIES["helix"](
        radius_m=1.5, angular_rate_rad_s=0.7, climb_rate_m_s=0.0, z0_m=2.0
    )
    t = np.linspace(0.0, 10.0, 101)
    a, b = circle.sample(t), helix.sample(t)
    for field in ("pos_w", "vel_w", "acc_w"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    np.testing.assert_allclose(a.pos_w[:, 2], 2.0)
