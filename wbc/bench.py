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
from wbc.mjcf import load_robot_model
from wbc.qp import available_solvers
from wbc.references import Circle, FixedOrientation
from wbc.resources import shipped
from wbc.sim import Plant
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_orientation import FrameOrientationTask
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.frame_position import FramePositionTask
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.regularization import RegularizationTask
from wbc.tasks.torque_limits import TorqueLimitsTask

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
    #: "python" or "compiled" (`wbc.controller.BACKENDS`)
    backend: str = "python"

    @property
    def label(self) -> str:
        lv = f" L{self.levels}" if self.formulation == "hierarchical" else ""
        compiled = " compiled" if self.backend == "compiled" else ""
        return f"{self.stack} {self.formulation}{lv} {self.solver}{compiled}"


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
    model = load_robot_model(path)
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

    path = shipped("scenarios") / f"{name}.yaml"
    if not path.exists():
        return None
    return load_scenario(path)


def backends_for(formulation: str, solver: str, backends: Iterable[str]) -> list[str]:
    """The backends to time for a formulation and solver: the compiled one exists for the
    weighted and hierarchical QPs on ProxSuite and for the analytic OSC (`wbc.compiled_step`)."""
    return [b for b in backends if b == "python" or formulation == "osc" or (
        formulation in ("weighted", "hierarchical") and solver == "proxsuite")]


def _timed(controller: Controller, backend: str, run, echo, label: str):
    """``run()`` with ``controller.backend`` set; None (and a skip line) when the stack is not
    compilable."""
    from wbc.compiled import NotCompilableError

    controller.backend = backend
    try:
        return run()
    except NotCompilableError as exc:
        echo(f"[bench] {label} compiled: skipped ({exc})")
        return None


def run_cases(stacks: Iterable[str], formulations: Iterable[str], solvers: Iterable[str],
              steps: int, warmup: int, chain_sizes: Iterable[int] = (7, 14, 28, 56),
              echo=print, backends: Iterable[str] = ("python",)) -> list[BenchResult]:
    results = []
    formulations = list(formulations)
    solvers = list(solvers)
    backends = list(backends)
    with tempfile.TemporaryDirectory() as tmp:
        for stack in stacks:
            if stack.startswith("chain"):
                sizes = list(chain_sizes) if stack == "chain" else [int(stack[5:])]
                for n in sizes:
                    results += _chain_cases(n, formulations, solvers, steps, warmup,
                                            Path(tmp), echo, backends)
                continue
            if stack in PEER_STACKS or stack == "humanoid":
                results += _matched_cases(stack, formulations, solvers, steps, warmup, echo,
                                          backends)
                continue
            scenario = scenario_case(stack)
            if scenario is None:
                echo(f"[bench] skipping {stack}: no scenarios/{stack}.yaml")
                continue
            for form in formulations:
                for solver in (solvers if form != "osc" else ["-"]):
                    if form == "osc" and scenario.controller.layout.nf:
                        continue
                    for backend in backends_for(form, solver, backends):
                        sc = scenario_case(stack)
                        sc.controller.formulation = make_formulation(
                            form, solver if solver != "-" else "proxsuite",
                            sc.settings.get("metric", "dynamic"))
                        levels = len({t.level for t in sc.controller.tasks if t.level > 0})
                        timed = _timed(sc.controller, backend, lambda sc=sc: time_loop(
                            sc.controller, sc.plant, sc.q0, steps, warmup), echo,
                            f"{stack} {form}")
                        if timed is None:
                            continue
                        times, failures = timed
                        results.append(BenchResult(stack, form, levels, solver, sc.model.nv,
                                                   steps, failures, summarize(times), backend))
                        echo(_row(results[-1]))
    return results


