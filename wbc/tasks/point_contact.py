"""Point contact: a site held on the environment by a force that is a QP variable.

A `PointContactTask` owns a `Contact` (site ``frame``, friction μ, normal n = world z,
normal-force bounds) and contributes, at its level (normally 0, i.e. hard):

1. **contact acceleration** (equality, world axes, the linear rows of the site Jacobian)

       J_c v̇ + J̇_c v = −K_c J_c v        [m/s²]

   J̇_c v is the classical acceleration of the site at v̇ = 0 (`RobotModel.frame_drift`); the
   right-hand side damps any residual sliding velocity with rate K_c [1/s] (drift correction).
   Rows of J_c that are identically zero (the y row of a planar robot) are dropped: they
   read 0 = 0 (harmless for the lstsq of the hierarchical QP, but a zero row is a degenerate
   equality for a QP solver), and the force component along that axis, which does no work
   and would be undetermined, is pinned to 0 instead (see `zero_axes`).

2. **unilateral normal force and linearised friction cone** (inequalities on f, world axes)

       fz_min ≤ nᵀ f ≤ fz_max,
       −μ' nᵀ f ≤ t_iᵀ f ≤ μ' nᵀ f,   i = 1, 2      (4 pyramid faces, t_i ⟂ n)

   with μ' = μ (outer pyramid; exact in the plane, where f_y = 0) or μ/√2 when
   ``inscribed`` (inside the circular cone in 3-D). Units: N.

3. **release ramp**: `release(t0, duration)` lowers the bound linearly,
   fz_max(t) = fz_max · (1 − (t − t0)/duration), fz_min(t) = min(fz_min, fz_max(t)), down to 0
   at t0 + duration; from then on the contact is **inactive**: its acceleration rows are
   dropped and its force is pinned, f = 0. `make_contact(t)` re-enables it with the mirror
   ramp: its acceleration rows at once (the foot is held where it touched down), and both
   bounds growing from 0, fz_max(t) = fz_max · s, fz_min(t) = min(fz_min · s, fz_max(t)),
   s = (t − t_c)/duration, so that the load moves onto the new contact gradually (and a foot
   that does not press yet is not asked to).
   The ramps bound the torque jump at either switch: the force a contact may gain or lose in
   one control period is at most fz_max · dt / duration, which is ‖J_cᵀ‖ · fz_max · dt /
   duration in joint torque (≈ 0.4 N·m for 150 N, 1 ms, 0.3 s and a 0.8 m leg), plus
   whatever the change of the active constraint set itself causes (the foot's acceleration
   rows replacing a swing task at touchdown: zero when the foot lands at rest).
   From YAML: ``release_at`` / ``release_duration`` / ``contact_at`` [s].

Formulations: both QPs express all of this (forces are variables). The analytic OSC has no
force variables and no inequalities: it cannot impose a contact, a unilateral force, or a
friction cone, and refuses a stack with contacts (its `solve` reports the failure), so a
biped in contact must run with ``weighted`` or ``hierarchical``.
"""

from __future__ import annotations

import numpy as np

from wbc.model import RobotModel
from wbc.tasks.base import Contact, LinearTerm, Task, TaskContext, register_task

#: a Jacobian row with a norm below this counts as identically zero (planar y row)
ZERO_ROW_TOLERANCE = 1e-12


def _zero_rows(J: np.ndarray) -> np.ndarray:
    """Rows of J that are identically zero (norm ≤ `ZERO_ROW_TOLERANCE`)."""
    return np.linalg.norm(J, axis=1) <= ZERO_ROW_TOLERANCE


