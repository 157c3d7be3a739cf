"""Scenario runner: a controller against the MuJoCo plant for a duration, then its metrics.

A `Scenario` is the fully built run (robot model, tasks with references, formulation, plant
with its mismatch and disturbances, thresholds); `wbc.config` builds it from YAML. `run`
executes it headless and returns a `RunResult` with every metric, and every expectation
checked against its threshold.

Metrics (names as used under ``expect:`` in a scenario file):

- ``<task>.position_rms_mm``, ``<task>.position_max_mm``: frame-position or CoM error of a
  task, from the plant's true state, against the task's reference at the same time;
- ``<task>.orientation_rms_deg``, ``<task>.orientation_max_deg``: angle of R_d Rᵀ;
- ``<task>.joint_rms_rad``: posture error norm;
- a frame task in cylindrical or spherical coordinates: ``<task>.radius_rms_mm``,
  ``.arc_rms_mm`` (ρ_d Δθ), ``.height_rms_mm``, or ``.azimuth_arc_rms_mm``, ``.polar_arc_rms_mm``;
  in Euler angles ``<task>.angles_rms_deg`` (the norm of the angles' error) beside
  ``.orientation_rms_deg`` (each with its ``_max_``);
- ``joints.range_violation_max_rad``: largest excursion of a joint beyond its range;
- ``joints.velocity_ratio_max``: largest |v_j| / v_max,j of an actuated joint (the plant's
  true velocity over the model's velocity limit; 0 for a joint without one);
- ``torques.limit_ratio_max``: largest |τ| / limit of the torques the controller sent;
- ``torques.rate_max_Nm_per_s``: largest |Δτ| / Δt between control steps;
- ``solver.failures``: control steps whose formulation failed (fallback used);
- ``controller.safe_mode``: 1 if the controller latched its safe mode (see `wbc.controller`);
- ``osc.clipped_steps``: steps where analytic OSC had to clip a torque;
- ``torques.non_finite_steps``: steps at which the plant was sent a non-finite torque;
- ``events.<name>``, ``events.total``: steps at which the sensor monitor raised each event
  (`wbc.monitor.EVENTS`), and steps with any; a run without faults is checked for
  ``events.total`` ≤ 0 unless its file bounds it itself (zero false positives);
- ``fallbacks.<kind>``, ``fallbacks.total``: the fallbacks the controller took, by kind
  (`wbc.controller.FALLBACKS`: ``pinned_retry``, ``solver_retry``,
  ``solver_fallback``, ``partial``, ``safe``, ``safe_mode_steps``), and their sum; a run without
  faults is checked for ``fallbacks.total`` ≤ 0 unless its file bounds it itself (nothing
  handed to a second attempt unseen);
- with faults (`wbc.faults`): ``faults.detection_latency_ms`` (the largest over the faults of the
  time from a fault's first sample to the first event in [start, end + 0.1 s]; NaN if a fault
  raised none), ``faults.undetected`` (faults with no event there), ``faults.false_positives``
  (steps with an event outside every such window); ``fault_recovery`` (a ``metrics:`` type) adds
  the recovery time and the worst deviation of a tracking error;
- ``controller.step_median_us``, ``controller.step_p99_us``, ``controller.step_max_us``:
  wall time of one controller step (not a benchmark: see ``wbc bench``).

Each expectation may give ``after_s``: the metric is then taken over t ≥ after_s only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc.controller import FALLBACKS, Controller
from wbc.model import RobotModel
from wbc.monitor import EVENTS
from wbc.sim import Disturbance, Plant


@dataclass(frozen=True)
class Expectation:
    metric: str
    max: float | None = None
    min: float | None = None
    after_s: float = 0.0

    def holds(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.max is not None and value > self.max:
            return False
        return not (self.min is not None and value < self.min)

    def describe(self) -> str:
        parts = []
        if self.min is not None:
            parts.append(f">= {self.min:g}")
        if self.max is not None:
            parts.append(f"<= {self.max:g}")
        text = " and ".join(parts)
        return text + (f" (t >= {self.after_s:g} s)" if self.after_s else "")


@dataclass
class Check:
    expectation: Expectation
    value: float
    passed: bool


@dataclass
class Scenario:
    name: str
    description: str
    source: Path | None
    model: RobotModel
    controller: Controller
    plant: Plant
    q0: np.ndarray
    duration: float
    expectations: list[Expectation]
    formulation: str
    solver: str
    seed: int = 0
    settings: dict[str, Any] = field(default_factory=dict)
    metric_providers: list[MetricProvider] = field(default_factory=list)


@dataclass
class RunResult:
    scenario: str
    formulation: str
    solver: str
    seed: int
    duration: float
    steps: int
    metrics: dict[str, float]
    checks: list[Check]
    series: dict[str, np.ndarray]
    wall_time_s: float

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def real_time_factor(self) -> float:
        return self.duration / self.wall_time_s if self.wall_time_s > 0 else math.inf


class Recorder:
    """Per-control-step time series, preallocated."""

    def __init__(self, steps: int) -> None:
        self.steps = steps
        self.k = 0
        self.data: dict[str, np.ndarray] = {}

    def put(self, name: str, value: float | np.ndarray) -> None:
        arr = self.data.get(name)
        if arr is None:
            shape = (self.steps, *np.shape(value))
            arr = self.data[name] = np.full(shape, np.nan)
        arr[self.k] = value

    def next(self) -> None:
        self.k += 1

    def series(self) -> dict[str, np.ndarray]:
        return {name: arr[:self.k] for name, arr in self.data.items()}


StepHook = Callable[[float, Plant, Controller, Any], None]


class MetricProvider:
    """Extra metrics of a scenario (contacts, forces, …): record per step, reduce at the end.

    ``record`` may read the plant's internals (it is judging, not controlling) and writes
    series with ``rec.put(name, value)``; ``compute`` reduces the series over the samples
    ``sel`` (a boolean mask over the steps) into named metrics.
    """

    def record(self, t: float, plant: Plant, truth: RobotModel, controller: Controller,
               output: Any, rec: Recorder) -> None:
        raise NotImplementedError

    def missing(self, controller: Controller) -> str | None:
        """What the controller lacks for this metric (a sentence), or None; checked when the
        scenario loads, so that the mistake is reported at the metric's entry."""
        return None

    def compute(self, series: dict[str, np.ndarray], sel: np.ndarray) -> dict[str, float]:
        raise NotImplementedError