def _chain_cases(n, formulations, solvers, steps, warmup, directory, echo,
                 backends=("python",)):
    out = []
    for form in formulations:
        level_options = (2, 3, 4) if form == "hierarchical" else (2,)
        for levels in level_options:
            for solver in (solvers if form != "osc" else ["-"]):
                for backend in backends_for(form, solver, backends):
                    model, tasks, path, q0 = chain_case(n, levels, directory)
                    formulation = make_formulation(form,
                                                   solver if solver != "-" else "proxsuite")
                    controller = Controller(model, tasks, formulation, dt=1e-3)
                    plant = Plant(path, model)
                    timed = _timed(controller, backend, lambda c=controller, p=plant, q=q0:
                                   time_loop(c, p, q, steps, warmup), echo, f"chain{n} {form}")
                    if timed is None:
                        continue
                    times, failures = timed
                    out.append(BenchResult(f"chain{n}", form, levels, solver, model.nv, steps,
                                           failures, summarize(times), backend))
                    echo(_row(out[-1]))
    return out


def _matched_cases(stack, formulations, solvers, steps, warmup, echo, backends=("python",)):
    """A matched peer stack (benchmarks/peers/wbc_bench.py) for every formulation and solver.

    ``humanoid`` is ``talos_humanoid`` when a peer env already holds the Talos files (else a
    skip line: building one downloads about 1 GB); a named stack builds the env if needed.
    The state advances by integration (v ← v + v̇ Δt, q ← q ⊕ v Δt), the residual metric is
    the kinematic one (as the peers'), the hierarchical QP keeps the stack's levels.
    """
    rp = _peers_module()
    if stack == "humanoid":
        robots = _existing_peer_robots(rp)
        if robots is None:
            echo("[bench] skipping humanoid: no peer env with the Talos URDF yet (run "
                 "`wbc bench --stacks talos_humanoid` or `python benchmarks/peers/setup_env.py "
                 "placo` once: it downloads example-robot-data)")
            return []
        stack = "talos_humanoid"
    else:
        robots = rp.peer_robots()
    import wbc_bench  # benchmarks/peers, on sys.path through _peers_module

    from wbc.compiled import NotCompilableError

    out = []
    for form in formulations:
        for solver in (solvers if form != "osc" else ["-"]):
            for backend in backends_for(form, solver, backends):
                name = solver if solver != "-" else "proxsuite"
                try:
                    bench = wbc_bench.BUILDERS[stack](robots, f"{name} {backend}")
                except NotCompilableError as exc:
                    echo(f"[bench] {stack} {form} compiled: skipped ({exc})")
                    continue
                if form == "osc" and bench.controller.layout.nf:
                    break
                if form != "weighted":
                    bench.controller.formulation = make_formulation(form, name, "kinematic")
                levels = len({t.level for t in bench.controller.tasks if t.level > 0})
                times, failures = time_integrated(bench, steps, warmup)
                out.append(BenchResult(stack, form, levels, solver, bench.nv, steps, failures,
                                       summarize(times), backend))
                echo(_row(out[-1]))
    return out


def _existing_peer_robots(rp) -> dict[str, str] | None:
    """The robot files of an already built peer env, or None (nothing is built here)."""
    for peer in rp.PEERS:
        stamp = rp.setup_env.read_stamp(peer)
        robots = (stamp or {}).get("robots", {})
        if robots and all(Path(v).exists() for v in robots.values()):
            return robots
    return None


def time_integrated(bench, steps: int, warmup: int) -> tuple[dict[str, np.ndarray], int]:
    """Per-phase step times [µs] of the last ``steps`` steps of a matched stack.

    ``bench`` is a benchmarks/peers/wbc_bench.py stack: ``step(t)`` runs the controller,
    ``advance(dv, dt)`` integrates the state (v̇ = 0 after a failed step).
    """
    dt = bench.controller.dt
    times = {p: np.empty(steps) for p in PHASES}
    failures = 0
    for k in range(warmup + steps):
        ok, _tau, dv = bench.step(k * dt)
        bench.advance(dv if ok else None, dt)
        if k >= warmup:
            timing = bench.timings[-1]
            for p in PHASES:
                times[p][k - warmup] = timing[p]
            failures += 0 if ok else 1
    return times, failures


