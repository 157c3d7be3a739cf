"""The robot model: Pinocchio's rigid-body dynamics plus the actuator, limit and sensor metadata.

One MJCF file describes each robot: `wbc.mjcf.load_robot_model` reads it (Pinocchio for the
dynamics, MuJoCo's compiler once at load time for the actuators, limits and sensors). A URDF
(`RobotModel.from_urdf`) or a model built in code needs no MuJoCo: this module never imports it.

Conventions (design.md §6): SI units, world frame z up. The equation of motion is

    M(q) v̇ + h(q, v) = Sᵀ τ + J_cᵀ f,        h = C(q, v) v + g(q),

with S (n_a × n_v) selecting the actuated joints. Frame quantities come in two references:
``"world"`` (LOCAL_WORLD_ALIGNED: origin at the frame, axes of the world) and ``"local"``
(axes of the frame itself). Spatial vectors are ordered (linear; angular).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin

from wbc.errors import WbcError

Reference = Literal["world", "local"]
BaseKind = Literal["fixed", "planar", "free"]

_PIN_REFERENCE = {
    "world": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    "local": pin.ReferenceFrame.LOCAL,
}


#: MuJoCo's joint torque sensor type (``jointactuatorfrc``; ``jointactfrc`` in its compiled
#: model's type names)
JOINT_TORQUE_SENSOR_KINDS = ("jointactfrc", "jointactuatorfrc")


class ModelError(WbcError, ValueError):
    """The robot description is unusable: a missing file, joints that disagree, an unknown frame."""


@dataclass(frozen=True)
class Actuator:
    """One joint-space actuator: torque τ on velocity index ``v_index``, within ±``limit``."""

    name: str
    joint: str
    v_index: int
    tau_min: float
    tau_max: float


@dataclass(frozen=True)
class Sensor:
    """A sensor the MJCF declares: what a real robot's driver would also report."""

    name: str
    kind: str  # MuJoCo sensor type name, e.g. "force", "torque", "jointactuatorfrc"
    dim: int
    site: str | None  # the site it is attached to (force/torque sensors), else None


