"""Each task's linear term against finite differences, and the viability bounds."""

import numpy as np
import pytest

from wbc.references import FixedOrientation, SetPoint
from wbc.tasks.base import TaskContext, VariableLayout
from wbc.tasks.com import CoMTask
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask, viable_acceleration_bounds
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask


def frame_acceleration(wam, q, v, a, eps=1e-6):
    """(a; α) of the tool frame by central differences of its velocity along q̈ = a."""
    out = []
    for t in (-eps, eps):
        wam.update(q + v * t + 0.5 * a * t * t, v + a * t)
        out.append(wam.frame_velocity("ee").copy())
    wam.update(q, v)
    return (out[1] - out[0]) / (2 * eps)


def zero_gain_term(task, wam, q, v):
    task.kp[:] = 0.0
    task.kd[:] = 0.0
    layout = VariableLayout(wam.nv)
    return task.compute(TaskContext(wam, layout, 0.0, 1e-3, wam.h.copy()))


@pytest.mark.parametrize("cls,rows,mask,task_frame", [
    (FramePoseTask, slice(0, 6), None, "world"),
    (FramePoseTask, slice(0, 6), [True, False, True, False, True, True], "local"),
    (FramePositionTask, slice(0, 3), [False, True, True], "wam_link4"),
    (FrameOrientationTask, slice(3, 6), None, "local"),
])
def test_frame_task_term_is_the_frame_acceleration(wam, cls, rows, mask, task_frame) -> None:
    """With zero gains and a fixed target, A v̇ − b = Σ R_tᵀ (a; α) for any v̇ (FD in time)."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = wam.keyframe("ready") + rng.uniform(-0.5, 0.5, 7)
        v, a = rng.uniform(-1, 1, 7), rng.normal(size=7)
        task = cls("t", "ee", mask=mask, task_frame=task_frame)
        task.initialize(wam, q)
        wam.update(q, v)
        term = zero_gain_term(task, wam, q, v)
        R_t = task.task_rotation(wam)
        k = len(task.components)
        acc = np.kron(np.eye(k), R_t.T) @ frame_acceleration(wam, q, v, a)[rows]
        keep = task.mask
        np.testing.assert_allclose(term.A @ a - term.b, acc[keep], atol=2e-5)


def test_frame_task_feedback_law(wam) -> None:
    """b + (J̇ v) = K_p e + K_d ė for a displaced target (world frame, all axes)."""
    q = wam.keyframe("ready")
    v = np.full(7, 0.1)
    task = FramePoseTask("t", "ee", kp=[100, 200, 300, 10, 20, 30], kd=5.0)
    task.initialize(wam, q)
    wam.update(q, v)
    R = wam.frame_rotation("ee").copy()
    p = wam.frame_position("ee").copy()
    target = SetPoint(p + np.array([0.01, -0.02, 0.03]))
    task.set_reference(PoseReference(target, FixedOrientation(R)))
    term = task.compute(TaskContext(wam, VariableLayout(7), 0.0, 1e-3, wam.h.copy()))
    e = np.array([0.01, -0.02, 0.03, 0, 0, 0])
    expected = task.kp * e - 5.0 * wam.frame_velocity("ee") - wam.frame_drift("ee")
    np.testing.assert_allclose(term.b, expected, atol=1e-12)


def test_com_and_posture_terms(wam) -> None:
    rng = np.random.default_rng(1)
    q = wam.keyframe("ready") + rng.uniform(-0.3, 0.3, 7)
    v, a = rng.uniform(-1, 1, 7), rng.normal(size=7)
    com = CoMTask("com", mask=[True, False, True])
    com.initialize(wam, q)
    wam.update(q, v)
    term = zero_gain_term(com, wam, q, v)
    eps = 1e-6
    vel = []
    for t in (-eps, eps):
        wam.update(q + v * t + 0.5 * a * t * t, v + a * t)
        vel.append(wam.com_velocity.copy())
    wam.update(q, v)
    np.testing.assert_allclose(term.A @ a - term.b, ((vel[1] - vel[0]) / (2 * eps))[[0, 2]],
                               atol=1e-6)
    posture = PostureTask("posture", kp=9.0, kd=2.0, target="ready")
    posture.initialize(wam, q)
    term = posture.compute(TaskContext(wam, VariableLayout(7), 0.0, 1e-3, wam.h.copy()))
    np.testing.assert_allclose(term.A, np.eye(7))
    np.testing.assert_allclose(term.b, 9.0 * (wam.keyframe("ready") - q) - 2.0 * v)


def test_torque_limit_rows(wam) -> None:
    q = wam.keyframe("ready")
    wam.update(q, np.full(7, 0.3))
    term = TorqueLimitsTask("torques", scale=0.5).compute(
        TaskContext(wam, VariableLayout(7), 0.0, 1e-3, wam.h.copy()))
    dv = np.linalg.solve(wam.M, 0.5 * wam.tau_max - wam.h)  # exactly at the upper limit
    np.testing.assert_allclose(term.A @ dv, term.upper, atol=1e-9)
    np.testing.assert_allclose(term.lower, -0.5 * wam.tau_max - wam.h)


def test_viability_bounds_keep_every_joint_in_range() -> None:
    """Adversarial: apply the most outward acceleration allowed at every step, from random
    states inside the range: the joint never leaves [q_min, q_max] and the bounds never cross.
    """
    rng = np.random.default_rng(3)
    dt, q_min, q_max = 1e-3, np.full(200, -1.0), np.full(200, 1.0)
    dq_max, ddq_max = np.full(200, 2.0), np.full(200, 10.0)
    q = rng.uniform(-0.9, 0.9, 200)
    # start viable: able to stop before the limit with ddq_max
    dq = rng.uniform(-1, 1, 200) * np.sqrt(2 * 10.0 * np.minimum(q_max - q, q - q_min)) * 0.9
    dq = np.clip(dq, -2.0, 2.0)
    direction = np.sign(rng.normal(size=200))
    for _ in range(3000):
        lo, hi = viable_acceleration_bounds(q, dq, q_min, q_max, dq_max, ddq_max, dt)
        assert np.all(lo <= hi + 1e-9)
        ddq = np.where(direction > 0, hi, lo)
        q = q + dt * dq + 0.5 * dt * dt * ddq
        dq = dq + dt * ddq
        assert np.all(q <= q_max + 1e-9) and np.all(q >= q_min - 1e-9)
        assert np.all(np.abs(dq) <= dq_max + 1e-9)


def test_joint_limit_task_rejects_bad_parameters(wam) -> None:
    with pytest.raises(ValueError, match="empties a joint range"):
        JointLimitsTask("limits", margin=5.0).initialize(wam, wam.keyframe("ready"))
    with pytest.raises(ValueError, match="must be > 0"):
        JointLimitsTask("limits", max_acceleration=-1.0).initialize(wam, wam.keyframe("ready"))
