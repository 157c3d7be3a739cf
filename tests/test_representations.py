"""Tests for wbc.representations: E(x) against finite differences, inverses,
conversions, the lecture's closed forms and the singular configurations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from wbc import representations as rep

POSITION_REPS = ["cartesian", "cylindrical", "spherical"]
ORIENTATION_REPS = ["euler_zxz", "quaternion", "direction_cosines"]
ALL_REPS = POSITION_REPS + ORIENTATION_REPS
# coordinates that are angles (differences are wrapped to (-pi, pi])
ANGULAR = {"cylindrical": [1], "spherical": [1], "euler_zxz": [0, 2]}
N_STATES = 25
H = 1e-5  # central-difference step [s]


def hat(w: np.ndarray) -> np.ndarray:
    """Skew matrix written out here, independently of rep.skew: hat(w) @ u == w x u."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return expm(hat(axis * rng.uniform(0.0, np.pi)))


def random_position(rng: np.random.Generator) -> np.ndarray:
    """Point away from the z axis (cylindrical/spherical singularities)."""
    while True:
        p = rng.uniform(-2.0, 2.0, size=3)
        if np.hypot(p[0], p[1]) > 0.2 and np.hypot(p[0], p[1]) / np.linalg.norm(p) > 0.1:
            return p


def random_orientation(rng: np.random.Generator) -> np.ndarray:
    """Rotation away from the Z-X-Z gimbal lock (sin(theta) > 0.1)."""
    while True:
        R = random_rotation(rng)
        if np.hypot(R[0, 2], R[1, 2]) > 0.1:
            return R


def random_state(name: str, rng: np.random.Generator) -> np.ndarray:
    r = rep.get_representation(name)
    if r.kind == "position":
        return r.from_position(random_position(rng))
    return r.from_rotation(random_orientation(rng))


def coord_diff(name: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a - b
    for i in ANGULAR.get(name, []):
        d[i] = (d[i] + np.pi) % (2.0 * np.pi) - np.pi
    return d


# ------------------------------------------------------------------ (a) finite differences


@pytest.mark.parametrize("name", POSITION_REPS)
def test_position_E_matches_finite_difference(name: str) -> None:
    r = rep.get_representation(name)
    rng = np.random.default_rng(1)
    for _ in range(N_STATES):
        p0 = random_position(rng)
        v = rng.normal(size=3)
        x = r.from_position(p0)
        fd = coord_diff(name, r.from_position(p0 + v * H), r.from_position(p0 - v * H)) / (2 * H)
        np.testing.assert_allclose(fd, r.E(x) @ v, rtol=0, atol=1e-6)


@pytest.mark.parametrize("name", ORIENTATION_REPS)
def test_orientation_E_matches_finite_difference(name: str) -> None:
    """R(t) = exp(hat(w) t) R0 with world-frame w; dx/dt at t=0 must be E(x) w."""
    r = rep.get_representation(name)
    rng = np.random.default_rng(2)
    for _ in range(N_STATES):
        R0 = random_orientation(rng)
        w = rng.normal(size=3)
        x = r.from_rotation(R0)
        xp = r.from_rotation(expm(hat(w) * H) @ R0)
        xm = r.from_rotation(expm(-hat(w) * H) @ R0)
        if name == "quaternion":  # lambda and -lambda are the same rotation
            xp *= np.sign(xp @ x)
            xm *= np.sign(xm @ x)
        fd = coord_diff(name, xp, xm) / (2 * H)
        np.testing.assert_allclose(fd, r.E(x) @ w, rtol=0, atol=1e-6)


def test_representation_jacobian_matches_finite_difference() -> None:
    """x(q) driven by v = Jv qd, w = Jw qd: dx/dt = E(x) J0 qd for every pair of reps."""
    rng = np.random.default_rng(3)
    n = 7
    for pos in POSITION_REPS:
        for ori in ORIENTATION_REPS:
            rp, ro = rep.get_representation(pos), rep.get_representation(ori)
            p0, R0 = random_position(rng), random_orientation(rng)
            J0 = rng.normal(size=(6, n))
            qd = rng.normal(size=n)
            v, w = J0[:3] @ qd, J0[3:] @ qd
            xp0, xr0 = rp.from_position(p0), ro.from_rotation(R0)
            Jx = rep.representation_jacobian(J0, pos, xp0, ori, xr0)
            assert Jx.shape == (3 + ro.dim, n)

            def x_of(t: float, rp=rp, ro=ro, p0=p0, R0=R0, v=v, w=w) -> tuple:
                return rp.from_position(p0 + v * t), ro.from_rotation(expm(hat(w) * t) @ R0)

            (pp, rpl), (pm, rm) = x_of(H), x_of(-H)
            if ori == "quaternion":
                rpl *= np.sign(rpl @ xr0)
                rm *= np.sign(rm @ xr0)
            fd = np.concatenate(
                [coord_diff(pos, pp, pm), coord_diff(ori, rpl, rm)]
            ) / (2 * H)
            np.testing.assert_allclose(fd, Jx @ qd, rtol=0, atol=1e-6)


# ------------------------------------------------------------------------- (b), (c) inverses


@pytest.mark.parametrize("name", ALL_REPS)
def test_E_inv_is_left_inverse(name: str) -> None:
    r = rep.get_representation(name)
    rng = np.random.default_rng(4)
    for _ in range(N_STATES):
        x = random_state(name, rng)
        E, Ei = r.E(x), r.E_inv(x)
        assert E.shape == (r.dim, 3)
        assert Ei.shape == (3, r.dim)
        np.testing.assert_allclose(Ei @ E, np.eye(3), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["cartesian", "cylindrical", "spherical", "euler_zxz"])
def test_square_E_inv_is_right_inverse(name: str) -> None:
    r = rep.get_representation(name)
    rng = np.random.default_rng(5)
    for _ in range(N_STATES):
        x = random_state(name, rng)
        np.testing.assert_allclose(r.E(x) @ r.E_inv(x), np.eye(3), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["quaternion", "direction_cosines"])
def test_redundant_E_E_inv_is_tangent_projector(name: str) -> None:
    """E E+ is the orthogonal projector (symmetric, idempotent, rank 3) onto the tangent
    space; equivalently E+ is the Moore-Penrose pseudo-inverse on the manifold."""
    r = rep.get_representation(name)
    rng = np.random.default_rng(6)
    for _ in range(N_STATES):
        x = random_state(name, rng)
        E, Ei = r.E(x), r.E_inv(x)
        P = E @ Ei
        np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-12)
        np.testing.assert_allclose(P @ P, P, rtol=0, atol=1e-12)
        assert np.linalg.matrix_rank(P) == 3
        np.testing.assert_allclose(Ei, np.linalg.pinv(E), rtol=0, atol=1e-12)
        if name == "quaternion":
            np.testing.assert_allclose(P, np.eye(4) - np.outer(x, x), rtol=0, atol=1e-12)


