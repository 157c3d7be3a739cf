"""`wbc bench`: time the controller step, phase by phase, on fixed stacks and a scaling series.

Every measured case is a closed loop against the MuJoCo plant, so the state advances and no two
steps pose the same problem. Per control step the controller reports four wall-clock phases
(`wbc.controller.ControlOutput.timing_us`): ``model`` (Pinocchio terms), ``tasks`` (every task's
linear term), ``solve`` (formulation and QP) and ``total`` (the whole step, guards included).
After ``warmup`` steps, ``steps`` steps are timed and each phase's median, 99th percentile and
maximum are reported in µs.

Cases:

- ``wam_circle``: the stack and reference of scenarios/wam_circle.yaml;
- ``biped_sway``: the stack of scenarios/biped_sway.yaml, when that scenario exists;
- ``chain<N>``: generated serial chains of N = 7, 14, 28, 56 hinge joints (alternating pitch
  and yaw axes, 1 m long in all, 10 kg in all), with joint and torque limits, a tool pose task
  tracking a circle and a posture; the hierarchical QP is timed with 2, 3 and 4 task levels
  (pose; position then orientation; then a regularisation level).

For the chains the growth of the median total time with the DOF n is fitted as t ∝ n^k by
least squares on log t = k log n + c.
"""

from __future__ import annotations

import json
import platform
import tempfile
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from wbc.controller import Controller
from wbc.formulations import make_formulation
from wbc.model import RobotModel
from wbc.qp import available_solvers
from wbc.references import Circle, FixedOrientation
from wbc.sim import Plant
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.regularization import RegularizationTask
from wbc.tasks.torque_limits import TorqueLimitsTask

ROOT = Path(__file__).resolve().parent.parent
PHASES = ("model", "tasks", "solve", "total")


@dataclass
class BenchResult:
    stack: str
    formulation: str
    levels: int
    solver: str
    nv: int
    steps: int
    failures: int
    #: phase → (median, p99, max) in µs
    phases: dict[str, tuple[float, float, float]]

    @property
    def label(self) -> str:
        lv = f" L{self.levels}" if self.formulation == "hierarchical" else ""
        return f"{self.stack} {self.formulation}{lv} {self.solver}"


def time_loop(controller: Controller, plant: Plant, q0: np.ndarray, steps: int,
              warmup: int) -> tuple[dict[str, np.ndarray], int]:
    """Run the closed loop; per-phase step times [µs] of the last ``steps`` steps."""
    dt = controller.dt
    substeps = max(1, round(dt / plant.timestep))
    plant.reset(q0)
    controller.initialize(q0)
    times = {p: np.empty(steps) for p in PHASES}
    failures = 0
    for k in range(warmup + steps):
        q, v = plant.joint_state()
        out = controller.step(k * dt, q, v)
        plant.apply_torques(out.tau)
        plant.step(substeps)
        if k >= warmup:
            for p in PHASES:
                times[p][k - warmup] = out.timing_us[p]
            failures += 0 if out.ok else 1
    return times, failures


def summarize(times: dict[str, np.ndarray]) -> dict[str, tuple[float, float, float]]:
    return {p: (float(np.median(t)), float(np.percentile(t, 99)), float(np.max(t)))
            for p, t in times.items()}


# ---------------------------------------------------------------------------- the stacks
def chain_mjcf(n: int) -> str:
    """An n-joint serial arm, 1 m and 10 kg in all, alternating pitch (y) and yaw (z) hinges."""
    link = 1.0 / n
    mass = 10.0 / n
    inertia = mass * link * link / 12.0 + 1e-5
    body = ""
    for i in reversed(range(n)):
        axis = "0 1 0" if i % 2 == 0 else "0 0 1"
        pos = "0 0 0.1" if i == 0 else f"0 0 {link:.6f}"
        inner = body or f'<site name="ee" pos="0 0 {link:.6f}"/>'
        body = (f'<body name="link{i}" pos="{pos}">'
                f'<joint name="j{i}" type="hinge" axis="{axis}" range="-2.5 2.5" '
                f'armature="0.01"/>'
                f'<inertial pos="0 0 {link / 2:.6f}" mass="{mass:.6f}" '
                f'diaginertia="{inertia:.3g} {inertia:.3g} {1e-4 * mass + 1e-6:.3g}"/>'
                f'<geom type="capsule" fromto="0 0 0 0 0 {link:.6f}" size="0.02" '
                f'contype="0" conaffinity="0"/>{inner}</body>')
    motors = "".join(f'<motor name="j{i}" joint="j{i}" ctrllimited="true" '
                     f'ctrlrange="-{150 * (n - i) / n + 5:.1f} {150 * (n - i) / n + 5:.1f}"/>'
                     for i in range(n))
    q_init = " ".join(("0.3" if i % 2 == 0 else "0.1") for i in range(n))
    return (f'<mujoco model="chain{n}"><compiler angle="radian"/>'
            f'<option timestep="0.001" integrator="implicitfast"/>'
            f"<worldbody>{body}</worldbody><actuator>{motors}</actuator>"
            f'<keyframe><key name="start" qpos="{q_init}"/></keyframe></mujoco>')


