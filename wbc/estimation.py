"""External-force estimation from joint torques (the controller's side).

Estimators (they read only q, v and the measured joint torques τ, as on a robot):

- **Static** (the seeds' example 3): at rest (v = v̇ = 0) τ + J_cᵀ F_ext = g, so the wrench the
  robot applies at a frame is F = (J Jᵀ + λ² I)⁻¹ J (τ − g) and F_ext = −F
  (`wbc.opspace.estimate_applied_wrench`). Wrong in motion: M v̇ + C v leak into the estimate.
- **Generalised-momentum observer** (De Luca & Mattone 2003; De Luca, Albu-Schäffer, Haddadin &
  Hirzinger 2006). With p = M(q) v and Ṁ = C + Cᵀ, the dynamics M v̇ + C v + g = τ + τ_ext give
  ṗ = τ + Cᵀ v − g + τ_ext, so the residual

      r(t) = K_O ( p(t) − p(0) − ∫₀ᵗ (τ + Cᵀ v − g + r) ds )

  obeys ṙ = K_O (τ_ext − r): a first-order low-pass (time constant 1/K_O [s]) of the external
  joint torque, needing neither v̇ nor M⁻¹. C(q, v) is Pinocchio's `computeCoriolisMatrix`
  (Christoffel symbols, Ṁ − 2C skew-symmetric). The external wrench at a frame follows with the
  damped pseudo-inverse of Jᵀ: F_ext = (J Jᵀ + λ² I)⁻¹ J r (least squares; for a 7-dof arm and a
  6-D wrench it is exact when τ_ext = Jᵀ F_ext).

The scenarios' metrics that judge these estimates against the simulator's truth are in
`wbc.metrics_force` (the scenario side); this module is the controller's side: it imports
neither MuJoCo nor the runner.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.model import RobotModel
from wbc.opspace import estimate_applied_wrench


def static_external_wrench(model: RobotModel, frame: str, tau: np.ndarray,
                           damping: float = 0.0) -> np.ndarray:
    """F_ext = −(J Jᵀ + λ² I)⁻¹ J (τ − g): the environment's wrench on the robot at ``frame``
    (force [N]; moment [N·m] about the frame origin; world axes), valid at rest.

    ``model`` must be updated at the measured q; ``tau`` are the measured joint torques (nv).
    """
    J = model.frame_jacobian(frame)
    return -estimate_applied_wrench(J, tau, model.g, damping)


def wrench_from_joint_torque(J: np.ndarray, tau_ext: np.ndarray,
                             damping: float = 1e-3) -> np.ndarray:
    """F = (J Jᵀ + λ² I)⁻¹ J τ_ext: the least-squares wrench with Jᵀ F = τ_ext (damped)."""
    JJt = J @ J.T + damping**2 * np.eye(J.shape[0])
    return np.linalg.solve(JJt, J @ tau_ext)


class MomentumObserver:
    """The generalised-momentum residual r ≈ τ_ext (see the module docstring).

    Discretised with the rectangle rule at the control period: each `update` adds
    (τ + Cᵀ v − g + r) dt to the integral using the previous residual, then
    r = K_O (M v − p0 − integral). ``gain`` K_O [1/s], scalar or per joint.
    """

    def __init__(self, model: RobotModel, gain: float | np.ndarray = 100.0) -> None:
        self.model = model
        self.gain = np.broadcast_to(np.asarray(gain, float), model.nv).copy()
        if np.any(self.gain <= 0):
            raise ValueError("observer gain K_O must be > 0")
        self._data = model.pin_model.createData()
        self.reset()

    def reset(self) -> None:
        self.started = False
        self.integral = np.zeros(self.model.nv)
        self.r = np.zeros(self.model.nv)
        self.p0 = np.zeros(self.model.nv)
        self._state_term = np.zeros(self.model.nv)

    def update(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float) -> np.ndarray:
        """Advance to the sample (q, v), given the torques τ applied over the interval that
        just ended (nv, zeros on unactuated joints); returns r [N·m].

        integral += (τ + Cᵀ v − g − τ_f(v) + r)|previous sample · dt (explicit Euler, τ held
        over the interval; τ_f the model's joint friction, `RobotModel.friction_torque`, zero
        unless identified), then r = K_O (M v − p0 − integral).
        """
        model, data = self.model.pin_model, self._data
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        p = M @ v
        if not self.started:
            self.p0 = p.copy()
            self.started = True
        else:
            self.integral += (np.asarray(tau, float) + self._state_term + self.r) * dt
        C = pin.computeCoriolisMatrix(model, data, q, v)
        g = pin.computeGeneralizedGravity(model, data, q)
        self.r = self.gain * (p - self.p0 - self.integral)
        # the joints' friction the model knows is taken out of the measured torque
        self._state_term = C.T @ v - g - self.model.friction_torque(v)
        return self.r.copy()