def test_direction_cosine_E_inv_gives_khatib_orientation_error() -> None:
    """E+ (x - x_d) = -1/2 sum_i r_i x r_id (exact, by linearity)."""
    rng = np.random.default_rng(7)
    R, Rd = random_rotation(rng), random_rotation(rng)
    x, xd = rep.rotation_to_direction_cosines(R), rep.rotation_to_direction_cosines(Rd)
    expected = -0.5 * sum(np.cross(R[:, i], Rd[:, i]) for i in range(3))
    np.testing.assert_allclose(
        rep.E_inv_direction_cosines(x) @ (x - xd), expected, rtol=0, atol=1e-12
    )


# -------------------------------------------------------------------- (d) conversions


def test_position_conversion_round_trips() -> None:
    rng = np.random.default_rng(8)
    for _ in range(100):
        p = rng.uniform(-3.0, 3.0, size=3)
        c = rep.cartesian_to_cylindrical(p)
        s = rep.cartesian_to_spherical(p)
        assert c[0] >= 0.0 and -np.pi < c[1] <= np.pi
        assert s[0] >= 0.0 and -np.pi < s[1] <= np.pi and 0.0 <= s[2] <= np.pi
        np.testing.assert_allclose(rep.cylindrical_to_cartesian(c), p, rtol=0, atol=1e-12)
        np.testing.assert_allclose(rep.spherical_to_cartesian(s), p, rtol=0, atol=1e-12)
        np.testing.assert_allclose(rep.cylindrical_to_spherical(c), s, rtol=0, atol=1e-12)
        np.testing.assert_allclose(rep.spherical_to_cylindrical(s), c, rtol=0, atol=1e-12)


def test_position_conversion_formulas() -> None:
    """The stated conventions: x = rho cos(th) sin(phi), ..., z = rho cos(phi)."""
    rho, th, ph = 1.7, 2.1, 0.6
    np.testing.assert_allclose(
        rep.spherical_to_cartesian([rho, th, ph]),
        [rho * np.cos(th) * np.sin(ph), rho * np.sin(th) * np.sin(ph), rho * np.cos(ph)],
        rtol=0, atol=1e-15,
    )
    np.testing.assert_allclose(
        rep.cylindrical_to_cartesian([rho, th, 0.3]),
        [rho * np.cos(th), rho * np.sin(th), 0.3], rtol=0, atol=1e-15,
    )
    # on the z axis the azimuth is undefined and reported as 0
    np.testing.assert_array_equal(rep.cartesian_to_cylindrical([0.0, 0.0, 2.0]), [0, 0, 2])
    np.testing.assert_array_equal(rep.cartesian_to_spherical([0.0, 0.0, -2.0]), [2, 0, np.pi])


