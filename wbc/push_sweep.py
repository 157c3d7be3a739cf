"""The in-place push bound of the linear inverted pendulum, beside the push-limit sweep.

The push-limit search itself is a sweep spec, ``sweeps/biped_push_limit.yaml``, run by
``wbc sweep`` (`wbc.sweep`: bisection on the impulse per direction, link-mass scale and push
duration). A push is a horizontal force F on the torso over [t_push, t_push + T], impulse
I = F T. The bound it is compared with, the LIP with the CoP at the support edge:

    I_max = m ω d,    ω = √(g / z_com),    d = distance from the CoM's ground projection to
                                              the support edge in the push direction,

(the capture-point condition: x_cp = x + ẋ/ω stays inside the support iff ẋ ≤ ω d, and a
short push gives ẋ = I / m). Under mass mismatch m is the *plant's* mass: the impulse acts on
the true robot.
"""

from __future__ import annotations

import math

import numpy as np

from wbc.model import RobotModel

GRAVITY = 9.81
SITES = ("left_heel", "left_toe", "right_heel", "right_toe")


def lip_bound(model: RobotModel, q: np.ndarray, direction: float,
              sites: tuple[str, ...] = SITES, mass: float | None = None
              ) -> tuple[float, float, float]:
    """(m ω d [N·s], ω [1/s], d [m]) at configuration q for a push along sign(direction)·x.

    m is ``mass`` if given (the plant's, under mass mismatch), else the model's.
    """
    model.update(q, np.zeros(model.nv))
    com = model.com.copy()
    xs = [model.frame_position(s)[0] for s in sites]
    d = (max(xs) - com[0]) if direction > 0 else (com[0] - min(xs))
    omega = math.sqrt(GRAVITY / com[2])
    m = model.mass if mass is None else mass
    return m * omega * d, omega, d
