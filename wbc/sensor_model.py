"""What a real sensor does to the signal it measures: the plant's F/T and joint-torque sensors.

A reading y_k of a sensor at control time t_k (one per control step, `SensorChannel.read`) is
made from the true value s_k (MuJoCo's ideal sensor) in this order, per component:

1. **bandwidth** f_c [Hz] (``bandwidth_hz``; none: unfiltered): the sensor's own first-order
   low-pass, exact for s held constant between readings (Δt = t_k − t_{k−1}),

       z_k = z_{k−1} + α (s_k − z_{k−1}),   α = 1 − exp(−2π f_c Δt),   z_0 = s_0;

2. **bias** b and **drift** r [unit/s], a constant offset and a linear (thermal) drift from
   t = 0:  z_k + b + r t_k;
3. **noise** σ: zero-mean Gaussian, independent per reading and component (seeded);
4. **delay** d (``delay_steps``): the reading is the one made d readings earlier (the first
   one is held until d have been made), a transport delay of d control periods.

Units are the sensor's (N for a force sensor, N·m for a torque sensor, in its site's axes).
σ, b, r are a scalar for every component or one value per component.

**Presets** (``preset:``), from a real sensor class, for the WAM's wrist F/T sensor: ATI's
Gamma SI-65-5 calibration, whose published resolution with ATI's DAQ F/T system is 1/80 N
(F_x, F_y), 1/40 N (F_z) and 1/1333 N·m (T_x, T_y, T_z) (ATI Industrial Automation, F/T sensor
catalogue, Gamma specifications). Taken here as the noise σ (one count); such a sensor's bias
is what its tare leaves, so the presets have none and a scenario adds bias and drift
explicitly. Another preset, a keyword with the other keys beside it, overrides field by field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from wbc.errors import WbcError


class SensorModelError(WbcError, ValueError):
    """A sensor model that does not fit its sensor (a vector of the wrong size, a bad value)."""


Values = float | tuple[float, ...]


@dataclass(frozen=True)
class SensorModel:
    """The imperfections of one sensor (module docstring: the order they are applied in)."""

    noise: Values = 0.0  # σ per component [sensor units]
    bias: Values = 0.0  # b [sensor units]
    drift: Values = 0.0  # r [sensor units / s]
    bandwidth_hz: float | None = None  # f_c of the first-order low-pass; None: unfiltered
    delay_steps: int = 0  # d readings

    def __post_init__(self) -> None:
        for name in ("noise", "bias", "drift"):
            values = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if not np.all(np.isfinite(values)):
                raise SensorModelError(f"{name}: finite values, got {getattr(self, name)!r}")
        if np.any(np.atleast_1d(np.asarray(self.noise, dtype=float)) < 0):
            raise SensorModelError(f"noise: standard deviations >= 0, got {self.noise!r}")
        if self.bandwidth_hz is not None and not (math.isfinite(self.bandwidth_hz)
                                                  and self.bandwidth_hz > 0):
            raise SensorModelError(f"bandwidth_hz: a frequency > 0 [Hz], got "
                                   f"{self.bandwidth_hz!r}")
        if int(self.delay_steps) != self.delay_steps or self.delay_steps < 0:
            raise SensorModelError(f"delay_steps: an integer >= 0, got {self.delay_steps!r}")

    def per_component(self, name: str, size: int) -> np.ndarray:
        """σ, b or r as a vector of the sensor's ``size`` components."""
        values = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
        if values.size == 1:
            return np.full(size, float(values[0]))
        if values.size != size:
            raise SensorModelError(f"{name}: 1 or {size} values (the sensor's components), "
                                   f"got {values.size}")
        return values.copy()


#: `SensorModel`s of real sensor classes, by ``preset`` name (module docstring: the source)
PRESETS: dict[str, SensorModel] = {
    "ati_gamma_si_65_5_force": SensorModel(noise=(1 / 80, 1 / 80, 1 / 40)),
    "ati_gamma_si_65_5_torque": SensorModel(noise=1 / 1333),
}


def from_preset(preset: str | None, **fields: Any) -> SensorModel:
    """A preset (or the ideal sensor, None) with ``fields`` replacing its values."""
    if preset is None:
        return SensorModel(**fields)
    if preset not in PRESETS:
        raise SensorModelError(f"preset: unknown {preset!r}; known: {', '.join(PRESETS)}")
    return replace(PRESETS[preset], **fields)


@dataclass
class SensorChannel:
    """One sensor's state across readings: the filter, the delay line, the noise stream."""

    model: SensorModel
    size: int
    rng: np.random.Generator
    _sigma: np.ndarray = field(init=False)
    _offset: np.ndarray = field(init=False)
    _rate: np.ndarray = field(init=False)
    _filtered: np.ndarray | None = field(init=False, default=None)
    _t_last: float = field(init=False, default=math.nan)
    _line: list[np.ndarray] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        self._sigma = self.model.per_component("noise", self.size)
        self._offset = self.model.per_component("bias", self.size)
        self._rate = self.model.per_component("drift", self.size)

    def read(self, t: float, true: np.ndarray) -> np.ndarray:
        """The reading at control time ``t`` [s] of the true value ``true``."""
        true = np.asarray(true, dtype=float)
        f_c = self.model.bandwidth_hz
        if f_c is None or self._filtered is None:
            self._filtered = true.copy()
        else:
            alpha = 1.0 - math.exp(-2.0 * math.pi * f_c * max(t - self._t_last, 0.0))
            self._filtered = self._filtered + alpha * (true - self._filtered)
        self._t_last = t
        reading = self._filtered + self._offset + self._rate * t
        if np.any(self._sigma):
            reading = reading + self.rng.normal(0.0, 1.0, self.size) * self._sigma
        d = int(self.model.delay_steps)
        if d == 0:
            return reading
        self._line.append(reading)
        if len(self._line) > d + 1:
            self._line.pop(0)
        return self._line[0].copy()