def fit_exponent(results: list[BenchResult], formulation: str, solver: str,
                 levels: int = 2, backend: str = "python") -> float | None:
    """k in median total ∝ nv^k over the chains (least squares in log-log)."""
    pts = [(r.nv, r.phases["total"][0]) for r in results
           if r.stack.startswith("chain") and r.formulation == formulation
           and r.solver == solver and r.levels == levels and r.backend == backend]
    if len(pts) < 2:
        return None
    n, t = np.log(np.array(pts)).T
    return float(np.polyfit(n, t, 1)[0])


HEADER = (f"{'case':51s} {'nv':>3s} {'fail':>4s} | " + " | ".join(
    f"{p:>5s} p50/p99" for p in PHASES) + " | max")


def _row(r: BenchResult) -> str:
    cells = " | ".join(f"{r.phases[p][0]:6.0f}/{r.phases[p][1]:<6.0f}" for p in PHASES)
    return f"{r.label:51s} {r.nv:3d} {r.failures:4d} | {cells} | {r.phases['total'][2]:.0f}"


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


def limit_blas_threads(threads: int = 1) -> list[str]:
    """Set every OpenBLAS library loaded in this process to ``threads`` threads.

    NumPy and SciPy each bundle an OpenBLAS that starts one thread per core; on a 56-DOF
    chain its threads made `wbc bench`'s median step 1.8 ms instead of 1.0 ms and the p99
    33 ms instead of 5 ms on a busy 2-core machine (a control loop runs on one thread; the
    peers run with ``OMP_NUM_THREADS=1``). The environment variables act only before the
    libraries load, so this calls each library's ``*openblas_set_num_threads*`` (found
    through /proc/self/maps, Linux only; elsewhere nothing is done). Returns the names of
    the libraries set.
    """
    import ctypes

    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return []
    paths = sorted({line.split()[-1] for line in maps.splitlines()
                    if "openblas" in line.lower() and line.split()[-1].startswith("/")})
    done = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for symbol in ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                       "openblas_set_num_threads64_", "openblas_set_num_threads"):
            fn = getattr(lib, symbol, None)
            if fn is not None:
                fn.argtypes = [ctypes.c_int]
                fn.restype = None
                fn(int(threads))
                done.append(Path(path).name)
                break
    return done


def default_solvers() -> list[str]:
    preferred = ["proxsuite", "daqp", "quadprog", "osqp"]
    have = available_solvers()
    return [s for s in preferred if s in have]


def write_json(results: list[BenchResult], path: Path, extra: dict) -> None:
    data = {"machine": machine_description(), **extra,
            "results": [asdict(r) | {"label": r.label} for r in results]}
    path.write_text(json.dumps(data, indent=2))


# ---------------------------------------------------------------------------- peers
#: the matched stacks of benchmarks/peers/stacks.py (wbc, TSID and placo on the same problem)
PEER_STACKS = ("panda_arm", "talos_humanoid", "talos_humanoid_bounds")
PEER_NAMES = ("tsid", "placo")


def _peers_module():
    """benchmarks/peers/run_peers.py as shipped (`wbc.resources`; stdlib only), imported from
    its directory (its modules import each other as scripts)."""
    import importlib
    import sys

    here = shipped("benchmarks") / "peers"
    if str(here) not in sys.path:
        sys.path.insert(0, str(here))
    return importlib.import_module("run_peers")