class RobotModel:
    """Rigid-body model of one robot with every dynamics term computed once per control step.

    Typical use::

        model = load_robot_model("robots/wam/wam.xml")  # wbc.mjcf
        model.update(q, v)
        M, h = model.M, model.h
        J = model.frame_jacobian("ee")          # 6 × n_v, world-aligned at the frame
        a0 = model.frame_drift("ee")            # J̇ v, 6-vector (classical acceleration)
    """

    def __init__(
        self,
        pin_model: pin.Model,
        actuators: list[Actuator],
        sensors: list[Sensor],
        q_min: np.ndarray,
        q_max: np.ndarray,
        v_max: np.ndarray,
        source: Path | None = None,
        keyframes: dict[str, np.ndarray] | None = None,
    ) -> None:
        self.pin_model = pin_model
        self._pin_data = pin_model.createData()
        self.source = source
        self.nq = pin_model.nq
        self.nv = pin_model.nv
        self.actuators = actuators
        self.sensors = {s.name: s for s in sensors}
        self.keyframes = dict(keyframes or {})
        self.joint_names: list[str] = list(pin_model.names)[1:]
        self.actuated = np.array([a.v_index for a in actuators], dtype=int)
        self.na = len(actuators)
        self.S = np.zeros((self.na, self.nv))
        self.S[np.arange(self.na), self.actuated] = 1.0
        self.tau_min = np.array([a.tau_min for a in actuators])
        self.tau_max = np.array([a.tau_max for a in actuators])
        self.q_min = np.asarray(q_min, dtype=float)
        self.q_max = np.asarray(q_max, dtype=float)
        self.v_max = np.asarray(v_max, dtype=float)
        self.base_kind: BaseKind = _base_kind(pin_model, set(self.actuated.tolist()))
        #: velocity indices without an actuator (the base rows of the equation of motion)
        self.unactuated = np.setdiff1d(np.arange(self.nv), self.actuated)
        #: the actuated velocity indices as a slice when they are contiguous (else the index
        #: array): ``x[model.actuated_rows]`` equals ``x[model.actuated]`` without a gather
        self.actuated_rows: slice | np.ndarray = contiguous_slice(self.actuated)
        self.mass = float(sum(inertia.mass for inertia in pin_model.inertias))
        #: the joints' friction the model knows, τ_f(v) = b ∘ v + τ_c ∘ sgn(v) (`friction_torque`;
        #: n_v each, zero unless identified: `with_parameters`) [N·m·s/rad, N·m]
        self.viscous_friction = np.zeros(self.nv)
        self.coulomb_friction = np.zeros(self.nv)
        #: the payloads carried (`set_payload`): (name, frame) → (joint, inertia in its frame)
        self._payloads: dict[tuple[str, str], tuple[int, pin.Inertia]] = {}
        self._own_inertias = [pin.Inertia(i) for i in pin_model.inertias]
        self._own_mass = self.mass
        self._frame_ids = {f.name: i for i, f in enumerate(pin_model.frames)}
        self._frame_parents = {f.name: int(f.parentJoint) for f in pin_model.frames}
        # strictly lower triangle: Pinocchio fills only the upper triangle of M and M⁻¹
        self._lower = np.tri(self.nv, k=-1, dtype=bool)
        # per-update memo of the frame Jacobians / velocities / drifts (read-only arrays)
        self._frame_cache: dict[tuple[str, int, str], np.ndarray] = {}
        self.q = pin.neutral(pin_model)
        self.v = np.zeros(self.nv)
        self._M = np.zeros((self.nv, self.nv))
        self._h = np.zeros(self.nv)
        self._g: np.ndarray | None = None
        self._minv: np.ndarray | None = None
        #: the terms are those of an earlier state than (q, v): computed on first use
        self._stale = True
        self.update(self.q, self.v)

    # ---------------------------------------------------------------- loading
    @classmethod
    def from_urdf(cls, path: str | Path, root: Literal["fixed", "free"] = "fixed",
                  package_dirs: list[str] | None = None) -> RobotModel:
        """Build from a URDF file through Pinocchio alone (no MuJoCo plant for it).

        Every joint below the root is an actuator with the URDF's ``effort`` limit (±∞ when
        absent or zero), position limits from ``<limit lower upper>`` for revolute and
        prismatic joints, velocity limits from ``velocity``. ``root="free"`` adds a
        free-flyer base (unactuated).
        """
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"{path}: robot file not found")
        try:
            if root == "free":
                pin_model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
            else:
                pin_model = pin.buildModelFromUrdf(str(path))
        except Exception as exc:
            raise ModelError(f"{path}: cannot load the URDF file: {exc}") from exc
        actuators = []
        first = 2 if root == "free" else 1
        for j in range(first, pin_model.njoints):
            joint = pin_model.joints[j]
            if joint.nv != 1:
                raise ModelError(f"{path}: joint {pin_model.names[j]!r} has {joint.nv} DOF; "
                                 "only one-DOF joints can be actuated")
            effort = float(pin_model.effortLimit[joint.idx_v])
            limit = effort if np.isfinite(effort) and effort > 0 else np.inf
            actuators.append(Actuator(name=pin_model.names[j], joint=pin_model.names[j],
                                      v_index=joint.idx_v, tau_min=-limit, tau_max=limit))
        q_min = np.where(np.abs(pin_model.lowerPositionLimit) < 1e10,
                         pin_model.lowerPositionLimit, -np.inf)
        q_max = np.where(np.abs(pin_model.upperPositionLimit) < 1e10,
                         pin_model.upperPositionLimit, np.inf)
        if root == "free":
            q_min[:7], q_max[:7] = -np.inf, np.inf
        v_max = np.where((pin_model.velocityLimit > 0) & (pin_model.velocityLimit < 1e10),
                         pin_model.velocityLimit, np.inf)
        if root == "free":
            v_max[:6] = np.inf
        return cls(pin_model, actuators, [], q_min, q_max, v_max, source=path)

    def copy(self, own_parameters: bool = False) -> RobotModel:
        """A second model of the same robot with its own Pinocchio data (e.g. for metrics).

        It shares this model's Pinocchio model (a payload set on either is on both) unless
        ``own_parameters``: then its inertias are its own from now on."""
        pin_model = self.pin_model.copy() if own_parameters else self.pin_model
        other = RobotModel(pin_model, self.actuators, list(self.sensors.values()),
                           self.q_min, self.q_max, self.v_max, self.source, self.keyframes)
        other.viscous_friction = self.viscous_friction.copy()
        other.coulomb_friction = self.coulomb_friction.copy()
        other._payloads = dict(self._payloads)  # the same inertias carry the same payloads
        other._own_inertias, other._own_mass = list(self._own_inertias), self._own_mass
        other.mass = self.mass
        return other

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """τ_f(v) = b ∘ v + τ_c ∘ sgn(v) [N·m]: the part of the joint torque the joints' friction
        takes at velocity v (sgn(0) = 0: at rest dry friction holds any torque up to τ_c, which
        the model cannot know)."""
        return self.viscous_friction * v + self.coulomb_friction * np.sign(v)

    @property
    def joint_torque_sensors(self) -> list[str]:
        """The names of the joint torque sensors (MuJoCo ``jointactuatorfrc``), in file order."""
        return [s.name for s in self.sensors.values()
                if s.kind.lower() in JOINT_TORQUE_SENSOR_KINDS]

    def inertia_beyond(self, frame: str) -> pin.Inertia:
        """The model's inertia of everything beyond ``frame`` (an MJCF site), in the frame's axes
        about its origin: the body the site is on, with the bodies welded to it and the
        payloads set on them (`set_payload`), as a wrist F/T sensor on that site sees them.
        Raises `ModelError` when a joint moves beyond it."""
        model = self.pin_model
        fid = self.frame_id(frame)
        body = model.frames[fid].parentFrame  # the site's body
        welded = model.frames[body].parentFrame  # its weld to the body before, if any
        site = model.frames[fid].placement
        joint = model.frames[fid].parentJoint
        if model.frames[welded].type != pin.FrameType.FIXED_JOINT:
            # the site is on a joint's own body: that joint's whole inertia
            if any(model.parents[j] == joint for j in range(1, model.njoints)):
                raise ModelError(f"frame {frame!r}: joints move beyond it")
            return site.actInv(model.inertias[joint])

        def beyond(index: int) -> bool:
            while index > 0 and index != welded:
                index = model.frames[index].parentFrame
            return index == welded

        total = pin.Inertia.Zero()
        for index, f in enumerate(model.frames):
            if not beyond(index):
                continue
            if f.type == pin.FrameType.JOINT:
                raise ModelError(f"frame {frame!r}: joint {f.name!r} moves beyond it")
            if f.type == pin.FrameType.FIXED_JOINT:
                total += site.actInv(f.placement.act(f.inertia))
        for (_, on_frame), (_, placed) in self._payloads.items():
            if beyond(self.frame_id(on_frame)):
                total += site.actInv(placed)
        return total

    def set_payload(self, frame: str, inertia: pin.Inertia | None, name: str = "payload") -> int:
        """Carry ``inertia`` (a rigid body in ``frame``'s axes, about its origin; None: nothing)
        at ``frame`` as the payload ``name``, in place of the one of that name there before
        (an identified payload and an online estimate of what it lacks are two names): the
        frame's joint carries its own body plus every payload set on its frames. Returns that
        joint's index (the compiled step copies its inertia,
        `wbc.compiled_step.CompiledStep.inertia_changed`). The terms follow at the next `update`."""
        model = self.pin_model
        joint = self.frame_parent_joint(frame)
        if inertia is not None and not np.all(np.isfinite(inertia.toDynamicParameters())):
            raise ModelError(f"set_payload({frame!r}): a non-finite inertia")
        if inertia is None:
            self._payloads.pop((name, frame), None)
        else:
            placed = model.frames[self.frame_id(frame)].placement.act(inertia)
            self._payloads[(name, frame)] = (joint, placed)
        total = pin.Inertia(self._own_inertias[joint])
        for on_joint, placed in self._payloads.values():
            if on_joint == joint:
                total += placed
        model.inertias[joint] = total
        self.mass = self._own_mass + sum(placed.mass for _, placed in self._payloads.values())
        self._stale = True
        return joint

    def with_parameters(self, bodies: dict[str, tuple[float, np.ndarray, np.ndarray]],
                        friction: dict[str, tuple[float, float]] | None = None) -> RobotModel:
        """A model of the same robot whose joints' bodies have other inertial parameters
        (e.g. identified ones, `wbc.identify`): joint name → (mass m [kg], centre of mass c [m],
        rotational inertia about c, 3 × 3 [kg·m²]), in the joint's frame; and ``friction``,
        joint name → (viscous b [N·m·s/rad], Coulomb τ_c [N·m]), both ≥ 0. The kinematics, the
        armature and the limits are this model's; joints not named keep theirs. Raises
        `ModelError` for an unknown joint or a physically impossible body (m ≤ 0, an inertia
        with a negative principal moment or breaking the triangle inequalities; ~0 is allowed,
        a slender rod's smallest moment)."""
        pin_model = self.pin_model.copy()
        for name, (mass, com, inertia) in bodies.items():
            if not pin_model.existJointName(name) or name == "universe":
                raise ModelError(f"no joint {name!r} in the model; it has: "
                                 f"{', '.join(list(pin_model.names)[1:])}")
            I = np.asarray(inertia, dtype=float)
            eig = np.linalg.eigvalsh(0.5 * (I + I.T)) if I.shape == (3, 3) else None
            tol = 1e-9 * abs(eig[2]) if eig is not None else 0.0  # a slender rod's ~0
            if not (mass > 0 and eig is not None and eig[0] >= -tol
                    and eig[0] + eig[1] >= eig[2] - tol):
                raise ModelError(f"joint {name!r}: a body needs mass > 0 and a positive "
                                 f"semidefinite 3 × 3 inertia meeting the triangle "
                                 f"inequalities, got mass {mass!r}, inertia eigenvalues {eig}")
            pin_model.inertias[pin_model.getJointId(name)] = pin.Inertia(
                float(mass), np.asarray(com, dtype=float), I)
        other = RobotModel(pin_model, self.actuators, list(self.sensors.values()),
                           self.q_min, self.q_max, self.v_max, self.source, self.keyframes)
        other.viscous_friction = self.viscous_friction.copy()
        other.coulomb_friction = self.coulomb_friction.copy()
        for name, (viscous, coulomb) in (friction or {}).items():
            if name not in other.joint_names:
                raise ModelError(f"no joint {name!r} in the model; it has: "
                                 f"{', '.join(other.joint_names)}")
            if not (viscous >= 0 and coulomb >= 0 and np.isfinite(viscous + coulomb)):
                raise ModelError(f"joint {name!r}: friction b, τ_c must be finite and >= 0, "
                                 f"got {viscous!r}, {coulomb!r}")
            j = other.pin_model.joints[other.pin_model.getJointId(name)].idx_v
            other.viscous_friction[j], other.coulomb_friction[j] = viscous, coulomb
        return other

    # ---------------------------------------------------------------- per-step update
    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Make (q, v) the model's state; the terms of one control step follow on first use.

        ``q`` and ``v`` are copied (a caller may reuse its buffers, e.g. MuJoCo's
        ``data.qpos``). The first accessor that needs a term after the update (M, h, a frame,
        the CoM, `pin_data`) runs one pass of Pinocchio's `computeAllTerms` (M, h, joint
        Jacobians, CoM and its Jacobian, and in ``data.a`` each joint's acceleration at v̇ = 0,
        from which the frames' drifts J̇ v come), then the CoM drift J̇_com v from those
        accelerations (no second pass). Afterwards the accessors are cheap lookups; the gravity
        vector `g` and `M_inv` are computed on first use after each update, and each frame's
        Jacobian, velocity and drift once per update (the accessors return the same read-only
        array until the next update). A step that reads only q and v (a joint-space task on the
        compiled path) pays for none of it.
        """
        self.q = np.array(q, dtype=float)
        self.v = np.array(v, dtype=float)
        self._stale = True
        self._g = None
        self._minv = None
        self._frame_cache.clear()

    def _compute_terms(self) -> None:
        """`update`'s deferred pass at (q, v)."""
        model, data = self.pin_model, self._pin_data
        pin.computeAllTerms(model, data, self.q, self.v)  # also data.a: J̇ v of every joint
        pin.centerOfMass(model, data, pin.ACCELERATION, True)  # from data.v, data.a: J̇_com v
        pin.updateFramePlacements(model, data)
        M = data.M
        self._M = np.where(self._lower, M.T, M)  # the upper triangle mirrored
        self._h = data.nle.copy()
        self._stale = False

    def _current(self) -> RobotModel:
        """The model with the terms of (q, v) computed."""
        if self._stale:
            self._compute_terms()
        return self

    @property
    def pin_data(self) -> pin.Data:
        """Pinocchio's data at (q, v), with every term of `update`."""
        return self._current()._pin_data

    @property
    def M(self) -> np.ndarray:
        """M(q), n_v × n_v, symmetric [kg, kg·m, kg·m²]."""
        return self._current()._M

    @property
    def h(self) -> np.ndarray:
        """h(q, v) = C(q, v) v + g(q) [N·m or N]."""
        return self._current()._h

    # ---------------------------------------------------------------- joint space
    @property
    def g(self) -> np.ndarray:
        """g(q): the generalised gravity torques, computed on first use after each `update`
        (alone: it does not need the other terms, which a later accessor computes afresh)."""
        if self._g is None:
            self._g = pin.computeGeneralizedGravity(self.pin_model, self._pin_data,
                                                    self.q).copy()
        return self._g

    @property
    def M_inv(self) -> np.ndarray:
        """M⁻¹, computed on first use after each `update` (Pinocchio's computeMinverse)."""
        if self._minv is None:
            Minv = pin.computeMinverse(self.pin_model, self.pin_data, self.q)
            self._minv = np.where(self._lower, Minv.T, Minv)
        return self._minv

    @property
    def coriolis(self) -> np.ndarray:
        """C(q, v) v = h − g: centrifugal and Coriolis joint torques [N·m or N]."""
        return self.h - self.g

    # ---------------------------------------------------------------- frames
    def has_frame(self, name: str) -> bool:
        return name in self._frame_ids

    def frame_id(self, name: str) -> int:
        try:
            return self._frame_ids[name]
        except KeyError:
            raise ModelError(
                f"{self.source}: no frame {name!r}; the model has: "
                f"{', '.join(sorted(n for n in self._frame_ids if n != 'universe'))}"
            ) from None

    def frame_names(self) -> list[str]:
        return [n for n in self._frame_ids if n != "universe"]

    def frame_parent_joint(self, name: str) -> int:
        """Index of the joint that carries the frame (Pinocchio's ``parentJoint``)."""
        try:
            return self._frame_parents[name]
        except KeyError:
            self.frame_id(name)  # raises the ModelError naming the known frames
            raise

    def frame_placement(self, name: str) -> pin.SE3:
        """ᵂT_frame: the frame's pose in the world."""
        return self.pin_data.oMf[self.frame_id(name)]

    def frame_position(self, name: str) -> np.ndarray:
        """Origin of the frame in the world [m]."""
        return self.pin_data.oMf[self.frame_id(name)].translation

    def frame_rotation(self, name: str) -> np.ndarray:
        """ᵂR_frame."""
        return self.pin_data.oMf[self.frame_id(name)].rotation

    def frame_velocity(self, name: str, reference: Reference = "world") -> np.ndarray:
        """Spatial velocity (v; ω) of the frame, 6-vector [m/s; rad/s], in ``reference`` axes.

        Computed once per `update`; the array is read-only (copy it to modify it).
        """
        key = (name, 0, reference)
        out = self._frame_cache.get(key)
        if out is None:
            out = pin.getFrameVelocity(self.pin_model, self.pin_data, self.frame_id(name),
                                       _PIN_REFERENCE[reference]).vector.copy()
            out.flags.writeable = False
            self._frame_cache[key] = out
        return out

    def frame_jacobian(self, name: str, reference: Reference = "world") -> np.ndarray:
        """J with (v; ω) = J q̇, 6 × n_v, in ``reference`` axes (origin at the frame).

        Computed once per `update`; the array is read-only (copy it to modify it).
        """
        key = (name, 1, reference)
        out = self._frame_cache.get(key)
        if out is None:
            out = pin.getFrameJacobian(self.pin_model, self.pin_data, self.frame_id(name),
                                       _PIN_REFERENCE[reference])
            out.flags.writeable = False
            self._frame_cache[key] = out
        return out

    def frame_drift(self, name: str, reference: Reference = "world") -> np.ndarray:
        """J̇ v: the frame's classical acceleration (a; α) when v̇ = 0, 6-vector [m/s²; rad/s²].

        With it, the frame's acceleration is (a; α) = J v̇ + J̇ v exactly; the linear part is
        the acceleration of the frame's origin point (it includes ω × v), not the spatial one.
        Computed once per `update`; the array is read-only (copy it to modify it).
        """
        key = (name, 2, reference)
        out = self._frame_cache.get(key)
        if out is None:
            out = pin.getFrameClassicalAcceleration(
                self.pin_model, self.pin_data, self.frame_id(name), _PIN_REFERENCE[reference]
            ).vector.copy()  # own the memory: it outlives the temporary Motion
            out.flags.writeable = False
            self._frame_cache[key] = out
        return out

    # ---------------------------------------------------------------- centre of mass
    @property
    def com(self) -> np.ndarray:
        """Centre of mass in the world [m]."""
        return self.pin_data.com[0]

    @property
    def com_velocity(self) -> np.ndarray:
        return self.pin_data.vcom[0]

    @property
    def com_jacobian(self) -> np.ndarray:
        """J_com, 3 × n_v, with ċ = J_com v."""
        return self.pin_data.Jcom

    @property
    def com_drift(self) -> np.ndarray:
        """J̇_com v: the CoM acceleration when v̇ = 0 [m/s²]."""
        return self.pin_data.acom[0]

    # ---------------------------------------------------------------- joints
    def joint_index(self, name: str) -> tuple[int, int]:
        """(q index, v index) of a one-DOF joint."""
        if not self.pin_model.existJointName(name):
            raise ModelError(
                f"{self.source}: no joint {name!r}; the model has: {', '.join(self.joint_names)}"
            )
        joint = self.pin_model.joints[self.pin_model.getJointId(name)]
        return joint.idx_q, joint.idx_v

    def actuated_names(self) -> list[str]:
        return [a.joint for a in self.actuators]

    def keyframe(self, name: str) -> np.ndarray:
        try:
            return self.keyframes[name].copy()
        except KeyError:
            raise ModelError(
                f"{self.source}: no keyframe {name!r}; the model has: "
                f"{', '.join(self.keyframes) or 'none'}"
            ) from None

    def neutral(self) -> np.ndarray:
        return pin.neutral(self.pin_model)


def _base_kind(model: pin.Model, actuated_v: set[int]) -> BaseKind:
    """fixed: every joint actuated; free: a free-flyer root; planar: x/z/pitch root joints."""
    if model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer":
        return "free"
    unactuated = [i for i in range(model.nv) if i not in actuated_v]
    if not unactuated:
        return "fixed"
    if unactuated == [0, 1, 2]:
        return "planar"
    raise ModelError(
        f"unactuated velocity indices {unactuated}: wbc supports a fixed base, a planar "
        "x/z/pitch base (the first three joints) or a free-flyer root"
    )


def contiguous_slice(indices: np.ndarray) -> slice | np.ndarray:
    """``slice(a, b)`` when ``indices`` is a, a + 1, …, b − 1 (non-empty), else ``indices``.

    ``x[contiguous_slice(i)]`` equals ``x[i]`` (as a view instead of a gathered copy).
    """
    if indices.size and np.array_equal(indices, np.arange(indices[0], indices[0] + indices.size)):
        return slice(int(indices[0]), int(indices[0]) + indices.size)
    return indices