def test_rotation_conversion_round_trips() -> None:
    rng = np.random.default_rng(9)
    for _ in range(100):
        R = random_rotation(rng)
        np.testing.assert_allclose(
            rep.euler_zxz_to_rotation(rep.rotation_to_euler_zxz(R)), R, rtol=0, atol=1e-12
        )
        lam = rep.rotation_to_quaternion(R)
        assert lam[0] >= 0.0
        np.testing.assert_allclose(np.linalg.norm(lam), 1.0, rtol=0, atol=1e-15)
        np.testing.assert_allclose(rep.quaternion_to_rotation(lam), R, rtol=0, atol=1e-12)
        dc = rep.rotation_to_direction_cosines(R)
        np.testing.assert_array_equal(dc[3:6], R[:, 1])  # stacked columns
        np.testing.assert_allclose(rep.direction_cosines_to_rotation(dc), R, rtol=0, atol=0)


def test_coordinate_round_trips() -> None:
    rng = np.random.default_rng(10)
    for _ in range(100):
        ang = np.array(
            [rng.uniform(-np.pi, np.pi), rng.uniform(0.01, np.pi - 0.01),
             rng.uniform(-np.pi, np.pi)]
        )
        np.testing.assert_allclose(
            rep.rotation_to_euler_zxz(rep.euler_zxz_to_rotation(ang)), ang, rtol=0, atol=1e-9
        )
        lam = rng.normal(size=4)
        lam /= np.linalg.norm(lam)
        back = rep.rotation_to_quaternion(rep.quaternion_to_rotation(lam))
        np.testing.assert_allclose(back, np.sign(lam[0]) * lam, rtol=0, atol=1e-12)


def test_quaternion_extraction_all_branches() -> None:
    """Rotations by ~pi about each axis exercise every Shepperd branch."""
    for axis in np.eye(3):
        for angle in (np.pi, np.pi - 1e-3, 0.5):
            R = expm(hat(axis * angle))
            lam = rep.rotation_to_quaternion(R)
            expected = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])
            np.testing.assert_allclose(lam, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, np.pi])
