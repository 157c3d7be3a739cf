"""Reference generators: velocity and acceleration against central differences of the value."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.references import (
    Circle,
    MinJerk,
    OrientationWaypoints,
    SetPoint,
    Sinusoid,
    Waypoints,
    min_jerk,
    rotation_from_rpy,
)

TRAJECTORIES = {
    "setpoint": SetPoint(np.array([0.1, 0.2, 0.3])),
    "min_jerk": MinJerk(np.zeros(3), np.array([0.2, -0.1, 0.4]), t0=0.5, duration=1.5),
    "circle": Circle(np.array([0.5, 0.0, 0.4]), 0.1, "yz", 0.5, phase=0.3),
    "sinusoid": Sinusoid(np.zeros(2), [0.1, 0.2], [0.5, 1.5], [0.0, 1.0]),
    "waypoints": Waypoints([0.0, 1.0, 2.5], [np.zeros(3), np.ones(3), np.array([0, 2, 1.0])]),
}


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_rates_match_finite_differences(name) -> None:
    traj = TRAJECTORIES[name]
    eps = 1e-5
    for t in np.linspace(0.05, 2.95, 37):
        s = traj.sample(t)
        m, p = traj.sample(t - eps), traj.sample(t + eps)
        np.testing.assert_allclose(s.velocity, (p.value - m.value) / (2 * eps), atol=1e-6)
        np.testing.assert_allclose(s.acceleration, (p.velocity - m.velocity) / (2 * eps),
                                   atol=1e-5)


def test_min_jerk_boundary_conditions_and_shape() -> None:
    assert min_jerk(0.0, 0.0, 2.0) == (0.0, 0.0, 0.0)
    assert min_jerk(2.0, 0.0, 2.0) == (1.0, 0.0, 0.0)
    s, ds, dds = min_jerk(1.0, 0.0, 2.0)
    assert s == pytest.approx(0.5) and ds == pytest.approx(15 / 8 / 2.0) and dds == 0.0


def test_circle_geometry() -> None:
    c = TRAJECTORIES["circle"]
    for t in np.linspace(0, 2, 9):
        s = c.sample(t)
        d = s.value - c.center
        assert d[0] == 0.0 and np.linalg.norm(d) == pytest.approx(0.1)
        assert np.linalg.norm(s.velocity) == pytest.approx(0.1 * 2 * np.pi * 0.5)


def test_orientation_waypoints_rates() -> None:
    """ω and α of the geodesic min-jerk orientation path against finite differences."""
    R = [rotation_from_rpy(r) for r in ([0, 0, 0], [0.3, -0.2, 0.5], [0.1, 0.4, -0.3])]
    traj = OrientationWaypoints([0.0, 1.0, 2.0], R)
    eps = 1e-5
    for t in np.linspace(0.05, 1.95, 20):
        s = traj.sample(t)
        m, p = traj.sample(t - eps), traj.sample(t + eps)
        np.testing.assert_allclose(s.omega, pin.log3(p.rotation @ m.rotation.T) / (2 * eps),
                                   atol=1e-6)
        np.testing.assert_allclose(s.alpha, (p.omega - m.omega) / (2 * eps), atol=1e-5)
    np.testing.assert_allclose(traj.sample(1.0).rotation, R[1], atol=1e-12)
    np.testing.assert_allclose(traj.sample(5.0).rotation, R[2], atol=1e-12)