METRIC_TYPES: dict[str, type[MetricProvider]] = {}


def register_metric(type_name: str) -> Callable[[type[MetricProvider]], type[MetricProvider]]:
    """Class decorator: a metric provider usable in a scenario's ``metrics:`` list by type."""

    def decorate(cls: type[MetricProvider]) -> type[MetricProvider]:
        if type_name in METRIC_TYPES:
            raise ValueError(f"metric type {type_name!r} is registered twice")
        METRIC_TYPES[type_name] = cls
        cls.type_name = type_name
        return cls

    return decorate


@register_metric("fault_recovery")
class FaultRecoveryMetric(MetricProvider):
    """How a tracking error (a recorded scalar series, e.g. ``tool.position`` [m]) recovers from
    the scenario's faults (truth: the series judge the plant's true state).

    With T_e the end of the last fault (its last sample + one period): ``<name>.recovery_s`` is
    the time after T_e until the error is at or below ``threshold`` (the series' units) for the
    rest of the run (0 if it never left it; the run's remaining time plus one period if it never
    came back), and ``<name>.worst`` the largest error from the first fault's start to the end
    of the run. Without faults, neither is reported.
    """

    def __init__(self, error: str, threshold: float, name: str = "recovery") -> None:
        if not threshold > 0:
            raise ValueError(f"threshold must be > 0, got {threshold}")
        self.error, self.threshold, self.name = error, float(threshold), name

    def record(self, t, plant, truth, controller, output, rec) -> None:
        pass  # reads the series the loop records

    def compute(self, series, sel) -> dict[str, float]:
        windows = fault_windows(series)
        if not windows or self.error not in series:
            return {}
        t, error = series["t"], series[self.error]
        period = float(t[1] - t[0]) if t.size > 1 else 0.0
        start = min(first for first, _ in windows)
        end = max(last for _, last in windows) + period
        after = t >= end - 1e-12
        bad = np.flatnonzero(after & ~(error <= self.threshold))
        recovery = float(t[bad[-1]] + period - end) if bad.size else 0.0
        span = t >= start - 1e-12
        return {f"{self.name}.recovery_s": max(recovery, 0.0),
                f"{self.name}.worst": float(np.max(error[span])) if span.any() else math.nan}