def chain_case(n: int, levels: int, directory: Path):
    path = directory / f"chain{n}.xml"
    path.write_text(chain_mjcf(n))
    model = RobotModel.from_mjcf(path)
    q0 = model.keyframe("start")
    model.update(q0, np.zeros(model.nv))
    p0, R0 = model.frame_position("ee").copy(), model.frame_rotation("ee").copy()
    reference = PoseReference(Circle(p0 - [0.05, 0, 0], 0.05, "xz", 0.5),
                              FixedOrientation(R0))
    tasks = [JointLimitsTask("limits", max_acceleration=20.0), TorqueLimitsTask("torques")]
    if levels == 2:
        tool = FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1)
        tool.set_reference(reference)
        tasks += [tool]
    else:
        position = FramePositionTask("tool_position", "ee", kp=400.0, kd=40.0, level=1)
        orientation = FrameOrientationTask("tool_orientation", "ee", kp=400.0, kd=40.0,
                                           level=2)
        position.set_reference(reference.position)
        orientation.set_reference(reference.orientation)
        tasks += [position, orientation]
    posture_level = 2 if levels == 2 else 3
    tasks.append(PostureTask("posture", kp=25.0, kd=10.0, level=posture_level))
    if levels == 4:
        tasks.append(RegularizationTask("regularization", level=4))
    return model, tasks, path, q0


def scenario_case(name: str):
    from wbc.config import load_scenario

    path = ROOT / "scenarios" / f"{name}.yaml"
    if not path.exists():
        return None
    return load_scenario(path)


def run_cases(stacks: Iterable[str], formulations: Iterable[str], solvers: Iterable[str],
              steps: int, warmup: int, chain_sizes: Iterable[int] = (7, 14, 28, 56),
              echo=print) -> list[BenchResult]:
    results = []
    formulations = list(formulations)
    solvers = list(solvers)
    with tempfile.TemporaryDirectory() as tmp:
        for stack in stacks:
            if stack.startswith("chain"):
                sizes = list(chain_sizes) if stack == "chain" else [int(stack[5:])]
                for n in sizes:
                    results += _chain_cases(n, formulations, solvers, steps, warmup,
                                            Path(tmp), echo)
                continue
            scenario = scenario_case(stack)
            if scenario is None:
                echo(f"[bench] skipping {stack}: no scenarios/{stack}.yaml")
                continue
            for form in formulations:
                for solver in (solvers if form != "osc" else ["-"]):
                    if form == "osc" and scenario.controller.layout.nf:
                        continue
                    sc = scenario_case(stack)
                    sc.controller.formulation = make_formulation(
                        form, solver if solver != "-" else "proxsuite",
                        sc.settings.get("metric", "dynamic"))
                    levels = len({t.level for t in sc.controller.tasks if t.level > 0})
                    times, failures = time_loop(sc.controller, sc.plant, sc.q0, steps, warmup)
                    results.append(BenchResult(stack, form, levels, solver, sc.model.nv, steps,
                                               failures, summarize(times)))
                    echo(_row(results[-1]))
    return results


def _chain_cases(n, formulations, solvers, steps, warmup, directory, echo):
    out = []
    for form in formulations:
        level_options = (2, 3, 4) if form == "hierarchical" else (2,)
        for levels in level_options:
            for solver in (solvers if form != "osc" else ["-"]):
                model, tasks, path, q0 = chain_case(n, levels, directory)
                formulation = make_formulation(form, solver if solver != "-" else "proxsuite")
                controller = Controller(model, tasks, formulation, dt=1e-3)
                plant = Plant(path, model)
                times, failures = time_loop(controller, plant, q0, steps, warmup)
                out.append(BenchResult(f"chain{n}", form, levels, solver, model.nv, steps,
                                       failures, summarize(times)))
                echo(_row(out[-1]))
    return out


