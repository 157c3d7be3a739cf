"""A gain or weight assigned from Python while the compiled step runs takes effect at the next
step: the torques then equal those of a controller built with that value from the start."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.tasks.com import CoMTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.posture import PostureTask


def _wam(wam, formulation, tool_kp=400.0, posture_weight=1e-3):
    tasks = [FramePoseTask("tool", frame="ee", level=1, kp=tool_kp, kd=40.0, weight=1.0),
             PostureTask("posture", level=2, kp=25.0, kd=10.0, target="ready",
                         weight=posture_weight)]
    controller = Controller(wam.copy(), tasks, formulation, backend="compiled")
    controller.initialize(wam.keyframe("ready"))
    return controller


def _states(wam, n=4, seed=5):
    rng = np.random.default_rng(seed)
    q0 = wam.keyframe("ready")
    return [(0.01 * k, q0 + 0.05 * rng.standard_normal(7), 0.2 * rng.standard_normal(7))
            for k in range(n)]


@pytest.mark.parametrize("formulation", ["hierarchical", "weighted"])
def test_a_gain_assigned_after_initialize_acts_at_the_next_step(wam, formulation):
    live = _wam(wam, make_formulation(formulation))
    built = _wam(wam, make_formulation(formulation), tool_kp=100.0)
    states = _states(wam)
    t, q, v = states[0]
    before = live.step(t, q, v).tau.copy()
    live.task("tool").kp = 100.0  # a number: every row
    assert live.task("tool").kp.shape == (6,)
    for t, q, v in states[1:]:
        np.testing.assert_allclose(live.step(t, q, v).tau, built.step(t, q, v).tau,
                                   rtol=1e-10, atol=1e-10)
    t, q, v = states[0]
    assert np.abs(built.step(t, q, v).tau - before).max() > 1e-3  # the gain matters here


def test_a_weight_assigned_after_initialize_acts_at_the_next_step(wam):
    live = _wam(wam, make_formulation("weighted"))
    built = _wam(wam, make_formulation("weighted"), posture_weight=0.5)
    live.task("posture").weight = 0.5
    for t, q, v in _states(wam):
        np.testing.assert_allclose(live.step(t, q, v).tau, built.step(t, q, v).tau,
                                   rtol=1e-10, atol=1e-10)


def test_gains_of_the_biped_com_task():
    from wbc.config import load_scenario
    from wbc.resources import data_root

    path = data_root() / "scenarios" / "biped_stand.yaml"
    live, built = load_scenario(path), load_scenario(path, settings=["overrides.com.kp=60"])
    live.controller.task("com").kp = [60.0, 60.0, 60.0]
    q, v = live.q0, np.zeros(live.model.nv)
    a = live.controller.step(0.0, q, v).tau
    b = built.controller.step(0.0, q + 0.0, v).tau
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


def test_bad_or_in_place_assignments_are_refused(wam):
    controller = _wam(wam, make_formulation("hierarchical"))
    tool = controller.task("tool")
    with pytest.raises(ValueError, match=r"tool\.kp"):
        tool.kp = [1.0, 2.0]
    with pytest.raises(ValueError, match=r"tool\.kd"):
        tool.kd = -1.0
    with pytest.raises(ValueError, match="read-only"):
        tool.kp[0] = 5.0  # would not reach the kernel
    with pytest.raises(ValueError, match="weight"):
        tool.weight = float("nan")
    np.testing.assert_array_equal(tool.kp, 400.0)


def test_python_path_tasks_are_plain_attributes(wam):
    controller = Controller(wam.copy(), [CoMTask("com", kp=10.0)], make_formulation("weighted"),
                            backend="python")
    controller.initialize(wam.keyframe("ready"))
    com = controller.task("com")
    com.kp = 3.0
    assert com.kp == 3.0  # no kernel: a plain attribute