def control_steps(scenario: Scenario) -> tuple[int, int]:
    """(control steps of the run, plant substeps per control step).

    The run has N = round(T / Δt) control steps of Δt = the controller's period, each advancing
    the plant by n = round(Δt / h) substeps of its timestep h; raises `ValueError` unless
    n h = Δt (to 1e-9 s).
    """
    dt = scenario.controller.dt
    timestep = scenario.plant.timestep
    substeps = max(1, round(dt / timestep))
    if abs(substeps * timestep - dt) > 1e-9:
        raise ValueError(f"control period {dt} s is not a multiple of the plant timestep "
                         f"{timestep} s")
    return round(scenario.duration / dt), substeps


def simulate(scenario: Scenario, rec: Recorder, on_step: StepHook | None = None,
             progress: Callable[[float, float], None] | None = None) -> float:
    """The closed loop of `run`, writing each control step into ``rec``; its wall time [s].

    Per step k (t = k Δt): sense, ``controller.step``, apply τ, judge the plant's true state
    (``rec.put`` of t, q, τ, |τ|/limit, ok, safe mode, clipping, step time, the step's
    events and fallbacks (counts by kind, `FALLBACKS` order), every tracked
    task's errors, every metric provider's series), ``on_step``, advance the plant, then
    ``rec.next()``. ``rec`` decides what is kept: `Recorder` keeps every step; a recorder whose
    ``next`` reduces and reuses a bounded buffer (`wbc.soak`) keeps memory flat.
    """
    import time

    controller, plant, model = scenario.controller, scenario.plant, scenario.model
    dt = controller.dt
    steps, substeps = control_steps(scenario)
    truth = model.copy()  # judged at the plant's true state
    if controller.monitor is None:  # the loop runs the controller with its sensor monitor
        controller.enable_monitor()
    plant.reset(scenario.q0)
    controller.initialize(scenario.q0)
    tracked = [t for t in controller.tasks if hasattr(t, "tracking_errors")]
    limit = np.maximum(np.abs(model.tau_min), np.abs(model.tau_max))
    sensor_names = controller.sensor_names
    faults = list(plant.faults)
    sent = pending = out = None  # the torque the plant holds; a late step's torque
    wall0 = time.perf_counter()
    for k in range(steps):
        t = k * dt
        for i, fault in enumerate(faults):  # before sensing: a spike's sample ends it
            rec.put(f"fault.{i}.active", 1.0 if fault.active(t) else 0.0)
        q, v = plant.joint_state(t)
        readings = plant.sensor_readings(sensor_names, t)
        timing = plant.faults.timing(t) if faults else None
        events: tuple[str, ...] = ()
        fallbacks: tuple[str, ...] = ()
        if timing == "step_skipped" and out is not None:
            tau = sent  # no step: the plant holds the last torque
        else:
            late = timing == "step_late"
            out = controller.step(t, q, v, readings, clock=t + dt if late else t)
            events, fallbacks = out.events, out.fallbacks
            if late and sent is not None:  # its torque reaches the plant one period later
                tau, pending = (sent if pending is None else pending), out.tau
            else:
                tau, pending = out.tau, None
        plant.apply_torques(tau, t)
        sent = tau
        q, v = plant.true_joint_state()  # metrics judge the true state, not the sensed one
        truth.update(q, v)
        rec.put("t", t)
        rec.put("q", q)
        rec.put("v", v)
        rec.put("tau", tau)
        rec.put("tau_ratio", float(np.max(np.abs(tau) / limit)))
        rec.put("ok", 1.0 if out.ok else 0.0)
        rec.put("safe_mode", 1.0 if controller.safe_mode else 0.0)
        rec.put("clipped", float(out.solution.clipped if out.solution else 0))
        rec.put("step_us", out.timing_us.get("total", np.nan))
        rec.put("events", float(len(events)))
        for name in EVENTS:
            rec.put(f"event.{name}", 1.0 if name in events else 0.0)
        rec.put("fallbacks", _fallback_counts(fallbacks))
        for task in tracked:
            for component, value in task.tracking_errors(truth, t).items():
                rec.put(f"{task.name}.{component}", value)
        for provider in scenario.metric_providers:
            provider.record(t, plant, truth, controller, out, rec)
        if on_step is not None:
            on_step(t, plant, controller, out)
        plant.step(substeps)
        rec.next()
        if progress is not None and (k % 250 == 0 or k == steps - 1):
            progress((k + 1) * dt, time.perf_counter() - wall0)
    return time.perf_counter() - wall0