def _cached_zero_rows(cache: dict | None, frame: str, J: np.ndarray) -> np.ndarray:
    """`_zero_rows` of a site's J_c, once per step (``cache``: the step's shared cache)."""
    if cache is None:
        return _zero_rows(J)
    key = ("contact_zero_rows", frame)
    zero = cache.get(key)
    if zero is None:
        zero = cache[key] = _zero_rows(J)
    return zero


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors t1, t2 with (t1, t2, n) right-handed and orthonormal."""
    n = normal / np.linalg.norm(normal)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = ref - n * (n @ ref)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def friction_rows(contact: Contact, inscribed: bool = False) -> tuple[np.ndarray, np.ndarray,
                                                                      np.ndarray]:
    """(D, l, u) of the cone rows on f (3 columns): normal bound, then 4 pyramid faces.

    Row 0: nᵀ f ∈ [fz_min, fz_max]; rows 1..4: (±t_i − μ' n)ᵀ f ≤ 0.
    """
    n = contact.normal / np.linalg.norm(contact.normal)
    t1, t2 = tangent_basis(n)
    mu = contact.friction / np.sqrt(2.0) if inscribed else contact.friction
    D = np.vstack([n, t1 - mu * n, -t1 - mu * n, t2 - mu * n, -t2 - mu * n])
    lower = np.concatenate([[contact.fz_min], np.full(4, -np.inf)])
    upper = np.concatenate([[contact.fz_max], np.zeros(4)])
    return D, lower, upper


def friction_rows_bounds(contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    """The (l, u) of `friction_rows` alone (they change with the release ramp)."""
    return (np.array([contact.fz_min, -np.inf, -np.inf, -np.inf, -np.inf]),
            np.array([contact.fz_max, 0.0, 0.0, 0.0, 0.0]))


@register_task("point_contact")
class PointContactTask(Task):
    """A point contact of site ``frame`` (see the module docstring for its terms)."""

    is_constraint = True

    def __init__(self, name: str, frame: str, friction: float = 1.0, fz_min: float = 0.0,
                 fz_max: float = 1e4, kc: float = 10.0, inscribed: bool = False,
                 release_at: float | None = None, release_duration: float = 0.2,
                 contact_at: float | None = None, level: int = 0,
                 weight: float | None = None) -> None:
        super().__init__(name, level, weight)
        if not friction > 0 or not np.isfinite(friction):
            raise ValueError(f"{name}.friction: expected a number > 0, got {friction}")
        if not 0.0 <= fz_min <= fz_max:
            raise ValueError(f"{name}: expected 0 <= fz_min <= fz_max, got {fz_min}, {fz_max}")
        if kc < 0 or release_duration <= 0:
            raise ValueError(f"{name}: kc must be >= 0 and release_duration > 0")
        if release_at is not None and contact_at is not None and contact_at <= release_at:
            raise ValueError(f"{name}: contact_at ({contact_at}) must come after release_at "
                             f"({release_at})")
        self.frame = frame
        self.contact = Contact(name=name, frame=frame, friction=float(friction),
                               fz_min=float(fz_min), fz_max=float(fz_max), kc=float(kc))
        self.fz_min_nominal, self.fz_max_nominal = float(fz_min), float(fz_max)
        self.inscribed = bool(inscribed)
        self._release: tuple[float, float] | None = None
        self._made_at: float | None = None
        self._cone_key: tuple | None = None
        self._cone_A: np.ndarray | None = None
        self._cone_bounds: tuple | None = None
        self.release_at, self.release_duration, self.contact_at = (
            release_at, float(release_duration), contact_at)
        self._scheduled_release_done = False
        self._scheduled_contact_done = False

    @property
    def kc(self) -> float:
        """K_c [1/s] of the acceleration rows (the contact's, `Contact.kc`)."""
        return self.contact.kc

    def initialize(self, model: RobotModel, q0: np.ndarray) -> None:
        model.frame_id(self.frame)
        self.make_contact()
        self._scheduled_release_done = self._scheduled_contact_done = False

    # ------------------------------------------------------------------ switching
    def release(self, t0: float, duration: float) -> None:
        """Ramp fz_max to 0 over [t0, t0 + duration], then deactivate the contact."""
        if duration <= 0:
            raise ValueError("release duration must be > 0")
        self._release = (float(t0), float(duration))

    def make_contact(self, t: float | None = None) -> None:
        """(Re-)activate the contact; with a time t (touchdown), both normal-force bounds
        ramp from 0 to their nominal values over ``release_duration``.

        Without t the nominal bounds apply at once (the initial double support). At touchdown
        the foot may not press yet, and the load it takes over should grow gradually: see the
        module docstring for the torque-jump bound this gives.
        """
        self._release = None
        self.contact.active = True
        self.contact.fz_min, self.contact.fz_max = self.fz_min_nominal, self.fz_max_nominal
        self._made_at = t
        if t is not None:
            self.contact.fz_min = self.contact.fz_max = 0.0

    @property
    def releasing(self) -> bool:
        return self._release is not None and self.contact.active

    def update_state(self, t: float) -> None:
        """Apply the YAML schedule and the release ramp at time t."""
        if (self.release_at is not None and not self._scheduled_release_done
                and t >= self.release_at - 1e-12):
            self._scheduled_release_done = True
            self.release(self.release_at, self.release_duration)
        if (self.contact_at is not None and not self._scheduled_contact_done
                and t >= self.contact_at - 1e-12):
            self._scheduled_contact_done = True
            self.make_contact(self.contact_at)
        if self._release is None:
            if self._made_at is not None:
                s = float(np.clip((t - self._made_at) / self.release_duration, 0.0, 1.0))
                self.contact.fz_max = self.fz_max_nominal * s
                self.contact.fz_min = min(self.fz_min_nominal * s, self.contact.fz_max)
                if s >= 1.0:
                    self._made_at = None  # ramp done: nominal bounds from now on
            return
        t0, duration = self._release
        s = (t - t0) / duration
        if s >= 1.0 - 1e-12:
            self.contact.active = False
            self.contact.fz_min = self.contact.fz_max = 0.0
        elif s > 0.0:
            self.contact.fz_max = self.fz_max_nominal * (1.0 - s)
            self.contact.fz_min = min(self.fz_min_nominal, self.contact.fz_max)

    # ------------------------------------------------------------------ terms
    def zero_axes(self, model: RobotModel) -> np.ndarray:
        """World axes (of x, y, z) along which the site cannot move: J_c row ≡ 0."""
        return _zero_rows(model.frame_jacobian(self.frame)[:3])

    def acceleration_term(self, ctx: TaskContext) -> LinearTerm:
        """J_c v̇ = −J̇_c v − K_c J_c v on the movable axes; f_axis = 0 on the others."""
        model, layout = ctx.model, ctx.layout
        fcols = layout.force(self.contact.name)
        if not self.contact.active:
            A = layout.zeros(3)
            A[:, fcols] = np.eye(3)
            return LinearTerm.eq(A, np.zeros(3))
        J = model.frame_jacobian(self.frame)[:3]
        zero = _cached_zero_rows(ctx.cache, self.frame, J)
        A = layout.zeros(3)
        b = np.zeros(3)
        if not zero.any():  # a 3-D contact: every axis movable
            A[:, layout.dv] = J
            b[:] = self.consistent_rhs(model, layout, ctx.cache)
            return LinearTerm.eq(A, b)
        keep = ~zero
        k = int(keep.sum())
        A[:k, layout.dv] = J[keep]
        b[:k] = self.consistent_rhs(model, layout, ctx.cache)
        for i, axis in enumerate(np.flatnonzero(zero)):
            A[k + i, fcols.start + axis] = 1.0
        return LinearTerm.eq(A, b)

    def desired_acceleration(self, model: RobotModel) -> np.ndarray:
        """−J̇_c v − K_c J_c v on the movable axes (world) [m/s²]."""
        J = model.frame_jacobian(self.frame)[:3]
        drift = model.frame_drift(self.frame)[:3]
        return (-drift - self.kc * (J @ model.v))[~self.zero_axes(model)]

    def consistent_rhs(self, model: RobotModel, layout, cache: dict | None = None) -> np.ndarray:
        """This contact's rows of b projected onto range(J_g), g = active contacts on its body.

        Several point contacts on one rigid body (heel and toe of a foot) over-constrain it:
        with the foot flat, the heel's and toe's x rows of J are equal while their drifts
        differ by ω² r (r the heel-toe vector), so the desired accelerations are inconsistent
        whenever the foot rotates. Projecting the stacked b_g onto range(J_g) (through the SVD
        J_g = U Σ Vᵀ, b_g ← U_r U_rᵀ b_g) gives the least-squares closest consistent
        accelerations; for a single contact on its body this is b itself (J has full row
        rank).
        """
        parent = model.frame_parent_joint(self.frame)
        cache_key = ("contact_group_rhs", parent)
        if cache is not None and cache_key in cache:
            return cache[cache_key][self.contact.name]
        group = [c for c in layout.contacts if c.active and
                 model.frame_parent_joint(c.frame) == parent]
        J_rows, b_rows, spans = [], [], {}
        start = 0
        for c in group:
            task_J = model.frame_jacobian(c.frame)[:3]
            zero = _cached_zero_rows(cache, c.frame, task_J)
            drift = model.frame_drift(c.frame)[:3]
            rhs = -drift - c.kc * (task_J @ model.v)  # each contact's own K_c
            if zero.any():
                task_J, rhs = task_J[~zero], rhs[~zero]
            spans[c.name] = slice(start, start + rhs.shape[0])
            start += rhs.shape[0]
            J_rows.append(task_J)
            b_rows.append(rhs)
        if len(group) == 1:  # nothing to project (and no copy to make)
            projected = {group[0].name: b_rows[0]}
            if cache is not None:
                cache[cache_key] = projected
            return projected[self.contact.name]
        Jg, bg = np.vstack(J_rows), np.concatenate(b_rows)
        if len(group) > 1:
            U, sv, _ = np.linalg.svd(Jg, full_matrices=False)
            rank = int(np.sum(sv > 1e-9 * max(sv[0], 1.0)))
            Ur = U[:, :rank]
            bg = Ur @ (Ur.T @ bg)
        projected = {name: bg[span] for name, span in spans.items()}
        if cache is not None:  # the siblings of this step reuse it
            cache[cache_key] = projected
        return projected[self.contact.name]

    def cone_term(self, ctx: TaskContext) -> LinearTerm:
        layout, contact = ctx.layout, self.contact
        normal = contact.normal
        key = (layout.n, contact.friction, self.inscribed, float(normal[0]), float(normal[1]),
               float(normal[2]))
        if self._cone_key != key:  # the rows are constant: only the normal bounds ramp
            D, _, _ = friction_rows(contact, self.inscribed)
            self._cone_A = layout.zeros(D.shape[0])
            self._cone_A[:, layout.force(contact.name)] = D
            self._cone_key = key
        bounds = (contact.fz_min, contact.fz_max)
        if self._cone_bounds is None or self._cone_bounds[0] != bounds:
            # new arrays whenever the bounds change (a term handed out is never modified)
            lower, upper = friction_rows_bounds(contact)
            lower.flags.writeable = upper.flags.writeable = False
            self._cone_bounds = (bounds, lower, upper)
        _, lower, upper = self._cone_bounds
        return LinearTerm.ineq(self._cone_A, lower, upper)

    def begin_step(self, ctx: TaskContext) -> None:
        # before any task computes: the heel/toe projection reads its sibling's activity
        self.update_state(ctx.t)

    def compute(self, ctx: TaskContext) -> LinearTerm:
        """The equality part (see `compute_terms` for all of it)."""
        return self.acceleration_term(ctx)

    def compute_terms(self, ctx: TaskContext) -> list[LinearTerm]:
        terms = [self.acceleration_term(ctx)]
        if self.contact.active:
            terms.append(self.cone_term(ctx))
        return terms
