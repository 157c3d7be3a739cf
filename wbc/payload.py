"""Payload estimation: the inertial parameters of what a robot carries beyond a frame and its
model does not (the controller's side: no simulator here).

**Newton–Euler of the carried body** in the sensor frame s (its axes, moments about its origin):
the wrench W = (f; m) that the arm exerts on everything beyond s is linear in its inertial
parameters,

    W = Y(v_s, a_s − a_g) φ,     φ = (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz),

with v_s, a_s the frame's spatial velocity and acceleration in its own axes, a_g = (R_sᵀ g; 0)
gravity as an acceleration of the frame, I the rotational inertia about s's origin, and
Y = ``pinocchio.bodyRegressor`` (Y φ = I a + v ×* I v, Featherstone). In body axes a_s = d/dt v_s,
so the acceleration comes from differentiating the measured velocity, never from the
controller's command.

**Two sources of W** (``source``):

- ``ft``: a wrist force/torque sensor at s reads exactly W (MuJoCo's ``force``/``torque``
  sensors: the wrench the link before the site exerts on the body beyond it, site axes, moment
  about the site). It sees the tool as well: the payload is the fit minus the inertia the
  model already has beyond s (`RobotModel.inertia_beyond`).
- ``joint_torques``: a generalised-momentum observer (`wbc.estimation.MomentumObserver`) on
  the model *without* the payload gives r ≈ τ_ext, and the payload's wrench on the arm is −W, so
  r = −J_sᵀ Y φ (J_s: the frame's Jacobian in its own axes). Whatever else the model misses
  (link masses, friction) is read as payload too: use it on an identified model.

**Filtering.** The readings and the regressor go through the same first-order low-pass H (the
estimator's ``bandwidth_hz``; the observer's K_O before it for ``joint_torques``, its Euler
discretisation matched): φ is constant and H linear, so H[y] = H[Y] φ holds as y = Y φ did, and
H[a_s] is the difference of H[v_s] over the period, so nothing is differentiated twice. A
reading describes the period before its sample (MuJoCo computes its sensors at the start of a
step; ``delay_steps`` more for a sensor's own delay), so it is paired with the regressor at that
period's start; the first five time constants after a (re)start are left out, while the
filters forget how they were started.

**Estimate.** A regularised least squares over an exponentially fading window (time constant
``memory_s`` T [s]; ``None``: the whole run, as for an identification):

    φ̂ = argmin_φ Σ_k e^{−(t − t_k)/T} ‖(H[y_k] − H[Y_k] φ) / σ‖² + ‖(φ − φ_0) / σ_φ‖²,

with σ the rows' noise (``noise``: N for forces, N·m for moments and joint torques) and a weak
prior σ_φ about φ_0 = 0 (no payload) that holds the directions the motion does not excite
(a held orientation does not show the rotational inertia). The fading keeps the information
bounded, so a payload picked up or put down is followed within a few T. It is solved every
`SOLVE_EVERY` samples.

**What the model gets** (`PayloadBody.from_parameters`, `PayloadEstimator.step`): the nearest
physical body, a mass ≥ 0 at
c = m c / m, and a rotational inertia about c whose second moment Σ = ½ tr(I_c) 1 − I_c is made
positive semidefinite (which is the triangle inequality of the principal moments), so a point
mass stays a point mass; the model approaches it with the time constant ``apply_time_s``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.errors import WbcError
from wbc.estimation import MomentumObserver
from wbc.model import RobotModel

#: samples between two solves of the estimate (10 ms at 1 kHz: the estimate follows a memory of
#: seconds, so the 10 × 10 solve and the projection are not paid at every step)
SOLVE_EVERY = 10
#: the names of the payloads among the model's (`RobotModel.set_payload`): one identified (a
#: parameter file's) and the online estimate of what the model still lacks
IDENTIFIED = "identified"
ESTIMATED = "estimated"
#: a payload lighter than this [kg] is none (its centre of mass m c / m is meaningless)
MIN_MASS = 1e-6
#: the estimate's sources
SOURCES = ("ft", "joint_torques")
#: the prior's standard deviations of (m [kg], m c [kg·m] ×3, I [kg·m²] ×6) about no payload
PRIOR_SIGMA = (10.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1)


class PayloadError(WbcError, ValueError):
    """A payload estimator configured with something the model or its sensors do not have."""


@dataclass(frozen=True)
class PayloadBody:
    """A rigid body in a frame's axes: mass [kg], centre of mass [m], rotational inertia about
    the centre of mass [kg·m²] (3 × 3)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @classmethod
    def from_parameters(cls, phi: np.ndarray) -> PayloadBody:
        """The nearest physical body to the dynamic parameters φ (module docstring); none
        below `MIN_MASS`."""
        mass = float(phi[0])
        if not mass > MIN_MASS:
            return cls(0.0, np.zeros(3), np.zeros((3, 3)))
        com = np.asarray(phi[1:4], float) / mass
        xx, xy, yy, xz, yz, zz = phi[4:]
        I_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        skew = pin.skew(com)
        I_com = I_origin + mass * skew @ skew  # parallel axes: I_o = I_c + m [c]×ᵀ[c]×
        second_moment = 0.5 * np.trace(I_com) * np.eye(3) - I_com
        w, V = np.linalg.eigh(0.5 * (second_moment + second_moment.T))
        second_moment = (V * np.maximum(w, 0.0)) @ V.T
        return cls(mass, com, np.trace(second_moment) * np.eye(3) - second_moment)

    def inertia_about_origin(self) -> pin.Inertia:
        """This body as a Pinocchio inertia (in the frame's axes, about its origin)."""
        return pin.Inertia(self.mass, np.asarray(self.com, float), np.asarray(self.inertia, float))

    def is_physical(self, tolerance: float = 1e-12) -> bool:
        """m ≥ 0 and a second moment ½ tr(I_c) 1 − I_c ⪰ 0 (the principal moments' triangle
        inequalities)."""
        second_moment = 0.5 * np.trace(self.inertia) * np.eye(3) - self.inertia
        return bool(self.mass >= 0 and np.allclose(self.inertia, self.inertia.T)
                    and np.linalg.eigvalsh(second_moment)[0] >= -tolerance)


