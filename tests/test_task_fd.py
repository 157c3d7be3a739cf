"""Every registered task type against an independent reference (issue 15).

The decision variables are x = [v̇; f] (`VariableLayout`). For a motion (equality) task built
with zero gains and a stationary reference, ẍ* = 0 and b = −J̇ v, so at any state (q, v) and
any x

    A x − b = d/dt y(q(t), v(t)) at t = 0,   q(t) = q ⊕ (v t + ½ v̇ t²),   v(t) = v + v̇ t,

where y is the task's velocity (a frame's spatial velocity in world-aligned axes, the CoM
velocity, the centroidal angular momentum, the actuated joints' velocities, a contact point's
velocity), taken here by central differences of quantities Pinocchio computes by forward
kinematics, not from the task's own J and J̇ v. With gains, the feedback part of b is checked
against the closed form K_p e + K_d ė at a displaced target. Inequality and force-variable
tasks are checked against what their rows mean: torques from `pinocchio.rnea` with the contact
forces as external forces, joint-limit bounds by one step of the discrete-time motion they
allow, the friction pyramid by |f_t| ≤ μ f_n, wrenches and force shares by their closed forms.

Task classes are taken from the registry by their YAML type names only; `CASES` must cover
every type registered by the package (`test_every_built_in_task_type_has_a_case`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

import wbc.config  # noqa: F401  (the registry as the YAML loader sees it)
from wbc import representations
from wbc.mjcf import load_robot_model
from wbc.model import RobotModel
from wbc.references import FixedOrientation, SetPoint, Sinusoid
from wbc.tasks import TASK_TYPES
from wbc.tasks.base import Contact, LinearTerm, Task, TaskContext, VariableLayout
from wbc.tasks.frame import REPRESENTATIONS, PoseReference

DT = 1e-3
EPS = 1e-6  # central-difference step [s]
RTOL = 1e-5
STATES = 4  # random states per check


# ---------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def robots(wam: RobotModel) -> dict[str, RobotModel]:
    from tests.conftest import ROBOTS

    return {"wam": wam, "planar_biped": load_robot_model(ROBOTS["planar_biped"])}


# ---------------------------------------------------------------------------- helpers
def make(type_name: str, name: str = "t", **params) -> Task:
    """A task of a registered YAML type, built with the YAML keys ``params``."""
    return TASK_TYPES[type_name](name=name, **params)


def evaluate(task: Task, model: RobotModel, layout: VariableLayout, q: np.ndarray,
             v: np.ndarray, t: float = 0.0, cache: dict | None = None
             ) -> tuple[list[LinearTerm], np.ndarray | None]:
    """The task's terms at (q, v) in the controller's order (begin_step, generalized_force,
    compute_terms), and its generalised force (None if it commands no wrench)."""
    model.update(q, v)
    ctx = TaskContext(model=model, layout=layout, t=t, dt=DT, bias=model.h.copy(),
                      cache={} if cache is None else cache)
    task.begin_step(ctx)
    tau_F = task.generalized_force(ctx)
    if tau_F is not None:
        ctx.bias = ctx.bias + tau_F
    return task.compute_terms(ctx), tau_F


def one_term(task: Task, model: RobotModel, layout: VariableLayout, q: np.ndarray,
             v: np.ndarray, t: float = 0.0, cache: dict | None = None,
             equality: bool = True) -> LinearTerm:
    """The task's one equality (or inequality) term at (q, v)."""
    terms = [term for term in evaluate(task, model, layout, q, v, t, cache)[0]
             if term.equality == equality]
    assert len(terms) == 1, f"{task.name}: expected one such term, got {len(terms)}"
    return terms[0]


def equality(task: Task, model: RobotModel, layout: VariableLayout, q: np.ndarray,
             v: np.ndarray, t: float = 0.0, cache: dict | None = None) -> LinearTerm:
    return one_term(task, model, layout, q, v, t, cache, equality=True)


def inequality(task: Task, model: RobotModel, layout: VariableLayout, q: np.ndarray,
               v: np.ndarray, t: float = 0.0) -> LinearTerm:
    return one_term(task, model, layout, q, v, t, equality=False)


def residual(term: LinearTerm, x: np.ndarray) -> np.ndarray:
    return term.A @ x - term.b


