"""Infeasible QPs name the hard constraints that conflict (known conflicts built on purpose)."""

import numpy as np
import pytest

from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.references import SetPoint
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

HORIZONTAL = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])


def step(wam, tasks, formulation, q):
    c = Controller(wam, tasks, make_formulation(formulation), dt=1e-3)
    c.initialize(q)
    return c.step(0.0, q, np.zeros(7))


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_torque_limit_against_gravity(wam, formulation) -> None:
    """5 % of the torque cannot hold the horizontal arm while the accelerations are bounded
    to ±0.5 rad/s²: the limits and the torques conflict, nothing else."""
    tasks = [JointLimitsTask("joint_limits", max_acceleration=0.5),
             TorqueLimitsTask("torque_limits", scale=0.05), PostureTask("posture", level=1)]
    out = step(wam, tasks, formulation, HORIZONTAL)
    assert not out.ok and out.fallback == "safe"
    assert {c.group for c in out.solution.conflicts} == {"joint_limits", "torque_limits"}
    assert "conflicting hard constraints: " in out.status and "posture" not in out.status
    # the safe torque was sent instead: finite and within the limits
    assert np.all(np.isfinite(out.tau)) and np.all(np.abs(out.tau) <= wam.tau_max + 1e-12)


@pytest.mark.parametrize("formulation", ["weighted", "hierarchical"])
def test_contradictory_equalities_at_one_level(wam, formulation) -> None:
    q = wam.keyframe("ready")
    wam.update(q, np.zeros(7))
    p = wam.frame_position("ee").copy()
    a = FramePositionTask("reach_left", "ee", kp=100.0, level=0)
    b = FramePositionTask("reach_right", "ee", kp=100.0, level=0)
    a.set_reference(SetPoint(p + [0.0, 0.1, 0.0]))
    b.set_reference(SetPoint(p - [0.0, 0.1, 0.0]))
    out = step(wam, [TorqueLimitsTask("torque_limits"), a, b, PostureTask("posture")],
               formulation, q)
    assert not out.ok
    assert "reach_left" in out.status and "reach_right" in out.status
    assert "torque_limits (" not in out.status


def test_equality_against_joint_limits(wam) -> None:
    """A hard tool acceleration that the joint-acceleration bounds cannot deliver."""
    q = wam.keyframe("ready")
    wam.update(q, np.zeros(7))
    grab = FramePositionTask("grab", "ee", kp=2500.0, level=0)
    grab.set_reference(SetPoint(wam.frame_position("ee") + [0.3, 0.0, 0.0]))
    tasks = [JointLimitsTask("joint_limits", max_acceleration=1.0), grab, PostureTask("posture")]
    out = step(wam, tasks, "hierarchical", q)
    assert not out.ok
    conflicts = [c.group for c in out.solution.conflicts]
    assert set(conflicts) == {"grab", "joint_limits"}
