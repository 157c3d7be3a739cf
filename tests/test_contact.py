"""Point-contact rows, release ramp, angular momentum and force share, against closed forms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from wbc.mjcf import load_robot_model
from wbc.model import RobotModel
from wbc.resources import data_root
from wbc.tasks.angular_momentum import AngularMomentumTask, centroidal_terms
from wbc.tasks.base import Contact, TaskContext, VariableLayout
from wbc.tasks.contact_force_share import GRAVITY, ContactForceShareTask
from wbc.tasks.point_contact import PointContactTask, friction_rows, tangent_basis

ROOT = data_root()  # the shipped robots/, tasks/, scenarios/ (package data)
BIPED = ROOT / "robots" / "planar_biped" / "planar_biped.xml"
SITES = ["left_heel", "left_toe", "right_heel", "right_toe"]


def step_terms(task, ctx):
    """What the controller does with a task in one step: begin_step, then compute_terms."""
    task.begin_step(ctx)
    return task.compute_terms(ctx)


@pytest.fixture(scope="module")
def biped() -> RobotModel:
    return load_robot_model(BIPED)


def _setup(model, q, v, sites=SITES, **kw):
    tasks = [PointContactTask(s, frame=s, **kw) for s in sites]
    layout = VariableLayout(model.nv, [t.contact for t in tasks])
    for t in tasks:
        t.initialize(model, q)
    model.update(q, v)
    ctx = TaskContext(model=model, layout=layout, t=0.0, dt=1e-3, bias=model.h.copy())
    return tasks, layout, ctx


def test_friction_rows_closed_form():
    mu = 0.7
    c = Contact("c", "f", friction=mu, fz_min=2.0, fz_max=300.0)
    D, lo, hi = friction_rows(c)
    expected = np.array([[0, 0, 1], [1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu]])
    np.testing.assert_allclose(D, expected, atol=1e-15)
    np.testing.assert_allclose(lo, [2.0, -np.inf, -np.inf, -np.inf, -np.inf])
    np.testing.assert_allclose(hi, [300.0, 0, 0, 0, 0])

    def inside(f):
        r = D @ f
        return bool(np.all(r >= lo - 1e-12) and np.all(r <= hi + 1e-12))

    assert inside(np.array([mu * 10.0, 0.0, 10.0]))            # on a face
    assert not inside(np.array([mu * 10.0 + 1e-6, 0.0, 10.0]))  # just outside
    assert inside(np.array([-mu * 9.0, mu * 9.0, 10.0]))        # outer pyramid corner region
    assert not inside(np.array([0.0, 0.0, 1.0]))                # below fz_min
    D_in, _, _ = friction_rows(c, inscribed=True)
    np.testing.assert_allclose(D_in[1], [1, 0, -mu / np.sqrt(2)])
    # inscribed pyramid is inside the circular cone: a corner of it has |f_t| = mu f_n
    corner = np.array([mu / np.sqrt(2), mu / np.sqrt(2), 1.0])
    assert np.linalg.norm(corner[:2]) == pytest.approx(mu * corner[2])


def test_tangent_basis_orthonormal():
    for n in (np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0.3, -0.2, 0.9])):
        t1, t2 = tangent_basis(n)
        R = np.column_stack([t1, t2, n / np.linalg.norm(n)])
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_acceleration_rows_single_contact(biped):
    """One contact per foot: J v̇ = −J̇ v − K_c J v on x and z, and f_y pinned to 0."""
    rng = np.random.default_rng(0)
    q = biped.keyframe("stand")
    v = rng.normal(scale=0.3, size=biped.nv)
    tasks, layout, ctx = _setup(biped, q, v, sites=["left_heel", "right_toe"], kc=7.0)
    for t in tasks:
        term = step_terms(t, ctx)[0]
        J = biped.frame_jacobian(t.frame)[:3]
        drift = biped.frame_drift(t.frame)[:3]
        assert term.equality and term.rows == 3
        np.testing.assert_allclose(term.A[:2, layout.dv], J[[0, 2]], atol=1e-14)
        np.testing.assert_allclose(term.b[:2], (-drift - 7.0 * J @ v)[[0, 2]], atol=1e-12)
        assert np.all(term.A[:2, layout.forces] == 0)
        # the planar y row: J_y ≡ 0, so f_y is pinned instead
        np.testing.assert_allclose(J[1], 0.0, atol=1e-15)
        pin_row = np.zeros(layout.n)
        pin_row[layout.force(t.contact.name).start + 1] = 1.0
        np.testing.assert_array_equal(term.A[2], pin_row)
        assert term.b[2] == 0.0


def test_drift_is_site_acceleration(biped):
    """Finite differences: d/dt (J v) along (q + v ε, v + a ε) = J a + J̇ v (the b's ingredient)."""
    rng = np.random.default_rng(1)
    q = biped.keyframe("stand")
    v, a = rng.normal(size=biped.nv), rng.normal(size=biped.nv)
    eps = 1e-6

    def site_vel(qq, vv):
        biped.update(qq, vv)
        return biped.frame_jacobian("left_toe")[:3] @ vv

    fd = (site_vel(pin.integrate(biped.pin_model, q, v * eps), v + a * eps)
          - site_vel(pin.integrate(biped.pin_model, q, -v * eps), v - a * eps)) / (2 * eps)
    biped.update(q, v)
    exact = biped.frame_jacobian("left_toe")[:3] @ a + biped.frame_drift("left_toe")[:3]
    np.testing.assert_allclose(exact, fd, atol=1e-6)


def test_heel_toe_rows_are_made_consistent(biped):
    """Heel and toe on one foot: raw b is inconsistent when the foot rotates; ours is solvable."""
    q = biped.keyframe("stand")
    v = np.zeros(biped.nv)
    v[2] = 0.5  # pitch the whole robot: every foot rotates
    tasks, _, ctx = _setup(biped, q, v, kc=0.0)
    terms = [step_terms(t, ctx)[0] for t in tasks]
    A = np.vstack([t.A for t in terms])
    b = np.concatenate([t.b for t in terms])
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    assert np.max(np.abs(A @ x - b)) < 1e-10
    # raw rows (the desired accelerations unprojected) are inconsistent by ≈ ω² |r| = 0.0575 m/s²
    raw = np.concatenate([np.r_[t.desired_acceleration(biped), 0.0] for t in tasks])
    x_raw = np.linalg.lstsq(A, raw, rcond=None)[0]
    assert np.max(np.abs(A @ x_raw - raw)) > 1e-2
    # the projection changes only what is inconsistent: the z rows are kept exactly
    np.testing.assert_allclose(b[1::3], raw[1::3], atol=1e-12)


def test_cone_term_on_force_columns(biped):
    q = biped.keyframe("stand")
    tasks, layout, ctx = _setup(biped, q, np.zeros(biped.nv), friction=0.5, fz_min=1.0)
    _, cone = step_terms(tasks[1], ctx)
    assert not cone.equality and cone.rows == 5
    cols = layout.force("left_toe")
    np.testing.assert_array_equal(cone.A[:, layout.dv], 0.0)
    np.testing.assert_allclose(cone.A[:, cols], friction_rows(tasks[1].contact)[0])
    other = np.setdiff1d(np.arange(layout.nv, layout.n), np.arange(cols.start, cols.stop))
    np.testing.assert_array_equal(cone.A[:, other], 0.0)


def test_release_ramp_and_make_contact(biped):
    q = biped.keyframe("stand")
    tasks, layout, ctx = _setup(biped, q, np.zeros(biped.nv), fz_min=2.0, fz_max=200.0)
    task = tasks[0]
    task.release(1.0, 0.4)
    for t, fz_max in ((0.9, 200.0), (1.1, 150.0), (1.2, 100.0), (1.39, 5.0)):
        ctx.t = t
        terms = step_terms(task, ctx)
        assert task.contact.active and len(terms) == 2
        assert task.contact.fz_max == pytest.approx(fz_max)
        assert task.contact.fz_min == pytest.approx(min(2.0, fz_max))
        assert terms[1].upper[0] == pytest.approx(fz_max)
    ctx.t = 1.4
    terms = step_terms(task, ctx)
    assert not task.contact.active and len(terms) == 1
    np.testing.assert_array_equal(terms[0].A[:, layout.force(task.contact.name)], np.eye(3))
    np.testing.assert_array_equal(terms[0].A[:, layout.dv], 0.0)
    np.testing.assert_array_equal(terms[0].b, 0.0)
    task.make_contact()
    ctx.t = 2.0
    terms = step_terms(task, ctx)
    assert task.contact.active and len(terms) == 2 and task.contact.fz_max == 200.0


def test_release_schedule_from_keywords(biped):
    q = biped.keyframe("stand")
    tasks, _, ctx = _setup(biped, q, np.zeros(biped.nv), sites=["left_heel"],
                           release_at=0.5, release_duration=0.2, contact_at=1.5, fz_max=100.0)
    states = {}
    for t in (0.0, 0.6, 0.75, 1.0, 1.6):
        ctx.t = t
        step_terms(tasks[0], ctx)
        states[t] = (tasks[0].contact.active, tasks[0].contact.fz_max)
    assert states[0.0] == (True, 100.0)
    assert states[0.6] == (True, pytest.approx(50.0))
    assert states[0.75][0] is False and states[1.0][0] is False
    assert states[1.6] == (True, pytest.approx(50.0))  # halfway up the touchdown ramp
    # after touchdown both bounds ramp up from 0 over release_duration
    task = PointContactTask("c", frame="left_heel", fz_min=4.0, fz_max=100.0,
                            release_duration=0.2)
    task.make_contact(1.0)
    for t, fz_min, fz_max in ((1.0, 0.0, 0.0), (1.05, 1.0, 25.0), (1.1, 2.0, 50.0),
                              (1.5, 4.0, 100.0), (2.0, 4.0, 100.0)):
        task.update_state(t)
        assert task.contact.fz_min == pytest.approx(fz_min)
        assert task.contact.fz_max == pytest.approx(fz_max)
    # the lower bound never exceeds the upper one on the way up
    task = PointContactTask("c", frame="left_heel", fz_min=10.0, fz_max=12.0,
                            release_duration=0.2)
    task.make_contact(0.0)
    for t in np.linspace(0.0, 0.3, 31):
        task.update_state(t)
        assert task.contact.fz_min <= task.contact.fz_max
    with pytest.raises(ValueError):
        PointContactTask("c", frame="left_heel", release_at=1.0, contact_at=0.5)


def test_angular_momentum_against_finite_differences(biped):
    """ḣ_G = A_G v̇ + Ȧ_G v, against central differences of A_G(q) v along (q + v ε, v + a ε)."""
    rng = np.random.default_rng(2)
    q = biped.keyframe("stand") + rng.normal(scale=0.1, size=biped.nq)
    v, a = rng.normal(size=biped.nv), rng.normal(size=biped.nv)
    eps = 1e-6

    def momentum(qq, vv):
        biped.update(qq, vv)
        Ag, _ = centroidal_terms(biped)
        return Ag @ vv

    fd = (momentum(q + v * eps, v + a * eps) - momentum(q - v * eps, v - a * eps)) / (2 * eps)
    biped.update(q, v)
    Ag, dAg_v = centroidal_terms(biped)
    np.testing.assert_allclose(Ag @ a + dAg_v, fd, atol=1e-5)
    # the linear part is m × CoM acceleration
    np.testing.assert_allclose((Ag @ v)[:3], biped.mass * biped.com_velocity, atol=1e-10)

    task = AngularMomentumTask("k", kp=4.0)
    task.initialize(biped, q)
    layout = VariableLayout(biped.nv)
    ctx = TaskContext(model=biped, layout=layout, t=0.0, dt=1e-3, bias=biped.h)
    term = task.compute(ctx)
    k_y = (Ag @ v)[4]
    np.testing.assert_allclose(term.A[0], Ag[4])
    assert term.b[0] == pytest.approx(-4.0 * k_y - dAg_v[4])


def test_force_share_nominal(biped):
    q = biped.keyframe("stand")
    tasks, layout, ctx = _setup(biped, q, np.zeros(biped.nv))
    share = ContactForceShareTask("forces")
    term = share.compute(ctx)
    x = np.linalg.lstsq(term.A, term.b, rcond=None)[0]
    fz = x[layout.forces].reshape(-1, 3)
    np.testing.assert_allclose(fz[:, 2], biped.mass * GRAVITY / 4)
    np.testing.assert_allclose(fz[:, :2], 0.0, atol=1e-12)
    tasks[0].contact.active = False
    x = np.linalg.lstsq(*(lambda t: (t.A, t.b))(share.compute(ctx)), rcond=None)[0]
    fz = x[layout.forces].reshape(-1, 3)[:, 2]
    np.testing.assert_allclose(fz, [0.0, *[biped.mass * GRAVITY / 3] * 3])


def test_osc_refuses_contacts(biped):
    from wbc.controller import Controller
    from wbc.formulations import make_formulation

    q = biped.keyframe("stand")
    tasks = [PointContactTask(s, frame=s) for s in SITES]
    ctrl = Controller(biped, tasks, make_formulation("osc"))
    ctrl.initialize(q)
    out = ctrl.step(0.0, q, np.zeros(biped.nv))
    assert out.fallback == "safe" and "contact" in out.status


def test_swing_foot_is_silent_while_in_contact(biped):
    from wbc.tasks.swing_foot import SwingFootTask

    q = biped.keyframe("stand")
    tasks, layout, ctx = _setup(biped, q, np.zeros(biped.nv))
    swing = SwingFootTask("swing", frame="right_foot", contacts=["right_heel", "right_toe"],
                          mask=[True, False, True, False, True, False])
    swing.initialize(biped, q)
    biped.update(q, np.zeros(biped.nv))
    term = swing.compute(ctx)
    assert term.rows == 3 and not np.any(term.A) and not np.any(term.b)
    tasks[2].contact.active = False  # heel released, toe still on: still silent
    assert not np.any(swing.compute(ctx).A)
    tasks[3].contact.active = False
    term = swing.compute(ctx)
    J = biped.frame_jacobian("right_foot")[[0, 2, 4]]
    np.testing.assert_allclose(term.A[:, layout.dv], J)
    with pytest.raises(ValueError):
        SwingFootTask("s", frame="right_foot", contacts=[])