def peer_summary(rows: list[dict]) -> list[dict]:
    """One entry per (stack, side) over the rounds of `run_interleaved` rows.

    Each entry: ``stack``, ``side``, ``rounds`` (how many succeeded), ``median_us`` /
    ``p99_us`` / ``max_us`` / ``cpu_median_us`` (the median over the rounds of each round's
    figure; ``max_us`` the largest; also ``cpu_p99_us``), ``failures`` (summed), ``phases``
    (wbc only: the median over the rounds per phase and statistic), ``sizes``,
    ``tracking_max`` and ``q_final`` (of the last round) and ``errors`` (the error messages
    of the rounds that failed). Order: stacks as first seen, then sides as first seen.
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["stack"], r.get("side", r.get("peer", "?"))), []).append(r)
    out = []
    for (stack, side), rs in groups.items():
        ok = [r for r in rs if "error" not in r]
        entry: dict = {"stack": stack, "side": side, "rounds": len(ok),
                       "errors": [r["error"] for r in rs if "error" in r]}
        if ok:
            for key in ("median_us", "p99_us", "cpu_median_us", "cpu_p99_us"):
                vals = [r[key] for r in ok if key in r]
                entry[key] = float(np.median(vals)) if vals else float("nan")
            entry["max_us"] = max(r["max_us"] for r in ok)
            entry["failures"] = sum(int(r.get("failures", 0)) for r in ok)
            entry["sizes"] = {k: ok[0].get(k) for k in ("n_variables", "n_equalities",
                                                        "n_inequalities", "nv")}
            entry["tracking_max"] = ok[-1].get("tracking_max", {})
            entry["q_final"] = ok[-1].get("q_final")
            if all("phases" in r for r in ok):
                entry["phases"] = {p: [float(np.median([r["phases"][p][i] for r in ok]))
                                       for i in range(3)] for p in ok[0]["phases"]}
        out.append(entry)
    return out


def peer_ratios(rows: list[dict]) -> list[dict]:
    """wbc / peer per stack, each wbc side against each peer side, from `run_interleaved` rows.

    Per round the ratio of the two medians (and of the two p99s) measured in that round (so
    under the same machine load), then the median over the rounds in which both succeeded.
    Entries: ``stack``, ``wbc`` (side), ``peer``, ``median_ratio``, ``p99_ratio``, ``rounds``.
    """
    by: dict[tuple[str, str, int], dict] = {}
    for r in rows:
        if "error" not in r:
            by[(r["stack"], r.get("side", r.get("peer", "?")), int(r.get("round", 0)))] = r
    stacks = list(dict.fromkeys(r["stack"] for r in rows))
    sides = list(dict.fromkeys(r.get("side", r.get("peer", "?")) for r in rows))
    wbc_sides = [s for s in sides if s.startswith("wbc")]
    peer_sides = [s for s in sides if not s.startswith("wbc")]
    rounds = sorted({int(r.get("round", 0)) for r in rows})
    out = []
    for stack in stacks:
        for w in wbc_sides:
            for p in peer_sides:
                pairs = [(by[(stack, w, k)], by[(stack, p, k)]) for k in rounds
                         if (stack, w, k) in by and (stack, p, k) in by]
                if not pairs:
                    continue
                med = [a["median_us"] / b["median_us"] for a, b in pairs]
                p99 = [a["p99_us"] / b["p99_us"] for a, b in pairs]
                out.append({"stack": stack, "wbc": w, "peer": p, "rounds": len(pairs),
                            "median_ratio": float(np.median(med)),
                            "p99_ratio": float(np.median(p99))})
    return out


PEER_HEADER = (f"{'stack':22s} {'side':23s} {'median':>8s} {'p99':>8s} {'max':>8s} "
               f"{'cpu p50':>8s} {'cpu p99':>8s} {'vars':>4s} {'eq':>3s} {'ineq':>4s} "
               f"{'fail':>4s} {'Δq_end':>8s} | wbc phases p50: model tasks solve")


def final_state_gap(q: list[float] | None, q_ref: list[float] | None) -> float:
    """max |q − q_ref| of two final configurations, aligned on their last entries.

    placo gives the fixed-base Panda a free-flyer root (7 more coordinates first); the joint
    coordinates come last in every side's q. NaN when either is missing.
    """
    if not q or not q_ref:
        return float("nan")
    k = min(len(q), len(q_ref))
    return float(np.max(np.abs(np.asarray(q[-k:]) - np.asarray(q_ref[-k:]))))


def peer_table(rows: list[dict]) -> str:
    """The `wbc bench --peers` table: per stack every side, then the wbc/peer ratios.

    ``Δq_end`` is `final_state_gap` to the first wbc side's final configuration (all sides
    start at q₀ and integrate their own v̇: a small gap means they solved the same problems).
    """
    lines = [PEER_HEADER, "-" * len(PEER_HEADER)]
    summary = peer_summary(rows)
    ratios = peer_ratios(rows)
    for stack in dict.fromkeys(e["stack"] for e in summary):
        ref = next((e.get("q_final") for e in summary if e["stack"] == stack
                    and e["side"].startswith("wbc") and e["rounds"]), None)
        for e in (e for e in summary if e["stack"] == stack):
            if not e["rounds"]:
                error = e["errors"][0]
                if _not_compiled(error):
                    lines.append(f"{stack:22s} {e['side']:23s} not compiled: "
                                 f"{error.split(': ', 1)[1]}")
                else:
                    lines.append(f"{stack:22s} {e['side']:23s} error: {error}")
                continue
            sz = e["sizes"]
            cells = (f"{stack:22s} {e['side']:23s} {e['median_us']:8.1f} {e['p99_us']:8.1f} "
                     f"{e['max_us']:8.0f} {e['cpu_median_us']:8.1f} {e['cpu_p99_us']:8.1f} "
                     f"{sz['n_variables']:4d} {sz['n_equalities']:3d} "
                     f"{sz['n_inequalities']:4d} {e['failures']:4d} "
                     f"{final_state_gap(e.get('q_final'), ref):8.1e}")
            if "phases" in e:
                ph = e["phases"]
                cells += (f" | {ph['model'][0]:6.1f} {ph['tasks'][0]:6.1f} "
                          f"{ph['solve'][0]:6.1f}")
            lines.append(cells)
        for r in (r for r in ratios if r["stack"] == stack):
            lines.append(f"{'':22s} {r['wbc']} / {r['peer']}: median x{r['median_ratio']:.2f}, "
                         f"p99 x{r['p99_ratio']:.2f} ({r['rounds']} round"
                         f"{'s' if r['rounds'] > 1 else ''})")
    return "\n".join(lines)


def run_peer_comparison(args, solvers: list[str], steps: int, warmup: int) -> int:
    """`wbc bench --peers`: wbc, TSID and placo on the matched stacks, interleaved."""
    import sys

    rp = _peers_module()
    stacks = args.peer_stacks
    unknown = sorted(set(stacks) - set(PEER_STACKS))
    if unknown:
        print(f"error: --peer-stacks: unknown {', '.join(unknown)}; known: "
              f"{', '.join(PEER_STACKS)}", file=sys.stderr)
        return 2
    print(f"# matched stacks (benchmarks/peers/README.md), {args.rounds} round(s), sides "
          f"interleaved per stack, 1 thread each; {steps} timed steps after {warmup}; "
          "µs per control step")
    try:
        rows = rp.run_interleaved(stacks, peers=args.peer_names, solvers=solvers, steps=steps,
                                  warmup=warmup, rounds=args.rounds,
                                  echo=None if args.out_quiet else print)
    except rp.PeerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(peer_table(rows))
    versions = {}
    for r in rows:
        if "versions" in r:
            versions[r.get("side", r["peer"])] = r["versions"]
    for side, v in versions.items():
        print(f"# {side}: " + ", ".join(f"{k} {x}" for k, x in v.items()))
    if args.out:
        data = {"machine": machine_description(), "steps": steps, "warmup": warmup,
                "rounds": args.rounds, "summary": peer_summary(rows),
                "ratios": peer_ratios(rows), "runs": rows}
        Path(args.out).write_text(json.dumps(data, indent=2))
    return 0 if all("error" not in r or _not_compiled(r["error"]) for r in rows) else 1


def _not_compiled(error: str) -> bool:
    """A compiled wbc side on a stack the kernel does not cover: reported, not a failure."""
    return error.startswith("NotCompilableError")


def add_arguments(p) -> None:
    p.add_argument("--stacks", nargs="+", default=["wam_circle", "biped_sway", "chain",
                                                   "humanoid"],
                   metavar="S", help="wam_circle, biped_sway, chain (7/14/28/56) or chainN, "
                   "humanoid (Talos, 38 DOF, two feet: when a peer env has its URDF), or a "
                   f"matched peer stack ({', '.join(PEER_STACKS)})")
    p.add_argument("--formulations", nargs="+", default=["weighted", "hierarchical", "osc"],
                   metavar="F")
    p.add_argument("--solvers", nargs="+", default=None, metavar="S",
                   help="QP solvers (default: every installed one of proxsuite, daqp, "
                   "quadprog, osqp)")
    p.add_argument("--backends", nargs="+", default=["python", "compiled"], metavar="B",
                   choices=["python", "compiled"],
                   help="controller backends (default both; the compiled one covers the "
                   "QPs on ProxSuite and the analytic OSC for the stacks `wbc.compiled_step` "
                   "lists, and is "
                   "skipped, with the reason, elsewhere); with --peers each is one wbc side "
                   "per solver")
    p.add_argument("--steps", type=int, default=2000, help="timed steps per case (2000)")
    p.add_argument("--warmup", type=int, default=200, help="untimed steps first (200)")
    p.add_argument("--quick", action="store_true",
                   help="500 steps, chains of 7 and 14, proxsuite only (a smoke test)")
    p.add_argument("--out", metavar="bench.json", help="write the results as JSON")
    p.add_argument("--blas-threads", type=int, default=1, metavar="N",
                   help="threads of NumPy's and SciPy's OpenBLAS for wbc's runs (default 1, "
                   "as a control loop and as the peers; 0 leaves them as they are)")
    g = p.add_argument_group("peers", "wbc against TSID and placo on matched stacks "
                             "(benchmarks/peers/README.md); each peer in its own venv, built "
                             "on first use (TSID compiles libtsid: about 6 minutes)")
    g.add_argument("--peers", action="store_true",
                   help="run the matched stacks on wbc and the peers, interleaved, and print "
                   "the wbc/peer ratios (instead of the cases above); wbc solver(s) from "
                   "--solvers, default proxsuite")
    g.add_argument("--peer-stacks", nargs="+", default=list(PEER_STACKS), metavar="S",
                   help=f"matched stacks ({', '.join(PEER_STACKS)}; default all)")
    g.add_argument("--peer-names", nargs="+", default=list(PEER_NAMES), metavar="P",
                   choices=list(PEER_NAMES), help="peers to run (default tsid placo)")
    g.add_argument("--rounds", type=int, default=1,
                   help="repeat the interleaved runs; medians and ratios over rounds (1)")
    g.add_argument("--quiet-progress", dest="out_quiet", action="store_true",
                   help="no progress line per run")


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
    if args.peers and args.rounds < 1:
        print("error: --rounds must be >= 1", file=sys.stderr)
        return 2
    print(f"# wbc bench on {machine_description()}")
    print(f"# command: wbc bench {shlex.join(sys.argv[2:])}".rstrip())
    if args.blas_threads > 0:
        libs = limit_blas_threads(args.blas_threads)
        print(f"# BLAS threads: {args.blas_threads} ({', '.join(libs) or 'no OpenBLAS found'})")
    if args.peers:
        sides = [s if b == "python" else f"{s} {b}" for s in args.solvers or ["proxsuite"]
                 for b in backends_for("weighted", s, args.backends)]
        return run_peer_comparison(args, sides, steps, warmup)
    print(f"# {steps} timed steps per case after {warmup}; times in µs per control step")
    print(HEADER)
    results = run_cases(args.stacks, args.formulations, solvers, steps, warmup, chains,
                        backends=args.backends)
    exponents = {}
    for form in args.formulations:
        for solver in (solvers if form != "osc" else ["-"]):
            for backend in backends_for(form, solver, args.backends):
                k = fit_exponent(results, form, solver, backend=backend)
                if k is not None:
                    name = f"{form} {solver}" + (" compiled" if backend == "compiled" else "")
                    exponents[name] = k
                    print(f"# growth with DOF (chains): {name}: median total ∝ n^{k:.2f}")
    if args.out:
        write_json(results, Path(args.out), {"steps": steps, "warmup": warmup,
                                             "exponents": exponents})
    return 0
