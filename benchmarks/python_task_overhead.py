#!/usr/bin/env python3
"""What a task type defined in Python costs inside the compiled step (issue 15's goal: ≤ 5 µs
per step for a one-row task).

The WAM's default stack (tasks/wam_tool_posture.yaml: joint and torque limits, tool pose,
posture; hierarchical QP) in closed loop on MuJoCo, on the default (compiled) path, timed with
and without one extra task at the lowest level, interleaved over several rounds:

- ``joint_centring``: one row, v̇_j = k_p (q_c − q_j) − k_d v_j: reads q and v only, so the
  Python model's dynamic terms are never computed;
- ``tool_height``: one row on the tool's Jacobian: reads a frame, so it pays for one Pinocchio
  pass in Python per step (`RobotModel.update` computes the terms on first use).

Both sit at level 2 beside the posture (no new level of the hierarchy to solve). Prints the
median and p99 of `Controller.step` per configuration [µs] and the medians' differences, then
the Python route alone: `PythonTerms.write` (the context, ``begin_step``, ``compute_terms``,
the term written into the kernel) per call, median over 20000 calls at one state. Usage
(repository root, the wbc venv)::

    .venv/bin/python benchmarks/python_task_overhead.py [--steps 3000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from wbc.config import load_scenario
from wbc.controller import Controller
from wbc.resources import data_root
from wbc.tasks.base import LinearTerm, Task


class JointCentring(Task):
    def __init__(self, name: str, iq: int, iv: int, centre: float) -> None:
        super().__init__(name, level=2, weight=1e-3)
        self.iq, self.iv, self.centre, self.kp, self.kd = iq, iv, centre, 25.0, 10.0

    def compute(self, ctx):
        q, v = ctx.model.q, ctx.model.v
        A = np.zeros((1, ctx.layout.n))
        A[0, self.iv] = 1.0
        return LinearTerm.eq(A, np.array([self.kp * (self.centre - q[self.iq])
                                          - self.kd * v[self.iv]]))


class ToolHeight(Task):
    def __init__(self, name: str, height: float) -> None:
        super().__init__(name, level=2, weight=1e-3)
        self.height = height

    def compute(self, ctx):
        model = ctx.model
        A = np.zeros((1, ctx.layout.n))
        A[0, :model.nv] = model.frame_jacobian("ee")[2]
        z, dz = model.frame_position("ee")[2], model.frame_velocity("ee")[2]
        return LinearTerm.eq(A, np.array([100.0 * (self.height - z) - 20.0 * dz
                                          - model.frame_drift("ee")[2]]))


def timed(scenario, extra: Task | None, steps: int) -> np.ndarray:
    base = scenario.controller
    tasks = base.tasks + ([extra] if extra is not None else [])
    controller = Controller(scenario.model, tasks, base.formulation, dt=base.dt)
    plant, q0 = scenario.plant, scenario.q0
    plant.reset(q0)
    controller.initialize(q0)
    assert controller.path == "compiled", controller.not_compiled
    times = np.empty(steps)
    for k in range(steps + 200):
        q, v = plant.joint_state()
        t0 = time.perf_counter()
        out = controller.step(k * base.dt, q, v)
        if k >= 200:
            times[k - 200] = (time.perf_counter() - t0) * 1e6
        plant.apply_torques(out.tau)
        plant.step(1)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(data_root() / "scenarios" / "wam_circle.yaml")
    iq, iv = scenario.model.joint_index("wam_j3")
    configs = {"stack alone": None,
               "+ joint_centring (1 row, q and v)": JointCentring("centring", iq, iv, 0.0),
               "+ tool_height (1 row, a frame)": ToolHeight("height", 0.5)}
    samples: dict[str, list[np.ndarray]] = {name: [] for name in configs}
    for _ in range(args.rounds):
        for name, extra in configs.items():
            samples[name].append(timed(scenario, extra, args.steps))
    base = None
    for name, runs in samples.items():
        t = np.concatenate(runs)
        median, p99 = np.median(t), np.percentile(t, 99)
        base = median if base is None else base
        print(f"{name:38s} median {median:7.1f} µs   p99 {p99:7.1f} µs   "
              f"Δ median {median - base:+6.1f} µs")
    for name, extra in list(configs.items())[1:]:
        base_c = scenario.controller
        controller = Controller(scenario.model, base_c.tasks + [extra], base_c.formulation,
                                dt=base_c.dt)
        controller.initialize(scenario.q0)
        terms, kernel = controller.compiled.python_terms, controller.compiled.kernel
        controller.model.update(scenario.q0, np.zeros(scenario.model.nv))
        calls = np.empty(20000)
        for k in range(calls.size):
            t0 = time.perf_counter()
            terms.write(kernel, 0.0, base_c.dt, None)
            calls[k] = (time.perf_counter() - t0) * 1e6
            if k % 2 == 0:  # the next call finds the terms stale, as at every step
                controller.model.update(scenario.q0, np.zeros(scenario.model.nv))
        print(f"PythonTerms.write {name:26s} median {np.median(calls[2::2]):6.2f} µs "
              f"(model's terms current), {np.median(calls[1::2]):6.2f} µs (stale: computed)")


if __name__ == "__main__":
    main()
