"""Fault detection from what a robot sees: the controller's sensor monitor.

The monitor runs in front of every control step (`wbc.controller.Controller.step`, both
backends): it inspects the encoder readings, the sensor readings and the step's timestamps,
raises named events, and hands the step the readings it should use. No simulator here.

Tests, per sample k at time t_k (Δ = t_k − t_{k−1}, at least the control period dt):

- **encoder_frozen** (joint j): q_j and v_j bit-identical to the previous sample while the
  velocity reading says the joint must have moved, |v_j| Δ > ``encoder_resolution``
  (1e-12 rad or m: the plant's encoders report doubles; a real robot sets its count size), and
  only once the joint has been seen moving (at start the robot rests). Latency: one sample.
- **encoder_jump** (joint j): the reading is further than the velocity bound allows in one
  period from both the prediction and its own previous sample,
  |q_j − q̂_j| > v̄_j Δ and |q_j − q_j,prev − ½ (v_j + v_j,prev) Δ| > v̄_j Δ, with v̄_j the
  joint's velocity limit (``wbc_velocity_limits``) or ``speed_bound`` (10 rad/s or m/s) for a
  joint without one, and q̂ = q̂_{k−1} + Δ v̂, v̂ = v̂_{k−1} + Δ v̇*_{k−1} the prediction from the
  last accepted state and the acceleration the controller commanded. Latency: one sample.
- **sensor_non_finite** (a sensor the tasks or the monitor read): a NaN or infinite component.
- **sensor_stale**: the reading bit-identical over ``stale_samples`` (3) consecutive samples,
  once it has been seen changing (an F/T sensor's noise and contact dynamics change every
  sample). A joint torque sensor's reading changes only when its command does, and also
  freezes when its actuator saturates: it is stale only if its commanded torque changed since
  the freeze while the observer driven by the command shows no residual growing on the joint
  (|Δr_j| ≤ the mismatch threshold below: the joint responded as commanded). Latency: two
  samples.
- **actuator_mismatch** (joint j, robots with one joint torque sensor, ``jointactuatorfrc``, per
  actuator, in the actuators' order): the generalised-momentum observer of
  `wbc.estimation.MomentumObserver` (gain ``observer_gain`` K_O = 200 /s) driven by the
  commanded torques τ_cmd has the residual r(τ_cmd) = τ_ext + the model's error + the torque
  the joints did not deliver, low-passed; driven by the measured ones τ_m, r(τ_m) would lack
  the last. The observer is linear in τ, so their difference Δr = r(τ_cmd) − r(τ_m) is exactly
  the low-passed missing torque, Δṙ = −K_O (τ_cmd − τ_m + Δr) (computed by that recursion, not
  by a second observer: tested against two): external forces, contacts and model error cancel.
  Flagged when |Δr_j| > max(``mismatch_fraction`` · τ_limit,j, ``mismatch_floor``) (1 %, 0.05 N·m: a
  healthy actuator delivers what it is sent, to the solver's tolerance).
- **deadline_missed**: the sample's timestamp is more than 1.5 dt after the previous one (a step
  was skipped), or the step started (``clock``, from the loop) at least one period after its
  sample (its torque misses the next sample).

Responses:

- encoder_frozen, encoder_jump: **reject the sample, hold** the joint at its prediction (q̂, v̂:
  the last good reading extrapolated with the commanded acceleration) until a reading agrees
  with it or with its own previous sample again;
- sensor_non_finite, sensor_stale: **reject the sample, hold** the last good reading; a held
  joint torque reading leaves the mismatch test on its joint (it is fed τ_cmd);
- a hold longer than ``max_hold_s`` (0.1 s): the step is **not solved** and the controller's
  existing guard sends the safe torque (gravity compensation with damping, counted as a failure,
  latching **safe mode** after ``safe_mode_after`` consecutive ones);
- actuator_mismatch: **reported**; the controller goes on (its feedback sees the missing torque
  as a disturbance; stopping the robot is the supervisor's decision);
- deadline_missed: the plant **held** the last torque; the step runs from the new sample;
  ``safe_mode_after`` consecutive missed deadlines latch safe mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc.estimation import MomentumObserver
from wbc.model import RobotModel

#: every event the monitor raises, in a fixed order (series and metrics: ``events.<name>``)
EVENTS = ("encoder_frozen", "encoder_jump", "sensor_non_finite", "sensor_stale",
          "actuator_mismatch", "deadline_missed")
#: the response to each event (the module docstring says more)
RESPONSES = {
    "encoder_frozen": "reject, hold the prediction",
    "encoder_jump": "reject, hold the prediction",
    "sensor_non_finite": "reject, hold the last good reading",
    "sensor_stale": "reject, hold the last good reading",
    "actuator_mismatch": "reported, control goes on",
    "deadline_missed": "the plant holds the last torque",
}


@dataclass(frozen=True)
class MonitorSettings:
    """Thresholds of the tests (see the module docstring)."""

    speed_bound: float = 10.0
    encoder_resolution: float = 1e-12
    stale_samples: int = 3
    mismatch_fraction: float = 0.01
    mismatch_floor: float = 0.05
    observer_gain: float = 200.0
    max_hold_s: float = 0.1


@dataclass
class Inspection:
    """What the step should use, and what the monitor saw."""

    q: np.ndarray
    v: np.ndarray
    readings: dict[str, np.ndarray]
    events: tuple[str, ...] = ()
    #: why the readings cannot be used (a hold expired), else None
    unusable: str | None = None


class SensorMonitor:
    """The tests and responses of the module docstring, for one robot at period ``dt``."""

    def __init__(self, model: RobotModel, dt: float, settings: MonitorSettings | None = None
                 ) -> None:
        self.model, self.dt = model, float(dt)
        self.settings = s = settings or MonitorSettings()
        speed = np.where(np.isfinite(model.v_max) & (model.v_max > 0), model.v_max,
                         s.speed_bound)
        self.speed_bound = speed
        # encoder tests on one-DOF joints only (q and v indices agree)
        self.encoders = model.nq == model.nv
        torque = model.joint_torque_sensors
        self.torque_sensors = torque if len(torque) == model.na else []
        limit = np.maximum(np.abs(model.tau_min), np.abs(model.tau_max))
        limit = np.where(np.isfinite(limit), limit, 0.0)
        self.mismatch_threshold = np.maximum(s.mismatch_fraction * limit, s.mismatch_floor)
        self._observer = None
        if self.torque_sensors:
            self._observer = MomentumObserver(model, s.observer_gain)
        self.reset(model.q.copy())

    @property
    def sensors(self) -> list[str]:
        """The sensors the monitor reads itself (the joint torque sensors)."""
        return list(self.torque_sensors)

    def reset(self, q0: np.ndarray) -> None:
        nv = self.model.nv
        self.t_prev: float | None = None
        self.q_hat = np.asarray(q0, float).copy()
        self.v_hat = np.zeros(nv)
        self.q_raw: np.ndarray | None = None
        self.v_raw: np.ndarray | None = None
        self.moved = np.zeros(nv, dtype=bool)
        self.joint_held_since = np.full(nv, np.nan)
        self.acceleration = np.zeros(nv)
        self.tau_sent: np.ndarray | None = None
        self._sensor_raw: dict[str, list[float]] = {}
        self._sensor_good: dict[str, tuple[list[float], tuple[int, ...]]] = {}
        self._sensor_repeats: dict[str, int] = {}
        self._sensor_changed: dict[str, bool] = {}
        self._sensor_held_since: dict[str, float] = {}
        self._tau_at_freeze: dict[str, np.ndarray] = {}
        self._r_at_freeze: dict[str, np.ndarray] = {}
        self._r_command = np.zeros(nv)
        #: the last mismatch residual Δr = r(τ_cmd) − r(τ_m) [N·m] (nv)
        self.mismatch = np.zeros(nv)
        if self._observer is not None:
            self._observer.reset()

    # ------------------------------------------------------------------ one sample
    def inspect(self, t: float, q: np.ndarray, v: np.ndarray,
                readings: dict[str, np.ndarray], clock: float | None = None) -> Inspection:
        """Test the sample at time t (``clock``: when the step started; default t)."""
        events: list[str] = []
        dt = self.dt
        elapsed = dt if self.t_prev is None else max(t - self.t_prev, dt)
        skipped = self.t_prev is not None and t - self.t_prev > 1.5 * dt
        if skipped or (clock is not None and clock - t >= dt - 1e-12):
            events.append("deadline_missed")
        self.t_prev = t
        q = np.asarray(q, float)
        v = np.asarray(v, float)
        finite = bool(np.all(np.isfinite(q)) and np.all(np.isfinite(v)))
        unusable = None
        if finite and self.encoders:
            q, v, unusable = self._encoders(t, q, v, elapsed, events)
        residual = None
        if finite and self._observer is not None and self.tau_sent is not None:
            residual = self._residuals(q, v, readings, elapsed)
        readings, why = self._sensors(t, dict(readings), events)
        unusable = unusable or why
        if residual is not None:
            held = np.array([name in self._sensor_held_since for name in self.torque_sensors])
            mismatch = np.abs(residual[self.model.actuated]) > self.mismatch_threshold
            if np.any(mismatch & ~held):
                events.append("actuator_mismatch")
        return Inspection(q, v, readings, tuple(events), unusable)

    def sent(self, tau: np.ndarray, acceleration: np.ndarray | None) -> None:
        """The torque the step sent (na) and its commanded joint acceleration v̇* (nv)."""
        self.tau_sent = np.asarray(tau, float).copy()
        if acceleration is not None and np.all(np.isfinite(acceleration)):
            self.acceleration = np.asarray(acceleration, float).copy()
        else:
            self.acceleration = np.zeros(self.model.nv)

    def _encoders(self, t: float, q: np.ndarray, v: np.ndarray, elapsed: float,
                  events: list[str]) -> tuple[np.ndarray, np.ndarray, str | None]:
        v_pred = self.v_hat + self.acceleration * elapsed
        q_pred = self.q_hat + v_pred * elapsed
        if self.q_raw is None:
            accept = np.ones(q.size, dtype=bool)
            frozen = np.zeros(q.size, dtype=bool)
        else:
            bound = self.speed_bound * elapsed
            same = (q == self.q_raw) & (v == self.v_raw)
            self.moved |= ~same
            frozen = same & self.moved & (np.abs(self.v_raw) * elapsed >
                                          self.settings.encoder_resolution)
            near_prediction = np.abs(q - q_pred) <= bound
            self_consistent = np.abs(q - self.q_raw - 0.5 * (v + self.v_raw) * elapsed) <= bound
            accept = ~frozen & (near_prediction | self_consistent)
            if frozen.any():
                events.append("encoder_frozen")
            if (~accept & ~frozen).any():
                events.append("encoder_jump")
        self.q_raw, self.v_raw = q.copy(), v.copy()
        q_out = np.where(accept, q, q_pred)
        v_out = np.where(accept, v, v_pred)
        self.q_hat, self.v_hat = q_out.copy(), v_out.copy()
        self.joint_held_since[accept] = np.nan
        start = ~accept & np.isnan(self.joint_held_since)
        self.joint_held_since[start] = t
        held_for = t - self.joint_held_since
        unusable = None
        expired = np.flatnonzero(held_for > self.settings.max_hold_s)
        if expired.size:
            names = ", ".join(self.model.joint_names[i] for i in expired)
            unusable = f"encoder reading of {names} rejected for more than " \
                       f"{self.settings.max_hold_s:g} s"
        return q_out, v_out, unusable

    def _sensors(self, t: float, readings: dict[str, np.ndarray], events: list[str]
                 ) -> tuple[dict[str, np.ndarray], str | None]:
        # readings are a few numbers each: compared as Python floats (exact equality)
        unusable = None
        stale_after = self.settings.stale_samples - 1
        for name, reading in readings.items():
            array = np.asarray(reading, float)
            values = array.ravel().tolist()
            good = True
            if not all(map(math.isfinite, values)):
                good = False
                if "sensor_non_finite" not in events:
                    events.append("sensor_non_finite")
            else:
                previous = self._sensor_raw.get(name)
                if values == previous:
                    repeats = self._sensor_repeats.get(name, 0) + 1
                    if repeats == 1 and self.tau_sent is not None:
                        self._tau_at_freeze[name] = self.tau_sent.copy()
                        self._r_at_freeze[name] = self._r_command.copy()
                else:
                    repeats = 0
                    if previous is not None:
                        self._sensor_changed[name] = True
                self._sensor_repeats[name] = repeats
                if repeats >= stale_after and name in self._sensor_changed and \
                        self._should_change(name):
                    good = False
                    if "sensor_stale" not in events:
                        events.append("sensor_stale")
                self._sensor_raw[name] = values
            if good:
                self._sensor_good[name] = (values, array.shape)  # a copy
                if self._sensor_held_since:
                    self._sensor_held_since.pop(name, None)
                continue
            since = self._sensor_held_since.setdefault(name, t)
            if t - since > self.settings.max_hold_s:
                unusable = f"sensor {name} rejected for more than {self.settings.max_hold_s:g} s"
            if name in self._sensor_good:
                good_values, shape = self._sensor_good[name]
                readings[name] = np.array(good_values, dtype=float).reshape(shape)
        return readings, unusable

    def _should_change(self, name: str) -> bool:
        """Whether a repeated reading is implausible: always for sensors of the world (F/T);
        for a joint torque sensor, only if its commanded torque changed since the freeze while
        the joint responded as commanded (an actuator saturating at c reads c while it is sent
        more: the joint then does not respond as commanded, the mismatch test's case)."""
        if name not in self.torque_sensors or self.tau_sent is None:
            return True
        i = self.torque_sensors.index(name)
        at_freeze = self._tau_at_freeze.get(name)
        if at_freeze is None or at_freeze[i] == self.tau_sent[i]:
            return False
        # a joint that does not respond as commanded: the observer driven by the command sees
        # a residual grow on it since the freeze (it does not when only the sensor froze)
        j = self.model.actuated[i]
        grown = abs(self._r_command[j] - self._r_at_freeze[name][j])
        return not grown > self.mismatch_threshold[i]

    def _residuals(self, q: np.ndarray, v: np.ndarray, readings: dict[str, np.ndarray],
                   elapsed: float) -> np.ndarray:
        """Advance the observer over the interval that ended (driven by τ_cmd) and the mismatch
        Δr = r(τ_cmd) − r(τ_m) (nv).

        The observer is linear in τ: two of them on the same state, driven by τ_cmd and by τ_m,
        differ by Δr_k = Δr_{k−1} − K_O Δ (τ_cmd − τ_m + Δr_{k−1}) (their rectangle rule), which
        needs neither the model nor a second observer (tested against two). A missing or
        non-finite torque reading is replaced by the command (no evidence)."""
        model, observer = self.model, self._observer
        commanded = np.zeros(model.nv)
        commanded[model.actuated] = self.tau_sent
        missing = np.zeros(model.nv)
        for i, name in enumerate(self.torque_sensors):
            value = float(np.asarray(readings.get(name, np.nan), float).ravel()[0])
            if math.isfinite(value):
                missing[model.actuated[i]] = self.tau_sent[i] - value
        if observer.started:
            self.mismatch = self.mismatch - observer.gain * elapsed * (missing + self.mismatch)
        self._r_command = observer.update(q, v, commanded, elapsed)
        return self.mismatch