def run(scenario: Scenario, on_step: StepHook | None = None,
        progress: Callable[[float, float], None] | None = None) -> RunResult:
    """Run ``scenario`` to its duration; ``on_step`` sees every control step (logging)."""
    model = scenario.model
    steps, _ = control_steps(scenario)
    rec = Recorder(steps)
    wall = simulate(scenario, rec, on_step, progress)
    series = rec.series()
    metrics = compute_metrics(series, model, 0.0, scenario.metric_providers)
    checks = []
    expectations = list(scenario.expectations)
    if not scenario.plant.faults:
        for default in ("events.total", "fallbacks.total"):  # no false positive, no fallback
            if not any(e.metric == default for e in expectations):
                expectations.append(Expectation(default, max=0.0))
    for e in expectations:
        value = compute_metrics(series, model, e.after_s,
                                scenario.metric_providers).get(e.metric, math.nan)
        checks.append(Check(e, value, e.holds(value)))
    return RunResult(scenario=scenario.name, formulation=scenario.formulation,
                     solver=scenario.solver, seed=scenario.seed,
                     duration=steps * scenario.controller.dt, steps=steps, metrics=metrics,
                     checks=checks, series=series, wall_time_s=wall)


#: a task's tracking-error components (`tracking_errors`' keys) → (unit, scale from SI): the
#: metrics ``<task>.<component>_rms_<unit>``, ``…_max_<unit>``; the lengths of a position in
#: cylindrical or spherical coordinates and the norm of Euler-angle errors (wbc.tasks.frame)
ERROR_UNITS = {"position": ("mm", 1e3), "orientation": ("deg", 180.0 / math.pi),
               "joint": ("rad", 1.0), "radius": ("mm", 1e3), "arc": ("mm", 1e3),
               "height": ("mm", 1e3), "azimuth_arc": ("mm", 1e3), "polar_arc": ("mm", 1e3),
               "angles": ("deg", 180.0 / math.pi)}


