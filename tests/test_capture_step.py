"""The capture step (wbc/tasks/capture_step.py, issue 17) against closed forms and its own rules.

- the touchdown capture point ξ(T) = p + (ξ₀ − p) e^{ωT} against the LIP's solution with the
  CoP held at p (analytic, and integrated);
- the realisable CoP range with per-point upper bounds (a ramping contact) against a linear
  program;
- the quintic to rest and the swing reference (ends, lift, vertical descent, a retarget that
  keeps position, velocity and acceleration);
- the step's phases on the planar biped's model: trigger when ξ leaves the support, lift-off
  when the ramps end, the touchdown point from ξ at lift-off, contacts made and the balance
  reference moved to the middle of the new support at touchdown;
- a stack naming a balance task of the wrong type fails with the key's line.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from wbc.config import ConfigError, check_stack
from wbc.mjcf import load_robot_model
from wbc.references import MinJerk
from wbc.resources import data_root
from wbc.tasks.base import TaskContext, VariableLayout
from wbc.tasks.capture_point import GRAVITY, CapturePointTask, capture_point, cop_range
from wbc.tasks.capture_step import (
    DESCENT,
    CaptureStepTask,
    SwingTrajectory,
    quintic_to_rest,
    touchdown_xi,
)
from wbc.tasks.point_contact import PointContactTask

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
SITES = ("left_heel", "left_toe", "right_heel", "right_toe")


@pytest.mark.parametrize(("c0", "v0", "p", "T"), [(0.08, 0.5, 0.165, 0.3),
                                                 (0.05, -0.4, -0.04, 0.25), (0.0, 0.1, 0.2, 0.5)])
def test_touchdown_xi_is_the_lip_solution(c0: float, v0: float, p: float, T: float) -> None:
    omega = math.sqrt(GRAVITY / 0.9)
    xi0 = float(capture_point(c0, v0, omega))
    # c(t) = p + A e^{ωt} + B e^{−ωt} with c(0) = c0, ċ(0) = v0
    A, B = 0.5 * ((c0 - p) + v0 / omega), 0.5 * ((c0 - p) - v0 / omega)
    c = p + A * math.exp(omega * T) + B * math.exp(-omega * T)
    cdot = omega * (A * math.exp(omega * T) - B * math.exp(-omega * T))
    assert touchdown_xi(xi0, p, omega, T) == pytest.approx(c + cdot / omega, abs=1e-12)
    # and by integrating c̈ = ω² (c − p) (semi-implicit Euler, 1e-5 s)
    x, xd, dt = c0, v0, 1e-5
    for _ in range(round(T / dt)):
        xd += omega**2 * (x - p) * dt
        x += xd * dt
    assert touchdown_xi(xi0, p, omega, T) == pytest.approx(x + xd / omega, abs=2e-4)


def test_cop_range_with_upper_bounds_is_the_linear_program() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        n = int(rng.integers(2, 6))
        xs = rng.uniform(-0.2, 0.5, n)
        f_min = rng.uniform(0.0, 10.0, n)
        f_max = f_min + rng.uniform(0.0, 120.0, n)
        total = float(rng.uniform(f_min.sum() + 1.0, max(f_max.sum(), f_min.sum() + 1.0)))
        if f_max.sum() <= total:
            continue
        bounds = list(zip(f_min, f_max, strict=True))
        ends = []
        for sign in (1.0, -1.0):  # min then max of Σ f x / F
            res = linprog(sign * xs / total, A_eq=np.ones((1, n)), b_eq=[total], bounds=bounds)
            assert res.success
            ends.append(float(xs @ res.x / total))
        assert cop_range(xs, f_min, total, f_max) == pytest.approx(tuple(ends), abs=1e-9)
    # without binding upper bounds: the closed form of the in-place support
    xs = np.array([-0.0575, 0.1725, -0.0575, 0.1725])
    assert cop_range(xs, 5.0, 139.5, np.full(4, 1e4)) == pytest.approx(cop_range(xs, 5.0, 139.5))


def test_quintic_to_rest_meets_its_boundary_conditions() -> None:
    c = quintic_to_rest(np.array([0.1]), np.array([0.7]), np.array([-3.0]), np.array([0.4]), 0.2)
    T = 0.2
    k = np.arange(6)
    assert float(c[:, 0] @ T**k) == pytest.approx(0.4, abs=1e-12)
    assert float(c[1:, 0] @ (k[1:] * T ** k[:-1])) == pytest.approx(0.0, abs=1e-12)
    assert float(c[2:, 0] @ (k[2:] * (k[2:] - 1) * T ** k[:-2])) == pytest.approx(0.0, abs=1e-9)
    assert (c[0, 0], c[1, 0], c[2, 0]) == (0.1, 0.7, -1.5)


def test_swing_trajectory_lifts_lands_vertically_and_retargets_smoothly() -> None:
    start, goal = np.array([0.0, -0.12, 0.04]), np.array([0.3, -0.12, 0.04])
    h, t0, T = 0.05, 1.0, 0.3
    traj = SwingTrajectory(start, goal, h, t0, T)
    s0, s1 = traj.sample(t0), traj.sample(t0 + T)
    np.testing.assert_allclose(s0.value, start, atol=1e-12)
    np.testing.assert_allclose(s1.value, goal, atol=1e-12)
    np.testing.assert_allclose(s1.velocity, 0.0, atol=1e-12)
    assert traj.sample(t0 + 0.5 * T).value[2] == pytest.approx(0.04 + h, abs=1e-12)
    t_h = t0 + (1.0 - DESCENT) * T
    for t in np.linspace(t_h, t0 + T, 7):  # the last share: vertical only
        sample = traj.sample(t)
        assert sample.value[0] == pytest.approx(0.3, abs=1e-12) and sample.velocity[0] == 0.0
    t = t0 + 0.1
    before = traj.sample(t)
    traj.retarget(np.array([0.45, -0.12]), t)
    after = traj.sample(t)
    for a, b in ((before.value, after.value), (before.velocity, after.velocity),
                 (before.acceleration, after.acceleration)):
        np.testing.assert_allclose(a, b, atol=1e-9)
    assert traj.sample(t_h).value[0] == pytest.approx(0.45, abs=1e-12)
    np.testing.assert_allclose(traj.sample(t_h).velocity[:2], 0.0, atol=1e-9)


@pytest.fixture(scope="module")
def biped():
    return load_robot_model(ROOT / "robots/planar_biped/planar_biped.xml")


def _stack(biped, q0: np.ndarray):
    contacts = {n: PointContactTask(n, n, friction=0.9, fz_min=5.0,
                                    fz_max=150.0 if n.startswith("right") else 1e4,
                                    release_duration=0.03) for n in SITES}
    com = CapturePointTask("com", support=list(SITES), k_xi=10.0, kp=[30, 30, 300])
    step = CaptureStepTask("step", "right_foot", ["right_heel", "right_toe"], "com",
                           swing_time=0.3, com_height=0.84, settle_time=2.0)
    tasks = {**contacts, "com": com, "step": step}
    for task in tasks.values():
        task.bind(tasks)
        task.initialize(biped, q0)
    layout = VariableLayout(biped.nv, [c.contact for c in contacts.values()])
    return contacts, com, step, layout


def _advance(tasks, biped, layout, t: float) -> None:
    ctx = TaskContext(biped, layout, t, 1e-3)
    for task in tasks:  # the stack's order: contacts, balance, step
        task.begin_step(ctx)


def test_step_phases_on_the_biped_model(biped) -> None:
    q0 = biped.keyframe("stand")
    contacts, com, step, layout = _stack(biped, q0)
    order = [*contacts.values(), com, step]
    v = np.zeros(biped.nv)
    biped.update(q0, v)
    _advance(order, biped, layout, 0.0)
    assert step.phase == "stand"  # at rest over the middle of the feet
    v[0] = 0.6  # the base moving forward: ξ = c + ċ/ω beyond the toes
    biped.update(q0, v)
    _advance(order, biped, layout, 0.5)
    assert step.phase == "release" and step.t_trigger == 0.5
    assert all(c.releasing for n, c in contacts.items() if n.startswith("right"))
    _advance(order, biped, layout, 0.515)
    assert step.phase == "release"  # the ramp runs 0.03 s
    _advance(order, biped, layout, 0.53)
    assert not contacts["right_toe"].contact.active and step.phase == "swing"
    # the touchdown point: the LIP from ξ at lift-off with the CoP at the stance foot's edge
    pts = np.array([biped.frame_position(n) for n in ("left_heel", "left_toe")])
    omega = math.sqrt(GRAVITY / (biped.com[2] - pts[:, 2].mean()))
    xi0 = float(capture_point(biped.com, biped.com_velocity, omega)[0])
    _, hi = cop_range(pts[:, 0], 5.0, biped.mass * GRAVITY)
    assert xi0 > hi and step.cop_liftoff == pytest.approx(hi, abs=1e-12)
    expected = hi + (xi0 - hi) * math.exp(omega * 0.3)
    assert step.xi_predicted == pytest.approx(expected, abs=1e-12)
    offset = np.mean([biped.frame_position(n)[0] for n in ("right_heel", "right_toe")]) \
        - biped.frame_position("right_foot")[0]
    assert step.foot_middle == pytest.approx(offset, abs=1e-12)
    assert step.touchdown_x == pytest.approx(expected - offset, abs=1e-12)
    assert step.reference.position.goal[0] == pytest.approx(step.touchdown_x, abs=1e-12)
    # the balance reference lowers the CoM over the ramp and the swing
    assert isinstance(com.reference, MinJerk) and com.reference.goal[2] == 0.84
    _advance(order, biped, layout, 0.829)
    assert step.phase == "swing"
    _advance(order, biped, layout, 0.83)
    assert step.phase == "done" and step.t_touchdown == 0.83
    assert all(contacts[n].contact.active for n in ("right_heel", "right_toe"))
    assert contacts["right_toe"].contact.fz_max == 0.0  # made with its ramp
    xs = [biped.frame_position(n)[0] for n in SITES]
    assert com.reference.goal[0] == pytest.approx(0.5 * (min(xs) + max(xs)), abs=1e-12)
    assert com.reference.start[0] == pytest.approx(step.xi_touchdown, abs=1e-12)
    v[0] = 3.0
    biped.update(q0, v)
    _advance(order, biped, layout, 2.0)
    assert step.phase == "done"  # one step only
    original = step._balance_original
    for task in order:  # a second run: the stack's reference again, the step armed
        task.initialize(biped, q0)
    assert com.reference is original and step.phase == "stand"
    assert all(c.contact.active for c in contacts.values())


def test_a_balance_task_of_the_wrong_type_is_refused_with_its_line(tmp_path: Path) -> None:
    stack = tmp_path / "stack.yaml"
    stack.write_text(
        "description: broken\n"
        "tasks:\n"
        "  - {name: right_heel, type: point_contact, frame: right_heel}\n"
        "  - {name: right_toe, type: point_contact, frame: right_toe}\n"
        "  - {name: com, type: com, mask: [true, false, true]}\n"
        "  - {name: step, type: capture_step, frame: right_foot,\n"
        "     contacts: [right_heel, right_toe], balance: com}\n")
    with pytest.raises(ConfigError, match=r"stack.yaml:7: tasks\[3\].balance: step.balance: "
                                          r"expected the name of a capture_point task, got "
                                          r"'com' \(a com task\)"):
        check_stack(stack)
    stack.write_text(stack.read_text().replace("contacts: [right_heel, right_toe]",
                                               "contacts: [right_heel, rigth_toe]"))
    with pytest.raises(ConfigError, match=r"tasks\[3\].contacts: step.contacts: no task "
                                          r"rigth_toe in the stack"):
        check_stack(stack)
