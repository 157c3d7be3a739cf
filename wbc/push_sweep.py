"""Push recovery sweep: the largest torso push the biped survives, against the LIP bound.

A push is a horizontal force F on the torso over [t_push, t_push + T] (impulse I = F T).
Survived means: no fall, no step (no foot entirely off the floor; rocking on the toes or
heels is allowed), foot slip ≤ ``max_slip_mm`` and back to
standing within ``recover_s`` after the push (CoM within ``recover_mm`` of its reference from
then on). The in-place bound of the linear inverted pendulum (LIP) with the CoP at the support
edge is

    I_max = m ω d,    ω = √(g / z_com),    d = distance from the CoM's ground projection to
                                              the support edge in the push direction,

(the capture-point condition: x_cp = x + ẋ/ω stays inside the support iff ẋ ≤ ω d, and a
short push gives ẋ = I / m). The sweep bisects on I in each direction and prints both and
their ratio::

    python -m wbc.push_sweep scenarios/biped_push.yaml [--formulation weighted]
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wbc.config import load_scenario
from wbc.model import RobotModel
from wbc.scenario import compute_metrics, run

GRAVITY = 9.81
SITES = ("left_heel", "left_toe", "right_heel", "right_toe")


def lip_bound(model: RobotModel, q: np.ndarray, direction: float,
              sites: tuple[str, ...] = SITES) -> tuple[float, float, float]:
    """(m ω d [N·s], ω [1/s], d [m]) at configuration q for a push along sign(direction)·x."""
    model.update(q, np.zeros(model.nv))
    com = model.com.copy()
    xs = [model.frame_position(s)[0] for s in sites]
    d = (max(xs) - com[0]) if direction > 0 else (com[0] - min(xs))
    omega = math.sqrt(GRAVITY / com[2])
    return model.mass * omega * d, omega, d


@dataclass
class PushOutcome:
    impulse: float
    survived: bool
    why: str
    metrics: dict[str, float]


def push_setting(impulse: float, direction: float, start: float, duration: float,
                 body: str = "torso") -> str:
    force = math.copysign(impulse / duration, direction)
    return (f"disturbances=[{{body: {body}, start: {start}, duration: {duration}, "
            f"force: [{force}, 0.0, 0.0]}}]")


def try_push(path: Path, impulse: float, direction: float, formulation: str | None = None,
             start: float = 0.5, push_duration: float = 0.1, recover_s: float = 3.0,
             recover_mm: float = 5.0, max_slip_mm: float = 5.0) -> PushOutcome:
    """Run the scenario with one push and judge it (see the module docstring)."""
    settings = [push_setting(impulse, direction, start, push_duration)]
    t_back = start + push_duration + recover_s
    scenario = load_scenario(Path(path), settings=settings, formulation=formulation,
                             duration=t_back + 0.2)
    result = run(scenario)
    m = result.metrics
    late = compute_metrics(result.series, scenario.model, t_back, scenario.metric_providers)
    checks = [
        ("fall", m.get("contacts.falls", 1.0) == 0),
        ("step (a foot off the floor)", m.get("contacts.feet_lost_steps", 1.0) == 0),
        (f"slip > {max_slip_mm} mm", m.get("contacts.slip_max_mm", math.inf) <= max_slip_mm),
        (f"not back within {recover_mm} mm after {recover_s} s",
         late.get("com.position_max_mm", math.inf) <= recover_mm),
    ]
    failed = [name for name, ok in checks if not ok]
    why = ", ".join(failed) or "survived"
    why += (f" (heel/toe lift {m.get('contacts.lost_steps', math.nan):.0f} steps, slip "
            f"{m.get('contacts.slip_max_mm', math.nan):.2f} mm, solver failures "
            f"{m.get('solver.failures', math.nan):.0f})")
    return PushOutcome(impulse, not failed, why, m)


def sweep(path: Path, direction: float, formulation: str | None = None, low: float = 0.0,
          high: float = 8.0, tolerance: float = 0.1, verbose: bool = True) -> float:
    """Largest survived impulse [N·s] by bisection on [low, high] (survival assumed monotone)."""
    lo, hi = low, high
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        outcome = try_push(path, mid, direction, formulation)
        if verbose:
            print(f"  {'+' if direction > 0 else '-'}x  I = {mid:5.2f} N·s: {outcome.why}",
                  flush=True)
        lo, hi = (mid, hi) if outcome.survived else (lo, mid)
    return lo


def report(path: Path, formulation: str | None = None, **kw) -> dict[str, tuple[float, float]]:
    scenario = load_scenario(Path(path), formulation=formulation)
    out = {}
    for name, direction in (("forward", 1.0), ("backward", -1.0)):
        bound, omega, d = lip_bound(scenario.model, scenario.q0, direction)
        best = sweep(path, direction, formulation, **kw)
        out[name] = (best, bound)
        print(f"{name:8s} largest impulse survived {best:5.2f} N·s | LIP bound m·ω·d = "
              f"{scenario.model.mass:.3f}·{omega:.3f}·{d:.4f} = {bound:5.2f} N·s | "
              f"ratio {best / bound:5.1%}", flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--formulation", default=None)
    parser.add_argument("--low", type=float, default=0.0)
    parser.add_argument("--high", type=float, default=8.0)
    parser.add_argument("--tolerance", type=float, default=0.1)
    args = parser.parse_args(argv)
    report(args.scenario, args.formulation, low=args.low, high=args.high,
           tolerance=args.tolerance)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
