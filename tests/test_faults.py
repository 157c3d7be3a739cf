"""Faults in the loop: injection (wbc.faults, the plant and the loop), detection (wbc.monitor in
front of both backends), the fault metrics, and the ``faults:`` schema's messages."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wbc.cases import run_case
from wbc.cli import main
from wbc.config import ConfigError, load_scenario
from wbc.controller import Controller
from wbc.estimation import MomentumObserver
from wbc.faults import Fault, FaultSet
from wbc.formulations import make_formulation
from wbc.monitor import MonitorSettings, SensorMonitor
from wbc.resources import data_root
from wbc.scenario import FaultRecoveryMetric, compute_metrics
from wbc.sim import Plant
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

ROOT = data_root()  # the shipped files (package data)
SUPPORT = Path(__file__).parent / "config_errors" / "_support" / "scenario.yaml"
DT = 1e-3


# ---------------------------------------------------------------------------- the schema
def _with_faults(tmp_path: Path, faults: str) -> Path:
    text = SUPPORT.read_text().replace("robots/", f"{ROOT}/robots/").replace(
        "_support/", f"{SUPPORT.parent}/")
    path = tmp_path / "scenario.yaml"
    path.write_text(text + f"faults:\n{faults}")
    return path


@pytest.mark.parametrize(("entry", "message"), [
    ("  - {type: encoder_drop, joint: wam_j2, start: 1.0, duration: 0.01}",
     "faults[0].type: found 'encoder_drop'; expected one of encoder_dropout"),
    ("  - {type: encoder_dropout, joint: wam_j9, start: 1.0, duration: 0.01}",
     "faults[0].joint: found 'wam_j9'; expected one of wam_j1"),
    ("  - {type: encoder_dropout, joint: wam_j2, start: 1.0}",
     "faults[0]: missing required key 'duration'"),
    ("  - {type: sensor_nan, sensor: ft, start: 1.0, duration: 0.01}",
     "faults[0].sensor: found 'ft'; expected one of tau_wam_j1"),
    ("  - {type: actuator_weak, joint: wam_j2, start: 1.0, duration: 0.1, fraction: 1}",
     "faults[0].fraction: found 1; expected a number in [0, 1)"),
    ("  - {type: encoder_spike, joint: wam_j2, start: 1.0, offset: 0.1, duration: 0.01}",
     "faults[0].duration: unknown key; allowed here: joint, offset, start, type"),
    ("  - {type: step_late, start: -1, duration: 0.01}",
     "faults[0].start: found -1; expected a number >= 0"),
])
def test_fault_schema_names_file_line_key_and_what_is_allowed(tmp_path, entry, message):
    path = _with_faults(tmp_path, entry)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    text = str(info.value)
    assert message in text
    assert text.startswith(f"{path}:"), text  # file:line first
    assert main(["validate", str(path)]) == 2


# ---------------------------------------------------------------------------- injection
@pytest.fixture(scope="module")
def plant(wam):
    return Plant(ROOT / "robots/wam/scene_wall.xml", wam)


def _run_plant(plant, wam, faults: list[Fault], steps: int, tau_fn=None):
    """Drive the plant with gravity torques; (sensed, true) joint states and readings."""
    plant.faults = FaultSet(faults)
    plant.reset(wam.keyframe("ready"))
    sensed, true, readings = [], [], []
    for k in range(steps):
        t = k * DT
        sensed.append(plant.joint_state(t))
        true.append(plant.true_joint_state())
        readings.append(plant.sensor_readings(["ft_force", "tau_wam_j2"], t))
        tau = np.zeros(7) if tau_fn is None else tau_fn(t)
        plant.apply_torques(tau, t)
        plant.step(1)
    plant.faults = FaultSet()
    return sensed, true, readings


def test_encoder_dropout_freezes_and_spike_offsets_one_sample(plant, wam):
    j2 = wam.joint_index("wam_j2")
    faults = [Fault("encoder_dropout", 0.010, 0.005, joint="wam_j2"),
              Fault("encoder_spike", 0.020, joint="wam_j4", offset=0.1)]
    sensed, true, _ = _run_plant(plant, wam, faults, 30)  # falls under gravity: it moves
    for k in range(30):
        q, v = sensed[k]
        if 10 <= k < 15:  # frozen at the reading of sample 9
            assert q[j2[0]] == true[9][0][j2[0]] and v[j2[1]] == true[9][1][j2[1]]
            assert q[j2[0]] != true[k][0][j2[0]]
        else:
            assert q[j2[0]] == true[k][0][j2[0]]
        j4 = wam.joint_index("wam_j4")[0]
        assert q[j4] - true[k][0][j4] == pytest.approx(0.1 if k == 20 else 0.0, abs=1e-15)


def test_sensor_faults_and_actuator_faults_against_mujoco(plant, wam):
    faults = [Fault("sensor_stale", 0.005, 0.005, sensor="tau_wam_j2"),
              Fault("sensor_nan", 0.015, 0.003, sensor="ft_force"),
              Fault("actuator_weak", 0.0, 0.010, joint="wam_j2", fraction=0.25),
              Fault("actuator_saturation", 0.010, 0.010, joint="wam_j4", limit=0.5)]
    tau = np.array([1.0, 8.0, 1.0, 2.0, 0.1, 0.1, 0.1])
    _, _, readings = _run_plant(plant, wam, faults, 25, lambda t: tau * (1 + t))
    for k in range(1, 25):
        t = k * DT
        measured = readings[k]["tau_wam_j2"][0]
        if 5 <= k < 10:  # stale: the reading of sample 4
            assert measured == readings[4]["tau_wam_j2"][0]
        else:  # MuJoCo's actuator force over the last interval: a quarter while weak
            expected = tau[1] * (1 + t - DT) * (0.25 if k - 1 < 10 else 1.0)
            assert measured == pytest.approx(expected, rel=1e-12)
        assert np.all(np.isnan(readings[k]["ft_force"])) == (15 <= k < 18)
    # saturation: MuJoCo applied ±0.5 on J4 during [10, 20) ms
    plant.faults = FaultSet([Fault("actuator_saturation", 0.0, 1.0, joint="wam_j4", limit=0.5)])
    plant.apply_torques(tau, 0.0)
    plant.step(1)
    assert plant.applied_torques()[3] == pytest.approx(0.5)
    plant.faults = FaultSet()


# ---------------------------------------------------------------------------- detection
def _monitor(wam, **settings) -> SensorMonitor:
    m = SensorMonitor(wam, DT, MonitorSettings(**settings))
    m.reset(wam.keyframe("ready"))
    return m


def test_encoder_tests_hold_the_prediction_and_reacquire(wam):
    """A joint moving at constant velocity: no event; frozen for 5 samples: encoder_frozen
    from the first, the held reading is the constant-velocity extrapolation (zero commanded
    acceleration: q̂ = q + v Δt exactly); a spike: encoder_jump on that sample only."""
    m = _monitor(wam)
    q0, v = wam.keyframe("ready"), np.linspace(0.1, 0.7, 7)
    m.sent(np.zeros(7), np.zeros(7))
    seen = []
    for k in range(40):
        q = q0 + v * k * DT
        qs, vs = q.copy(), v.copy()
        if 10 <= k < 15:
            qs[1], vs[1] = q0[1] + v[1] * 9 * DT, v[1]  # frozen at sample 9
        if k == 25:
            qs[3] += 0.05
        out = m.inspect(k * DT, qs, vs, {})
        m.sent(np.zeros(7), np.zeros(7))
        seen.append(out.events)
        np.testing.assert_allclose(out.q, q, atol=1e-12)  # the repaired reading is the truth
    assert [k for k, e in enumerate(seen) if e] == [*range(10, 15), 25]
    assert all(seen[k] == ("encoder_frozen",) for k in range(10, 15))
    assert seen[25] == ("encoder_jump",)


def test_sensor_tests_nan_and_stale(wam):
    m = _monitor(wam, stale_samples=3)
    rng = np.random.default_rng(0)
    readings = [rng.normal(size=3) for _ in range(20)]
    for k in range(5, 8):
        readings[k] = np.full(3, np.nan)
    for k in range(13, 17):  # frozen: samples 12 to 16 read the same
        readings[k] = readings[12]
    events, held = [], []
    last = None
    for k, f in enumerate(readings):
        out = m.inspect(k * DT, q=wam.keyframe("ready"), v=np.zeros(7), readings={"ft": f})
        events.append(out.events)
        held.append(out.readings["ft"])
        if 5 <= k < 8:
            np.testing.assert_array_equal(out.readings["ft"], last)  # the last good one
        last = out.readings["ft"]
    flagged = [k for k, e in enumerate(events) if e]
    # NaN: each sample; stale: from the 3rd identical sample (12, 13, 14 ...) on
    assert flagged == [5, 6, 7, 14, 15, 16]
    assert events[5] == ("sensor_non_finite",) and events[14] == ("sensor_stale",)


def test_deadline_missed_by_timestamps(wam):
    m = _monitor(wam)
    stamps = [(0.0, 0.0), (0.001, 0.001), (0.004, 0.004), (0.005, 0.006), (0.006, 0.0065)]
    found = [m.inspect(t, wam.keyframe("ready"), np.zeros(7), {}, clock).events
             for t, clock in stamps]
    assert found == [(), (), ("deadline_missed",), ("deadline_missed",), ()]


def test_mismatch_residual_is_the_difference_of_two_momentum_observers(wam):
    """Δr against its definition: two `MomentumObserver`s on the same moving state, driven by
    the commanded and by the measured torques (the monitor computes it without the second)."""
    m = _monitor(wam)
    K = m.settings.observer_gain
    by_command, by_measurement = (MomentumObserver(wam, K) for _ in range(2))
    rng = np.random.default_rng(1)
    missing = np.array([0.0, 2.0, 0.0, -0.5, 0.0, 0.0, 0.0])
    w = np.arange(1, 8)
    for k in range(60):
        t = k * DT
        q, v = wam.keyframe("ready") + 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t)
        tau_cmd = rng.normal(size=7) * 5  # the torque sent at the previous step
        m.sent(tau_cmd, None)
        reading = {n: np.array([tau_cmd[i] - missing[i]]) for i, n in enumerate(m.sensors)}
        out = m.inspect(t, q, v, reading)
        expected = by_command.update(q, v, tau_cmd, DT) - by_measurement.update(
            q, v, tau_cmd - missing, DT)
        np.testing.assert_allclose(m.mismatch, expected, atol=1e-9)
    assert "actuator_mismatch" in out.events
    assert abs(m.mismatch[1]) == pytest.approx(2.0 * (1 - (1 - K * DT) ** 59), rel=1e-6)


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_the_monitor_wraps_both_backends(wam, backend):
    """A spiked sample: the step with the monitor sends what the step without it sends on the
    monitor's held reading, and not what it sends on the spike."""
    def make(monitor: bool) -> Controller:
        c = Controller(wam, [TorqueLimitsTask("torques"), PostureTask("posture", kp=25, kd=10)],
                       make_formulation("hierarchical"), dt=DT, backend=backend,
                       monitor=monitor)
        c.initialize(wam.keyframe("ready"))
        return c

    watched, plain, reference = make(True), make(False), make(False)
    q0, v = wam.keyframe("ready"), np.full(7, 0.05)
    for k in range(5):
        q = q0 + v * k * DT
        for c in (watched, plain, reference):
            c.step(k * DT, q, v)
    spiked = q0 + v * 5 * DT
    spiked[2] += 0.3
    out = watched.step(5 * DT, spiked, v)
    assert out.events == ("encoder_jump",) and watched.events == {"encoder_jump": 1}
    held_q, held_v = watched.monitor.q_hat, watched.monitor.v_hat
    np.testing.assert_allclose(out.tau, plain.step(5 * DT, held_q, held_v).tau, atol=1e-9)
    assert np.max(np.abs(out.tau - reference.step(5 * DT, spiked, v).tau)) > 1.0