def time_derivative(model: RobotModel, q: np.ndarray, v: np.ndarray, dv: np.ndarray,
                    quantity: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """d/dt quantity(q(t), v(t)) at t = 0 by central differences along
    q(t) = q ⊕ (v t + ½ v̇ t²), v(t) = v + v̇ t."""
    values = []
    for s in (-EPS, EPS):
        q_s = pin.integrate(model.pin_model, q, v * s + 0.5 * dv * s * s)
        values.append(np.array(quantity(q_s, v + dv * s), dtype=float))
    return (values[1] - values[0]) / (2.0 * EPS)


def frame_velocity_of(model: RobotModel, frame: str) -> Callable:
    """(q, v) ↦ the frame's spatial velocity (v; ω), world-aligned axes (forward kinematics)."""
    def velocity(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        model.update(q, v)
        return model.frame_velocity(frame).copy()
    return velocity


def assert_close(actual: np.ndarray, expected: np.ndarray, what: str, rtol: float = RTOL
                 ) -> None:
    scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale, err_msg=what)


def random_state(model: RobotModel, rng: np.random.Generator, spread: float = 0.3
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, v, v̇): q near the robot's working keyframe, random v and v̇."""
    home = "ready" if "ready" in model.keyframes else "stagger"
    q = pin.integrate(model.pin_model, model.keyframe(home),
                      rng.uniform(-spread, spread, model.nv))
    return q, rng.uniform(-1.0, 1.0, model.nv), rng.normal(size=model.nv)


def random_x(layout: VariableLayout, dv: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    x = np.empty(layout.n)
    x[layout.dv] = dv
    x[layout.forces] = rng.normal(scale=50.0, size=layout.nf)
    return x


def block_rotation(R: np.ndarray, blocks: int) -> np.ndarray:
    return np.kron(np.eye(blocks), R)


def task_axes(model: RobotModel, frame: str, task_frame: str) -> np.ndarray:
    """R_t, read from the model's kinematics: world, the frame's own axes or another frame's."""
    if task_frame == "world":
        return np.eye(3)
    return model.frame_rotation(frame if task_frame == "local" else task_frame).copy()


BIPED_CONTACTS = ("left_heel", "left_toe", "right_heel", "right_toe")


def biped_layout(model: RobotModel, active: dict[str, bool] | None = None) -> VariableLayout:
    """x = [v̇; f_left_heel; f_left_toe; f_right_heel; f_right_toe] (sites of the same name)."""
    active = active or {}
    return VariableLayout(model.nv, [Contact(name=c, frame=c, active=active.get(c, True))
                                     for c in BIPED_CONTACTS])


# ---------------------------------------------------------------------------- frame motion
ROWS6 = {"linear": slice(0, 3), "angular": slice(3, 6)}


def check_frame_kinematics(type_name: str, model: RobotModel, layout: VariableLayout,
                           rng: np.random.Generator, frame: str, components: tuple[str, ...],
                           variants: list[dict], selected: Callable[[dict], np.ndarray]
                           | None = None, **params) -> None:
    """Zero gains: A x − b = Σ blkdiag(R_tᵀ) (a; α) with (a; α) = d/dt (v; ω) by FD.

    Σ: the rows ``selected(keys)`` (default: the ``mask`` key, else all)."""
    rows = np.r_[tuple(ROWS6[c] for c in components)]
    for variant in variants:
        kw = {**params, **variant}
        for _ in range(STATES):
            q, v, dv = random_state(model, rng)
            task = make(type_name, frame=frame, kp=0.0, kd=0.0, **kw)
            task.initialize(model, q)
            term = equality(task, model, layout, q, v)
            R_t = task_axes(model, frame, kw.get("task_frame", "world"))
            x = random_x(layout, dv, rng)
            acc = time_derivative(model, q, v, dv, frame_velocity_of(model, frame))[rows]
            expected = block_rotation(R_t.T, len(components)) @ acc
            mask = (np.asarray(kw.get("mask", [True] * rows.size), dtype=bool)
                    if selected is None else selected(kw))
            assert_close(residual(term, x), expected[mask], f"{type_name} {kw}")


def displaced_reference(task: Task, model: RobotModel, frame: str,
                        components: tuple[str, ...], offset: np.ndarray,
                        rotation_vector: np.ndarray) -> np.ndarray:
    """Target p_d = p + δ, R_d = exp(θ) R (world axes), so e = (δ; θ) exactly."""
    err = []
    if "linear" in components:
        task.set_reference(SetPoint(model.frame_position(frame) + offset))
        err.append(offset)
    if "angular" in components:
        task.set_reference(FixedOrientation(pin.exp3(rotation_vector)
                                            @ model.frame_rotation(frame)))
        err.append(rotation_vector)
    return np.concatenate(err)


def check_frame_feedback(type_name: str, model: RobotModel, layout: VariableLayout,
                         rng: np.random.Generator, frame: str, components: tuple[str, ...],
                         task_frame: str, force_rows: np.ndarray | None = None,
                         **params) -> None:
    """b(K_p, K_d) − b(0, 0) = (K_p R_tᵀ e + K_d R_tᵀ ė) on the selected rows, e = x_d − x,
    ė = −(v; ω) for a displaced stationary target (zero on force-controlled rows)."""
    size = 3 * len(components)
    kp, kd = rng.uniform(10.0, 400.0, size), rng.uniform(1.0, 40.0, size)
    q, v, _ = random_state(model, rng)
    offset, theta = rng.uniform(-0.05, 0.05, 3), rng.uniform(-0.3, 0.3, 3)
    terms = []
    for gains in ({"kp": 0.0, "kd": 0.0}, {"kp": kp.tolist(), "kd": kd.tolist()}):
        task = make(type_name, frame=frame, task_frame=task_frame, **gains, **params)
        task.initialize(model, q)
        model.update(q, v)
        err = displaced_reference(task, model, frame, components, offset, theta)
        terms.append(equality(task, model, layout, q, v))
    model.update(q, v)
    rot = block_rotation(task_axes(model, frame, task_frame).T, len(components))
    twist = model.frame_velocity(frame)[np.r_[tuple(ROWS6[c] for c in components)]]
    expected = kp * (rot @ err) - kd * (rot @ twist)
    if force_rows is not None:
        expected = np.where(force_rows, 0.0, expected)
    mask = np.asarray(params.get("mask", [True] * size), dtype=bool)
    assert_close(terms[1].b - terms[0].b, expected[mask], f"{type_name} feedback", rtol=1e-9)


def check_integral(model: RobotModel, rng: np.random.Generator) -> None:
    """ν_1 = clip(K_i R_tᵀ e Δt, ±ν_max), once per control time: ν_2 = clip(2 K_i R_tᵀ e Δt)."""
    q, v, _ = random_state(model, rng)
    ki, limit = np.array([200.0, 300.0, 400.0]), np.array([10.0, 10.0, 2e-3])
    offset = np.array([0.02, -0.03, 0.01])
    base = {"frame": "ee", "kp": 0.0, "kd": 0.0, "task_frame": "local"}
    plain, integral = (make("frame_position", **base),
                       make("frame_position", ki=ki.tolist(), integral_limit=limit.tolist(),
                            **base))
    layout = VariableLayout(model.nv)
    for task in (plain, integral):
        task.initialize(model, q)
        model.update(q, v)
        task.set_reference(SetPoint(model.frame_position("ee") + offset))
    model.update(q, v)
    e_t = model.frame_rotation("ee").T @ offset
    b0 = equality(plain, model, layout, q, v, t=0.0).b
    for t, steps in ((0.0, 1), (0.0, 1), (DT, 2)):
        b = equality(integral, model, layout, q, v, t=t).b
        assert_close(b - b0, np.clip(steps * ki * e_t * DT, -limit, limit),
                     f"frame_position integral at t={t}", rtol=1e-9)


def sinusoid(t: float, offset: np.ndarray, amplitude: np.ndarray, hz: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x_d, ẋ_d, ẍ_d of x_d = o + a sin(2π f t), written out (the reference's closed form)."""
    w = 2.0 * np.pi * hz
    return (offset + amplitude * np.sin(w * t), amplitude * w * np.cos(w * t),
            -amplitude * w**2 * np.sin(w * t))


def check_frame_feedforward(type_name: str, model: RobotModel, rng: np.random.Generator,
                            task_frame: str) -> None:
    """Moving position target at time t: b(K) − b(0, stationary) = R_tᵀ ẍ_d + K_d R_tᵀ (ẋ_d − ẋ)
    + K_p R_tᵀ (x_d − x) on the position rows."""
    q, v, _ = random_state(model, rng)
    t, hz, amplitude = 0.37, np.array([0.5, 1.0, 1.5]), np.array([0.05, 0.1, 0.02])
    pose = type_name == "frame_pose"  # 6 gains; the orientation rows masked out
    kp, kd = rng.uniform(10.0, 400.0, 6 if pose else 3), rng.uniform(1.0, 40.0, 6 if pose else 3)
    mask = {"mask": [True] * 3 + [False] * 3} if pose else {}
    layout = VariableLayout(model.nv)
    still = make(type_name, frame="ee", task_frame=task_frame, kp=0.0, kd=0.0, **mask)
    moving = make(type_name, frame="ee", task_frame=task_frame, kp=kp.tolist(),
                  kd=kd.tolist(), **mask)
    kp, kd = kp[:3], kd[:3]
    for task in (still, moving):
        task.initialize(model, q)
    model.update(q, v)
    offset = model.frame_position("ee").copy()
    moving.set_reference(Sinusoid(offset, amplitude, hz))
    b0 = equality(still, model, layout, q, v, t=t).b
    b = equality(moving, model, layout, q, v, t=t).b
    x_d, dx_d, ddx_d = sinusoid(t, offset, amplitude, hz)
    R_t = task_axes(model, "ee", task_frame)
    expected = (R_t.T @ ddx_d + kd * (R_t.T @ (dx_d - model.frame_velocity("ee")[:3]))
                + kp * (R_t.T @ (x_d - model.frame_position("ee"))))
    assert_close(b - b0, expected, f"{type_name} feedforward ({task_frame})", rtol=1e-9)


# ---------------------------------------------------------------------------- representations
#: a coordinate frame off the robot's base, its axis tilted (origin [m], axis, world)
COORDINATE_ORIGIN, COORDINATE_AXIS = np.array([0.3, 0.1, 0.4]), np.array([0.2, -0.1, 1.0])


def coordinate_axes() -> np.ndarray:
    """R_c by its definition (wbc.tasks.frame): z the axis, x world x normal to it."""
    z = COORDINATE_AXIS / np.linalg.norm(COORDINATE_AXIS)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def coordinates_of(model: RobotModel, frame: str, coordinates: str) -> Callable:
    """(q, v) ↦ the frame's position in the coordinates, by `wbc.representations` (the
    oracle: numpy, the lecture's maps) from forward kinematics."""
    rep = representations.get_representation(coordinates)
    R_c = coordinate_axes()

    def x(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        model.update(q, v)
        return rep.from_position(R_c.T @ (model.frame_position(frame) - COORDINATE_ORIGIN))
    return x


def euler_angles_of(model: RobotModel, frame: str) -> Callable:
    def x(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        model.update(q, v)
        return representations.rotation_to_euler_zxz(model.frame_rotation(frame))
    return x


def second_derivative(model: RobotModel, q: np.ndarray, v: np.ndarray, dv: np.ndarray,
                      quantity: Callable, h: float = 1e-4) -> np.ndarray:
    """d²/dt² quantity(q(t)) at t = 0, q(t) = q ⊕ (v t + ½ v̇ t²), by central differences."""
    values = [np.asarray(quantity(pin.integrate(model.pin_model, q, v * s + 0.5 * dv * s * s),
                                  v), dtype=float) for s in (-h, 0.0, h)]
    return (values[0] - 2.0 * values[1] + values[2]) / h**2


def check_representations(type_name: str, model: RobotModel, rng: np.random.Generator,
                          components: tuple[str, ...]) -> None:
    """In coordinates x (cylindrical, spherical; Z-X-Z Euler angles), zero gains and a
    stationary reference: A v̇ − b = ẍ, the second derivative of the oracle's coordinates along
    the motion; with gains, b(K) − b(0) = K_p (x_d − x) − K_d ẋ, ẋ = E(x) (v; ω) by the oracle's
    E. The redundant representations: rows J_ω, e = E⁺(x) (x_d − x) by the oracle's E⁺."""
    layout = VariableLayout(model.nv)
    frame = {"origin": COORDINATE_ORIGIN.tolist(), "axis": COORDINATE_AXIS.tolist()}
    variants = []
    if "linear" in components:
        variants += [{"coordinates": c, **frame} for c in ("cylindrical", "spherical")]
    if "angular" in components:
        variants += [{"representation": r} for r in REPRESENTATIONS[1:]]
    size = 3 * len(components)
    for variant in variants:
        for _ in range(STATES):
            q, v, dv = random_state(model, rng)
            kp, kd = rng.uniform(10.0, 400.0, size), rng.uniform(1.0, 40.0, size)
            still, task = (make(type_name, frame="ee", kp=0.0, kd=0.0, **variant),
                           make(type_name, frame="ee", kp=kp.tolist(), kd=kd.tolist(),
                                **variant))
            for t in (still, task):
                t.initialize(model, q)
            x = random_x(layout, dv, rng)
            model.update(q, v)
            expected, feedback, k = [], [], 0
            twist = model.frame_velocity("ee").copy()
            if "linear" in components:
                coords = variant.get("coordinates", "cartesian")
                if coords == "cartesian":
                    expected.append(time_derivative(model, q, v, dv,
                                                    frame_velocity_of(model, "ee"))[:3])
                    feedback.append(-kd[:3] * twist[:3])
                else:
                    expected.append(second_derivative(model, q, v, dv,
                                                      coordinates_of(model, "ee", coords)))
                    x_now = coordinates_of(model, "ee", coords)(q, v)
                    x_d = x_now + np.array([0.01, 0.2, 0.02])  # θ displaced by 0.2 rad
                    task.set_reference(SetPoint(x_d))
                    E = getattr(representations, f"E_{coords}")(x_now)
                    feedback.append(kp[:3] * (x_d - x_now)
                                    - kd[:3] * (E @ coordinate_axes().T @ twist[:3]))
                k = 3
            if "angular" in components:
                rep = variant.get("representation", "log_map")
                model.update(q, v)
                R = model.frame_rotation("ee").copy()
                rotvec = np.array([0.05, -0.1, 0.08])
                if rep == "euler_zxz":
                    expected.append(second_derivative(model, q, v, dv,
                                                      euler_angles_of(model, "ee")))
                    x_now = representations.rotation_to_euler_zxz(R)
                    x_d = x_now + rotvec
                    task.set_reference(PoseReference(angles=SetPoint(x_d)))
                    feedback.append(kp[k:] * rotvec - kd[k:] * (
                        representations.E_euler_zxz(x_now) @ twist[3:]))
                else:
                    expected.append(time_derivative(model, q, v, dv,
                                                    frame_velocity_of(model, "ee"))[3:])
                    R_d = pin.exp3(rotvec) @ R
                    task.set_reference(FixedOrientation(R_d))
                    if rep == "log_map":
                        e = rotvec
                    else:
                        to = getattr(representations, f"rotation_to_{rep}")
                        e = getattr(representations, f"E_inv_{rep}")(to(R)) @ _aligned(
                            to(R_d), to(R), rep)
                    feedback.append(kp[k:] * e - kd[k:] * twist[3:])
            expected, feedback = np.concatenate(expected), np.concatenate(feedback)
            term0 = equality(still, model, layout, q, v)
            assert_close(residual(term0, x), expected, f"{type_name} {variant} kinematics",
                         rtol=1e-5)
            term = equality(task, model, layout, q, v)
            assert_close(term.b - term0.b, feedback, f"{type_name} {variant} feedback",
                         rtol=1e-9)
            np.testing.assert_array_equal(term.A, term0.A)


def _aligned(x_d: np.ndarray, x: np.ndarray, rep: str) -> np.ndarray:
    """x_d − x, a quaternion's sign taken on x's side (λ and −λ are one rotation)."""
    if rep == "quaternion" and x_d @ x < 0.0:
        x_d = -x_d
    return x_d - x


def frame_case(type_name: str, components: tuple[str, ...]) -> Callable:
    def check(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
        wam = robots["wam"]
        layout = VariableLayout(wam.nv)
        size = 3 * len(components)
        partial = [True, False, True, False, True, True][:size]
        check_frame_kinematics(type_name, wam, layout, rng, "ee", components, [
            {"task_frame": "world"},
            {"task_frame": "local", "mask": partial},
            {"task_frame": "wam_link4", "mask": partial[::-1]},
        ])
        for task_frame in ("world", "local", "wam_link4"):
            check_frame_feedback(type_name, wam, layout, rng, "ee", components, task_frame)
            if "linear" in components:
                check_frame_feedforward(type_name, wam, rng, task_frame)
        if type_name == "frame_position":
            check_integral(wam, rng)
        check_representations(type_name, wam, rng, components)
        biped = robots["planar_biped"]  # a frame on the planar base (slides and a hinge)
        check_frame_kinematics(type_name, biped, biped_layout(biped), rng, "torso", components,
                               [{"task_frame": "world"}, {"task_frame": "local"}])
    return check


# ---------------------------------------------------------------------------- other motion
def check_swing_foot(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """Inactive contacts: the frame-pose law (FD, feedback); any active: 0 · x = 0."""
    biped = robots["planar_biped"]
    params = {"contacts": ["right_heel", "right_toe"],
              "mask": [True, False, True, False, True, False]}
    swinging = biped_layout(biped, {"right_heel": False, "right_toe": False})
    check_frame_kinematics("swing_foot", biped, swinging, rng, "right_foot",
                           ("linear", "angular"), [{"task_frame": "world"}], **params)
    check_frame_feedback("swing_foot", biped, swinging, rng, "right_foot",
                         ("linear", "angular"), "world", **params)
    for active in ({"right_heel": False}, {}):  # one or both of its contacts active
        q, v, _ = random_state(biped, rng)
        task = make("swing_foot", frame="right_foot", **params)
        task.initialize(biped, q)
        layout = biped_layout(biped, active)
        term = equality(task, biped, layout, q, v)
        assert term.rows == 3 and not term.A.any() and not term.b.any()


def check_capture_step(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """Swinging (its contacts inactive): the `swing_foot` term (checked against FD above) on the
    same swing reference and gains; before lift-off (a contact active): 0 · x = 0."""
    from wbc.tasks.capture_step import SwingTrajectory

    biped = robots["planar_biped"]
    params = {"contacts": ["right_heel", "right_toe"],
              "mask": [True, False, True, False, True, False]}
    swinging = biped_layout(biped, {"right_heel": False, "right_toe": False})
    kp, kd = rng.uniform(10.0, 400.0, 6).tolist(), rng.uniform(1.0, 40.0, 6).tolist()
    for _ in range(STATES):
        q, v, _ = random_state(biped, rng)
        step = make("capture_step", frame="right_foot", balance="com", kp=kp, kd=kd, **params)
        peers: dict[str, Task] = {n: make("point_contact", name=n, frame=n)
                                  for n in BIPED_CONTACTS}
        peers["com"] = make("capture_point", name="com", support=list(BIPED_CONTACTS))
        step.bind({**peers, step.name: step})
        step.initialize(biped, q)
        biped.update(q, v)
        start = biped.frame_position("right_foot").copy()
        reference = SwingTrajectory(start, start + [0.3, 0.0, 0.0], 0.05, 0.0, 0.3)
        step.set_reference(reference)
        step.phase, step.t_liftoff = "swing", 0.0  # mid-swing: begin_step keeps it there
        swing = make("swing_foot", frame="right_foot", kp=kp, kd=kd, **params)
        swing.initialize(biped, q)
        swing.set_reference(reference)
        ours, theirs = (equality(task, biped, swinging, q, v, t=0.12) for task in (step, swing))
        assert_close(ours.A, theirs.A, "capture_step A", rtol=1e-12)
        assert_close(ours.b, theirs.b, "capture_step b", rtol=1e-12)
        term = equality(step, biped, biped_layout(biped, {"right_heel": False}), q, v, t=0.12)
        assert term.rows == 3 and not term.A.any() and not term.b.any()


def check_com(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = d/dt ċ (Pinocchio's centerOfMass with velocity) on the mask; feedback."""
    biped = robots["planar_biped"]
    data = biped.pin_model.createData()

    def com_velocity(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        pin.centerOfMass(biped.pin_model, data, q, v)
        return data.vcom[0].copy()

    layout = biped_layout(biped)
    for mask in ([True, True, True], [True, False, True]):
        for _ in range(STATES):
            q, v, dv = random_state(biped, rng)
            task = make("com", kp=0.0, kd=0.0, mask=mask)
            task.initialize(biped, q)
            term = equality(task, biped, layout, q, v)
            x = random_x(layout, dv, rng)
            expected = time_derivative(biped, q, v, dv, com_velocity)[mask]
            assert_close(residual(term, x), expected, f"com mask {mask}")
    q, v, _ = random_state(biped, rng)
    kp, kd, offset = np.array([30.0, 40.0, 50.0]), np.array([3.0, 4.0, 5.0]), rng.normal(size=3)
    pin.centerOfMass(biped.pin_model, data, q, v)
    c, dc = data.com[0].copy(), data.vcom[0].copy()
    b = []
    for gains in ({"kp": 0.0, "kd": 0.0}, {"kp": kp.tolist(), "kd": kd.tolist()}):
        task = make("com", **gains)
        task.initialize(biped, q)
        task.set_reference(SetPoint(c + offset))
        b.append(equality(task, biped, layout, q, v).b)
    assert_close(b[1] - b[0], kp * offset - kd * dc, "com feedback", rtol=1e-9)
    t, hz, amplitude = 0.8, np.array([0.3, 0.0, 0.7]), np.array([0.04, 0.0, 0.01])
    task = make("com", kp=kp.tolist(), kd=kd.tolist())
    task.initialize(biped, q)
    task.set_reference(Sinusoid(c, amplitude, hz))
    c_d, dc_d, ddc_d = sinusoid(t, c, amplitude, hz)
    assert_close(equality(task, biped, layout, q, v, t=t).b - b[0],
                 ddc_d + kd * (dc_d - dc) + kp * (c_d - c), "com feedforward", rtol=1e-9)


def check_capture_point(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = d/dt ċ − c̈* on the mask, with c̈* the LIP capture-point law's closed form
    (ξ, the CoP range of the four feet points at f_min, the clip) from Pinocchio's CoM and
    forward kinematics: inside the support and with the CoP clipped."""
    biped = robots["planar_biped"]
    data = biped.pin_model.createData()
    pm = biped.pin_model

    def com_velocity(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        pin.centerOfMass(pm, data, q, v)
        return data.vcom[0].copy()

    layout = biped_layout(biped)
    g, f_min, k_xi, kp, kd = 9.81, 5.0, 4.0, 30.0, 11.0
    clipped = {}
    for spread in (0.02, 0.3):  # near the stance (CoP inside) and far (clipped)
        for _ in range(STATES):
            q, v, dv = random_state(biped, rng, spread)
            q = pin.integrate(pm, biped.keyframe("stand"), pin.difference(
                pm, biped.keyframe("stagger"), q))
            v = v * spread
            task = make("capture_point", support=list(BIPED_CONTACTS), fz_min=f_min,
                        cop_margin=0.0, k_xi=k_xi, kp=kp, kd=kd)
            task.initialize(biped, biped.keyframe("stand"))
            c_d = task.reference.sample(0.0).value
            term = equality(task, biped, layout, q, v)
            pin.centerOfMass(pm, data, q, v)
            c, dc = data.com[0].copy(), data.vcom[0].copy()
            pin.framesForwardKinematics(pm, data, q)
            pts = np.array([data.oMf[pm.getFrameId(f)].translation for f in BIPED_CONTACTS])
            z = c[2] - pts[:, 2].mean()
            w = np.sqrt(g / z)
            acc_z = kp * (c_d[2] - c[2]) - kd * dc[2]
            total = biped.mass * (g + acc_z)
            xs = pts[:, 0]
            lo = xs.min() + f_min * np.sum(xs - xs.min()) / total
            hi = xs.max() - f_min * np.sum(xs.max() - xs) / total
            xi, xi_d = c[0] + dc[0] / w, c_d[0]
            p = np.clip(xi + k_xi / w * (xi - xi_d), lo, hi)
            acc = np.array([(g + acc_z) / z * (c[0] - p), acc_z])
            x = random_x(layout, dv, rng)
            expected = time_derivative(biped, q, v, dv, com_velocity)[[0, 2]] - acc
            assert_close(residual(term, x), expected, f"capture_point spread {spread}")
            clipped.setdefault(spread, []).append(task.cop[0] != task.cop_desired[0])
    assert not any(clipped[0.02]) and any(clipped[0.3]), clipped


def check_angular_momentum(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = d/dt k_G (Pinocchio's computeCentroidalMomentum) on the mask; K_p (k_d − k_G)."""
    biped = robots["planar_biped"]
    data = biped.pin_model.createData()

    def momentum(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return pin.computeCentroidalMomentum(biped.pin_model, data, q, v).angular.copy()

    layout = biped_layout(biped)
    for mask in (None, [True, True, True]):
        for _ in range(STATES):
            q, v, dv = random_state(biped, rng)
            task = make("angular_momentum", kp=0.0, **({} if mask is None else {"mask": mask}))
            task.initialize(biped, q)
            term = equality(task, biped, layout, q, v)
            x = random_x(layout, dv, rng)
            sel = [False, True, False] if mask is None else mask
            expected = time_derivative(biped, q, v, dv, momentum)[sel]
            assert_close(residual(term, x), expected, f"angular_momentum mask {mask}")
    q, v, _ = random_state(biped, rng)
    k_d = np.array([0.0, 1.5, 0.0])
    b = []
    for kp in (0.0, 7.0):
        task = make("angular_momentum", kp=kp)
        task.initialize(biped, q)
        task.set_reference(SetPoint(k_d))
        b.append(equality(task, biped, layout, q, v).b)
    k_G = momentum(q, v)
    assert_close(b[1] - b[0], 7.0 * (k_d - k_G)[1:2], "angular_momentum feedback", rtol=1e-9)


def check_posture(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = d/dt q̇_actuated = v̇_actuated; b = K_p (q_d − q) − K_d q̇ on the actuated joints."""
    biped = robots["planar_biped"]
    actuated = [biped.joint_index(j)[1] for j in biped.actuated_names()]
    assert actuated == [3, 4, 5, 6, 7, 8]  # the planar base (x, z, pitch) is not actuated
    layout = biped_layout(biped)
    for _ in range(STATES):
        q, v, dv = random_state(biped, rng)
        task = make("posture", kp=0.0, kd=0.0)
        task.initialize(biped, q)
        term = equality(task, biped, layout, q, v)
        x = random_x(layout, dv, rng)
        expected = time_derivative(biped, q, v, dv, lambda q_, v_: v_[actuated])
        assert_close(residual(term, x), expected, "posture")
    q, v, _ = random_state(biped, rng)
    target = rng.uniform(-0.5, 0.5, 6)
    kp, kd = rng.uniform(5.0, 50.0, 6), rng.uniform(1.0, 10.0, 6)
    task = make("posture", kp=kp.tolist(), kd=kd.tolist(), target=target.tolist())
    task.initialize(biped, q)
    term = equality(task, biped, layout, q, v)
    q_act = np.array([q[biped.joint_index(j)[0]] for j in biped.actuated_names()])
    assert_close(term.b, kp * (target - q_act) - kd * v[actuated], "posture feedback",
                 rtol=1e-9)


def check_limit_margin(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """Per actuated joint j, rows a (v̇_j − v̇*_j): with the activations a of the term's own
    rows, A x − b = a ⊙ (d/dt q̇_j − v̇*_j) (finite differences of q̇ along the motion), and
    the targets are the closed forms of wbc/tasks/limit_margin.py."""
    wam = robots["wam"]
    layout = VariableLayout(wam.nv)
    v_max = wam.v_max[wam.actuated]
    span = wam.q_max - wam.q_min
    for _ in range(STATES):
        q, _, dv = random_state(wam, rng)
        v = rng.uniform(-1.0, 1.0, 7) * v_max  # some joints beyond 60 % of their limit
        q = np.clip(q + rng.choice([-1, 1], 7) * rng.uniform(0.0, 0.06, 7) * span,
                    wam.q_min, wam.q_max)  # some in the outer 5 % of their range
        task = make("limit_margin")
        task.initialize(wam, q)
        term = equality(task, wam, layout, q, v)
        a_vel, a_pos = np.diag(term.A[:7, :7]), np.diag(term.A[7:, :7])
        x = random_x(layout, dv, rng)
        rate = time_derivative(wam, q, v, dv, lambda q_, v_: v_[wam.actuated])
        band = 0.6 * v_max
        t_vel = -20.0 * (v - np.clip(v, -band, band))
        inner = np.clip(q, wam.q_min + 0.05 * span, wam.q_max - 0.05 * span)
        t_pos = 100.0 * (inner - q) - 20.0 * v
        assert_close(residual(term, x), np.concatenate([a_vel * (rate - t_vel),
                                                        a_pos * (rate - t_pos)]), "limit_margin")
        u_vel = np.clip((np.abs(v) / v_max - 0.6) / 0.4, 0.0, 1.0)
        assert_close(a_vel, u_vel**2 * (3 - 2 * u_vel), "limit_margin velocity activation",
                     rtol=1e-12)


def check_force(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """Rows: blkdiag(R_tᵀ) d/dt (v; ω) (FD) on motion and force axes alike; feedback zero on
    force axes; τ_F·u = W · (v; ω)(q, u) with W = blkdiag(R_t) Ω_f (F_d − D ẋ_t) (power)."""
    wam = robots["wam"]
    layout = VariableLayout(wam.nv)
    force_axes = np.array([False, False, True, False, True, False])
    params = {"force_axes": force_axes.tolist()}
    check_frame_kinematics("force", wam, layout, rng, "ee", ("linear", "angular"), [
        {"task_frame": "world"}, {"task_frame": "local"},
        {"task_frame": "local", "motion_axes": [True, True, False, False, True, True]},
    ], selected=lambda kw: np.array(kw.get("motion_axes", [True] * 6)) | force_axes, **params)
    check_frame_feedback("force", wam, layout, rng, "ee", ("linear", "angular"), "local",
                         force_rows=force_axes, **params)
    F_d = np.array([1.0, 2.0, -8.0, 0.1, 0.5, -0.2])
    damping = np.array([0.0, 0.0, 6.0, 0.0, 0.3, 0.0])
    for task_frame in ("world", "local"):
        q, v, _ = random_state(wam, rng)
        task = make("force", frame="ee", task_frame=task_frame, force_damping=damping.tolist(),
                    **params)
        task.initialize(wam, q)
        task.set_reference(SetPoint(F_d))
        _, tau_F = evaluate(task, wam, layout, q, v)
        model_twist = frame_velocity_of(wam, "ee")
        wam.update(q, v)
        R = block_rotation(task_axes(wam, "ee", task_frame), 2)
        command = np.where(force_axes, F_d - damping * (R.T @ model_twist(q, v)), 0.0)
        wrench = R @ command
        power = np.array([wrench @ model_twist(q, e) for e in np.eye(wam.nv)])
        assert_close(tau_F, power, f"force generalized force ({task_frame})", rtol=1e-9)


# ---------------------------------------------------------------------------- contacts
def check_point_contact(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    biped = robots["planar_biped"]
    contact_velocity = frame_velocity_of(biped, "left_toe")
    # equality rows: x and z accelerations of the site (FD), f_y = 0 (no motion along y)
    for _ in range(STATES):
        q, v, dv = random_state(biped, rng)
        task = make("point_contact", name="left_toe", frame="left_toe", kc=0.0)
        task.initialize(biped, q)
        layout = VariableLayout(biped.nv, [task.contact])
        term = equality(task, biped, layout, q, v)
        x = random_x(layout, dv, rng)
        acc = time_derivative(biped, q, v, dv, contact_velocity)[:3]
        assert abs(acc[1]) < 1e-9  # planar: the site never moves along y
        f = x[layout.force("left_toe")]
        assert_close(residual(term, x), np.array([acc[0], acc[2], f[1]]), "point_contact rows")
    # drift correction: b(K_c) − b(0) = −K_c ṗ on the movable axes
    q, v, _ = random_state(biped, rng)
    b = []
    for kc in (0.0, 12.0):
        task = make("point_contact", name="left_toe", frame="left_toe", kc=kc)
        task.initialize(biped, q)
        b.append(equality(task, biped, VariableLayout(biped.nv, [task.contact]), q, v).b)
    velocity = contact_velocity(q, v)[:3]
    assert_close(b[1] - b[0], np.array([-12.0 * velocity[0], -12.0 * velocity[2], 0.0]),
                 "point_contact kc", rtol=1e-9)
    check_contact_pair(biped, rng)
    check_friction_cone(biped, rng)
    check_release(biped, rng)


def foot_not_rotating(model: RobotModel, q: np.ndarray, v: np.ndarray, foot: str
                      ) -> np.ndarray:
    """v with the foot's angular velocity projected out (a state whose heel and toe
    accelerations are rigidly consistent for any v̇: no centripetal term)."""
    model.update(q, v)
    J_w = np.array(model.frame_jacobian(foot)[3:])
    return v - np.linalg.pinv(J_w) @ (J_w @ v)


def check_contact_pair(biped: RobotModel, rng: np.random.Generator) -> None:
    """Heel and toe of one foot (projected onto range(J_g)): at a state where the foot does not
    rotate, each site's rows still equal its FD acceleration."""
    for _ in range(STATES):
        q, v, dv = random_state(biped, rng)
        v = foot_not_rotating(biped, q, v, "left_foot")
        tasks = [make("point_contact", name=c, frame=c, kc=0.0) for c in ("left_heel",
                                                                          "left_toe")]
        for task in tasks:
            task.initialize(biped, q)
        layout = VariableLayout(biped.nv, [task.contact for task in tasks])
        x = random_x(layout, dv, rng)
        cache: dict = {}
        for site, task in zip(("left_heel", "left_toe"), tasks, strict=True):
            term = equality(task, biped, layout, q, v, cache=cache)
            acc = time_derivative(biped, q, v, dv, frame_velocity_of(biped, site))[:3]
            f = x[layout.force(site)]
            assert_close(residual(term, x), np.array([acc[0], acc[2], f[1]]),
                         f"point_contact pair: {site}")


def test_point_contact_pair_uses_each_contacts_own_kc(robots) -> None:
    """b_g = P [−J̇_h v − K_h J_h v; −J̇_t v − K_t J_t v], P the projector onto range(J_g)."""
    biped = robots["planar_biped"]
    rng = np.random.default_rng(7)
    q, v, _ = random_state(biped, rng)
    v = foot_not_rotating(biped, q, v, "left_foot")
    kc = {"left_heel": 0.0, "left_toe": 20.0}
    tasks = [make("point_contact", name=c, frame=c, kc=kc[c]) for c in kc]
    for task in tasks:
        task.initialize(biped, q)
    layout = VariableLayout(biped.nv, [task.contact for task in tasks])
    biped.update(q, v)
    J_g = np.vstack([biped.frame_jacobian(c)[[0, 2]] for c in kc])
    b_g = np.concatenate([(-biped.frame_drift(c)[:3] - kc[c] * biped.frame_velocity(c)[:3])
                          [[0, 2]] for c in kc])
    projected = J_g @ np.linalg.lstsq(J_g, b_g, rcond=None)[0]
    cache: dict = {}
    b = [equality(task, biped, layout, q, v, cache=cache).b[:2] for task in tasks]
    assert_close(np.concatenate(b), projected, "point_contact pair with own kc", rtol=1e-9)


def in_pyramid(f: np.ndarray, mu: float, fz_min: float, fz_max: float) -> bool:
    """fz_min ≤ f_n ≤ fz_max and |f_t,i| ≤ μ f_n along both tangents (n = world z)."""
    return bool(fz_min <= f[2] <= fz_max and abs(f[0]) <= mu * f[2] and abs(f[1]) <= mu * f[2])


def check_friction_cone(biped: RobotModel, rng: np.random.Generator) -> None:
    """l ≤ A x ≤ u of the cone rows ⇔ the closed-form pyramid (outer μ, inscribed μ/√2), at
    random forces inside and outside (none within 1e-6 N of a face)."""
    mu, fz_min, fz_max = 0.7, 2.0, 150.0
    for inscribed, mu_face in ((False, mu), (True, mu / np.sqrt(2.0))):
        task = make("point_contact", name="left_toe", frame="left_toe", friction=mu,
                    fz_min=fz_min, fz_max=fz_max, inscribed=inscribed)
        q, v, dv = random_state(biped, rng)
        task.initialize(biped, q)
        layout = VariableLayout(biped.nv, [task.contact])
        cone = inequality(task, biped, layout, q, v)
        inside = outside = 0
        for _ in range(400):
            f = np.array([rng.uniform(-80, 80), rng.uniform(-80, 80), rng.uniform(-20, 200)])
            margins = [f[2] - fz_min, fz_max - f[2], mu_face * f[2] - abs(f[0]),
                       mu_face * f[2] - abs(f[1])]
            if min(abs(m) for m in margins) < 1e-6:
                continue
            x = random_x(layout, dv, rng)
            x[layout.force("left_toe")] = f
            Ax = cone.A @ x
            admitted = bool(np.all(cone.lower <= Ax) and np.all(Ax <= cone.upper))
            expected = in_pyramid(f, mu_face, fz_min, fz_max)
            assert admitted == expected, f"f = {f}, inscribed = {inscribed}"
            if inscribed and admitted:  # inside the circular cone |f_t| ≤ μ f_n
                assert np.hypot(f[0], f[1]) <= mu * f[2]
            inside += expected
            outside += not expected
        assert inside > 20 and outside > 20


def check_release(biped: RobotModel, rng: np.random.Generator) -> None:
    """Release ramp: fz_max(t) = fz_max (1 − (t − t0)/T) on the normal row; after it the
    contact is inactive: its only term reads A x − b = f (the force pinned to 0); touchdown at
    t_c: both bounds grow, fz_max(t) = fz_max s, fz_min(t) = min(fz_min s, fz_max(t)),
    s = (t − t_c)/T, and the site's acceleration rows are back at once."""
    q, v, dv = random_state(biped, rng)
    task = make("point_contact", name="left_toe", frame="left_toe", fz_min=4.0, fz_max=100.0,
                release_at=0.1, release_duration=0.2, contact_at=0.5)
    task.initialize(biped, q)
    layout = VariableLayout(biped.nv, [task.contact])
    for t in (0.0, 0.1, 0.15, 0.25):
        cone = inequality(task, biped, layout, q, v, t=t)
        fz_max = 100.0 * (1.0 - max(t - 0.1, 0.0) / 0.2)
        assert cone.upper[0] == pytest.approx(fz_max, rel=1e-12)
        assert cone.lower[0] == pytest.approx(min(4.0, fz_max), rel=1e-12)
    x = random_x(layout, dv, rng)
    for t in (0.3, 0.45):
        terms, _ = evaluate(task, biped, layout, q, v, t=t)
        assert len(terms) == 1 and terms[0].equality
        assert_close(residual(terms[0], x), x[layout.force("left_toe")], f"released at t={t}")
    for t in (0.5, 0.55, 0.65, 0.8):
        s = min((t - 0.5) / 0.2, 1.0)
        cone = inequality(task, biped, layout, q, v, t=t)
        assert cone.upper[0] == pytest.approx(100.0 * s, rel=1e-12, abs=1e-12)
        assert cone.lower[0] == pytest.approx(min(4.0 * s, 100.0 * s), rel=1e-12, abs=1e-12)
        assert equality(task, biped, layout, q, v, t=t).A[:2, layout.dv].any()


# ---------------------------------------------------------------------------- inequalities
def contact_torques(model: RobotModel, q: np.ndarray, v: np.ndarray, dv: np.ndarray,
                    forces: dict[str, np.ndarray]) -> np.ndarray:
    """τ = M v̇ + h − Σ J_cᵀ w by Pinocchio's RNEA with each wrench w (f, or (f; m), world axes,
    about the frame's origin) on the robot as an external force on the frame's joint, in that
    joint's frame."""
    pm = model.pin_model
    data = pm.createData()
    pin.framesForwardKinematics(pm, data, q)
    fext = [pin.Force.Zero() for _ in range(pm.njoints)]
    for site, w in forces.items():
        f, m = (w, np.zeros(3)) if len(w) == 3 else (w[:3], w[3:])
        frame = pm.frames[pm.getFrameId(site)]
        p = data.oMf[pm.getFrameId(site)].translation
        world = pin.Force(f, m + np.cross(p, f))  # the wrench about the world origin
        fext[frame.parentJoint] = fext[frame.parentJoint] + data.oMi[frame.parentJoint].actInv(
            world)
    return pin.rnea(pm, data, q, v, dv, pin.StdVec_Force(fext)).copy()


def check_torque_limits(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − l = τ − s τ_min and u − A x = s τ_max − τ on the actuated joints, with τ from RNEA
    (contact forces as external forces on the biped; none on the WAM)."""
    scale = 0.8
    for robot, layout_of in (("wam", lambda m: VariableLayout(m.nv)),
                             ("planar_biped", biped_layout)):
        model = robots[robot]
        layout = layout_of(model)
        actuated = [model.joint_index(j)[1] for j in model.actuated_names()]
        for _ in range(STATES):
            q, v, dv = random_state(model, rng)
            task = make("torque_limits", scale=scale)
            task.initialize(model, q)
            term = inequality(task, model, layout, q, v)
            x = random_x(layout, dv, rng)
            forces = {c.frame: x[layout.force(c.name)] for c in layout.contacts}
            tau = contact_torques(model, q, v, dv, forces)[actuated]
            Ax = term.A @ x
            assert_close(Ax - term.lower, tau - scale * model.tau_min, f"{robot} lower")
            assert_close(term.upper - Ax, scale * model.tau_max - tau, f"{robot} upper")
    # a wrench F the robot is commanded to apply at the WAM's tool (a force task's Jᵀ F in the
    # bias): τ covers it as if the environment pushed back with −F
    wam = robots["wam"]
    q, v, dv = random_state(wam, rng)
    wrench = rng.normal(scale=10.0, size=6)
    task = make("torque_limits")
    task.initialize(wam, q)
    layout = VariableLayout(wam.nv)
    wam.update(q, v)
    ctx = TaskContext(model=wam, layout=layout, t=0.0, dt=DT,
                      bias=wam.h + wam.frame_jacobian("ee").T @ wrench)
    term = task.compute_terms(ctx)[0]
    tau = contact_torques(wam, q, v, dv, {"ee": -wrench})
    assert_close(term.A @ dv - term.lower, tau - wam.tau_min, "wam with a commanded wrench")


def check_joint_limits(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """Rows select v̇ of the actuated joints; v̇ = 0 is inside the bounds at rest mid-range; at
    a limit moving outward the bound forbids outward acceleration; and one step of
    q̈ ∈ {l, u} keeps q in range, |q̇| ≤ q̇_max, |q̈| ≤ ā, and the joint able to stop with ā."""
    biped = robots["planar_biped"]
    task = make("joint_limits", max_acceleration=10.0)
    q, v, dv = random_state(biped, rng)
    task.initialize(biped, q)
    layout = biped_layout(biped)
    term = inequality(task, biped, layout, q, v)
    x = random_x(layout, dv, rng)
    actuated = [biped.joint_index(j)[1] for j in biped.actuated_names()]
    assert_close(term.A @ x, dv[actuated], "joint_limits rows (biped)", rtol=1e-12)
    hips = [i for i, j in enumerate(biped.actuated_names()) if j.endswith("_hip")]
    assert len(hips) == 2  # no range, no velocity limit: only the braking bound |q̈| ≤ ā
    np.testing.assert_array_equal(term.lower[hips], -10.0)
    np.testing.assert_array_equal(term.upper[hips], 10.0)

    wam = robots["wam"]
    a_max = 10.0
    task = make("joint_limits", max_acceleration=a_max)
    task.initialize(wam, wam.keyframe("ready"))
    layout = VariableLayout(wam.nv)
    lo, hi, dq_max = wam.q_min, wam.q_max, wam.v_max
    mid = 0.5 * (lo + hi)

    def bounds(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, LinearTerm]:
        term = inequality(task, wam, layout, q, v)
        return term.lower, term.upper, term

    lower, upper, term = bounds(mid, np.zeros(7))
    x = rng.normal(size=layout.n)
    assert_close(term.A @ x, x[:7], "joint_limits rows (wam)", rtol=1e-12)
    assert np.all(lower < 0.0) and np.all(upper > 0.0)
    for j in range(7):  # at the limit, moving outward
        for limit, sign in ((hi, 1.0), (lo, -1.0)):
            q, v = mid.copy(), np.zeros(7)
            q[j], v[j] = limit[j], sign * 0.3
            lower, upper = bounds(q, v)[:2]
            outward = upper[j] if sign > 0 else -lower[j]
            assert outward < 0.0, f"joint {j} at its {'upper' if sign > 0 else 'lower'} limit"
    tol = 1e-9
    for _ in range(40):
        near = rng.random() < 0.5
        q = rng.uniform(lo + 0.02, hi - 0.02)
        if near:  # near a limit, moving towards it at up to the speed it can still stop from
            side = rng.random(7) < 0.5
            gap = rng.uniform(0.0, 0.05, 7)
            q = np.where(side, hi - gap, lo + gap)
            v = np.where(side, 1.0, -1.0) * np.minimum(
                np.sqrt(2.0 * a_max * gap), dq_max) * rng.uniform(0.97, 1.0, 7)
        else:
            v = rng.uniform(-0.5, 0.5, 7)
        lower, upper = bounds(q, v)[:2]
        assert np.all(lower <= upper + tol)
        for ddq in (lower, upper):
            q1, v1 = q + DT * v + 0.5 * DT**2 * ddq, v + DT * ddq
            assert np.all(q1 <= hi + tol) and np.all(q1 >= lo - tol)
            assert np.all(np.abs(v1) <= dq_max + tol) and np.all(np.abs(ddq) <= a_max + tol)
            stop = q1 + v1 * np.abs(v1) / (2.0 * a_max)  # where braking with ā halts it
            assert np.all(stop <= hi + 1e-7) and np.all(stop >= lo - 1e-7)


# ---------------------------------------------------------------------------- forces
def check_regularization(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = (√w_a v̇; √w_f f)."""
    biped = robots["planar_biped"]
    layout = biped_layout(biped)
    task = make("regularization", acceleration=2.0, force=1e-3)
    q, v, dv = random_state(biped, rng)
    task.initialize(biped, q)
    x = random_x(layout, dv, rng)
    expected = np.concatenate([np.sqrt(2.0) * dv, np.sqrt(1e-3) * x[layout.forces]])
    assert_close(residual(equality(task, biped, layout, q, v), x), expected, "regularization",
                 rtol=1e-12)


def check_contact_force_share(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = w ∘ (f_i − f_i,nom), w = (√c_t, √c_t, 1), f_i,nom = m g s_i / Σ s ẑ over the
    active contacts with s_i = min(1, fz_max,i / m g); inactive contacts: w ∘ f_i."""
    biped = robots["planar_biped"]
    mass = pin.computeTotalMass(biped.pin_model)
    weight = mass * float(np.linalg.norm(biped.pin_model.gravity.linear))
    tangential = 0.25
    w = np.array([0.5, 0.5, 1.0])
    fz_max = {"left_heel": 1e4, "left_toe": 1e4, "right_heel": 0.25 * weight,
              "right_toe": 0.5 * weight}
    for active in ({}, {"right_heel": False, "right_toe": False}):
        layout = VariableLayout(biped.nv, [
            Contact(name=c, frame=c, fz_max=fz_max[c], active=active.get(c, True))
            for c in BIPED_CONTACTS])
        shares = {c: min(1.0, fz_max[c] / weight) for c in BIPED_CONTACTS
                  if active.get(c, True)}
        task = make("contact_force_share", tangential=tangential)
        q, v, dv = random_state(biped, rng)
        task.initialize(biped, q)
        x = random_x(layout, dv, rng)
        expected = []
        for c in BIPED_CONTACTS:
            nominal = np.zeros(3)
            if c in shares:
                nominal[2] = weight * shares[c] / sum(shares.values())
            expected.append(w * (x[layout.force(c)] - nominal))
        assert_close(residual(equality(task, biped, layout, q, v), x), np.concatenate(expected),
                     f"contact_force_share, inactive {sorted(active)}", rtol=1e-9)


def check_contact_wrench(robots: dict[str, RobotModel], rng: np.random.Generator) -> None:
    """A x − b = Σ_i (f_i; (p_i − p_o) × f_i) over the listed, active contacts (sites and
    origin from Pinocchio's forward kinematics); others contribute nothing."""
    biped = robots["planar_biped"]
    pm = biped.pin_model
    data = pm.createData()
    for active in ({}, {"left_toe": False}):
        layout = biped_layout(biped, active)
        task = make("contact_wrench", frame="left_foot", contacts=["left_heel", "left_toe"])
        q, v, dv = random_state(biped, rng)
        task.initialize(biped, q)
        x = random_x(layout, dv, rng)
        pin.framesForwardKinematics(pm, data, q)

        def position(frame: str) -> np.ndarray:
            return data.oMf[pm.getFrameId(frame)].translation

        expected = np.zeros(6)
        for c in ("left_heel", "left_toe"):
            if active.get(c, True):
                f = x[layout.force(c)]
                expected += np.concatenate([f, np.cross(position(c) - position("left_foot"), f)])
        assert_close(residual(equality(task, biped, layout, q, v), x), expected,
                     f"contact_wrench, inactive {sorted(active)}", rtol=1e-9)


# ---------------------------------------------------------------------------- the registry
@dataclass(frozen=True)
class Case:
    """How a registered type is checked: ``check(robots, rng)`` raises on a disagreement."""

    check: Callable[[dict[str, RobotModel], np.random.Generator], None]


CASES: dict[str, Case] = {
    "frame_pose": Case(frame_case("frame_pose", ("linear", "angular"))),
    "frame_position": Case(frame_case("frame_position", ("linear",))),
    "frame_orientation": Case(frame_case("frame_orientation", ("angular",))),
    "swing_foot": Case(check_swing_foot),
    "capture_step": Case(check_capture_step),
    "com": Case(check_com),
    "capture_point": Case(check_capture_point),
    "angular_momentum": Case(check_angular_momentum),
    "posture": Case(check_posture),
    "limit_margin": Case(check_limit_margin),
    "force": Case(check_force),
    "point_contact": Case(check_point_contact),
    "torque_limits": Case(check_torque_limits),
    "joint_limits": Case(check_joint_limits),
    "regularization": Case(check_regularization),
    "contact_force_share": Case(check_contact_force_share),
    "contact_wrench": Case(check_contact_wrench),
}


def built_in_types() -> list[str]:
    """The types the package registers (classes defined under ``wbc.``), not those that test
    files register (test_python_tasks.py: ``test_*`` in the file, ``file_*`` loaded from one)."""
    return sorted(name for name, cls in TASK_TYPES.items()
                  if cls.__module__.startswith("wbc.") and not name.startswith(("test_", "file_")))


def test_every_built_in_task_type_has_a_case() -> None:
    assert set(CASES) == set(built_in_types()), (
        f"no case for {sorted(set(built_in_types()) - set(CASES))}; "
        f"cases for unregistered types {sorted(set(CASES) - set(built_in_types()))}")


@pytest.mark.parametrize("type_name", built_in_types())
def test_task_term_against_independent_reference(type_name: str, robots) -> None:
    if type_name not in CASES:
        pytest.fail(f"task type {type_name!r} is registered but has no case in CASES")
    CASES[type_name].check(robots, np.random.default_rng(sorted(CASES).index(type_name)))
