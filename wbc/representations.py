r"""Task representations :math:`E(x)` of the operational-space formulation.

Khatib (1987), "A unified approach for motion and force control of robot
manipulators: the operational space formulation", and the CS223A/CS225A notes
separate the *basic* (representation-independent) Jacobian from the
*representation-specific* one.  The basic Jacobian :math:`J_0 = [J_v; J_\omega]`
(6 x n) maps joint velocities to the linear velocity :math:`v` (m/s) of the
operational point and the angular velocity :math:`\omega` (rad/s) of the
effector, both expressed in the **world** frame.  A task chooses coordinates
:math:`x = (x_P, x_R)` for position and orientation, and

.. math::

    \dot x = E(x)\, J_0\, \dot q, \qquad
    E(x) = \begin{bmatrix} E_P(x_P) & 0 \\ 0 & E_R(x_R) \end{bmatrix},
    \qquad \dot x_P = E_P(x_P)\, v, \quad \dot x_R = E_R(x_R)\, \omega .

The inverse relationship maps a change of representation back to the basic
quantities, :math:`v = E_P^{-1} \dot x_P` and :math:`\delta\phi = E_R^{-1}
\delta x_R` (instantaneous angular error).  For redundant orientation
representations (direction cosines, 9 numbers; Euler parameters, 4 numbers)
:math:`E_R` is tall and :math:`E_R^{+}` denotes the closed-form left inverse with
:math:`E_R^{+} E_R = I_3` *on the manifold* (orthonormal :math:`R`, unit
quaternion); there it coincides with the Moore-Penrose pseudo-inverse.

Conventions
-----------
* Rotation matrices ``R`` are world <- body: columns are the body axes in world
  coordinates, ``p_world = R @ p_body``, and :math:`\dot R = \hat\omega R` with
  world-frame :math:`\omega`.
* Cylindrical :math:`(\rho, \theta, z)`: :math:`x = \rho\cos\theta,\ y =
  \rho\sin\theta`.
* Spherical :math:`(\rho, \theta, \phi)`: :math:`x = \rho\cos\theta\sin\phi,\ y =
  \rho\sin\theta\sin\phi,\ z = \rho\cos\phi` (:math:`\theta` azimuth,
  :math:`\phi` polar angle from +z).
* Euler angles :math:`(\psi, \theta, \phi)` are **Z-X-Z** (intrinsic: :math:`\psi`
  about z, :math:`\theta` about the new x', :math:`\phi` about the new z''),
  :math:`R = R_z(\psi) R_x(\theta) R_z(\phi)`; this is the convention whose
  :math:`E_R` equals the lecture's closed form.
* Euler parameters :math:`\lambda = (\lambda_0, \lambda_1, \lambda_2,
  \lambda_3)` are a unit quaternion, scalar first, canonicalised to
  :math:`\lambda_0 \ge 0` by :func:`rotation_to_quaternion`.
* Direction cosines :math:`x_R = (r_1; r_2; r_3)` stack the columns of ``R``
  (9-vector, column-major).

Singularities
-------------
``E`` raises :class:`ValueError` (naming the representation) where it is
unbounded: cylindrical :math:`\rho = 0`, spherical :math:`\rho = 0` or
:math:`\sin\phi = 0`, Z-X-Z Euler :math:`\sin\theta = 0`.  ``E_inv`` is finite
everywhere for these representations, but it is rank-deficient at exactly those
configurations (the coordinate velocity has no effect there); it does not
raise.  The redundant representations have no singularity; their ``E`` and
``E_inv`` raise if the state is off the manifold (non-unit quaternion,
non-orthonormal direction cosines) beyond :data:`MANIFOLD_TOL`, because the
closed-form left inverse is only valid on the manifold.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Threshold below which |rho| or |sin| is considered singular in ``E``.
SINGULARITY_TOL: float = 1e-9
#: Allowed deviation from the manifold (unit quaternion / orthonormal R).
MANIFOLD_TOL: float = 1e-6
#: Threshold on sin(theta) under which Z-X-Z extraction uses the gimbal-lock branch.
GIMBAL_LOCK_TOL: float = 1e-12


# --------------------------------------------------------------------------- helpers


def _vec(x: ArrayLike, n: int, name: str) -> FloatArray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected a vector of shape ({n},), got shape {a.shape}")
    return a


def _rot(R: ArrayLike, name: str) -> FloatArray:
    a = np.asarray(R, dtype=float)
    if a.shape != (3, 3):
        raise ValueError(f"{name}: expected a 3x3 rotation matrix, got shape {a.shape}")
    return a


def skew(w: ArrayLike) -> FloatArray:
    r"""Skew-symmetric matrix :math:`\hat w` with :math:`\hat w\, u = w \times u`.

    .. math:: \hat w = \begin{bmatrix} 0 & -w_3 & w_2 \\ w_3 & 0 & -w_1 \\
              -w_2 & w_1 & 0 \end{bmatrix}
    """
    w1, w2, w3 = _vec(w, 3, "skew")
    return np.array([[0.0, -w3, w2], [w3, 0.0, -w1], [-w2, w1, 0.0]])


# ---------------------------------------------------------------- position: conversions


def cartesian_to_cylindrical(p: ArrayLike) -> FloatArray:
    r"""Cartesian :math:`(x, y, z)` [m] -> cylindrical :math:`(\rho, \theta, z)` [m, rad, m].

    :math:`\rho = \sqrt{x^2 + y^2} \ge 0`, :math:`\theta = \operatorname{atan2}(y, x)
    \in (-\pi, \pi]`.  On the z axis (:math:`\rho = 0`) :math:`\theta` is undefined
    and 0 is returned.
    """
    x, y, z = _vec(p, 3, "cylindrical")
    return np.array([np.hypot(x, y), np.arctan2(y, x), z])


def cylindrical_to_cartesian(c: ArrayLike) -> FloatArray:
    r"""Cylindrical :math:`(\rho, \theta, z)` -> Cartesian: :math:`(\rho\cos\theta,
    \rho\sin\theta, z)`."""
    rho, th, z = _vec(c, 3, "cylindrical")
    return np.array([rho * np.cos(th), rho * np.sin(th), z])


def cartesian_to_spherical(p: ArrayLike) -> FloatArray:
    r"""Cartesian :math:`(x, y, z)` [m] -> spherical :math:`(\rho, \theta, \phi)` [m, rad, rad].

    :math:`\rho = \lVert p \rVert`, :math:`\theta = \operatorname{atan2}(y, x) \in
    (-\pi, \pi]` (azimuth), :math:`\phi = \operatorname{atan2}(\sqrt{x^2+y^2}, z) \in
    [0, \pi]` (polar angle from +z).  On the z axis :math:`\theta = 0` is returned;
    at the origin also :math:`\phi = 0`.
    """
    x, y, z = _vec(p, 3, "spherical")
    r_xy = np.hypot(x, y)
    return np.array([np.sqrt(r_xy**2 + z**2), np.arctan2(y, x), np.arctan2(r_xy, z)])


def spherical_to_cartesian(s: ArrayLike) -> FloatArray:
    r"""Spherical :math:`(\rho, \theta, \phi)` -> Cartesian:
    :math:`(\rho\cos\theta\sin\phi,\ \rho\sin\theta\sin\phi,\ \rho\cos\phi)`."""
    rho, th, ph = _vec(s, 3, "spherical")
    return np.array(
        [rho * np.cos(th) * np.sin(ph), rho * np.sin(th) * np.sin(ph), rho * np.cos(ph)]
    )


def cylindrical_to_spherical(c: ArrayLike) -> FloatArray:
    r"""Cylindrical :math:`(\rho_c, \theta, z)` -> spherical :math:`(\rho, \theta, \phi)`:
    :math:`\rho = \sqrt{\rho_c^2 + z^2}`, same azimuth, :math:`\phi =
    \operatorname{atan2}(\rho_c, z)` (assumes :math:`\rho_c \ge 0`)."""
    rho_c, th, z = _vec(c, 3, "cylindrical")
    return np.array([np.hypot(rho_c, z), th, np.arctan2(rho_c, z)])


def spherical_to_cylindrical(s: ArrayLike) -> FloatArray:
    r"""Spherical :math:`(\rho, \theta, \phi)` -> cylindrical:
    :math:`(\rho\sin\phi,\ \theta,\ \rho\cos\phi)`."""
    rho, th, ph = _vec(s, 3, "spherical")
    return np.array([rho * np.sin(ph), th, rho * np.cos(ph)])


# ---------------------------------------------------------------- position: E matrices


def E_cartesian(x_p: ArrayLike | None = None) -> FloatArray:
    r""":math:`E_P = E_P^{-1} = I_3` for Cartesian coordinates (:math:`\dot x_P = v`).

    ``x_p`` is accepted (and shape-checked if given) for a uniform signature.
    """
    if x_p is not None:
        _vec(x_p, 3, "cartesian")
    return np.eye(3)


def E_inv_cartesian(x_p: ArrayLike | None = None) -> FloatArray:
    r""":math:`E_P^{-1} = I_3` for Cartesian coordinates."""
    return E_cartesian(x_p)


def E_cylindrical(x_p: ArrayLike, tol: float = SINGULARITY_TOL) -> FloatArray:
    r"""Cylindrical :math:`E_P(\rho, \theta, z)` with :math:`\dot x_P = E_P\, v`.

    .. math::

        E_P = \begin{bmatrix} \cos\theta & \sin\theta & 0 \\
              -\sin\theta/\rho & \cos\theta/\rho & 0 \\ 0 & 0 & 1 \end{bmatrix}

    ``v`` is the world-frame linear velocity [m/s]; rows give
    :math:`\dot\rho` [m/s], :math:`\dot\theta` [rad/s], :math:`\dot z` [m/s].

    Raises:
        ValueError: on the z axis, :math:`|\rho| <` ``tol`` (:math:`\dot\theta`
        unbounded).
    """
    rho, th, _ = _vec(x_p, 3, "cylindrical")
    if abs(rho) < tol:
        raise ValueError(f"cylindrical: E_P is singular at rho = {rho:g} (on the z axis)")
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, s, 0.0], [-s / rho, c / rho, 0.0], [0.0, 0.0, 1.0]])


def E_inv_cylindrical(x_p: ArrayLike) -> FloatArray:
    r"""Cylindrical :math:`E_P^{-1}(\rho, \theta, z) = \partial p / \partial(\rho,\theta,z)`.

    .. math::

        E_P^{-1} = \begin{bmatrix} \cos\theta & -\rho\sin\theta & 0 \\
                   \sin\theta & \rho\cos\theta & 0 \\ 0 & 0 & 1 \end{bmatrix}

    Finite everywhere; rank 2 (singular) at :math:`\rho = 0`.
    """
    rho, th, _ = _vec(x_p, 3, "cylindrical")
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -rho * s, 0.0], [s, rho * c, 0.0], [0.0, 0.0, 1.0]])


def E_spherical(x_p: ArrayLike, tol: float = SINGULARITY_TOL) -> FloatArray:
    r"""Spherical :math:`E_P(\rho, \theta, \phi)` with :math:`\dot x_P = E_P\, v`.

    .. math::

        E_P = \begin{bmatrix}
            \cos\theta\sin\phi & \sin\theta\sin\phi & \cos\phi \\
            -\sin\theta / (\rho\sin\phi) & \cos\theta / (\rho\sin\phi) & 0 \\
            \cos\theta\cos\phi / \rho & \sin\theta\cos\phi / \rho & -\sin\phi / \rho
        \end{bmatrix}

    Rows give :math:`\dot\rho` [m/s], :math:`\dot\theta` [rad/s],
    :math:`\dot\phi` [rad/s] from the world-frame :math:`v` [m/s].

    Raises:
        ValueError: at the origin (:math:`|\rho| <` ``tol``) or on the z axis
        (:math:`|\sin\phi| <` ``tol``).
    """
    rho, th, ph = _vec(x_p, 3, "spherical")
    if abs(rho) < tol:
        raise ValueError(f"spherical: E_P is singular at rho = {rho:g} (origin)")
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    if abs(sp) < tol:
        raise ValueError(f"spherical: E_P is singular at sin(phi) = {sp:g} (on the z axis)")
    return np.array(
        [
            [ct * sp, st * sp, cp],
            [-st / (rho * sp), ct / (rho * sp), 0.0],
            [ct * cp / rho, st * cp / rho, -sp / rho],
        ]
    )


def E_inv_spherical(x_p: ArrayLike) -> FloatArray:
    r"""Spherical :math:`E_P^{-1}(\rho, \theta, \phi) = \partial p / \partial(\rho,\theta,\phi)`.

    .. math::

        E_P^{-1} = \begin{bmatrix}
            \cos\theta\sin\phi & -\rho\sin\theta\sin\phi & \rho\cos\theta\cos\phi \\
            \sin\theta\sin\phi & \rho\cos\theta\sin\phi & \rho\sin\theta\cos\phi \\
            \cos\phi & 0 & -\rho\sin\phi
        \end{bmatrix}

    Finite everywhere; singular at :math:`\rho = 0` and :math:`\sin\phi = 0`.
    """
    rho, th, ph = _vec(x_p, 3, "spherical")
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    return np.array(
        [
            [ct * sp, -rho * st * sp, rho * ct * cp],
            [st * sp, rho * ct * sp, rho * st * cp],
            [cp, 0.0, -rho * sp],
        ]
    )


# ------------------------------------------------------------- orientation: conversions


def rot_x(a: float) -> FloatArray:
    """Elementary rotation about x by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(a: float) -> FloatArray:
    """Elementary rotation about z by ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zxz_to_rotation(x_r: ArrayLike) -> FloatArray:
    r"""Z-X-Z Euler angles :math:`(\psi, \theta, \phi)` [rad] -> ``R`` (world <- body).

    .. math::

        R = R_z(\psi) R_x(\theta) R_z(\phi) = \begin{bmatrix}
        c_\psi c_\phi - s_\psi c_\theta s_\phi & -c_\psi s_\phi - s_\psi c_\theta c_\phi
            & s_\psi s_\theta \\
        s_\psi c_\phi + c_\psi c_\theta s_\phi & -s_\psi s_\phi + c_\psi c_\theta c_\phi
            & -c_\psi s_\theta \\
        s_\theta s_\phi & s_\theta c_\phi & c_\theta \end{bmatrix}
    """
    psi, th, ph = _vec(x_r, 3, "euler_zxz")
    return rot_z(psi) @ rot_x(th) @ rot_z(ph)


def rotation_to_euler_zxz(R: ArrayLike) -> FloatArray:
    r"""``R`` -> Z-X-Z Euler angles :math:`(\psi, \theta, \phi)` with :math:`\theta \in [0, \pi]`.

    :math:`\theta = \operatorname{atan2}(\sqrt{R_{13}^2 + R_{23}^2}, R_{33})`,
    :math:`\psi = \operatorname{atan2}(R_{13}, -R_{23})`,
    :math:`\phi = \operatorname{atan2}(R_{31}, R_{32})`.

    At the representation singularity :math:`\sin\theta = 0` (gimbal lock) only
    :math:`\psi \pm \phi` is defined; then :math:`\psi = 0` is returned and
    :math:`\phi` carries the whole rotation about z
    (:math:`\theta = 0`: :math:`\phi = \operatorname{atan2}(R_{21}, R_{11})`;
    :math:`\theta = \pi`: :math:`\phi = \operatorname{atan2}(-R_{12}, R_{11})`).
    """
    R = _rot(R, "euler_zxz")
    s_th = np.hypot(R[0, 2], R[1, 2])
    th = np.arctan2(s_th, R[2, 2])
    if s_th < GIMBAL_LOCK_TOL:
        if R[2, 2] > 0.0:
            return np.array([0.0, 0.0, np.arctan2(R[1, 0], R[0, 0])])
        return np.array([0.0, np.pi, np.arctan2(-R[0, 1], R[0, 0])])
    return np.array([np.arctan2(R[0, 2], -R[1, 2]), th, np.arctan2(R[2, 0], R[2, 1])])


def quaternion_to_rotation(x_r: ArrayLike, tol: float = MANIFOLD_TOL) -> FloatArray:
    r"""Unit quaternion :math:`\lambda = (\lambda_0, \lambda_1, \lambda_2, \lambda_3)`
    (scalar first) -> ``R`` (world <- body).

    .. math::

        R = (\lambda_0^2 - \lVert\lambda_v\rVert^2) I + 2 \lambda_v \lambda_v^T
            + 2 \lambda_0 \hat\lambda_v ,\qquad \lambda_v = (\lambda_1, \lambda_2, \lambda_3)

    Raises:
        ValueError: if :math:`|\lVert\lambda\rVert - 1| >` ``tol``.
    """
    lam = _unit_quaternion(x_r, tol)
    l0, lv = lam[0], lam[1:]
    return (l0**2 - lv @ lv) * np.eye(3) + 2.0 * np.outer(lv, lv) + 2.0 * l0 * skew(lv)


def rotation_to_quaternion(R: ArrayLike) -> FloatArray:
    r"""``R`` -> unit quaternion (scalar first) with :math:`\lambda_0 \ge 0`.

    Shepperd's method: pick the largest of :math:`4\lambda_0^2 = 1 + \operatorname{tr}R`
    and :math:`4\lambda_i^2 = 1 + 2R_{ii} - \operatorname{tr}R` for numerical
    stability, then e.g. :math:`\lambda_1 = (R_{32} - R_{23}) / (4\lambda_0)`.
    :math:`\lambda` and :math:`-\lambda` encode the same rotation; the sign is
    fixed by :math:`\lambda_0 \ge 0` (for :math:`\lambda_0 = 0` the first nonzero
    component is made positive).
    """
    R = _rot(R, "quaternion")
    tr = np.trace(R)
    d = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(d))
    if k == 0:
        l0 = 0.5 * np.sqrt(max(1.0 + tr, 0.0))
        f = 0.25 / l0
        lam = np.array([l0, f * (R[2, 1] - R[1, 2]), f * (R[0, 2] - R[2, 0]),
                        f * (R[1, 0] - R[0, 1])])
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        li = 0.5 * np.sqrt(max(1.0 + 2.0 * R[i, i] - tr, 0.0))
        f = 0.25 / li
        lam = np.empty(4)
        lam[0] = f * (R[m, j] - R[j, m])
        lam[1 + i] = li
        lam[1 + j] = f * (R[j, i] + R[i, j])
        lam[1 + m] = f * (R[m, i] + R[i, m])
    lam /= np.linalg.norm(lam)
    nz = np.flatnonzero(np.abs(lam) > 1e-15)
    if lam[nz[0]] < 0.0:
        lam = -lam
    return lam


def rotation_to_direction_cosines(R: ArrayLike) -> FloatArray:
    r"""``R`` -> direction cosines :math:`x_R = (r_1; r_2; r_3)`, the stacked columns
    of ``R`` (9-vector; :math:`r_i` is body axis i in world coordinates)."""
    return _rot(R, "direction_cosines").flatten(order="F")


def direction_cosines_to_rotation(x_r: ArrayLike, tol: float = MANIFOLD_TOL) -> FloatArray:
    r"""Direction cosines :math:`(r_1; r_2; r_3)` -> ``R = [r_1\ r_2\ r_3]``.

    Raises:
        ValueError: if :math:`\lVert R^T R - I \rVert_\infty >` ``tol`` or
        :math:`\det R < 0`.
    """
    return _orthonormal(x_r, tol)


# -------------------------------------------------------------- orientation: E matrices


def _unit_quaternion(x_r: ArrayLike, tol: float) -> FloatArray:
    lam = _vec(x_r, 4, "quaternion")
    n = float(np.linalg.norm(lam))
    if abs(n - 1.0) > tol:
        raise ValueError(f"quaternion: Euler parameters must have unit norm, got |lambda| = {n}")
    return lam


def _orthonormal(x_r: ArrayLike, tol: float) -> FloatArray:
    R = _vec(x_r, 9, "direction_cosines").reshape(3, 3, order="F")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > tol or np.linalg.det(R) < 0.0:
        raise ValueError(
            f"direction_cosines: columns must form a proper rotation (|R^T R - I| = {err:g}, "
            f"det = {np.linalg.det(R):g})"
        )
    return R


def E_euler_zxz(x_r: ArrayLike, tol: float = SINGULARITY_TOL) -> FloatArray:
    r"""Z-X-Z Euler :math:`E_R(\psi, \theta, \phi)` with
    :math:`(\dot\psi, \dot\theta, \dot\phi) = E_R\, \omega` (world-frame :math:`\omega`
    [rad/s] -> angle rates [rad/s]).  This is the lecture's closed form:

    .. math::

        E_R = \begin{bmatrix}
            -\sin\psi\cos\theta/\sin\theta & \cos\psi\cos\theta/\sin\theta & 1 \\
            \cos\psi & \sin\psi & 0 \\
            \sin\psi/\sin\theta & -\cos\psi/\sin\theta & 0
        \end{bmatrix}

    Raises:
        ValueError: at gimbal lock, :math:`|\sin\theta| <` ``tol``.
    """
    psi, th, _ = _vec(x_r, 3, "euler_zxz")
    st = np.sin(th)
    if abs(st) < tol:
        raise ValueError(f"euler_zxz: E_R is singular at sin(theta) = {st:g} (gimbal lock)")
    cp, sp, ct = np.cos(psi), np.sin(psi), np.cos(th)
    return np.array(
        [
            [-sp * ct / st, cp * ct / st, 1.0],
            [cp, sp, 0.0],
            [sp / st, -cp / st, 0.0],
        ]
    )


def E_inv_euler_zxz(x_r: ArrayLike) -> FloatArray:
    r"""Z-X-Z Euler :math:`E_R^{-1}`: :math:`\omega = \dot\psi\, z + \dot\theta\, x'
    + \dot\phi\, z''` (the three rotation axes in world coordinates).

    .. math::

        E_R^{-1} = \begin{bmatrix} 0 & \cos\psi & \sin\psi\sin\theta \\
                   0 & \sin\psi & -\cos\psi\sin\theta \\ 1 & 0 & \cos\theta \end{bmatrix}

    Finite everywhere; singular (first and third columns parallel) at
    :math:`\sin\theta = 0`.
    """
    psi, th, _ = _vec(x_r, 3, "euler_zxz")
    cp, sp, ct, st = np.cos(psi), np.sin(psi), np.cos(th), np.sin(th)
    return np.array([[0.0, cp, sp * st], [0.0, sp, -cp * st], [1.0, 0.0, ct]])


def E_quaternion(x_r: ArrayLike, tol: float = MANIFOLD_TOL) -> FloatArray:
    r"""Euler-parameter :math:`E_R(\lambda)` with :math:`\dot\lambda = E_R\, \omega`,
    world-frame :math:`\omega` [rad/s] (4 x 3).

    From :math:`\dot\lambda = \tfrac12 (0, \omega) \otimes \lambda`:
    :math:`\dot\lambda_0 = -\tfrac12 \lambda_v^T\omega`,
    :math:`\dot\lambda_v = \tfrac12 (\lambda_0 I - \hat\lambda_v)\,\omega`, i.e.

    .. math::

        E_R = \tfrac12 H(\lambda), \qquad H = \begin{bmatrix}
            -\lambda_1 & -\lambda_2 & -\lambda_3 \\
            \lambda_0 & \lambda_3 & -\lambda_2 \\
            -\lambda_3 & \lambda_0 & \lambda_1 \\
            \lambda_2 & -\lambda_1 & \lambda_0 \end{bmatrix}

    (With body-frame :math:`\omega` the signs of the :math:`\hat\lambda_v` block
    flip; that is *not* the convention here.)  No singularity.

    Raises:
        ValueError: if :math:`|\lVert\lambda\rVert - 1| >` ``tol``.
    """
    l0, l1, l2, l3 = _unit_quaternion(x_r, tol)
    return 0.5 * np.array(
        [[-l1, -l2, -l3], [l0, l3, -l2], [-l3, l0, l1], [l2, -l1, l0]]
    )


def E_inv_quaternion(x_r: ArrayLike, tol: float = MANIFOLD_TOL) -> FloatArray:
    r"""Euler-parameter left inverse :math:`E_R^{+} = 2 H^T = 4 E_R^T` (3 x 4), so
    :math:`\omega = 2 H^T \dot\lambda`.

    :math:`H^T H = \lVert\lambda\rVert^2 I_3`, hence :math:`E_R^{+} E_R = I_3` for a
    unit quaternion (the Moore-Penrose pseudo-inverse there).  :math:`E_R E_R^{+}
    = I_4 - \lambda\lambda^T` projects onto the tangent space of the unit sphere.

    Raises:
        ValueError: if :math:`|\lVert\lambda\rVert - 1| >` ``tol``.
    """
    return 4.0 * E_quaternion(x_r, tol).T


def E_direction_cosines(x_r: ArrayLike, tol: float = MANIFOLD_TOL) -> FloatArray:
    r"""Direction-cosine :math:`E_R` (9 x 3) with :math:`\dot x_R = E_R\,\omega`.

    Each column of ``R`` moves as :math:`\dot r_i = \omega \times r_i = -\hat r_i\, \omega`
    (world-frame :math:`\omega` [rad/s]), so

    .. math:: E_R = \begin{bmatrix} -\hat r_1 \\ -\hat r_2 \\ -\hat r_3 \end{bmatrix}

    No singularity.

    Raises:
        ValueError: if the columns are not a proper orthonormal frame within ``tol``.
    """
    R = _orthonormal(x_r, tol)
    return -np.vstack([skew(R[:, i]) for i in range(3)])


def E_inv_direction_cosines(x_r: ArrayLike, tol: float = MANIFOLD_TOL) -> FloatArray:
    r"""Direction-cosine left inverse (3 x 9):

    .. math:: E_R^{+} = \tfrac12 \begin{bmatrix} \hat r_1 & \hat r_2 & \hat r_3 \end{bmatrix}

    Since :math:`\sum_i \hat r_i^T \hat r_i = \sum_i (\lVert r_i\rVert^2 I - r_i r_i^T)
    = 3I - RR^T = 2I` for orthonormal ``R``, :math:`E_R^{+} E_R = -\tfrac12 \sum_i
    \hat r_i \hat r_i = I_3` (the pseudo-inverse, :math:`E_R^{+} = \tfrac12 E_R^T`).
    Applied to :math:`\delta x_R = x_R - x_{R,d}` it gives Khatib's angular error
    :math:`\delta\phi = E_R^{+}\delta x_R = -\tfrac12 \sum_i r_i \times r_{i,d}`.

    Raises:
        ValueError: if the columns are not a proper orthonormal frame within ``tol``.
    """
    R = _orthonormal(x_r, tol)
    return 0.5 * np.hstack([skew(R[:, i]) for i in range(3)])


# -------------------------------------------------------------------------- registry


@dataclass(frozen=True)
class Representation:
    r"""One task representation (position or orientation coordinates).

    Attributes:
        name: registry key, e.g. ``"spherical"`` or ``"quaternion"``.
        kind: ``"position"`` (native quantity: point ``p`` in world, 3-vector [m])
            or ``"orientation"`` (native quantity: ``R`` world <- body).
        dim: number of coordinates in ``x`` (3, 4 or 9).
        encode: native quantity -> coordinates ``x``.
        decode: coordinates ``x`` -> native quantity.
        E: ``x`` -> ``E(x)`` (dim x 3), :math:`\dot x = E(x)\,[v \text{ or } \omega]`.
        E_inv: ``x`` -> ``E^{-1}(x)`` or left inverse ``E^{+}(x)`` (3 x dim).
    """

    name: str
    kind: str
    dim: int
    encode: Callable[[ArrayLike], FloatArray]
    decode: Callable[[ArrayLike], FloatArray]
    E: Callable[[ArrayLike], FloatArray]
    E_inv: Callable[[ArrayLike], FloatArray]

    @property
    def redundant(self) -> bool:
        """True if ``dim > 3`` (``E_inv`` is a left inverse only)."""
        return self.dim > 3

    def from_position(self, p: ArrayLike) -> FloatArray:
        """Coordinates of the world-frame point ``p`` [m] (position representations)."""
        if self.kind != "position":
            raise ValueError(f"{self.name}: is an orientation representation, use from_rotation")
        return self.encode(p)

    def to_position(self, x: ArrayLike) -> FloatArray:
        """World-frame point [m] from coordinates ``x`` (position representations)."""
        if self.kind != "position":
            raise ValueError(f"{self.name}: is an orientation representation, use to_rotation")
        return self.decode(x)

    def from_rotation(self, R: ArrayLike) -> FloatArray:
        """Coordinates of the rotation ``R`` (world <- body) (orientation representations)."""
        if self.kind != "orientation":
            raise ValueError(f"{self.name}: is a position representation, use from_position")
        return self.encode(R)

    def to_rotation(self, x: ArrayLike) -> FloatArray:
        """Rotation ``R`` (world <- body) from coordinates ``x`` (orientation representations)."""
        if self.kind != "orientation":
            raise ValueError(f"{self.name}: is a position representation, use to_position")
        return self.decode(x)


def _identity3(p: ArrayLike) -> FloatArray:
    return _vec(p, 3, "cartesian").copy()


REPRESENTATIONS: dict[str, Representation] = {
    r.name: r
    for r in (
        Representation("cartesian", "position", 3, _identity3, _identity3,
                       E_cartesian, E_inv_cartesian),
        Representation("cylindrical", "position", 3, cartesian_to_cylindrical,
                       cylindrical_to_cartesian, E_cylindrical, E_inv_cylindrical),
        Representation("spherical", "position", 3, cartesian_to_spherical,
                       spherical_to_cartesian, E_spherical, E_inv_spherical),
        Representation("euler_zxz", "orientation", 3, rotation_to_euler_zxz,
                       euler_zxz_to_rotation, E_euler_zxz, E_inv_euler_zxz),
        Representation("quaternion", "orientation", 4, rotation_to_quaternion,
                       quaternion_to_rotation, E_quaternion, E_inv_quaternion),
        Representation("direction_cosines", "orientation", 9, rotation_to_direction_cosines,
                       direction_cosines_to_rotation, E_direction_cosines,
                       E_inv_direction_cosines),
    )
}
"""All representations by name."""

RepLike = str | Representation


def get_representation(rep: RepLike) -> Representation:
    """Look a representation up by name (instances are passed through).

    Raises:
        ValueError: for an unknown name (the message lists the known ones).
    """
    if isinstance(rep, Representation):
        return rep
    try:
        return REPRESENTATIONS[rep]
    except KeyError:
        raise ValueError(
            f"unknown representation {rep!r}; known: {sorted(REPRESENTATIONS)}"
        ) from None


def task_E(
    position: RepLike | None,
    x_p: ArrayLike | None,
    orientation: RepLike | None,
    x_r: ArrayLike | None,
) -> FloatArray:
    r"""Block-diagonal :math:`E(x) = \operatorname{diag}(E_P(x_P), E_R(x_R))`.

    Either part may be ``None`` (absent); then only the other block is returned.
    Shape is ``(dim_P + dim_R) x (3 + 3)`` for both parts, ``dim x 3`` for one.
    """
    blocks: list[FloatArray] = []
    if position is not None:
        rp = get_representation(position)
        if rp.kind != "position":
            raise ValueError(f"{rp.name}: not a position representation")
        blocks.append(rp.E(x_p))
    if orientation is not None:
        ro = get_representation(orientation)
        if ro.kind != "orientation":
            raise ValueError(f"{ro.name}: not an orientation representation")
        blocks.append(ro.E(x_r))
    if not blocks:
        raise ValueError("task_E: need a position and/or an orientation representation")
    rows = sum(b.shape[0] for b in blocks)
    out = np.zeros((rows, 3 * len(blocks)))
    r = 0
    for k, b in enumerate(blocks):
        out[r : r + b.shape[0], 3 * k : 3 * k + 3] = b
        r += b.shape[0]
    return out


def representation_jacobian(
    J0: ArrayLike,
    position: RepLike | None,
    x_p: ArrayLike | None,
    orientation: RepLike | None,
    x_r: ArrayLike | None,
) -> FloatArray:
    r"""Representation-specific Jacobian :math:`J_x = E(x)\, J_0`.

    ``J0`` is the basic Jacobian: 6 x n, rows :math:`[J_v; J_\omega]` (world
    frame) when both parts are given; 3 x n (:math:`J_v` or :math:`J_\omega`) when
    one part is ``None``.  Result: :math:`\dot x = J_x \dot q`, with
    ``dim_P + dim_R`` rows.

    Raises:
        ValueError: on a shape mismatch, or from ``E`` at a singular configuration.
    """
    J = np.asarray(J0, dtype=float)
    E = task_E(position, x_p, orientation, x_r)
    if J.ndim != 2 or J.shape[0] != E.shape[1]:
        raise ValueError(
            f"representation_jacobian: J0 must have {E.shape[1]} rows, got shape {J.shape}"
        )
    return E @ J