def test_a_hold_beyond_its_limit_sends_the_safe_torque(wam):
    c = Controller(wam, [TorqueLimitsTask("torques"), PostureTask("posture")],
                   make_formulation("hierarchical"), dt=DT, monitor=True)
    c.initialize(wam.keyframe("ready"))
    q0, v = wam.keyframe("ready"), np.full(7, 0.05)
    for k in range(3):  # moving, then frozen from sample 3 while v says it moves
        c.step(k * DT, q0 + v * k * DT, v)
    outs = {k: c.step(k * DT, q0 + v * 2 * DT, v) for k in range(3, 120)}
    first_safe = next(k for k, o in outs.items() if o.fallback == "safe")
    assert 0.1 <= (first_safe - 3) * DT <= 0.102  # held for 0.1 s, then not usable
    assert "sensor monitor: encoder reading of wam_j1" in outs[first_safe].status
    assert all(o.events == ("encoder_frozen",) for o in outs.values())
    assert all(np.all(np.isfinite(o.tau)) for o in outs.values())


# ---------------------------------------------------------------------------- metrics
def test_fault_metrics_and_recovery_on_known_series(wam):
    t = np.arange(1000) * DT
    n = t.size
    series = {"t": t, "q": np.tile(wam.keyframe("ready"), (n, 1)), "tau": np.zeros((n, 7)),
              "tau_ratio": np.zeros(n), "ok": np.ones(n), "safe_mode": np.zeros(n),
              "clipped": np.zeros(n), "step_us": np.ones(n), "events": np.zeros(n),
              "fault.0.active": ((t >= 0.2 - 1e-9) & (t < 0.25 - 1e-9)).astype(float),
              "fault.1.active": ((t >= 0.6 - 1e-9) & (t < 0.601 - 1e-9)).astype(float)}
    series["events"][203:240] = 1.0  # fault 0 seen after 3 ms
    series["events"][780] = 1.0  # 0.18 s after fault 1: outside its window (+0.1 s)
    error = np.where((t >= 0.6) & (t < 0.9), 0.01, 0.001)
    series["tool.position"] = error
    m = compute_metrics(series, wam, 0.0, [FaultRecoveryMetric("tool.position", 0.002)])
    assert m["faults.undetected"] == 1 and math.isnan(m["faults.detection_latency_ms"])
    assert m["faults.false_positives"] == 1 and m["events.total"] == 38
    # the last fault ends at 0.601; the error is back at 0.9
    assert m["recovery.recovery_s"] == pytest.approx(0.9 - 0.601, abs=1e-9)
    assert m["recovery.worst"] == pytest.approx(0.01)
    series["events"][600] = 1.0
    m = compute_metrics(series, wam, 0.0)
    assert m["faults.undetected"] == 0 and m["faults.detection_latency_ms"] == pytest.approx(3.0)


@pytest.mark.slow
def test_a_run_without_faults_is_checked_for_zero_events():
    result = run_case(SUPPORT, duration=1.1).result
    check = next(c for c in result.checks if c.expectation.metric == "events.total")
    assert check.passed and check.value == 0.0


def test_each_matrix_has_every_fault_at_two_severities():
    """Each matrix file (run by the regression suite, one case per variant) holds every fault
    type at two severities at least; the F/T faults on the wall push, which reads the F/T."""
    import yaml

    from wbc.faults import FAULT_KEYS

    for name in ("faults_wam_circle", "faults_wam_wall_push", "faults_biped"):
        doc = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
        entries = [doc["faults"], *(v["faults"] for v in doc["variants"].values()
                                    if "faults" in v)]
        severities: dict[str, set] = {}
        for faults in entries:
            (fault,) = faults
            severity = tuple(fault.get(k) for k in ("duration", "offset", "fraction", "limit"))
            severities.setdefault(fault["type"], set()).add(severity)
        wanted = set(FAULT_KEYS) - ({"sensor_nan"} if name != "faults_wam_wall_push" else set())
        assert wanted <= set(severities), (name, wanted - set(severities))
        assert all(len(severities[t]) >= 2 for t in wanted), (name, severities)
