"""Dynamics identification: the inertial parameters and the joint friction of the robot, fitted
to torques and motion recorded on the plant, kept physically consistent.

**The model.** Per actuated joint j, the measured joint torque is

    τ_j = [Y(q, v, a) π]_j + I_a,j a_j + b_j v_j + τ_c,j sgn(v_j),

with Y Pinocchio's joint-torque regressor (``computeJointTorqueRegressor``: τ linear in the 10
inertial parameters π_i = (m, m c, I) of each joint's body, about the joint frame's origin, in
its axes), I_a the motor armature (known: the model's ``armature``), b the viscous and τ_c the
Coulomb friction.

**Physical consistency** by construction: each body's π_i is the image of log-Cholesky
parameters z_i ∈ R¹⁰ (Rucker & Wensing 2022, Pinocchio's ``LogCholeskyParameters``): the
pseudo-inertia J_i = U Uᵀ with U upper triangular with a positive diagonal is positive
definite for every z_i, so every fitted body has m > 0, a positive definite inertia and the
triangle inequalities. The fit is the nonlinear least squares

    min_z,b,τ_c  Σ_k ‖Y_k π(z) + I_a a_k + F_k (b, τ_c) − τ_k‖² + λ ‖W (π(z) − π₀)‖²,

over the recorded samples k (rows of a joint moving slower than ``v_min`` are left out: there
the Coulomb term is not sgn(v)), solved by ``scipy.optimize.least_squares`` with the exact
Jacobian (∂π/∂z from Pinocchio), b, τ_c ≥ 0, started at the nominal model π₀. The prior
(W: 1/kg, 1/(kg·m), 1/(kg·m²) scales, times the torques' RMS so that it weighs the same on a
light arm and a heavy one; λ = 1e-8) only holds the parameter combinations the data cannot see
(a regressor has a null space: only the base parameters are identifiable) at their nominal
values: measured on the WAM, λ = 1e-4 biased the fit (mass matrix 1.3 % off against 0.19 %)
and on the two-link arm 9.4 % against 0.00 %.

**The excitation** (`Excitation`): per joint a finite Fourier series (Swevers et al. 1997),

    q_j(t) = q₀,j + Σ_{l=1..L} (a_jl / (l ω)) sin(l ω t) − (b_jl / (l ω)) cos(l ω t),

periodic (ω = 2π / T), kept inside the joint ranges (with a margin) and the velocity limits;
among random coefficient sets the one whose base regressor (the identifiable columns of the
stacked Y, from a pivoted QR) has the lowest condition number, after scaling each column to
unit norm, is taken.

**The recording** (`record`): the plant follows the excitation under a computed-torque law on
the nominal model (τ = M (q̈_d + K_d ė + K_p e) + h, clipped to the limits); per control step
the encoders' q, v, the joint torque sensors' reading (or, without them, the torque the
actuators delivered) and a = (v_{k+1} − v_k) / Δt, the acceleration over the step the torque
was held for.

The identified parameters are written as a YAML file (`write_parameters`) that a scenario's
``controller: {model_parameters: FILE}`` applies to the controller's model
(`wbc.model.RobotModel.with_parameters`); the command is ``wbc identify``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml
from scipy.linalg import qr
from scipy.optimize import least_squares

from wbc.config import ConfigError, did_you_mean, load_scenario
from wbc.metrics_force import PayloadTruth
from wbc.model import RobotModel
from wbc.payload import SOURCES, PayloadBody, PayloadError, PayloadEstimator, wrench_regressor
from wbc.sim import Plant

#: the excitation's amplitude [rad] on a joint without a range (a continuous joint)
UNBOUNDED_REACH = 1.0

#: the joints a payload identification moves (the wrist's three, the last of the chain), the
#: period of its excitation and the recording [s]: a short motion
PAYLOAD_JOINTS = 3
PAYLOAD_PERIOD = 5.0
PAYLOAD_DURATION = 5.0

#: parameter scales of W in the prior: m [kg], m c [kg·m], I [kg·m²]
PARAMETER_SCALE = np.array([1.0, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01])


@dataclass
class Excitation:
    """q(t) = q₀ + Σ_l (a_l / (lω)) sin(lωt) − (b_l / (lω)) cos(lωt), per joint (module doc)."""

    q0: np.ndarray  # (n,)
    a: np.ndarray  # (n, L) [rad/s]
    b: np.ndarray  # (n, L) [rad/s]
    period: float  # T [s]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) at time t."""
        omega = 2.0 * math.pi / self.period
        harmonics = np.arange(1, self.a.shape[1] + 1) * omega
        s, c = np.sin(harmonics * t), np.cos(harmonics * t)
        q = self.q0 + (self.a / harmonics) @ s - (self.b / harmonics) @ c
        v = self.a @ c + self.b @ s
        acc = -(self.a * harmonics) @ s + (self.b * harmonics) @ c
        return q, v, acc


