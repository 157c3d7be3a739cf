"""The scenarios' force metrics: estimates and force control judged against MuJoCo's truth.

Metric providers (``metrics:`` in a scenario, see `wbc.scenario.register_metric`; registered
when `wbc.config` imports this module):

- ``wrench_estimation``: both estimators against the plant's applied disturbances (truth);
- ``contact_force``: MuJoCo's contact force on a robot geom against a force task's reference;
- ``constraint_wrench``: the wrench a welded tool applies to its fixture (from MuJoCo's
  constraint forces) against a force task's reference, and the seeds' example-2 law as baseline.
They read the plant's internals (judging, not controlling); the estimators they judge are
`wbc.estimation`'s, run as a robot would run them: on the controller's model, from what the
plant reported at the step (the encoders' q and v, the joint torque sensors through their
`wbc.sensor_model`), judged against the plant's true wrench.
"""

from __future__ import annotations

import math
from collections import deque

import mujoco
import numpy as np

from wbc.estimation import MomentumObserver, static_external_wrench, wrench_from_joint_torque
from wbc.model import RobotModel
from wbc.scenario import MetricProvider, Recorder, register_metric


def _joint_torques(plant, robot: RobotModel, sensors: list[str] | None, t: float
                   ) -> np.ndarray:
    """Measured joint torques (nv) as the plant reports them at t (`Plant.sensor_readings`,
    the controller's readings if it read them): the named sensors, else every
    jointactuatorfrc sensor."""
    names = sensors or robot.joint_torque_sensors
    if len(names) != robot.na:
        raise ValueError(f"wrench_estimation: need {robot.na} joint torque sensors, found "
                         f"{names}; name them with torque_sensors")
    tau = np.zeros(robot.nv)
    readings = plant.sensor_readings(names, t)
    tau[robot.actuated] = np.array([readings[n][0] for n in names])
    return tau


def _disturbance_wrench(plant, robot: RobotModel, frame: str, t: float) -> np.ndarray:
    """The plant's disturbances active at t, as one wrench about ``frame``'s origin (world)."""
    p = robot.frame_position(frame)
    out = np.zeros(6)
    for d in plant.disturbances:
        if d.active(t):
            com = plant.data.xipos[plant.body_id(d.body)]
            f = np.asarray(d.force, float)
            out[:3] += f
            out[3:] += np.asarray(d.torque, float) + np.cross(com - p, f)
    return out