def wrench_regressor(model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray,
                     v: np.ndarray, a: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(Y(v_s, a_s − a_g), v_s): the regressor [6 × 10] of the wrench beyond the frame (module
    docstring) and the frame's spatial velocity in its axes, at (q, v) and joint accelerations
    ``a`` (None: the state part alone, a_s = 0). Leaves ``data``'s kinematics at (q, v, a)."""
    if a is None:
        pin.forwardKinematics(model, data, q, v)
    else:
        pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacement(model, data, frame_id)
    v_s = pin.getFrameVelocity(model, data, frame_id, pin.LOCAL)
    R = data.oMf[frame_id].rotation
    acceleration = pin.Motion(-R.T @ model.gravity.linear, np.zeros(3))
    if a is not None:
        acceleration += pin.getFrameAcceleration(model, data, frame_id, pin.LOCAL)
    return pin.bodyRegressor(v_s, acceleration), v_s.vector


class _LowPass:
    """y ← y + α (u − y), started at the first input (a system at rest stays so)."""

    def __init__(self, alpha: float) -> None:
        self.alpha = alpha
        self.y: np.ndarray | None = None

    def __call__(self, u: np.ndarray) -> np.ndarray:
        if self.y is None:
            self.y = np.array(u, dtype=float)
        else:
            self.y += self.alpha * (u - self.y)
        return self.y


class PayloadEstimator:
    """The online estimate of the module docstring at ``frame`` (an MJCF site of the model).

    ``force_sensor``/``torque_sensor``: the F/T sensor's names (``source: ft``; default the
    model's force and torque sensors on ``frame``);
    ``joint_torque_sensors``: one per actuator (``source: joint_torques``, default every
    joint-torque sensor of the model), ``observer_gain`` K_O [1/s]. ``noise``: σ of the rows,
    (forces [N], moments [N·m]) for ``ft``, one value [N·m] for ``joint_torques`` (given two,
    the second). A controller calls `step` once per control period with the measured state
    and readings and carries what it returns; `update` and `solve` are its two halves (an
    identification calls them over a recording). `estimate` is the payload, in the frame's
    axes.
    """

    def __init__(self, model: RobotModel, frame: str, source: str = "ft", dt: float = 1e-3,
                 force_sensor: str | None = None, torque_sensor: str | None = None,
                 joint_torque_sensors: list[str] | None = None, observer_gain: float = 200.0,
                 bandwidth_hz: float = 20.0, memory_s: float | None = 2.0,
                 noise: tuple[float, float] | float = (0.1, 0.01),
                 delay_steps: int = 0, apply_time_s: float = 0.03) -> None:
        if source not in SOURCES:
            raise PayloadError(f"source: expected one of {', '.join(SOURCES)}, got {source!r}")
        if not model.has_frame(frame):
            raise PayloadError(f"frame: no frame {frame!r} in the model")
        for key, value in (("dt", dt), ("bandwidth_hz", bandwidth_hz),
                           ("observer_gain", observer_gain), ("apply_time_s", apply_time_s)):
            if not (math.isfinite(value) and value > 0):
                raise PayloadError(f"{key}: a number > 0, got {value!r}")
        if not (isinstance(delay_steps, int) and delay_steps >= 0):
            raise PayloadError(f"delay_steps: an integer >= 0, got {delay_steps!r}")
        self.delay_steps = delay_steps
        self._approach = 1.0 - math.exp(-dt / apply_time_s)
        if memory_s is not None and not (math.isfinite(memory_s) and memory_s > 0):
            raise PayloadError(f"memory_s: a time > 0 [s] (or null: no forgetting), got "
                               f"{memory_s!r}")
        self.model = model.copy(own_parameters=True)  # without the payload (the observer's)
        self.frame = frame
        self.source = source
        self.dt = float(dt)
        self._fid = model.frame_id(frame)
        self._pin = self.model.pin_model
        self._data = self._pin.createData()
        self.tool = model.inertia_beyond(frame) if source == "ft" else pin.Inertia.Zero()
        self._tool_parameters = self.tool.toDynamicParameters()
        if source == "ft":
            on_frame = {s.kind: s.name for s in model.sensors.values() if s.site == frame}
            force_sensor = force_sensor or on_frame.get("force")
            torque_sensor = torque_sensor or on_frame.get("torque")
            if force_sensor is None or torque_sensor is None:
                raise PayloadError(f"source: ft needs a force and a torque sensor on {frame!r} "
                                   "(force_sensor, torque_sensor)")
            for name in (force_sensor, torque_sensor):
                if name not in model.sensors:
                    raise PayloadError(f"no sensor {name!r} in the model; it has: "
                                       f"{', '.join(model.sensors) or 'none'}")
                if model.sensors[name].site != frame:
                    raise PayloadError(f"sensor {name!r} sits on {model.sensors[name].site!r}, "
                                       f"not on the frame {frame!r}")
            self.sensors: tuple[str, ...] = (force_sensor, torque_sensor)
            sigma = np.repeat(np.broadcast_to(np.asarray(noise, float), 2), 3)
            self._alphas = [1.0 - math.exp(-2.0 * math.pi * bandwidth_hz * dt)]
            self.observer = None
        else:
            names = joint_torque_sensors or model.joint_torque_sensors
            if len(names) != model.na or any(n not in model.sensors for n in names):
                raise PayloadError(f"source: joint_torques needs one joint torque sensor per "
                                   f"actuator ({model.na}), got {names}")
            self.sensors = tuple(names)
            sigma = np.full(model.nv, float(np.ravel(noise)[-1]))
            # the observer's own lag (its Euler step: α = K_O dt), then the estimator's filter
            self._alphas = [observer_gain * dt,
                            1.0 - math.exp(-2.0 * math.pi * bandwidth_hz * dt)]
            self.observer = MomentumObserver(self.model, observer_gain)
        if not all(0.0 < a <= 1.0 for a in self._alphas):
            raise PayloadError(f"observer_gain: K_O dt must be <= 1 (its Euler step), got "
                               f"{observer_gain * dt:g}")
        #: samples left out while the filters settle: 5 time constants of the slowest
        self._warm_up = math.ceil(5.0 / -math.log(1.0 - min(min(self._alphas), 1 - 1e-12)))
        if np.any(sigma <= 0):
            raise PayloadError(f"noise: standard deviations > 0, got {noise!r}")
        self._row_weight = 1.0 / sigma
        self._decay = 1.0 if memory_s is None else math.exp(-dt / memory_s)
        self._prior = np.diag(1.0 / np.square(PRIOR_SIGMA))
        self.reset()

    def reset(self) -> None:
        """Forget every sample: the estimate is no payload."""
        self._restart()
        self.information = np.zeros((10, 10))
        self.moment = np.zeros(10)
        self.samples = 0
        #: samples left out for a non-finite reading
        self.rejected = 0
        self.phi = np.zeros(10)
        #: the payload as a physical body in the frame's axes, as of the last `solve`
        self.estimate = PayloadBody(0.0, np.zeros(3), np.zeros((3, 3)))
        #: the dynamic parameters the model carries (`step`) and those they approach
        self.applied = np.zeros(10)
        self._target = np.zeros(10)
        self._solved_at = 0  # samples at the last solve

    def _restart(self) -> None:
        """The filters, the observer and the pairing started afresh at the next sample."""
        self._velocity_filters = [_LowPass(a) for a in self._alphas]
        self._regressor_filters = [_LowPass(a) for a in self._alphas]
        # the observer is the joint-torque source's first stage
        skip = 0 if self.observer is None else 1
        self._measurement_filters = [_LowPass(a) for a in self._alphas[skip:]]
        self._paired = 0
        # the regressor's samples the readings still refer to: the sample of the period the
        # readings describe (delay_steps + 1 periods back) and the one after it
        self._history: deque[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = deque(
            maxlen=self.delay_steps + 2)
        if self.observer is not None:
            self.observer.reset()

    # ------------------------------------------------------------------ one sample
    def regressor(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`wrench_regressor`'s state part at (q, v) on the estimator's model."""
        return wrench_regressor(self._pin, self._data, self._fid, q, v)

    def update(self, q: np.ndarray, v: np.ndarray, readings: dict[str, np.ndarray]) -> None:
        """Add the sample (q, v, readings) taken one period after the previous one.

        The readings describe the period that ended ``delay_steps`` periods before this sample
        (a MuJoCo sensor is computed at the start of the simulator's step, the observer
        integrates the torque held over the period; a sensor's own delay adds to it), so they
        are paired with the regressor at that period's start and the acceleration over it, the
        forward difference of the filtered velocity."""
        Y_state, velocity = self.regressor(q, v)
        J = None
        if self.observer is not None:  # the rows of r = −J_sᵀ Y φ are filtered whole
            # on the placements `regressor` just computed (no second kinematics pass)
            pin.computeJointJacobians(self._pin, self._data)
            J = pin.getFrameJacobian(self._pin, self._data, self._fid, pin.LOCAL).copy()
            Y_state = -J.T @ Y_state
        for velocity_filter, regressor_filter in zip(self._velocity_filters,
                                                     self._regressor_filters, strict=True):
            velocity = velocity_filter(velocity)
            Y_state = regressor_filter(Y_state)
        if self.observer is None:
            y = np.concatenate([np.asarray(readings[s], float).ravel() for s in self.sensors])
        else:
            tau = np.zeros(self.model.nv)
            tau[self.model.actuated] = [float(np.asarray(readings[s]).ravel()[0])
                                        for s in self.sensors]
            y = tau
        if not np.all(np.isfinite(y)):
            # a non-finite reading: the filters start again after it, the information stays
            self.rejected += 1
            self._restart()
            return
        if self.observer is not None:
            y = self.observer.update(q, v, tau, self.dt)
        history = self._history
        history.append((Y_state.copy(), velocity.copy(), J))
        if len(history) < history.maxlen:
            return  # these readings describe a period before the first sample
        for measurement_filter in self._measurement_filters:
            y = measurement_filter(y)
        self._paired += 1
        if self._paired <= self._warm_up:
            return  # the filters forget how they were started (5 time constants)
        (Y_before, velocity_before, J_before), (_, velocity_after, _) = history[0], history[1]
        # H[Y(v, a − a_g)] = H[Y(v, −a_g)] + Y(0, H[a]), H[a] the difference of H[v]
        acceleration = (velocity_after - velocity_before) / self.dt
        Y_acceleration = pin.bodyRegressor(pin.Motion.Zero(), pin.Motion(acceleration))
        if J_before is not None:  # J_s held over the filter's window (an approximation)
            Y_acceleration = -J_before.T @ Y_acceleration
        rows = Y_before + Y_acceleration
        rows = rows * self._row_weight[:, None]
        y = y * self._row_weight
        decay = self._decay
        self.information = decay * self.information + rows.T @ rows
        self.moment = decay * self.moment + rows.T @ y
        self.samples += 1

    def solve(self) -> PayloadBody:
        """φ̂ of the module docstring from the samples so far (of everything beyond the frame
        for ``ft``, the tool included), and the payload it makes (`estimate`)."""
        self.phi = np.linalg.solve(self.information + self._prior, self.moment)
        self.estimate = PayloadBody.from_parameters(self.payload_parameters)
        return self.estimate

    def step(self, q: np.ndarray, v: np.ndarray, readings: dict[str, np.ndarray]) -> pin.Inertia:
        """One control period: `update`, `solve` every `SOLVE_EVERY` samples, and the inertia
        the model carries at the frame from now on (its axes, about its origin): the estimate
        approached at the rate 1/``apply_time_s`` (a convex combination of physical bodies is
        one), so that a payload found at once does not step the torques."""
        self.update(q, v, readings)
        if self.samples >= self._solved_at + SOLVE_EVERY:
            self._solved_at = self.samples
            body = self.solve()
            self._target = body.inertia_about_origin().toDynamicParameters()
        self.applied += self._approach * (self._target - self.applied)
        if not self.applied[0] > MIN_MASS:
            return pin.Inertia.Zero()
        return pin.Inertia.FromDynamicParameters(self.applied)

    @property
    def payload_parameters(self) -> np.ndarray:
        """φ̂ of the payload alone: for ``ft``, less the model's own inertia beyond the frame."""
        return self.phi - self._tool_parameters
