"""Reference generators: each gives the desired value, its rate and its acceleration at time t.

Vector references (positions [m], CoM, joint angles [rad]) are `Trajectory` objects returning a
`Sample` (value, velocity, acceleration). Orientation references return an `OrientationSample`
(rotation matrix ᵂR, world angular velocity ω [rad/s], world angular acceleration α [rad/s²]).
A frame-pose reference is a pair of both. All times are in seconds, from the start of the run.

Minimum-jerk profile (Flash & Hogan 1985): with τ = (t − t₀)/T clipped to [0, 1],
s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, so ṡ and s̈ vanish at both ends.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Sample:
    value: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class OrientationSample:
    rotation: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray


def min_jerk(t: float, t0: float, duration: float) -> tuple[float, float, float]:
    """s, ṡ, s̈ of the minimum-jerk profile from 0 to 1 over [t0, t0 + duration]."""
    if duration <= 0.0:
        return (1.0 if t >= t0 else 0.0), 0.0, 0.0
    tau = (t - t0) / duration
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / duration**2
    return s, ds, dds


class Trajectory(ABC):
    """A vector-valued reference x_d(t) with ẋ_d(t) and ẍ_d(t)."""

    dim: int

    @abstractmethod
    def sample(self, t: float) -> Sample: ...


class SetPoint(Trajectory):
    """x_d(t) = x̄ (constant)."""

    def __init__(self, value: np.ndarray) -> None:
        self.value = np.asarray(value, dtype=float)
        self.dim = self.value.size
        self._zero = np.zeros(self.dim)

    def sample(self, t: float) -> Sample:
        return Sample(self.value, self._zero, self._zero)


class MinJerk(Trajectory):
    """x_d(t) = x₀ + s(t) (x₁ − x₀) with the minimum-jerk s over [t0, t0 + duration]."""

    def __init__(self, start: np.ndarray, goal: np.ndarray, t0: float, duration: float) -> None:
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        if self.start.shape != self.goal.shape:
            raise ValueError("min-jerk start and goal have different sizes")
        self.t0, self.duration = float(t0), float(duration)
        self.dim = self.start.size

    def sample(self, t: float) -> Sample:
        s, ds, dds = min_jerk(t, self.t0, self.duration)
        delta = self.goal - self.start
        return Sample(self.start + s * delta, ds * delta, dds * delta)


_PLANE_AXES = {"xy": (0, 1), "yz": (1, 2), "xz": (0, 2), "yx": (1, 0), "zy": (2, 1), "zx": (2, 0)}


class Circle(Trajectory):
    """p_d(t) = c + r (cos φ e₁ + sin φ e₂), φ = 2π f t + φ₀, in the plane spanned by e₁, e₂.

    ``plane`` names the two world axes (``"yz"``: e₁ = y, e₂ = z). Velocity r φ̇ (−sin φ e₁ +
    cos φ e₂); acceleration −r φ̇² (cos φ e₁ + sin φ e₂).
    """

    def __init__(self, center: np.ndarray, radius: float, plane: str, frequency_hz: float,
                 phase: float = 0.0) -> None:
        if plane not in _PLANE_AXES:
            raise ValueError(f"circle plane must be one of {sorted(_PLANE_AXES)}, got {plane!r}")
        self.center = np.asarray(center, dtype=float)
        self.radius, self.frequency, self.phase = float(radius), float(frequency_hz), float(phase)
        self.dim = 3
        i, j = _PLANE_AXES[plane]
        self.e1, self.e2 = np.eye(3)[i], np.eye(3)[j]

    def sample(self, t: float) -> Sample:
        w = 2.0 * np.pi * self.frequency
        phi = w * t + self.phase
        c, s = np.cos(phi), np.sin(phi)
        radial = c * self.e1 + s * self.e2
        tangent = -s * self.e1 + c * self.e2
        return Sample(self.center + self.radius * radial, self.radius * w * tangent,
                      -self.radius * w * w * radial)


class Sinusoid(Trajectory):
    """x_d,i(t) = o_i + a_i sin(2π f_i t + φ_i), per axis."""

    def __init__(self, offset: np.ndarray, amplitude: np.ndarray, frequency_hz: np.ndarray,
                 phase: np.ndarray | None = None) -> None:
        self.offset = np.asarray(offset, dtype=float)
        self.dim = self.offset.size
        self.amplitude = np.broadcast_to(np.asarray(amplitude, dtype=float), self.dim).copy()
        self.w = 2.0 * np.pi * np.broadcast_to(np.asarray(frequency_hz, dtype=float),
                                               self.dim).copy()
        self.phase = np.zeros(self.dim) if phase is None else np.broadcast_to(
            np.asarray(phase, dtype=float), self.dim).copy()

    def sample(self, t: float) -> Sample:
        arg = self.w * t + self.phase
        return Sample(self.offset + self.amplitude * np.sin(arg),
                      self.amplitude * self.w * np.cos(arg),
                      -self.amplitude * self.w**2 * np.sin(arg))


class Waypoints(Trajectory):
    """Timed waypoints (t_k, x_k) joined by minimum-jerk segments (at rest at every waypoint).

    Before t_0 the reference is x_0; after the last time it holds the last waypoint.
    """

    def __init__(self, times: list[float], points: list[np.ndarray]) -> None:
        if len(times) != len(points) or not times:
            raise ValueError("waypoints need as many times as points, at least one")
        self.times = np.asarray(times, dtype=float)
        if np.any(np.diff(self.times) <= 0):
            raise ValueError(f"waypoint times must increase strictly, got {list(times)}")
        self.points = [np.asarray(p, dtype=float) for p in points]
        self.dim = self.points[0].size

    def segment(self, t: float) -> tuple[int, float, float, float]:
        """Index k of the segment k → k+1 containing t, with its s, ṡ, s̈."""
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        if k < 0:
            return 0, 0.0, 0.0, 0.0
        if k >= len(self.times) - 1:
            return len(self.times) - 2, 1.0, 0.0, 0.0
        s, ds, dds = min_jerk(t, self.times[k], self.times[k + 1] - self.times[k])
        return k, s, ds, dds

    def sample(self, t: float) -> Sample:
        if len(self.points) == 1:
            return SetPoint(self.points[0]).sample(t)
        k, s, ds, dds = self.segment(t)
        delta = self.points[k + 1] - self.points[k]
        return Sample(self.points[k] + s * delta, ds * delta, dds * delta)


class OrientationTrajectory(ABC):
    @abstractmethod
    def sample(self, t: float) -> OrientationSample: ...


class FixedOrientation(OrientationTrajectory):
    def __init__(self, rotation: np.ndarray) -> None:
        self.rotation = np.asarray(rotation, dtype=float)
        self._zero = np.zeros(3)

    def sample(self, t: float) -> OrientationSample:
        return OrientationSample(self.rotation, self._zero, self._zero)


class OrientationWaypoints(OrientationTrajectory):
    """Minimum-jerk geodesics between timed orientations: R(t) = R_k exp(s(t) [θu]×).

    θu = log(R_kᵀ R_{k+1}) is the relative rotation in R_k's axes, so the world angular
    velocity is ω = R_k θu ṡ and the angular acceleration α = R_k θu s̈.
    """

    def __init__(self, times: list[float], rotations: list[np.ndarray]) -> None:
        self._timing = Waypoints(times, [np.zeros(1)] * len(times))
        self.times = self._timing.times
        self.rotations = [np.asarray(R, dtype=float) for R in rotations]
        #: θu_k = log(R_kᵀ R_{k+1}), the relative rotation of each segment (R_k's axes)
        self.logs = [pin.log3(self.rotations[k].T @ self.rotations[k + 1])
                     for k in range(len(rotations) - 1)]

    def sample(self, t: float) -> OrientationSample:
        if len(self.rotations) == 1:
            return FixedOrientation(self.rotations[0]).sample(t)
        k, s, ds, dds = self._timing.segment(t)
        R_k, w = self.rotations[k], self.logs[k]
        return OrientationSample(R_k @ pin.exp3(s * w), R_k @ (w * ds), R_k @ (w * dds))


def rotation_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """ᵂR = Rz(yaw) Ry(pitch) Rx(roll) for rpy = (roll, pitch, yaw) [rad]."""
    return pin.rpy.rpyToMatrix(*np.asarray(rpy, dtype=float))