def compute_metrics(series: dict[str, np.ndarray], model: RobotModel, after_s: float,
                    providers: list[MetricProvider] = ()) -> dict[str, float]:
    """Every metric over the samples with t ≥ after_s (see the module docstring)."""
    t = series["t"]
    sel = t >= after_s - 1e-12
    out: dict[str, float] = {}
    for name, values in series.items():
        task, _, component = name.rpartition(".")
        if not task or component not in ERROR_UNITS:
            continue
        unit, scale = ERROR_UNITS[component]
        v = values[sel] * scale
        out[f"{task}.{component}_rms_{unit}"] = _rms(v)
        out[f"{task}.{component}_max_{unit}"] = float(np.max(v)) if v.size else math.nan
    q = series["q"][sel]
    excess = np.maximum(q - model.q_max, model.q_min - q)
    out["joints.range_violation_max_rad"] = float(max(np.max(excess, initial=0.0), 0.0))
    if "v" in series:
        ratio = np.abs(series["v"][sel][:, model.actuated]) / model.v_max[model.actuated]
        out["joints.velocity_ratio_max"] = float(np.max(ratio, initial=0.0))
    out["torques.limit_ratio_max"] = float(np.max(series["tau_ratio"][sel], initial=0.0))
    tau, t_sel = series["tau"][sel], t[sel]
    if len(t_sel) > 1:
        rate = np.abs(np.diff(tau, axis=0)) / np.diff(t_sel)[:, None]
        out["torques.rate_max_Nm_per_s"] = float(np.max(rate))
    out["torques.non_finite_steps"] = float(np.sum(~np.all(np.isfinite(tau), axis=1)))
    out["solver.failures"] = float(np.sum(series["ok"][sel] == 0.0))
    for name in EVENTS:
        if f"event.{name}" in series:
            out[f"events.{name}"] = float(np.sum(series[f"event.{name}"][sel]))
    if "events" in series:
        out["events.total"] = float(np.sum(series["events"][sel] > 0))
    if "fallbacks" in series:
        taken = np.sum(series["fallbacks"][sel], axis=0)
        for kind, count in zip(FALLBACKS, taken, strict=True):
            out[f"fallbacks.{kind}"] = float(count)
        out["fallbacks.total"] = float(np.sum(taken))
    out.update(_fault_metrics(series))
    out["controller.safe_mode"] = float(np.max(series["safe_mode"][sel], initial=0.0))
    out["osc.clipped_steps"] = float(np.sum(series["clipped"][sel] > 0))
    step_us = series["step_us"][sel]
    if step_us.size:
        out["controller.step_median_us"] = float(np.median(step_us))
        out["controller.step_p99_us"] = float(np.percentile(step_us, 99))
        out["controller.step_max_us"] = float(np.max(step_us))
    for provider in providers:
        out.update(provider.compute(series, sel))
    return out


#: how long after a fault's end an event still counts as its detection [s]
FAULT_TAIL_S = 0.1


def fault_windows(series: dict[str, np.ndarray]) -> list[tuple[float, float]]:
    """(first, last) sample time of each fault's activity (``fault.<i>.active`` series)."""
    t, out, i = series["t"], [], 0
    while f"fault.{i}.active" in series:
        active = np.flatnonzero(series[f"fault.{i}.active"] > 0.5)
        if active.size:
            out.append((float(t[active[0]]), float(t[active[-1]])))
        i += 1
    return out


def _fault_metrics(series: dict[str, np.ndarray]) -> dict[str, float]:
    windows = fault_windows(series)
    if not windows or "events" not in series:
        return {}
    t, flagged = series["t"], series["events"] > 0
    inside = np.zeros(t.size, dtype=bool)
    latencies, undetected = [], 0
    for first, last in windows:
        window = (t >= first - 1e-12) & (t <= last + FAULT_TAIL_S + 1e-12)
        inside |= window
        hits = np.flatnonzero(window & flagged)
        if hits.size:
            latencies.append((t[hits[0]] - first) * 1e3)
        else:
            undetected += 1
    return {"faults.detection_latency_ms": max(latencies) if not undetected else math.nan,
            "faults.undetected": float(undetected),
            "faults.false_positives": float(np.sum(flagged & ~inside))}


_NO_FALLBACK = np.zeros(len(FALLBACKS))


def _fallback_counts(fallbacks: tuple[str, ...]) -> np.ndarray:
    """How many of each kind of `FALLBACKS` a step's list holds."""
    if not fallbacks:
        return _NO_FALLBACK
    return np.array([fallbacks.count(kind) for kind in FALLBACKS], dtype=float)


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v**2))) if v.size else math.nan


__all__ = ["Check", "Disturbance", "Expectation", "Recorder", "RunResult", "Scenario",
           "compute_metrics", "control_steps", "run", "simulate"]

