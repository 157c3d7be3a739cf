"""Numerical guards of the controller: non-finite input, a NaN reference, the safe-mode latch."""

import numpy as np

from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.references import SetPoint
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask


def make(wam, tasks, safe_mode_after=200):
    c = Controller(wam, tasks, make_formulation("hierarchical"), dt=1e-3,
                   safe_mode_after=safe_mode_after)
    c.initialize(wam.keyframe("ready"))
    return c


def gravity_hold(wam, q):
    wam.update(q, np.zeros(7))
    return np.clip(wam.g, wam.tau_min, wam.tau_max)


def test_non_finite_state_sends_the_safe_torque(wam) -> None:
    c = make(wam, [TorqueLimitsTask("torques"), PostureTask("posture")])
    q = wam.keyframe("ready")
    assert c.step(0.0, q, np.zeros(7)).ok
    bad = q.copy()
    bad[2] = np.nan
    out = c.step(0.001, bad, np.zeros(7))
    assert not out.ok and out.fallback == "safe" and "non-finite state" in out.status
    # gravity compensation at the last finite state
    np.testing.assert_allclose(out.tau, gravity_hold(wam, q), atol=1e-9)


def test_nan_reference_is_named_and_never_reaches_the_torque(wam) -> None:
    tool = FramePositionTask("tool", "ee")
    c = make(wam, [TorqueLimitsTask("torques"), tool, PostureTask("posture")])
    tool.set_reference(SetPoint(np.array([0.5, np.nan, 0.4])))
    out = c.step(0.0, wam.keyframe("ready"), np.zeros(7))
    assert not out.ok and "'tool'" in out.status
    assert np.all(np.isfinite(out.tau))


def test_safe_mode_latches_after_consecutive_failures_and_resets(wam) -> None:
    """An infeasible stack (5 % torque against gravity with bounded accelerations) fails every
    step; after 3 consecutive failures the controller stays in safe mode until reset."""
    horizontal = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    torques = TorqueLimitsTask("torques", scale=0.05)
    c = make(wam, [JointLimitsTask("limits", max_acceleration=0.5), torques,
                   PostureTask("posture")], safe_mode_after=3)
    for _ in range(3):
        assert not c.step(0.0, horizontal, np.zeros(7)).ok
    assert c.safe_mode
    torques.scale = 1.0  # the conflict is gone, but the latch holds
    out = c.step(0.0, horizontal, np.zeros(7))
    assert out.fallback == "safe" and "safe mode" in out.status
    c.reset_safe_mode()
    assert c.step(0.0, horizontal, np.zeros(7)).ok
