"""The public API of docs/api.md: `wbc.load_controller`, a controller built in code, one step,
the tracking errors."""

from __future__ import annotations

import numpy as np
import pytest

import wbc
from wbc.config import ConfigError
from wbc.references import Circle


def in_code(model):
    """docs/api.md's controller built in code: the stack of tasks/wam_tool_posture.yaml."""
    from wbc import Controller, make_formulation
    from wbc.tasks.frame_pose import FramePoseTask
    from wbc.tasks.joint_limits import JointLimitsTask
    from wbc.tasks.posture import PostureTask
    from wbc.tasks.torque_limits import TorqueLimitsTask

    tool = FramePoseTask("tool", "ee", kp=400, kd=40, level=1)
    tasks = [JointLimitsTask("limits", level=0, max_acceleration=20.0),
             TorqueLimitsTask("torques", level=0), tool,
             PostureTask("posture", level=2, kp=25, kd=10, target="ready")]
    return Controller(model, tasks, make_formulation("hierarchical"), dt=1e-3)


def test_every_public_name_resolves() -> None:
    for name in wbc.__all__:
        assert getattr(wbc, name) is not None
    with pytest.raises(AttributeError):
        _ = wbc.no_such_thing


def test_a_stack_file_and_the_same_stack_in_code_step_alike(wam) -> None:
    q = wam.keyframe("ready") + 0.05
    v = np.linspace(-0.2, 0.2, wam.nv)
    loaded = wbc.load_controller("tasks/wam_tool_posture.yaml", "robots/wam/wam.xml", q)
    built = in_code(wam.copy())
    built.initialize(q)
    for c in (loaded, built):
        c.task("tool").set_reference(Circle([0.4, 0.0, 0.5], 0.1, "xz", 0.5))
    a, b = loaded.step(0.01, q, v, {}), built.step(0.01, q, v, {})
    assert a.ok and b.ok and a.tau.shape == (wam.na,)
    np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-9)
    errors = loaded.tracking_errors(0.01)
    assert set(errors) == {"tool", "posture"}
    # the tool's error against the circle's point at t, from the model's own kinematics
    model = loaded.model
    expected = np.linalg.norm(Circle([0.4, 0.0, 0.5], 0.1, "xz", 0.5).sample(0.01).value
                              - model.frame_position("ee"))
    assert errors["tool"]["position"] == pytest.approx(expected, rel=1e-12)


def test_options_and_overrides_reach_the_controller(wam) -> None:
    c = wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", formulation="weighted",
                            dt=2e-3, overrides={"tool": {"kp": 900}}, safe_mode_after=7)
    assert c.formulation.name == "weighted" and c.dt == 2e-3 and c.safe_mode_after == 7
    assert np.all(c.task("tool").kp == 900)


def test_a_mistake_names_the_key(wam) -> None:
    with pytest.raises(ConfigError, match=r"overrides\.tool\.kpp: unknown key"):
        wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready",
                            overrides={"tool": {"kpp": 900}})
    with pytest.raises(ConfigError, match="no task 'tol'"):
        wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready",
                            overrides={"tol": {"kp": 900}})
    with pytest.raises(ValueError, match="formulation"):
        wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", formulation="qp")