def stacked_regressor(model: RobotModel, samples) -> np.ndarray:
    """Y(q, v, a) (n_v × 10 n_bodies, τ − I_a a = Y π for the model's π; module doc) of each
    sample (q, v, a), stacked."""
    data = model.pin_model.createData()
    return np.vstack([pin.computeJointTorqueRegressor(model.pin_model, data, q, v, a).copy()
                      for q, v, a in samples])


def nominal_parameters(model: RobotModel) -> np.ndarray:
    """π₀: the model's inertial parameters, 10 per body (joint 1 … n), stacked."""
    return np.concatenate([model.pin_model.inertias[j].toDynamicParameters()
                           for j in range(1, model.pin_model.njoints)])


def _base_condition(Y: np.ndarray) -> tuple[float, int]:
    """(condition number of the identifiable columns of Y, each scaled to unit norm; rank)."""
    norms = np.linalg.norm(Y, axis=0)
    keep = norms > 1e-9 * max(norms.max(), 1e-300)
    Ys = Y[:, keep] / norms[keep]
    _, r, perm = qr(Ys, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > 1e-8 * diag[0]))
    base = Ys[:, perm[:rank]]
    s = np.linalg.svd(base, compute_uv=False)
    return float(s[0] / s[-1]), rank


def excitation(model: RobotModel, period: float = 10.0, harmonics: int = 5,
               candidates: int = 20, margin: float = 0.15, samples: int = 200,
               seed: int = 0, center: np.ndarray | None = None,
               moving: np.ndarray | None = None,
               condition: Callable[[Excitation, np.ndarray], float] | None = None,
               ) -> tuple[Excitation, float]:
    """The best of ``candidates`` random Fourier excitations (module doc) and its condition
    number: by default its base regressor's, else ``condition(motion, times)``. Each joint
    stays ``margin`` [rad] inside its range and below 60 % of its velocity limit; only the
    joints ``moving`` (a mask, default all) move, the others hold ``center``."""
    if model.nq != model.nv:
        raise ValueError("identification needs a fixed-base robot with one coordinate per joint")
    rng = np.random.default_rng(seed)
    lo, hi = model.q_min + margin, model.q_max - margin
    bounded = np.isfinite(lo) & np.isfinite(hi)
    middle = model.neutral().copy()
    middle[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    q0 = middle if center is None else np.clip(np.asarray(center, float), lo, hi)
    reach = np.where(bounded, np.minimum(q0 - lo, hi - q0), UNBOUNDED_REACH)
    v_cap = 0.6 * np.where(np.isfinite(model.v_max), model.v_max, 2.0)
    times = np.linspace(0.0, period, samples, endpoint=False)
    best, best_cond = None, math.inf
    for _ in range(candidates):
        a = rng.standard_normal((model.nv, harmonics))
        b = rng.standard_normal((model.nv, harmonics))
        if moving is not None:
            a[~moving], b[~moving] = 0.0, 0.0
        trial = Excitation(q0, a, b, period)
        traj = np.array([np.concatenate(trial.sample(t)) for t in times])
        n = model.nv
        dq = np.max(np.abs(traj[:, :n] - q0), axis=0)
        dv = np.max(np.abs(traj[:, n:2 * n]), axis=0)
        scale = np.minimum(reach / np.maximum(dq, 1e-12), v_cap / np.maximum(dv, 1e-12))
        scale[dv == 0] = 0.0
        trial = Excitation(q0, a * scale[:, None], b * scale[:, None], period)
        if condition is None:
            cond, _ = _base_condition(stacked_regressor(model, (trial.sample(t) for t in times)))
        else:
            cond = condition(trial, times)
        if cond < best_cond:
            best, best_cond = trial, cond
    return best, best_cond


@dataclass
class Recording:
    """Per control step k: the encoders' q, v, the acceleration over the step, the torque."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    source: str  # "joint torque sensors" or "actuators"
    #: per step, the readings of the sensors `record` was asked to keep (at the step's time)
    readings: list[dict[str, np.ndarray]] = field(default_factory=list)


def record(plant: Plant, model: RobotModel, motion: Excitation, duration: float,
           dt: float = 1e-3, kp: float = 400.0, kd: float = 40.0,
           keep: tuple[str, ...] = ()) -> Recording:
    """Run ``motion`` on the plant under computed torque on the nominal ``model`` (module doc);
    the readings of the sensors ``keep`` are kept per step too (``Recording.readings``)."""
    substeps = max(1, round(dt / plant.timestep))
    sensors = model.joint_torque_sensors
    use_sensors = len(sensors) == model.na
    q0, v0, _ = motion.sample(0.0)
    plant.reset(q0, v0)
    steps = round(duration / dt)
    ts, qs, vs, taus = [], [], [], []
    kept: list[dict[str, np.ndarray]] = []
    for k in range(steps + 1):
        t = k * dt
        q, v = plant.joint_state(t)
        if keep and k < steps:
            kept.append(plant.sensor_readings(list(keep), t))
        if k > 0:  # the torque held over the step that just ended
            if use_sensors:
                readings = plant.sensor_readings(sensors, t)
                taus.append(np.array([readings[n][0] for n in sensors]))
            else:
                taus.append(plant.applied_torques())
        ts.append(t)
        qs.append(q)
        vs.append(v)
        if k == steps:
            break
        q_d, v_d, a_d = motion.sample(t)
        model.update(q, v)
        tau = model.M @ (a_d + kd * (v_d - v) + kp * (q_d - q)) + model.h
        tau = np.clip(tau[model.actuated], -model.tau_max, model.tau_max)
        plant.apply_torques(tau, t)
        plant.step(substeps)
    q, v = np.array(qs), np.array(vs)
    acc = np.diff(v, axis=0) / dt
    tau_full = np.zeros((steps, model.nv))
    tau_full[:, model.actuated] = np.array(taus)
    return Recording(np.array(ts[:-1]), q[:-1], v[:-1], acc, tau_full,
                     "joint torque sensors" if use_sensors else "actuators", kept)


@dataclass
class Identified:
    """The fit: π per body (10 each, pinocchio's order), friction per joint, diagnostics."""

    parameters: np.ndarray  # (n_bodies, 10)
    viscous: np.ndarray  # b [N·m·s/rad]
    coulomb: np.ndarray  # τ_c [N·m]
    condition_number: float  # of the recording's base regressor
    rank: int
    residual_rms: float  # [N·m]
    samples: int


def _log_cholesky(inertia: pin.Inertia) -> np.ndarray:
    """z with LogCholeskyParameters(z) = the inertia (the pseudo-inertia's reverse Cholesky)."""
    J = pin.PseudoInertia.FromInertia(inertia).toMatrix()
    flip = np.eye(4)[::-1]
    U = flip @ np.linalg.cholesky(flip @ J @ flip) @ flip  # upper, J = U Uᵀ
    alpha = math.log(U[3, 3])
    U = U / U[3, 3]
    return np.array([alpha, math.log(U[0, 0]), math.log(U[1, 1]), math.log(U[2, 2]),
                     U[0, 1], U[1, 2], U[0, 2], U[0, 3], U[1, 3], U[2, 3]])


def fit(model: RobotModel, rec: Recording, v_min: float = 0.1, prior: float = 1e-8,
        every: int = 10) -> Identified:
    """The physically consistent least-squares fit of π, b, τ_c (module doc), on every
    ``every``-th sample."""
    n, bodies = model.nv, model.pin_model.njoints - 1
    index = np.arange(0, len(rec.t), every)
    Y = stacked_regressor(model, ((rec.q[k], rec.v[k], rec.a[k]) for k in index))
    armature = np.asarray(model.pin_model.armature, float)
    target = np.concatenate([rec.tau[k] - armature * rec.a[k] for k in index])
    v = np.concatenate([rec.v[k] for k in index])
    rows = np.abs(v) >= v_min  # Coulomb friction is sgn(v) only away from v = 0
    joint = np.tile(np.arange(n), len(index))
    F = np.zeros((len(v), 2 * n))
    F[np.arange(len(v)), joint] = v
    F[np.arange(len(v)), n + joint] = np.sign(v)
    Y, F, target = Y[rows], F[rows], target[rows]
    cond, rank = _base_condition(Y)
    pi0 = nominal_parameters(model)
    # the prior's weight relative to the data: λ N against N rows of torque at their RMS size
    tau_rms = float(np.sqrt(np.mean(target ** 2))) or 1.0
    weight = math.sqrt(prior * len(target)) * tau_rms * np.tile(1.0 / PARAMETER_SCALE, bodies)
    z0 = np.concatenate([_log_cholesky(model.pin_model.inertias[j])
                         for j in range(1, bodies + 1)])

    def parameters(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pis, jac = [], np.zeros((10 * bodies, 10 * bodies))
        for i in range(bodies):
            lc = pin.LogCholeskyParameters(z[10 * i:10 * i + 10])
            pis.append(lc.toDynamicParameters())
            jac[10 * i:10 * i + 10, 10 * i:10 * i + 10] = lc.calculateJacobian()
        return np.concatenate(pis), jac

    def residual(x: np.ndarray) -> np.ndarray:
        pi, _ = parameters(x[:10 * bodies])
        return np.concatenate([Y @ pi + F @ x[10 * bodies:] - target, weight * (pi - pi0)])

    def jacobian(x: np.ndarray) -> np.ndarray:
        _, dpi = parameters(x[:10 * bodies])
        top = np.hstack([Y @ dpi, F])
        bottom = np.hstack([weight[:, None] * dpi, np.zeros((10 * bodies, 2 * n))])
        return np.vstack([top, bottom])

    x0 = np.concatenate([z0, np.zeros(2 * n)])
    lower = np.concatenate([np.full(10 * bodies, -np.inf), np.zeros(2 * n)])
    with np.errstate(over="ignore", invalid="ignore"):  # a trial step that overflows is rejected
        solution = least_squares(residual, x0, jac=jacobian, bounds=(lower, np.inf),
                                 x_scale="jac", max_nfev=200)
    pi, _ = parameters(solution.x[:10 * bodies])
    friction = solution.x[10 * bodies:]
    fitted = Y @ pi + F @ friction - target
    return Identified(pi.reshape(bodies, 10), friction[:n], friction[n:], cond, rank,
                      float(np.sqrt(np.mean(fitted ** 2))), len(index))


def compare_with_plant(plant: Plant, model: RobotModel, count: int = 50, seed: int = 1,
                       margin: float = 0.15) -> dict[str, float]:
    """The model's g(q) and M(q) against the plant's (MuJoCo's ``qfrc_bias`` at v = 0 and
    ``mj_fullM``) at ``count`` random configurations inside the ranges: the largest relative
    errors ‖g − g_plant‖ / ‖g_plant‖ and ‖M − M_plant‖_F / ‖M_plant‖_F."""
    import mujoco

    rng = np.random.default_rng(seed)
    g_err, M_err = [], []
    data = mujoco.MjData(plant.model)
    lo = np.where(np.isfinite(model.q_min), model.q_min + margin, -math.pi)
    hi = np.where(np.isfinite(model.q_max), model.q_max - margin, math.pi)
    for _ in range(count):
        q = rng.uniform(lo, hi)
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(plant.model, data)
        M_plant = np.zeros((plant.model.nv, plant.model.nv))
        mujoco.mj_fullM(plant.model, data, M_plant)
        g_plant = data.qfrc_bias.copy()
        model.update(q, np.zeros(model.nv))
        if np.linalg.norm(g_plant) > 1e-9:  # a horizontal arm has none
            g_err.append(np.linalg.norm(model.g - g_plant) / np.linalg.norm(g_plant))
        M_err.append(np.linalg.norm(model.M - M_plant) / np.linalg.norm(M_plant))
    return {"gravity_rel_error_max": float(max(g_err)) if g_err else math.nan,
            "gravity_rel_error_median": float(np.median(g_err)) if g_err else math.nan,
            "mass_matrix_rel_error_max": float(max(M_err)),
            "mass_matrix_rel_error_median": float(np.median(M_err))}


def write_parameters(path: Path, model: RobotModel, result: Identified,
                     provenance: dict) -> None:
    """The YAML file ``controller: {model_parameters: …}`` reads: per joint the body's mass
    [kg], centre of mass [m] and rotational inertia about it [kg·m²] (xx, xy, yy, xz, yz, zz),
    in the joint frame, and its friction."""
    names = [model.pin_model.names[j] for j in range(1, model.pin_model.njoints)]
    bodies = {}
    for name, pi in zip(names, result.parameters, strict=True):
        inertia = pin.Inertia.FromDynamicParameters(pi)
        I = inertia.inertia
        bodies[name] = {"mass": float(inertia.mass),
                        "com": [float(x) for x in inertia.lever],
                        "inertia": [float(I[0, 0]), float(I[0, 1]), float(I[1, 1]),
                                    float(I[0, 2]), float(I[1, 2]), float(I[2, 2])],
                        "viscous_friction": float(result.viscous[names.index(name)]),
                        "coulomb_friction": float(result.coulomb[names.index(name)])}
    doc = {"description": "inertial parameters identified by wbc identify",
           **provenance,
           "condition_number": float(result.condition_number),
           "residual_rms_Nm": float(result.residual_rms),
           "bodies": bodies}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def identified_model(model: RobotModel, result: Identified) -> RobotModel:
    """The model with the fitted bodies and friction (`RobotModel.with_parameters`)."""
    bodies, friction = {}, {}
    for j, pi in enumerate(result.parameters, start=1):
        inertia = pin.Inertia.FromDynamicParameters(pi)
        name = model.pin_model.names[j]
        bodies[name] = (inertia.mass, inertia.lever, inertia.inertia)
        friction[name] = (float(result.viscous[j - 1]), float(result.coulomb[j - 1]))
    return model.with_parameters(bodies, friction)


# --------------------------------------------------------------------------- payloads
def payload_condition(model: RobotModel, frame: str) -> Callable[[Excitation, np.ndarray], float]:
    """A scorer for `excitation`: the base condition number (`_base_condition`) of the
    payload's wrench regressor Y(v_s, a_s − a_g) (`wbc.payload`) stacked over the sampled
    times."""
    pin_model, fid = model.pin_model, model.frame_id(frame)
    data = pin_model.createData()

    def condition(motion: Excitation, times: np.ndarray) -> float:
        Y = np.vstack([wrench_regressor(pin_model, data, fid, *motion.sample(t))[0]
                       for t in times])
        return _base_condition(Y)[0]

    return condition


def identify_payload(plant: Plant, model: RobotModel, frame: str, motion: Excitation,
                     duration: float, dt: float = 1e-3, source: str = "ft"
                     ) -> tuple[PayloadBody, PayloadEstimator]:
    """Run ``motion`` on the plant (`record`) and fit the payload beyond ``frame`` over the
    whole recording (`wbc.payload.PayloadEstimator` without forgetting): the payload the
    model does not carry, from the F/T sensor on the frame (``source: ft``) or from the joint
    torque sensors."""
    estimator = PayloadEstimator(model, frame, source, dt, memory_s=None)
    rec = record(plant, model, motion, duration, dt=dt, keep=estimator.sensors)
    for q, v, readings in zip(rec.q, rec.v, rec.readings, strict=True):
        estimator.update(q, v, readings)
    return estimator.solve(), estimator


def write_payload(path: Path, frame: str, body: PayloadBody, provenance: dict) -> None:
    """The YAML file ``controller: {model_parameters: …}`` reads, with one payload: at
    ``frame``, its mass [kg], centre of mass [m] and rotational inertia about it [kg·m²]
    (xx, xy, yy, xz, yz, zz), in the frame's axes."""
    I = body.inertia
    doc = {"description": "a payload identified by wbc identify --payload", **provenance,
           "payloads": {frame: {"mass": float(body.mass),
                                "com": [float(x) for x in body.com],
                                "inertia": [float(I[0, 0]), float(I[0, 1]), float(I[1, 1]),
                                            float(I[0, 2]), float(I[1, 2]), float(I[2, 2])]}}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False))


def _cmd_identify_payload(args: argparse.Namespace, scenario, start: float) -> int:
    model, plant, frame = scenario.model, scenario.plant, args.payload
    if not model.has_frame(frame):
        raise ConfigError("--payload", None, "", f"found {frame!r}; expected a frame of the "
                          f"robot (an MJCF site){did_you_mean(frame, model.frame_names())}")
    moving = np.zeros(model.nv, dtype=bool)
    moving[-PAYLOAD_JOINTS:] = True
    condition = payload_condition(model, frame)
    motion, cond = excitation(model, period=args.period, harmonics=3,
                              candidates=args.candidates, seed=args.seed,
                              center=scenario.q0, moving=moving, condition=condition)
    print(f"excitation: the last {PAYLOAD_JOINTS} joints about the scenario's initial "
          f"configuration, period {motion.period:g} s, 3 harmonics, payload regressor condition "
          f"number {cond:.1f} (best of {args.candidates})")
    try:
        duration = args.duration
        body, estimator = identify_payload(plant, model, frame, motion, duration,
                                           dt=scenario.controller.dt, source=args.source)
    except PayloadError as exc:
        raise ConfigError("--source", None, "", str(exc)) from None
    print(f"recorded {estimator.samples} samples ({duration:g} s) from "
          f"{', '.join(estimator.sensors)}")
    true_mass, true_com = PayloadTruth(plant, model, frame).payload()
    com_error = 1e3 * float(np.linalg.norm(body.com - true_com))
    mass_error = abs(body.mass - true_mass) / true_mass if true_mass > 0 else math.nan
    print(f"payload at {frame}: mass {body.mass:.4f} kg, centre of mass "
          f"[{', '.join(f'{x:.4f}' for x in body.com)}] m (frame axes)")
    print(f"the plant's: mass {true_mass:.4f} kg, centre of mass "
          f"[{', '.join(f'{x:.4f}' for x in true_com)}] m: mass "
          f"{100 * mass_error:.2f} % off, centre of mass {com_error:.2f} mm off")
    if args.out:
        write_payload(Path(args.out), frame, body, {
            "scenario": str(args.scenario), "variant": args.variant,
            "settings": list(args.set or []), "duration_s": duration,
            "condition_number": cond, "mass_rel_error": mass_error,
            "com_error_mm": com_error})
        print(f"payload: {args.out} (controller: {{model_parameters: {args.out}}})")
    print(f"{time.perf_counter() - start:.0f} s")
    return 0


def cmd_identify(args: argparse.Namespace) -> int:
    """``wbc identify SCENARIO.yaml``: excite the scenario's plant (its robot, scene and model
    mismatch; not its task stack), fit, compare with the plant, write ``--out``."""
    payload = args.payload is not None
    if args.duration is None:
        args.duration = PAYLOAD_DURATION if payload else 30.0
    if args.period is None:
        args.period = PAYLOAD_PERIOD if payload else 10.0
    if args.duration <= 0 or args.period <= 0 or args.candidates < 1:
        raise ConfigError("--duration/--candidates", None, "",
                          "expected a duration and a period > 0 [s] and at least one candidate")
    start = time.perf_counter()
    scenario = load_scenario(Path(args.scenario), args.variant, settings=args.set or [])
    model, plant = scenario.model, scenario.plant
    if model.nq != model.nv or model.unactuated.size:
        raise ConfigError(args.scenario, None, "robot", "wbc identify needs a fixed-base robot "
                          "whose every joint is actuated, with one coordinate each (an arm)")
    plant.disturbances = []  # the excitation alone: no pushes
    if args.payload:
        return _cmd_identify_payload(args, scenario, start)
    motion, cond = excitation(model, period=args.period, candidates=args.candidates,
                              seed=args.seed)
    print(f"excitation: {model.nv} joints, period {args.period:g} s, {motion.a.shape[1]} "
          f"harmonics, base regressor condition number {cond:.1f} (best of "
          f"{args.candidates})")
    rec = record(plant, model, motion, args.duration, dt=scenario.controller.dt)
    print(f"recorded {len(rec.t)} steps ({args.duration:g} s), torques from the {rec.source}")
    result = fit(model, rec)
    parameters = 10 * (model.pin_model.njoints - 1)
    print(f"fit: {result.samples} samples, rank {result.rank} of {parameters} parameters, "
          f"condition number {result.condition_number:.1f}, torque residual "
          f"{result.residual_rms:.4f} N·m RMS")
    identified = identified_model(model, result)
    rows = [("nominal model", compare_with_plant(plant, model)),
            ("identified model", compare_with_plant(plant, identified))]
    print(f"{'against the plant (50 random states)':38s} {'g max':>8s} {'g median':>9s} "
          f"{'M max':>8s} {'M median':>9s}")
    def percent(value: float, width: int) -> str:  # n/a: no gravity torque (a horizontal arm)
        return f"{'n/a':>{width}s} " if math.isnan(value) else f"{100 * value:{width - 1}.2f}% "

    for label, c in rows:
        print(f"{label:38s} {percent(c['gravity_rel_error_max'], 8)}"
              f"{percent(c['gravity_rel_error_median'], 9)}"
              f"{percent(c['mass_matrix_rel_error_max'], 8)}"
              f"{percent(c['mass_matrix_rel_error_median'], 9)}")
    names = [model.pin_model.names[j] for j in range(1, model.pin_model.njoints)]
    print("friction: " + ", ".join(f"{n} b {b:.3f} τc {c:.3f}" for n, b, c in
                                   zip(names, result.viscous, result.coulomb, strict=True)))
    if args.out:
        write_parameters(Path(args.out), model, result, {
            "scenario": str(args.scenario), "variant": args.variant,
            "settings": list(args.set or []), "duration_s": args.duration,
            "gravity_rel_error_max": rows[1][1]["gravity_rel_error_max"],
            "mass_matrix_rel_error_max": rows[1][1]["mass_matrix_rel_error_max"]})
        print(f"parameters: {args.out} (controller: {{model_parameters: {args.out}}})")
    print(f"{time.perf_counter() - start:.0f} s")
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO.yaml",
                   help="the robot, scene and plant (model mismatch, friction, sensors) to "
                   "identify; its task stack is not used")
    p.add_argument("--variant", metavar="V")
    p.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a key of the scenario (as wbc run --set)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="recorded excitation [s] (default 30; with --payload 5)")
    p.add_argument("--period", type=float, default=None, metavar="S",
                   help="the excitation's period [s] (default 10; with --payload 5)")
    p.add_argument("--candidates", type=int, default=20, metavar="N",
                   help="random excitations compared by condition number (default 20)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--payload", metavar="FRAME",
                   help="identify the payload beyond FRAME (a wrist F/T sensor's site) instead "
                   "of the robot: a short motion of the last joints, the payload's mass, "
                   "centre of mass and inertia written to --out")
    p.add_argument("--source", choices=SOURCES, default="ft",
                   help="with --payload: the F/T sensor on FRAME (ft, default) or the joint "
                   "torque sensors")
    p.add_argument("--out", metavar="FILE.yaml", help="write the identified parameters")