def _joint_friction_force(plant) -> np.ndarray:
    """The generalised force of MuJoCo's joint dry-friction constraints (``frictionloss``: one
    row per DOF, its force on that DOF) at the last step, nv."""
    d = plant.data
    out = np.zeros(plant.model.nv)
    rows = np.flatnonzero(d.efc_type[:d.nefc] == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
    np.add.at(out, d.efc_id[rows], d.efc_force[rows])
    return out


def _rel_norm_err(est: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.linalg.norm(est - ref, axis=-1) / np.maximum(np.linalg.norm(ref, axis=-1), 1e-9)


@register_metric("wrench_estimation")
class WrenchEstimationMetric(MetricProvider):
    """Static and momentum-observer estimates of the external force on ``frame``, vs truth.

    Truth: the plant's disturbances (`wbc.sim.Disturbance`), transported to the frame origin
    at the true state. Both estimators run on the controller's model at the measured state
    (the encoders' q and v as the plant reported them) from the measured joint torques
    (``torque_sensors``, default all ``jointactuatorfrc`` sensors, through their sensor
    models); the plant's applied torque at a step is the one held over the interval the
    observer integrates next. Metrics (``name`` prefix):

    - ``.static_rel_error_max``: max |F̂_s − F| / |F| over the samples at rest (‖v‖ < ``rest_speed``)
      with a disturbance active for at least ``settle_s``; with ``static_window_s`` > 0, F̂_s is
      the mean of the per-sample estimates over that window, judged where the whole window
      is at rest under the same force (a robot averages its torque readings before it
      trusts a static estimate; 0: every sample alone);
    - ``.observer_rms_rel``: RMS |F̂_o − F| / RMS |F| over the samples with a disturbance active
      for at least ``settle_s`` (the observer's lag is excluded by the settling time);
    - ``.static_rms_rel_moving``: the static estimate's RMS relative error over the same samples
      (it is not valid in motion; reported for comparison);
    - ``.observer_rel_error_max_rest``, ``.rest_samples``, ``.active_samples``.
    Forces only (3-D); the moment components are recorded in the series.
    """

    def __init__(self, frame: str, name: str = "estimation", gain: float = 100.0,
                 damping: float = 1e-3, torque_sensors: list[str] | None = None,
                 rest_speed: float = 1e-3, settle_s: float = 0.05,
                 static_window_s: float = 0.0) -> None:
        self.frame, self.name, self.gain = frame, name, float(gain)
        self.damping, self.torque_sensors = float(damping), torque_sensors
        self.rest_speed, self.settle_s = float(rest_speed), float(settle_s)
        if not (math.isfinite(static_window_s) and static_window_s >= 0):
            raise ValueError(f"static_window_s: a time >= 0 [s], got {static_window_s!r}")
        self.static_window_s = float(static_window_s)
        self._window: deque[np.ndarray] = deque()
        self.observer: MomentumObserver | None = None
        self._sensed: RobotModel | None = None  # the controller's model at the measured state
        self._since: float | None = None
        self._last_truth = None

    def record(self, t, plant, truth: RobotModel, controller, output, rec: Recorder) -> None:
        if self.observer is None:
            self._sensed = controller.model.copy()
            self.observer = MomentumObserver(self._sensed, self.gain)
        sensed = self._sensed
        q, v = plant.reported_joint_state or (truth.q, truth.v)
        sensed.update(q, v)
        tau = _joint_torques(plant, truth, self.torque_sensors, t)
        # the torque sensors report the torque applied in the step that just ended
        r = self.observer.update(q, v, tau, controller.dt)
        J = sensed.frame_jacobian(self.frame)
        F_obs = wrench_from_joint_torque(J, r, self.damping)
        F_static = static_external_wrench(sensed, self.frame, tau, self.damping)
        # truth over the last interval: the disturbances active during it
        F_true = _disturbance_wrench(plant, truth, self.frame, max(t - controller.dt, 0.0))
        key = tuple(np.round(F_true[:3], 9))
        if key != self._last_truth:
            self._last_truth, self._since = key, t
        # the static estimate averaged over the window, restarted by motion or a new force
        window = self._window
        at_rest = float(np.linalg.norm(truth.v)) < self.rest_speed
        if not at_rest or t == self._since:
            window.clear()
        window.append(F_static)
        size = max(1, round(self.static_window_s / controller.dt))
        while len(window) > size:
            window.popleft()
        static_ready = len(window) == size
        if size > 1 and static_ready:
            F_static = np.mean(window, axis=0)
        rec.put(f"{self.name}.truth", F_true)
        rec.put(f"{self.name}.static", F_static)
        rec.put(f"{self.name}.observer", F_obs)
        rec.put(f"{self.name}.speed", float(np.linalg.norm(truth.v)))
        rec.put(f"{self.name}.static_ready", float(static_ready))
        rec.put(f"{self.name}.settled", float(np.linalg.norm(F_true[:3]) > 0
                                              and t - self._since >= self.settle_s))

    def compute(self, series, sel) -> dict[str, float]:
        n = self.name
        if f"{n}.truth" not in series:
            return {}
        F = series[f"{n}.truth"][sel, :3]
        Fs = series[f"{n}.static"][sel, :3]
        Fo = series[f"{n}.observer"][sel, :3]
        active = series[f"{n}.settled"][sel] > 0.5
        rest = active & (series[f"{n}.speed"][sel] < self.rest_speed) \
            & (series[f"{n}.static_ready"][sel] > 0.5)
        out = {f"{n}.active_samples": float(active.sum()), f"{n}.rest_samples": float(rest.sum())}
        if rest.any():
            out[f"{n}.static_rel_error_max"] = float(np.max(_rel_norm_err(Fs[rest], F[rest])))
            out[f"{n}.observer_rel_error_max_rest"] = float(
                np.max(_rel_norm_err(Fo[rest], F[rest])))
        else:
            out[f"{n}.static_rel_error_max"] = math.nan
        if active.any():
            ref = math.sqrt(np.mean(np.sum(F[active] ** 2, axis=1)))
            for key, est in (("observer_rms_rel", Fo), ("static_rms_rel_moving", Fs)):
                err = math.sqrt(np.mean(np.sum((est[active] - F[active]) ** 2, axis=1)))
                out[f"{n}.{key}"] = err / ref
        else:
            out[f"{n}.observer_rms_rel"] = math.nan
        return out


def _task_reference(controller, task_name: str, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(reference wrench (6, task-frame axes), R_t) of a force task at time t."""
    task = controller.task(task_name)
    return task.wrench_reference.sample(t).value, task.task_rotation(controller.model)


@register_metric("contact_force")
class ContactForceMetric(MetricProvider):
    """MuJoCo's contact force between the robot geom ``geom`` and the scene (truth), compared
    with the reference of the force task ``task`` along its force-controlled force axes.

    The force the robot applies to the environment, f = −Σ (force on ``geom``), world axes, is
    rotated into the task's frame; metrics (``name`` prefix, default the task's name):
    ``.force_rms_error_N`` and ``.force_max_error_N`` (norm over the force axes fx fy fz
    selected by the task), ``.normal_mean_N`` (mean of the first selected axis),
    ``.contact_lost_steps`` (steps without any contact of the geom; the series ``.force_error``
    [N] is the norm per step, e.g. for ``fault_recovery``), and the position error of
    the task's frame (truth) against its reference on the linear axes that are *not* force
    axes (the tangential axes of a push): ``.tangential_rms_mm``, ``.tangential_max_mm``.
    All over the samples with t ≤ ``until_s`` (when given) besides an expectation's after_s,
    e.g. to end the window before a planned release of the contact.
    """

    def __init__(self, geom: str, task: str, name: str | None = None,
                 until_s: float | None = None) -> None:
        self.geom, self.task, self.name = geom, task, name or task
        self.until_s = until_s
        self._gid: int | None = None
        self._axes = np.arange(3)

    def record(self, t, plant, truth, controller, output, rec) -> None:
        m, d = plant.model, plant.data
        if self._gid is None:
            self._gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, self.geom)
            if self._gid < 0:
                raise ValueError(f"contact_force: the plant has no geom {self.geom!r}")
            self._axes = np.flatnonzero(controller.task(self.task).force_axes[:3])
        on_geom = np.zeros(3)
        n_contacts = 0
        buf = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if self._gid not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, buf)
            f_world = c.frame.reshape(3, 3).T @ buf[:3]  # force on geom2 from geom1
            on_geom += f_world if c.geom2 == self._gid else -f_world
            n_contacts += 1
        applied = -on_geom
        ref, R_t = _task_reference(controller, self.task, t)
        task = controller.task(self.task)
        e = R_t.T @ (task.reference.position.sample(t).value - truth.frame_position(task.frame))
        rec.put(f"{self.name}.tangential_error", float(np.linalg.norm(
            e[~task.force_axes[:3]])))
        rec.put(f"{self.name}.contact_force", applied)
        rec.put(f"{self.name}.contact_force_task", R_t.T @ applied)
        rec.put(f"{self.name}.force_reference", ref[:3])
        rec.put(f"{self.name}.force_error", float(np.linalg.norm(
            (R_t.T @ applied - ref[:3])[self._axes])))
        rec.put(f"{self.name}.in_contact", float(n_contacts > 0))

    def compute(self, series, sel) -> dict[str, float]:
        n = self.name
        if f"{n}.contact_force_task" not in series:
            return {}
        if self.until_s is not None:
            sel = sel & (series["t"] <= self.until_s + 1e-12)
        axes = self._axes
        f = series[f"{n}.contact_force_task"][sel][:, axes]
        tangential = series[f"{n}.tangential_error"][sel] * 1e3
        ref = series[f"{n}.force_reference"][sel][:, axes]
        err = np.linalg.norm(f - ref, axis=1)
        out = {f"{n}.contact_lost_steps": float(np.sum(series[f"{n}.in_contact"][sel] < 0.5))}
        if err.size:
            out[f"{n}.force_rms_error_N"] = float(np.sqrt(np.mean(err**2)))
            out[f"{n}.force_max_error_N"] = float(np.max(err))
            out[f"{n}.normal_mean_N"] = float(np.mean(f[:, 0]))
            out[f"{n}.tangential_rms_mm"] = float(np.sqrt(np.mean(tangential**2)))
            out[f"{n}.tangential_max_mm"] = float(np.max(tangential))
        return out



@register_metric("constraint_wrench")
class ConstraintWrenchMetric(MetricProvider):
    """The wrench a welded tool applies to its fixture, from MuJoCo's constraint forces (truth).

    With no contacts, MuJoCo's generalised constraint force is qfrc_constraint = Jᵀ W_ext + τ_fr
    for the weld's wrench W_ext on the robot and the joints' dry friction τ_fr (the plant's
    ``joint_friction``, MuJoCo's ``frictionloss`` rows, taken out); about ``frame``'s origin
    (world axes)
    W_ext = (J Jᵀ)⁻¹ J qfrc_constraint (exact for a full-rank 6 × n J), and the robot applies
    W = −W_ext. Compared with the reference of force task ``task`` (task-frame axes):
    ``.force_rel_error`` = RMS |f − f_d| / |f_d|, ``.moment_rel_error`` likewise, and
    ``.force_rel_error_max`` / ``.moment_rel_error_max``; RMS over the selected samples
    where the reference is nonzero.
    """

    def __init__(self, frame: str, task: str, name: str | None = None) -> None:
        self.frame, self.task, self.name = frame, task, name or task

    def record(self, t, plant, truth, controller, output, rec) -> None:
        J = truth.frame_jacobian(self.frame)
        qfrc = plant.data.qfrc_constraint[:truth.nv] - _joint_friction_force(plant)[:truth.nv]
        W_ext = np.linalg.solve(J @ J.T, J @ qfrc)
        ref, R_t = _task_reference(controller, self.task, t)
        W = -W_ext
        rec.put(f"{self.name}.wrench", np.concatenate([R_t.T @ W[:3], R_t.T @ W[3:]]))
        rec.put(f"{self.name}.wrench_reference", ref)

    def compute(self, series, sel) -> dict[str, float]:
        n = self.name
        if f"{n}.wrench" not in series:
            return {}
        W, ref = series[f"{n}.wrench"][sel], series[f"{n}.wrench_reference"][sel]
        out = {}
        for part, s in (("force", slice(0, 3)), ("moment", slice(3, 6))):
            mag = np.linalg.norm(ref[:, s], axis=1)
            use = mag > 1e-9
            if not use.any():
                continue
            err = np.linalg.norm(W[use, s] - ref[use, s], axis=1)
            out[f"{n}.{part}_rel_error"] = float(np.sqrt(np.mean(err**2) / np.mean(mag[use]**2)))
            out[f"{n}.{part}_rel_error_max"] = float(np.max(err / mag[use]))
        return out


class PayloadTruth:
    """What the plant carries beyond a site that a model does not: the plant's bodies in the
    subtree of the site's body (MuJoCo's masses and centres of mass, at the plant's current
    state) less the model's inertia beyond the site (`RobotModel.inertia_beyond`), first
    moments subtracted: m = m_plant − m_model, m c = (m c)_plant − (m c)_model, in the site's
    axes."""

    def __init__(self, plant, model: RobotModel, site: str) -> None:
        self.plant, self.site = plant, plant.site_id(site)
        body = plant.model.site_bodyid[self.site]
        parents = plant.model.body_parentid
        inside = []
        for b in range(plant.model.nbody):
            a = b
            while a not in (body, 0):
                a = parents[a]
            inside.append(a == body)
        self.subtree = np.flatnonzero(inside)
        self.known = model.inertia_beyond(site)

    def payload(self) -> tuple[float, np.ndarray]:
        """(m [kg], c [m]) now (c = 0 when m ≤ 0)."""
        m, d = self.plant.model, self.plant.data
        R, p = d.site_xmat[self.site].reshape(3, 3), d.site_xpos[self.site]
        masses = m.body_mass[self.subtree]
        first = masses @ ((d.xipos[self.subtree] - p) @ R)  # Σ m_b Rᵀ (c_b − p) [kg·m]
        mass = float(masses.sum()) - self.known.mass
        com = (first - self.known.mass * np.asarray(self.known.lever)) / mass if mass > 0 \
            else np.zeros(3)
        return mass, com


@register_metric("payload_estimation")
class PayloadEstimationMetric(MetricProvider):
    """The controller's online payload estimate (`wbc.payload`, ``controller.payload_estimation``)
    against the plant's truth.

    Truth: the mass m and centre of mass c (in the estimator's frame, an MJCF site) of what the
    plant carries beyond that site and the controller's model does not: the plant's bodies in
    the subtree of the site's body (MuJoCo's masses and centres of mass at the true state) less
    the model's own inertia there (`RobotModel.inertia_beyond`), first moments subtracted:
    m = m_plant − m_model, m c = (m c)_plant − (m c)_model. Metrics (``name`` prefix):

    - ``.mass_rel_error_max``: max |m̂ − m| / m over the judged samples;
    - ``.com_error_max_mm``: max ‖ĉ − c‖ [mm] over them;
    - ``.converged_s``: the first time from which both stay within ``mass_tolerance`` (a
      fraction) and ``com_tolerance_mm`` to the end of the run (the whole run, whatever the
      window; the run's duration if never);
    - ``.mass_kg``, ``.com_error_mm``: the final estimate's mass and CoM error.
    """

    def __init__(self, name: str = "payload", mass_tolerance: float = 0.02,
                 com_tolerance_mm: float = 5.0) -> None:
        self.name = name
        self.mass_tolerance, self.com_tolerance_mm = float(mass_tolerance), float(com_tolerance_mm)
        self._truth: PayloadTruth | None = None

    def missing(self, controller) -> str | None:
        if controller.payload_estimator is None:
            return "a controller with an online payload estimate (controller.payload_estimation)"
        return None

    def record(self, t, plant, truth: RobotModel, controller, output, rec: Recorder) -> None:
        estimator = controller.payload_estimator
        if self._truth is None:
            self._truth = PayloadTruth(plant, estimator.model, estimator.frame)
        mass, com = self._truth.payload()
        body = estimator.estimate
        rec.put(f"{self.name}.mass_true", mass)
        rec.put(f"{self.name}.mass", body.mass)
        rec.put(f"{self.name}.com_true", com)
        rec.put(f"{self.name}.com", body.com)

    def compute(self, series, sel) -> dict[str, float]:
        n = self.name
        if f"{n}.mass" not in series:
            return {}
        m, m_true = series[f"{n}.mass"], series[f"{n}.mass_true"]
        mass_err = np.abs(m - m_true) / np.maximum(np.abs(m_true), 1e-12)
        com_err = 1e3 * np.linalg.norm(series[f"{n}.com"] - series[f"{n}.com_true"], axis=1)
        t = series["t"]
        bad = (mass_err > self.mass_tolerance) | (com_err > self.com_tolerance_mm)
        last_bad = np.flatnonzero(bad)
        if last_bad.size == 0:
            converged = float(t[0])
        elif last_bad[-1] == len(t) - 1:
            converged = float(t[-1] + (t[1] - t[0] if len(t) > 1 else 0.0))
        else:
            converged = float(t[last_bad[-1] + 1])
        return {f"{n}.mass_rel_error_max": float(np.max(mass_err[sel])) if sel.any() else math.nan,
                f"{n}.com_error_max_mm": float(np.max(com_err[sel])) if sel.any() else math.nan,
                f"{n}.converged_s": converged, f"{n}.mass_kg": float(m[-1]),
                f"{n}.com_error_mm": float(com_err[-1])}
