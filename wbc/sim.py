"""The simulated plant: MuJoCo steps the robot; the controller sees only what a robot reports.

The controller runs at its own rate and the torque is held between its updates (zero-order
hold over ``substeps`` MuJoCo steps). What the controller may read: joint positions and
velocities (encoders; for the planar biped the base coordinates stand for a state estimator's
output) and the sensors declared in the MJCF (`Plant.sensor`). MuJoCo's contact forces and body
poses are read only by the metrics (`Plant.truth_*`).

Everything that differs between the plant and the controller's model lives here and changes only
the plant: disturbances (a wrench on a body over a time window), an unmodelled payload on a
body, scaled link masses, joint viscous damping and dry friction, encoder noise and measurement
delay, the imperfections of the F/T and joint-torque sensors (`wbc.sensor_model`: bandwidth,
bias, drift, noise, delay; ``sensors``), and the faults of `wbc.faults` (encoder dropouts and
spikes, stale or NaN sensors, weak or saturating actuators: `Plant.faults`, applied to what the
plant reports and what it is sent).

Joint friction (``joint_damping`` b [N·m·s/rad], ``joint_friction`` τ_c [N·m], each a scalar for
every actuated joint or one value per actuated joint in the actuators' order) is added to what
the MJCF declares; per joint the plant then feels

    τ_f = −b q̇ − τ_c sgn(q̇)      (MuJoCo: viscous ``damping``; Coulomb ``frictionloss``),

which the controller's model (Pinocchio, no friction) does not know. MuJoCo's dry friction is a
constraint whose force is bounded by τ_c, so it also holds a joint at rest under a torque below
τ_c (stiction), but a *soft* one: of such a torque it cancels only the impedance d (0.9 by
default) and the rest makes the joint creep (on the WAM's J7, 0.8 N·m against τ_c = 1.2 N·m
turns it by 0.4 rad in 0.2 s). Where the plant adds friction it sets d = 0.99
(``solimp_friction``): 1 % of such a torque is left to make the joint creep.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from wbc.errors import WbcError
from wbc.faults import FaultSet
from wbc.model import RobotModel
from wbc.sensor_model import SensorChannel, SensorModel, SensorModelError


@dataclass(frozen=True)
class Disturbance:
    """A wrench (force [N], torque [N·m], world axes, at the body's CoM) over [start, start+dur)."""

    body: str
    start: float
    duration: float
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + self.duration


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the encoder noise: positions [rad or m], velocities [per s]."""

    q: float = 0.0
    v: float = 0.0


@dataclass(frozen=True)
class Payload:
    """A point-like mass [kg] rigidly attached to ``body`` at ``offset`` [m, body axes]."""

    body: str
    mass: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


#: impedance d of the dry-friction constraint on joints whose friction the plant adds
FRICTION_IMPEDANCE = 0.99


class PlantError(WbcError, ValueError):
    pass


def _per_joint(value: float | Sequence[float], joints: list[str], key: str) -> np.ndarray:
    """A scalar or one value per actuated joint, as a vector of finite values ≥ 0."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(len(joints), float(arr))
    if arr.shape != (len(joints),):
        raise PlantError(f"{key}: expected a number or one number per actuated joint "
                         f"({len(joints)}: {', '.join(joints)}), got {len(arr)}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise PlantError(f"{key}: values must be finite and >= 0, got {value!r}")
    return arr


class Plant:
    """A MuJoCo model of the robot in its scene, with the model mismatch applied."""

    def __init__(self, scene: str | Path, robot: RobotModel, payload: Payload | None = None,
                 mass_scale: float = 1.0, timestep: float | None = None,
                 noise: SensorNoise | None = None, delay_steps: int = 0,
                 joint_damping: float | Sequence[float] = 0.0,
                 joint_friction: float | Sequence[float] = 0.0, seed: int = 0,
                 sensors: dict[str, SensorModel] | None = None) -> None:
        spec = mujoco.MjSpec.from_file(str(scene))
        bodies = {b.name: b for b in spec.bodies}
        actuated = robot.actuated_names()
        damping_added = _per_joint(joint_damping, actuated, "joint_damping")
        friction_added = _per_joint(joint_friction, actuated, "joint_friction")
        if damping_added.any() or friction_added.any():
            index = {name: i for i, name in enumerate(actuated)}
            for joint in spec.joints:
                if joint.name in index:  # added to what the MJCF declares
                    i = index[joint.name]
                    damping = np.array(joint.damping, dtype=float)
                    damping.flat[0] += damping_added[i]  # MuJoCo 4: the first entry is viscous
                    joint.damping = damping
                    joint.frictionloss = joint.frictionloss + friction_added[i]
                    if friction_added[i] > 0:
                        solimp = np.array(joint.solimp_friction, dtype=float)
                        solimp[:2] = FRICTION_IMPEDANCE  # d0 = d_width: constant impedance
                        joint.solimp_friction = solimp
        if mass_scale != 1.0:
            for b in spec.bodies:
                if b.name != "world" and b.mass > 0:
                    b.mass *= mass_scale
                    b.inertia = [x * mass_scale for x in b.inertia]
                    b.fullinertia = [x * mass_scale for x in b.fullinertia]
        if payload is not None and payload.mass > 0:
            if payload.body not in bodies:
                raise PlantError(f"payload body {payload.body!r} is not in {scene}")
            child = bodies[payload.body].add_body(name="wbc_payload", pos=list(payload.offset))
            child.mass = payload.mass
            # the centre of mass at the body's origin: left unset, MuJoCo's spec puts it at
            # ``pos`` again, i.e. at twice the offset from the parent
            child.ipos = [0.0, 0.0, 0.0]
            child.iquat = [1.0, 0.0, 0.0, 0.0]
            child.inertia = [1e-6, 1e-6, 1e-6]
            child.explicitinertial = True
        self.model = spec.compile()
        if timestep is not None:
            self.model.opt.timestep = timestep
        self.data = mujoco.MjData(self.model)
        self.robot = robot
        self._check_joints(scene)
        self._actuator_ids = np.array([self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, a.name)
                                       for a in robot.actuators])
        self._gear = self.model.actuator_gear[self._actuator_ids, 0].copy()
        self._body_ids: dict[str, int] = {}
        self.disturbances: list[Disturbance] = []
        self.noise = noise
        self.delay_steps = int(delay_steps)
        self._rng = np.random.default_rng(seed)
        self._history: list[tuple[np.ndarray, np.ndarray]] = []
        #: the faults of the run (`wbc.faults`); set by the scenario
        self.faults = FaultSet()
        self._encoder_index = {name: robot.joint_index(name) for name in robot.joint_names
                               if robot.pin_model.joints[robot.pin_model.getJointId(name)].nq
                               == 1}
        self._actuator_index = {name: i for i, name in enumerate(robot.actuated_names())}
        self._last_readings: dict[str, np.ndarray] = {}
        #: what each MJCF sensor named here does to its true value (`wbc.sensor_model`)
        self.sensor_models = dict(sensors or {})
        self._seed = seed
        self._reset_sensor_channels()
        #: (q, v) as the last `joint_state` reported them (what the controller read)
        self.reported_joint_state: tuple[np.ndarray, np.ndarray] | None = None

    def _id(self, kind, name: str) -> int:
        i = mujoco.mj_name2id(self.model, kind, name)
        if i < 0:
            raise PlantError(f"the plant has no {kind.name.removeprefix('mjOBJ_').lower()} "
                             f"{name!r}")
        return i

    def _check_joints(self, scene) -> None:
        names = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)
                 for j in range(self.model.njnt)]
        if names[:len(self.robot.joint_names)] != self.robot.joint_names or \
                self.model.nq != self.robot.nq:
            raise PlantError(f"{scene}: the plant's joints {names} do not match the "
                             f"controller model's {self.robot.joint_names}")

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def body_id(self, name: str) -> int:
        if name not in self._body_ids:
            self._body_ids[name] = self._id(mujoco.mjtObj.mjOBJ_BODY, name)
        return self._body_ids[name]

    def site_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_SITE, name)

    def _reset_sensor_channels(self) -> None:
        # a noise stream of their own: adding a sensor model leaves the encoders' noise as it was
        self._reported_t, self._reported = math.nan, {}  # the readings made at that time
        rng = np.random.default_rng([self._seed, 1])
        self._channels: dict[str, SensorChannel] = {}
        for name, sensor_model in self.sensor_models.items():
            try:
                self._channels[name] = SensorChannel(sensor_model, self.sensor(name).size, rng)
            except SensorModelError as exc:
                raise PlantError(f"sensors.{name}.{exc}") from None

    def reset(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        self._history.clear()
        self._reset_sensor_channels()
        self.reported_joint_state = None
        self.faults.reset()
        self._last_readings.clear()
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if v is None else v
        mujoco.mj_forward(self.model, self.data)

    # ------------------------------------------------------------------ what a robot reports
    def joint_state(self, t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(q, v): the encoders' positions and velocities, in the controller's joint order.

        With ``noise``, zero-mean Gaussian noise of the given standard deviations is added
        (seeded, so runs repeat); with ``delay_steps`` d, the reading is the one taken d calls
        earlier (a measurement delay of d control periods; the first reading is held until the
        buffer fills); then the encoder faults active at loop time ``t`` (default: the
        simulation time) are applied.
        """
        q, v = self._encoder_readings()
        if self.faults:
            t = self.data.time if t is None else t
            q, v = self.faults.encoders(t, q.copy(), v.copy(), self._encoder_index)
        self.reported_joint_state = (q.copy(), v.copy())
        return q, v

    def _encoder_readings(self) -> tuple[np.ndarray, np.ndarray]:
        q, v = self.data.qpos.copy(), self.data.qvel.copy()
        if self.noise is not None:
            q += self._rng.normal(0.0, self.noise.q, q.size)
            v += self._rng.normal(0.0, self.noise.v, v.size)
        if self.delay_steps:
            self._history.append((q, v))
            if len(self._history) > self.delay_steps + 1:
                self._history.pop(0)
            return self._history[0]
        return q, v

    def true_joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) of the simulation itself, without noise or delay (for metrics only)."""
        return self.data.qpos.copy(), self.data.qvel.copy()

    def sensor(self, name: str) -> np.ndarray:
        """The current value of a sensor declared in the MJCF, as MuJoCo computes it (the
        true value: metrics only; the controller gets `sensor_readings`)."""
        sid = self._id(mujoco.mjtObj.mjOBJ_SENSOR, name)
        adr, dim = self.model.sensor_adr[sid], self.model.sensor_dim[sid]
        return self.data.sensordata[adr:adr + dim].copy()

    def sensor_readings(self, names: list[str], t: float | None = None
                        ) -> dict[str, np.ndarray]:
        """The readings of the named sensors as the controller gets them, at loop time ``t``
        (default: the simulation time): through the sensor's model (`sensor_models`), then
        with the sensor faults active at t applied. Call it once per control step."""
        t = self.data.time if t is None else t
        if t != self._reported_t:
            self._reported_t, self._reported = t, {}
        for name in names:  # each made once per t: a metric asking again gets the same reading
            if name in self._reported:
                continue
            channel = self._channels.get(name)
            value = self.sensor(name) if channel is None else channel.read(t, self.sensor(name))
            if self.faults:
                value = self.faults.sensor(t, name, value, self._last_readings.get(name))
                self._last_readings[name] = value
            self._reported[name] = value
        return {name: self._reported[name].copy() for name in names}

    # ------------------------------------------------------------------ actuation and time
    def apply_torques(self, tau: np.ndarray, t: float | None = None) -> None:
        """Send joint torques (controller order); MuJoCo clamps them to the actuator ranges.
        The actuator faults active at loop time ``t`` (default: the simulation time) change
        what the actuators deliver."""
        if self.faults:
            tau = self.faults.actuators(self.data.time if t is None else t,
                                        np.asarray(tau, float), self._actuator_index)
        self.data.ctrl[self._actuator_ids] = tau / self._gear

    def step(self, substeps: int = 1) -> None:
        for _ in range(substeps):
            self._apply_disturbances(self.data.time)
            mujoco.mj_step(self.model, self.data)

    def _apply_disturbances(self, t: float) -> None:
        if not self.disturbances:
            return
        self.data.xfrc_applied[:] = 0.0
        for d in self.disturbances:
            if d.active(t):
                self.data.xfrc_applied[self.body_id(d.body), :3] += d.force
                self.data.xfrc_applied[self.body_id(d.body), 3:] += d.torque

    # ------------------------------------------------------------------ truth, for metrics
    def truth_site_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        sid = self._id(mujoco.mjtObj.mjOBJ_SITE, name)
        return self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3).copy()

    def truth_com(self) -> np.ndarray:
        """Centre of mass of the robot (the subtree of the world's first child) [m]."""
        return self.data.subtree_com[1].copy()

    def truth_com_velocity(self) -> np.ndarray:
        """Linear velocity of that centre of mass, world axes [m/s] (`mujoco.mj_subtreeVel`,
        which writes only the subtree velocities and momenta)."""
        mujoco.mj_subtreeVel(self.model, self.data)
        return self.data.subtree_linvel[1].copy()

    def applied_torques(self) -> np.ndarray:
        """The torques the plant actually applied (after clamping), controller order."""
        return self.data.actuator_force[self._actuator_ids].copy()
