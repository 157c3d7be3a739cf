"""The capture-point task (wbc/tasks/capture_point.py) against the LIP's closed forms (issue 17).

A point-mass LIP stands in for the robot (`LipModel`: the CoM, its velocity, the support
points, the mass), so each check is an independent closed form: ξ of a known state, the
capture-point law's ξ̇ = −k_ξ (ξ − ξ_d) inside the support, the realisable CoP range of point
contacts at f_min, the in-place capture bound ξ(0) ≤ p_max of an impulsive push, and the
integral action's removal of a constant unknown acceleration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbc.references import SetPoint
from wbc.tasks.capture_point import GRAVITY, CapturePointTask, capture_point, cop_range

HEEL, TOE, Z = -0.0575, 0.1725, 0.947
MASS = 14.225
OMEGA = math.sqrt(GRAVITY / Z)
POINTS = {"lh": (HEEL, 0.12), "lt": (TOE, 0.12), "rh": (HEEL, -0.12), "rt": (TOE, -0.12)}


class LipModel:
    """What the task reads of a `RobotModel`: a point mass over four point feet at z = 0."""

    def __init__(self, c: np.ndarray, cdot: np.ndarray) -> None:
        self.com, self.com_velocity, self.mass = np.asarray(c, float), np.asarray(cdot, float), MASS

    def frame_position(self, name: str) -> np.ndarray:
        x, y = POINTS[name]
        return np.array([x, y, 0.0])

    def has_frame(self, name: str) -> bool:
        return name in POINTS


def make_task(**kw) -> CapturePointTask:
    task = CapturePointTask("cp", support=list(POINTS), **kw)
    task.set_reference(SetPoint(np.array([0.0575, 0.0, Z])))
    return task


def test_capture_point_of_a_known_state() -> None:
    # the LIP's solution with the CoP fixed at p: x(t) = p + A e^{ωt} + B e^{−ωt}; ξ = p + 2A e^{ωt}
    p, A, B, t = 0.01, 0.003, -0.02, 0.4
    x = p + A * math.exp(OMEGA * t) + B * math.exp(-OMEGA * t)
    xd = OMEGA * (A * math.exp(OMEGA * t) - B * math.exp(-OMEGA * t))
    assert capture_point(x, xd, OMEGA) == pytest.approx(p + 2 * A * math.exp(OMEGA * t), 1e-12)


def test_cop_range_of_four_points_at_f_min() -> None:
    xs = np.array([HEEL, TOE, HEEL, TOE])
    total = MASS * GRAVITY
    lo, hi = cop_range(xs, 5.0, total)
    # at the toe edge both heels carry 5 N: p = (F − 10) x_toe + 10 x_heel) / F
    assert hi == pytest.approx(((total - 10.0) * TOE + 10.0 * HEEL) / total, 1e-12)
    assert lo == pytest.approx(((total - 10.0) * HEEL + 10.0 * TOE) / total, 1e-12)
    assert cop_range(xs, 0.0, total) == (HEEL, TOE)


def test_law_inside_the_support_gives_the_commanded_xi_rate() -> None:
    k = 4.0
    task = make_task(k_xi=k, kp=[0.0, 0.0, 30.0])
    model = LipModel([0.06, 0.0, Z], [0.05, 0.0, 0.0])
    acc = task.desired_acceleration(model, 0.0, 1e-3)
    xi = 0.06 + 0.05 / OMEGA
    # LIP: ξ̇ = ċ + c̈ / ω, to be −k (ξ − ξ_d) with ξ_d = c_d (at rest)
    assert 0.05 + acc[0] / OMEGA == pytest.approx(-k * (xi - 0.0575), rel=1e-9)
    assert task.hip_acceleration[0] == 0.0 and task.cop[0] == task.cop_desired[0]


def simulate_impulse(velocity: float, f_min: float, duration: float = 3.0, dt: float = 1e-3
                     ) -> tuple[float, float]:
    """(largest |ξ − c_d|, final |c − c_d|) of the LIP driven by the task from c_d at speed
    ``velocity`` (an impulsive push), ankle strategy only."""
    task = make_task(k_xi=10.0, kp=[0.0, 0.0, 30.0], fz_min=f_min, cop_margin=0.0)
    c, v = np.array([0.0575, 0.0, Z]), np.array([velocity, 0.0, 0.0])
    worst = 0.0
    for k in range(int(duration / dt)):
        acc = task.desired_acceleration(LipModel(c, v), k * dt, dt)
        acc[2] = 0.0  # the height is held
        v = v + acc * dt
        c = c + v * dt
        worst = max(worst, abs(c[0] + v[0] / OMEGA - 0.0575))
        if abs(c[0]) > 1.0:
            break
    return worst, abs(c[0] - 0.0575)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_in_place_capture_bound(direction: float) -> None:
    # survive iff ξ(0) = c + ẋ/ω is within the realisable CoP range: ẋ ≤ ω (p_max − c)
    lo, hi = cop_range(np.array([HEEL, TOE, HEEL, TOE]), 5.0, MASS * GRAVITY)
    reach = (hi - 0.0575) if direction > 0 else (0.0575 - lo)
    bound = OMEGA * reach
    worst, final = simulate_impulse(direction * 0.97 * bound, 5.0)
    assert worst <= reach + 1e-9 and final < 1e-3
    worst, final = simulate_impulse(direction * 1.03 * bound, 5.0)
    assert final > 0.5  # captured nowhere: it falls over the edge


def test_integral_action_removes_a_constant_unknown_acceleration() -> None:
    d, dt = -1.96, 1e-3  # the plant 20 % heavier than the model: 0.2 g that nobody commands
    finals = []
    for ki in (0.0, 60.0):
        task = make_task(kp=[0.0, 0.0, 30.0], ki=[0.0, 0.0, ki], integral_limit=3.0)
        c, v = np.array([0.0575, 0.0, Z]), np.zeros(3)
        for k in range(8000):
            acc = task.desired_acceleration(LipModel(c, v), k * dt, dt)
            v = v + (acc + [0.0, 0.0, d]) * dt
            c = c + v * dt
        finals.append(Z - c[2])
    assert finals[0] == pytest.approx(-d / 30.0, rel=1e-3)  # PD: the sag |d| / K_p
    assert abs(finals[1]) < 1e-4


def test_integral_reset_at_a_given_time_once() -> None:
    """``reset_integral_at`` (what `capture_step` sets to the end of its settling move): ν
    integrates until then, is cleared at the first step at or after it, then integrates
    again from 0; the time is then cleared (no second reset)."""
    task = make_task(kp=[0.0, 0.0, 30.0], ki=[5.0, 0.0, 0.0], integral_limit=3.0)
    model, dt = LipModel(np.array([0.0475, 0.0, Z]), np.zeros(3)), 1e-3  # 1 cm behind c_d
    task.reset_integral_at = 0.0105
    for k in range(10):
        task.desired_acceleration(model, k * dt, dt)
    assert task.integral[0] == pytest.approx(10 * 5.0 * 0.01 * dt)
    for k in range(10, 20):
        task.desired_acceleration(model, k * dt, dt)
    assert task.integral[0] == pytest.approx(9 * 5.0 * 0.01 * dt)  # from 0 at t = 11 ms
    assert task.reset_integral_at == math.inf


def test_velocity_filter_is_a_first_order_low_pass() -> None:
    # a step of the measured CoM velocity at t = 0 (the filter starts at the first sample):
    # after n steps ċ_f = v (1 − (1 − α)^n), α = Δt / (τ + Δt), advanced once per time t
    tau, dt, v = 0.01, 1e-3, 0.1
    task = make_task(velocity_filter=tau)
    assert task.filtered_velocity(np.zeros(3), 0.0, dt)[0] == 0.0
    for n in range(1, 21):
        out = task.filtered_velocity(np.array([v, 0.0, 0.0]), n * dt, dt)
        task.filtered_velocity(np.array([5.0, 0.0, 0.0]), n * dt, dt)  # same t: not advanced
    alpha = dt / (tau + dt)
    assert out[0] == pytest.approx(v * (1 - (1 - alpha) ** 20), rel=1e-12)
    # τ = 0: the measurement itself
    assert make_task().filtered_velocity(np.array([v, 0.0, 0.0]), 0.0, dt)[0] == v