def fit_exponent(results: list[BenchResult], formulation: str, solver: str,
                 levels: int = 2) -> float | None:
    """k in median total ∝ nv^k over the chains (least squares in log-log)."""
    pts = [(r.nv, r.phases["total"][0]) for r in results
           if r.stack.startswith("chain") and r.formulation == formulation
           and r.solver == solver and r.levels == levels]
    if len(pts) < 2:
        return None
    n, t = np.log(np.array(pts)).T
    return float(np.polyfit(n, t, 1)[0])


HEADER = (f"{'case':34s} {'nv':>3s} {'fail':>4s} | " + " | ".join(
    f"{p:>5s} p50/p99" for p in PHASES) + " | max")


def _row(r: BenchResult) -> str:
    cells = " | ".join(f"{r.phases[p][0]:6.0f}/{r.phases[p][1]:<6.0f}" for p in PHASES)
    return f"{r.label:34s} {r.nv:3d} {r.failures:4d} | {cells} | {r.phases['total'][2]:.0f}"


def machine_description() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import os

    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def default_solvers() -> list[str]:
    preferred = ["proxsuite", "daqp", "quadprog", "osqp"]
    have = available_solvers()
    return [s for s in preferred if s in have]


def write_json(results: list[BenchResult], path: Path, extra: dict) -> None:
    data = {"machine": machine_description(), **extra,
            "results": [asdict(r) | {"label": r.label} for r in results]}
    path.write_text(json.dumps(data, indent=2))


def add_arguments(p) -> None:
    p.add_argument("--stacks", nargs="+", default=["wam_circle", "biped_sway", "chain"],
                   metavar="S", help="wam_circle, biped_sway, chain (7/14/28/56) or chainN")
    p.add_argument("--formulations", nargs="+", default=["weighted", "hierarchical", "osc"],
                   metavar="F")
    p.add_argument("--solvers", nargs="+", default=None, metavar="S",
                   help="QP solvers (default: every installed one of proxsuite, daqp, "
                   "quadprog, osqp)")
    p.add_argument("--steps", type=int, default=2000, help="timed steps per case (2000)")
    p.add_argument("--warmup", type=int, default=200, help="untimed steps first (200)")
    p.add_argument("--quick", action="store_true",
                   help="500 steps, chains of 7 and 14, proxsuite only (a smoke test)")
    p.add_argument("--out", metavar="bench.json", help="write the results as JSON")


def main(args) -> int:
    """`wbc bench`: print one row per case, the fitted growth exponents; 0 on success."""
    import shlex
    import sys

    solvers = args.solvers or default_solvers()
    unknown = sorted(set(solvers) - set(available_solvers()))
    if unknown:
        print(f"error: --solvers: not installed: {', '.join(unknown)}; available: "
              f"{', '.join(available_solvers())}", file=sys.stderr)
        return 2
    chains: tuple[int, ...] = (7, 14, 28, 56)
    steps, warmup = args.steps, args.warmup
    if args.quick:
        steps, warmup, chains, solvers = 500, 100, (7, 14), ["proxsuite"]
    if steps < 1 or warmup < 0:
        print("error: --steps must be >= 1 and --warmup >= 0", file=sys.stderr)
        return 2
    print(f"# wbc bench on {machine_description()}")
    print(f"# command: wbc bench {shlex.join(sys.argv[2:])}".rstrip())
    print(f"# {steps} timed steps per case after {warmup}; times in µs per control step")
    print(HEADER)
    results = run_cases(args.stacks, args.formulations, solvers, steps, warmup, chains)
    exponents = {}
    for form in args.formulations:
        for solver in (solvers if form != "osc" else ["-"]):
            k = fit_exponent(results, form, solver)
            if k is not None:
                exponents[f"{form} {solver}"] = k
                print(f"# growth with DOF (chains): {form} {solver}: median total ∝ n^{k:.2f}")
    if args.out:
        write_json(results, Path(args.out), {"steps": steps, "warmup": warmup,
                                             "exponents": exponents})
    return 0
