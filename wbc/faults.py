"""Fault models of the plant and the loop, declared per scenario under ``faults:``.

Each fault acts over [start, start + duration) of the loop's time (a spike: on one sample) and
changes only what the controller is given or what the plant is sent; the plant's true state,
which the metrics judge, is never touched. The types and their keys (besides ``type``,
``start`` [s] and ``duration`` [s]):

- ``encoder_dropout`` (``joint``): the joint's position and velocity readings freeze at their
  last values before the fault;
- ``encoder_spike`` (``joint``, ``offset`` [rad or m]): one sample, the first at t ≥ start, of
  the joint's position reading is off by ``offset`` (no ``duration``);
- ``sensor_stale`` (``sensor``): an MJCF sensor (wrist F/T, joint torque) keeps reporting its
  last reading before the fault;
- ``sensor_nan`` (``sensor``): the sensor reports NaN in every component;
- ``actuator_weak`` (``joint``, ``fraction`` ∈ [0, 1)): the joint's actuator delivers
  ``fraction`` of the commanded torque;
- ``actuator_saturation`` (``joint``, ``limit`` [N·m] > 0): it delivers the commanded torque
  clipped to ±``limit`` (below its rated limit);
- ``step_skipped``: no control step runs; the plant holds the last torque it was sent;
- ``step_late``: each control step's torque reaches the plant one period late (the plant holds
  the previous torque meanwhile); the loop tells the controller the time the step started.

A joint torque sensor (MuJoCo ``jointactuatorfrc``) measures the torque the actuator delivers,
so an actuator fault is visible to it, as on a robot with joint torque sensing.

`build_faults` validates the ``faults:`` list of a scenario (wbc.config's conventions:
file:line: key: found …; expected …, exit 2); it reads the YAML through wbc.config's `Node`
interface and does not import wbc.config.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: every fault type and its keys besides type, start and duration: (required, optional)
FAULT_KEYS: dict[str, tuple[set[str], set[str]]] = {
    "encoder_dropout": ({"joint"}, set()),
    "encoder_spike": ({"joint", "offset"}, set()),
    "sensor_stale": ({"sensor"}, set()),
    "sensor_nan": ({"sensor"}, set()),
    "actuator_weak": ({"joint", "fraction"}, set()),
    "actuator_saturation": ({"joint", "limit"}, set()),
    "step_skipped": (set(), set()),
    "step_late": (set(), set()),
}
#: the fault types that change a step's timing (handled by the scenario loop)
TIMING_FAULTS = ("step_skipped", "step_late")


@dataclass
class Fault:
    """One fault over [start, start + duration) (a spike: the first sample at t ≥ start)."""

    type: str
    start: float
    duration: float = 0.0
    joint: str | None = None
    sensor: str | None = None
    offset: float = 0.0
    fraction: float = 1.0
    limit: float = math.inf
    #: the reading frozen by a dropout or a stale sensor (set when the fault starts)
    held: Any = None
    #: a spike's sample has been sent
    fired: bool = False

    @property
    def end(self) -> float:
        return self.start + self.duration

    def active(self, t: float) -> bool:
        """Whether the fault acts at loop time t (a spike: until its one sample is sent)."""
        if self.type == "encoder_spike":
            return t >= self.start - 1e-12 and not self.fired
        return self.start - 1e-12 <= t < self.end - 1e-12

    def reset(self) -> None:
        self.held, self.fired = None, False


class FaultSet:
    """The faults of one run, applied by the plant to what it reports and what it is sent."""

    def __init__(self, faults: list[Fault] | None = None) -> None:
        self.faults = list(faults or [])
        #: the encoder readings reported at the previous sample, by joint
        self._last_encoder: dict[str, tuple[float, float]] = {}

    def __bool__(self) -> bool:
        return bool(self.faults)

    def __iter__(self):
        return iter(self.faults)

    def __len__(self) -> int:
        return len(self.faults)

    def reset(self) -> None:
        for fault in self.faults:
            fault.reset()
        self._last_encoder = {}

    def encoders(self, t: float, q: np.ndarray, v: np.ndarray, index: dict[str, tuple[int, int]]
                 ) -> tuple[np.ndarray, np.ndarray]:
        """The encoder readings (q, v) with the dropouts and spikes active at t applied."""
        for f in self.faults:
            if f.type not in ("encoder_dropout", "encoder_spike") or not f.active(t):
                continue
            iq, iv = index[f.joint]
            if f.type == "encoder_dropout":
                if f.held is None:  # frozen at the last reading before the fault
                    f.held = self._last_encoder.get(f.joint, (q[iq], v[iv]))
                q[iq], v[iv] = f.held
            else:
                q[iq] += f.offset
                f.fired = True
        self._last_encoder = {name: (q[iq], v[iv]) for name, (iq, iv) in index.items()}
        return q, v

    def sensor(self, t: float, name: str, reading: np.ndarray, last: np.ndarray | None
               ) -> np.ndarray:
        """A sensor's reading at t with its stale or NaN faults applied (``last``: the reading
        it reported at the previous sample)."""
        for f in self.faults:
            if f.sensor != name or not f.active(t):
                continue
            if f.type == "sensor_nan":
                return np.full_like(reading, np.nan)
            if f.held is None:
                f.held = (reading if last is None else last).copy()
            return f.held.copy()
        return reading

    def actuators(self, t: float, tau: np.ndarray, index: dict[str, int]) -> np.ndarray:
        """The torques the actuators deliver at t (controller order) for the commanded τ."""
        for f in self.faults:
            if f.type not in ("actuator_weak", "actuator_saturation") or not f.active(t):
                continue
            tau = tau.copy()
            i = index[f.joint]
            if f.type == "actuator_weak":
                tau[i] *= f.fraction
            else:
                tau[i] = np.clip(tau[i], -f.limit, f.limit)
        return tau

    def timing(self, t: float) -> str | None:
        """``"step_skipped"``, ``"step_late"`` or None: what happens to the control step at t."""
        for f in self.faults:
            if f.type in TIMING_FAULTS and f.active(t):
                return f.type
        return None


# ---------------------------------------------------------------------------- YAML schema
def build_faults(node: Any, joint_names: list[str], actuated: list[str],
                 sensor_names: list[str]) -> FaultSet:
    """A `FaultSet` from a scenario's ``faults:`` list (a wbc.config `Node`); every mistake
    raises the node's `ConfigError` (file:line: key path: found …; expected …)."""
    faults = []
    for entry in node.sequence():
        entry.mapping(None, {"type", "start"})
        kind = entry.child("type").string(tuple(FAULT_KEYS))
        required, optional = FAULT_KEYS[kind]
        timed = kind != "encoder_spike"
        entry.mapping(required | optional | {"type", "start"} | ({"duration"} if timed else set()),
                      required | {"start"} | ({"duration"} if timed else set()))
        fault = Fault(type=kind, start=entry.child("start").number(0.0))
        if timed:
            fault.duration = entry.child("duration").number(0.0, strict_min=True)
        if "joint" in required:
            choices = actuated if kind.startswith("actuator") else joint_names
            fault.joint = entry.child("joint").string(choices)
        if "sensor" in required:
            fault.sensor = entry.child("sensor").string(sensor_names)
        if kind == "encoder_spike":
            fault.offset = entry.child("offset").number()
            if fault.offset == 0.0:
                raise entry.child("offset").fail("a number != 0")
        if kind == "actuator_weak":
            fault.fraction = entry.child("fraction").number(0.0, 1.0)
            if fault.fraction == 1.0:
                raise entry.child("fraction").fail("a number in [0, 1) (1 is no fault)")
        if kind == "actuator_saturation":
            fault.limit = entry.child("limit").number(0.0, strict_min=True)
        faults.append(fault)
    return FaultSet(faults)