def test_euler_gimbal_lock_conversion(theta: float) -> None:
    """At sin(theta) = 0 only psi +- phi is defined: psi = 0 is returned, R is recovered."""
    R = rep.euler_zxz_to_rotation([0.4, theta, 1.1])
    ang = rep.rotation_to_euler_zxz(R)
    assert ang[0] == 0.0
    np.testing.assert_allclose(ang[1], theta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(rep.euler_zxz_to_rotation(ang), R, rtol=0, atol=1e-12)


def test_euler_zxz_composition() -> None:
    """R = Rz(psi) Rx(theta) Rz(phi) and the extraction formulas of the docstring."""
    psi, th, ph = 0.3, 1.2, -2.5
    R = rep.euler_zxz_to_rotation([psi, th, ph])
    np.testing.assert_allclose(
        R, expm(hat([0, 0, psi])) @ expm(hat([th, 0, 0])) @ expm(hat([0, 0, ph])),
        rtol=0, atol=1e-12,
    )
    np.testing.assert_allclose(R[:, 2], [np.sin(psi) * np.sin(th),
                                         -np.cos(psi) * np.sin(th), np.cos(th)], atol=1e-15)


# -------------------------------------------------------------- (e) lecture closed forms


def test_euler_E_equals_lecture_closed_form() -> None:
    rng = np.random.default_rng(11)
    for _ in range(N_STATES):
        psi, th, ph = rng.uniform(-np.pi, np.pi), rng.uniform(0.1, np.pi - 0.1), rng.normal()
        sps, cps, st, ct = np.sin(psi), np.cos(psi), np.sin(th), np.cos(th)
        lecture_E = np.array(
            [[-sps * ct / st, cps * ct / st, 1.0], [cps, sps, 0.0], [sps / st, -cps / st, 0.0]]
        )
        lecture_E_inv = np.array([[0.0, cps, sps * st], [0.0, sps, -cps * st], [1.0, 0.0, ct]])
        np.testing.assert_allclose(rep.E_euler_zxz([psi, th, ph]), lecture_E, rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            rep.E_inv_euler_zxz([psi, th, ph]), lecture_E_inv, rtol=0, atol=1e-15
        )


def test_lecture_euler_E_is_not_zyz() -> None:
    """The lecture matrix fails for Z-Y-Z angles: the convention choice matters."""
    psi, th, ph, w = 0.7, 1.1, -0.4, np.array([0.3, -1.2, 0.8])
    R0 = expm(hat([0, 0, psi])) @ expm(hat([0, th, 0])) @ expm(hat([0, 0, ph]))

    def zyz(R: np.ndarray) -> np.ndarray:
        return np.array([np.arctan2(R[1, 2], R[0, 2]), np.arccos(R[2, 2]),
                         np.arctan2(R[2, 1], -R[2, 0])])

    fd = (zyz(expm(hat(w) * H) @ R0) - zyz(expm(-hat(w) * H) @ R0)) / (2 * H)
    assert np.max(np.abs(fd - rep.E_euler_zxz([psi, th, ph]) @ w)) > 0.1


def test_position_E_closed_forms() -> None:
    rho, th, ph = 1.3, -0.8, 2.0
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    np.testing.assert_array_equal(rep.E_cartesian([1.0, 2.0, 3.0]), np.eye(3))
    np.testing.assert_array_equal(rep.E_inv_cartesian(), np.eye(3))
    np.testing.assert_allclose(
        rep.E_cylindrical([rho, th, 0.5]),
        [[ct, st, 0], [-st / rho, ct / rho, 0], [0, 0, 1]], rtol=0, atol=1e-15,
    )
    np.testing.assert_allclose(
        rep.E_spherical([rho, th, ph]),
        [[ct * sp, st * sp, cp], [-st / (rho * sp), ct / (rho * sp), 0],
         [ct * cp / rho, st * cp / rho, -sp / rho]], rtol=0, atol=1e-15,
    )


def test_quaternion_E_world_versus_body_frame() -> None:
    """E_R(lambda) w (world w) equals 1/2 [[-l1 -l2 -l3],[l0 -l3 l2],[l3 l0 -l1],[-l2 l1 l0]]
    applied to the BODY-frame angular velocity R^T w (the other common form)."""
    rng = np.random.default_rng(12)
    for _ in range(N_STATES):
        R = random_rotation(rng)
        lam = rep.rotation_to_quaternion(R)
        l0, l1, l2, l3 = lam
        w = rng.normal(size=3)
        E_body = 0.5 * np.array(
            [[-l1, -l2, -l3], [l0, -l3, l2], [l3, l0, -l1], [-l2, l1, l0]]
        )
        np.testing.assert_allclose(rep.E_quaternion(lam) @ w, E_body @ (R.T @ w),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(rep.E_inv_quaternion(lam), 4.0 * rep.E_quaternion(lam).T,
                                   rtol=0, atol=0)


def test_direction_cosine_E_closed_form() -> None:
    rng = np.random.default_rng(13)
    R = random_rotation(rng)
    x = rep.rotation_to_direction_cosines(R)
    E = rep.E_direction_cosines(x)
    w = rng.normal(size=3)
    np.testing.assert_allclose(E @ w, np.concatenate([np.cross(w, R[:, i]) for i in range(3)]),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(rep.E_inv_direction_cosines(x), 0.5 * E.T, rtol=0, atol=0)


def test_skew() -> None:
    rng = np.random.default_rng(14)
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(rep.skew(a) @ b, np.cross(a, b), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(rep.skew(a), hat(a))


# -------------------------------------------------------------------- (f) singularities


@pytest.mark.parametrize(
    ("name", "x"),
    [
        ("cylindrical", [0.0, 0.3, 1.0]),
        ("cylindrical", [1e-12, 0.3, 1.0]),
        ("spherical", [0.0, 0.3, 1.0]),
        ("spherical", [1.0, 0.3, 0.0]),
        ("spherical", [1.0, 0.3, np.pi]),
        ("euler_zxz", [0.3, 0.0, 1.0]),
        ("euler_zxz", [0.3, np.pi, 1.0]),
    ],
)
def test_E_raises_at_singularity_and_E_inv_is_rank_deficient(name: str, x: list) -> None:
    r = rep.get_representation(name)
    with pytest.raises(ValueError, match=name):
        r.E(x)
    Ei = r.E_inv(x)
    assert np.all(np.isfinite(Ei))
    assert np.linalg.matrix_rank(Ei, tol=1e-9) < 3


def test_E_just_off_singularity_does_not_raise() -> None:
    assert np.all(np.isfinite(rep.E_cylindrical([1e-6, 0.3, 1.0])))
    assert np.all(np.isfinite(rep.E_spherical([1.0, 0.3, 1e-6])))
    assert np.all(np.isfinite(rep.E_euler_zxz([0.3, 1e-6, 1.0])))


def test_singularity_propagates_through_representation_jacobian() -> None:
    J0 = np.ones((6, 4))
    with pytest.raises(ValueError, match="spherical"):
        rep.representation_jacobian(J0, "spherical", [1.0, 0.0, 0.0], "quaternion",
                                    [1.0, 0.0, 0.0, 0.0])


def test_redundant_reps_off_manifold_raise() -> None:
    with pytest.raises(ValueError, match="quaternion"):
        rep.E_quaternion([1.0, 0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="quaternion"):
        rep.E_inv_quaternion([0.5, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="quaternion"):
        rep.quaternion_to_rotation([0.0, 0.0, 0.0, 2.0])
    bad = np.eye(3)
    bad[0, 1] = 0.01
    with pytest.raises(ValueError, match="direction_cosines"):
        rep.E_direction_cosines(bad.flatten(order="F"))
    with pytest.raises(ValueError, match="direction_cosines"):
        rep.E_inv_direction_cosines(np.diag([1.0, 1.0, -1.0]).flatten(order="F"))
    with pytest.raises(ValueError, match="direction_cosines"):
        rep.direction_cosines_to_rotation(2 * np.eye(3).flatten(order="F"))


# ------------------------------------------------------------------ registry and shapes


def test_registry() -> None:
    assert set(rep.REPRESENTATIONS) == set(ALL_REPS)
    dims = {n: rep.get_representation(n).dim for n in ALL_REPS}
    assert dims == {"cartesian": 3, "cylindrical": 3, "spherical": 3, "euler_zxz": 3,
                    "quaternion": 4, "direction_cosines": 9}
    r = rep.get_representation("spherical")
    assert rep.get_representation(r) is r
    assert not r.redundant and rep.get_representation("quaternion").redundant
    with pytest.raises(ValueError, match="unknown representation"):
        rep.get_representation("rodrigues")
    with pytest.raises(ValueError, match="spherical"):
        r.from_rotation(np.eye(3))
    with pytest.raises(ValueError, match="quaternion"):
        rep.get_representation("quaternion").from_position([1.0, 2.0, 3.0])
    p = np.array([0.3, -1.0, 0.7])
    np.testing.assert_allclose(r.to_position(r.from_position(p)), p, rtol=0, atol=1e-15)
    q = rep.get_representation("quaternion")
    np.testing.assert_allclose(q.to_rotation(q.from_rotation(np.eye(3))), np.eye(3), atol=0)


def test_task_E_block_structure_and_single_parts() -> None:
    rng = np.random.default_rng(15)
    xp = rep.cartesian_to_spherical(random_position(rng))
    xr = rep.rotation_to_direction_cosines(random_rotation(rng))
    E = rep.task_E("spherical", xp, "direction_cosines", xr)
    assert E.shape == (12, 6)
    np.testing.assert_array_equal(E[:3, :3], rep.E_spherical(xp))
    np.testing.assert_array_equal(E[3:, 3:], rep.E_direction_cosines(xr))
    np.testing.assert_array_equal(E[:3, 3:], 0.0)
    np.testing.assert_array_equal(E[3:, :3], 0.0)
    Jw = rng.normal(size=(3, 5))
    np.testing.assert_array_equal(
        rep.representation_jacobian(Jw, None, None, "direction_cosines", xr),
        rep.E_direction_cosines(xr) @ Jw,
    )
    Jv = rng.normal(size=(3, 5))
    np.testing.assert_array_equal(
        rep.representation_jacobian(Jv, "spherical", xp, None, None), rep.E_spherical(xp) @ Jv
    )
    with pytest.raises(ValueError, match="rows"):
        rep.representation_jacobian(Jv, "spherical", xp, "direction_cosines", xr)
    with pytest.raises(ValueError, match="position"):
        rep.task_E("quaternion", [1.0, 0, 0, 0], None, None)
    with pytest.raises(ValueError, match="orientation"):
        rep.task_E(None, None, "cartesian", [0.0, 0, 0])
    with pytest.raises(ValueError):
        rep.task_E(None, None, None, None)


@pytest.mark.parametrize("name", ALL_REPS)
def test_wrong_shape_raises_with_name(name: str) -> None:
    r = rep.get_representation(name)
    with pytest.raises(ValueError, match=name):
        r.E(np.zeros(r.dim + 1))
    with pytest.raises(ValueError, match=name):
        r.encode(np.zeros(5))
