"""Every fallback a step takes is counted by kind (`Controller.fallbacks`, per step in
`ControlOutput.fallbacks`) and reported: in a run's metrics (``fallbacks.<kind>``,
``fallbacks.total``, checked ≤ 0 by default without faults), the results JSON and the CLI's table.

Each kind is forced here by its real cause where a test can make one without depending on a
solver's rounding (a NaN reference, an infeasible QP, a step the kernel refuses); a level of the
hierarchy that fails below the first is a numerical accident (quadprog refusing a degenerate
vertex on AMD), so a solver that refuses it stands in for the accident.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import wbc
from wbc.controller import FALLBACKS, Controller
from wbc.formulations import HierarchicalQP, make_formulation
from wbc.qp import ProxSuiteSolver, QPResult, QPSolver
from wbc.references import SetPoint
from wbc.tasks.base import LinearTerm, Task
from wbc.tasks.joint_limits import JointLimitsTask
from wbc.tasks.posture import PostureTask
from wbc.tasks.torque_limits import TorqueLimitsTask

ROOT = Path(__file__).resolve().parent


def nan_posture(controller: Controller) -> None:
    posture = controller.task("posture")
    target = np.full(controller.model.na, np.nan)
    posture.set_reference(SetPoint(target))


def test_nan_reference_counts_safe_steps_then_safe_mode(wam) -> None:
    c = wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", backend="python",
                            safe_mode_after=3)
    assert set(c.fallbacks) == set(FALLBACKS) and not any(c.fallbacks.values())
    q, v = wam.keyframe("ready"), np.zeros(wam.nv)
    assert c.step(0.0, q, v).fallbacks == ()
    nan_posture(c)
    kinds = [c.step(0.001 * k, q, v).fallbacks for k in range(1, 6)]
    assert kinds == [("safe",)] * 3 + [("safe_mode_steps",)] * 2  # the 3rd failure latches
    assert c.fallbacks["safe"] == 3 and c.fallbacks["safe_mode_steps"] == 2
    assert sum(c.fallbacks.values()) == 5
    c.initialize(q)  # a new run
    assert not any(c.fallbacks.values())


def test_infeasible_qp_counts_the_exact_fallback_and_the_safe_torque(wam) -> None:
    """Torques too small to hold the arm, accelerations too small to let it fall: ProxSuite
    fails, DAQP (the exact fallback) confirms it, the safe torque is sent."""
    q0 = wam.keyframe("ready")
    tasks = [JointLimitsTask("limits", max_acceleration=1e-3),
             TorqueLimitsTask("torques", scale=1e-6), PostureTask("posture")]
    c = Controller(wam.copy(), tasks, make_formulation("weighted"))
    c.initialize(q0)
    out = c.step(0.0, q0, np.zeros(wam.nv))
    assert not out.ok and out.fallback == "safe"
    assert out.fallbacks[-2:] == ("solver_fallback", "safe")
    assert c.fallbacks["solver_fallback"] == 1 and c.fallbacks["safe"] == 1
    assert c.fallbacks["solver_retry"] == out.fallbacks.count("solver_retry")


def test_the_exact_fallback_is_reported_by_the_solver() -> None:
    C = np.array([[1.0], [1.0]])  # 1 ≤ x ≤ 2 and −3 ≤ x ≤ −2: no x
    result = ProxSuiteSolver().solve(np.eye(1), np.zeros(1), np.zeros((0, 1)), np.zeros(0), C,
                                     np.array([1.0, -3.0]), np.array([2.0, -2.0]))
    assert not result.ok and result.fallbacks[-1] == "solver_fallback"
    free = ProxSuiteSolver().solve(np.eye(1), np.ones(1), np.zeros((0, 1)), np.zeros(0), C[:1],
                                   np.array([-1.0]), np.array([2.0]))
    assert free.ok and free.fallbacks == ()


class Rows(Task):
    """A fixed term on v̇ (the test's own hand-made rows)."""

    def __init__(self, name: str, term: LinearTerm, level: int) -> None:
        super().__init__(name, level)
        self.term = term
        self.is_constraint = not term.equality

    def compute(self, ctx):
        return self.term


class RefusesOnce(QPSolver):
    """ProxSuite, except that it refuses its first ``refusals`` problems (as quadprog refused
    degenerate vertices on AMD EPYC, wbc.formulations.hierarchical)."""

    name = "refuses"

    def __init__(self, refusals: int) -> None:
        self.inner, self.refusals, self.calls = ProxSuiteSolver(), refusals, 0

    def _solve(self, H, g, A, b, C, l, u):
        self.calls += 1
        if self.calls <= self.refusals:
            return QPResult.failure("refused")
        return self.inner._solve(H, g, A, b, C, l, u)


def hierarchy(wam, level2_refusals: int, pinned: bool) -> tuple[Controller, list[QPSolver]]:
    """Level 0: v̇₂ ≤ 0 (and, with ``pinned``, v̇₂ ≥ 0: two rows that pin v̇₂ = 0 at every lower
    level); level 1: v̇₁ = 5; level 2: v̇₂ = 5 beside a posture, which needs the solver (the
    bound is in the way). The second level's solver refuses its first problems."""
    n = wam.nv

    def row(i: int) -> np.ndarray:
        a = np.zeros((1, n))
        a[0, i] = 1.0
        return a

    bounds = [Rows("v2_upper", LinearTerm.ineq(row(1), np.full(1, -np.inf), np.zeros(1)), 0)]
    if pinned:
        bounds.append(Rows("v2_lower", LinearTerm.ineq(row(1), np.zeros(1), np.full(1, np.inf)),
                           0))
    tasks = [*bounds, Rows("push1", LinearTerm.eq(row(0), np.full(1, 5.0)), 1),
             Rows("push2", LinearTerm.eq(row(1), np.full(1, 5.0)), 2),
             PostureTask("posture", level=2)]
    solvers = [ProxSuiteSolver(), RefusesOnce(level2_refusals)]
    formulation = HierarchicalQP(lambda: solvers[len(formulation._solvers)], "kinematic")
    # the Python hierarchy's retries and partial solutions (where the kernel hands a step it
    # does not solve): the kernel itself would pose these QPs in other coordinates
    c = Controller(wam.copy(), tasks, formulation, backend="python")
    c.initialize(wam.keyframe("ready"))
    return c, solvers


def test_pinned_rows_retry_is_counted(wam) -> None:
    c, solvers = hierarchy(wam, level2_refusals=1, pinned=True)
    out = c.step(0.0, wam.keyframe("ready"), np.zeros(wam.nv))
    assert out.ok and solvers[1].calls == 1  # refused; without the pinned rows, no QP left
    assert out.fallbacks == ("pinned_retry",) and out.solution.fallbacks == ["pinned_retry"]
    assert c.fallbacks["pinned_retry"] == 1
    assert abs(out.solution.x[1]) < 1e-6  # v̇₂ = 0 held


def test_a_refused_level_keeps_the_levels_above_and_is_counted(wam) -> None:
    c, solvers = hierarchy(wam, level2_refusals=10, pinned=False)
    out = c.step(0.0, wam.keyframe("ready"), np.zeros(wam.nv))
    assert not out.ok and out.fallback == "partial" and out.levels_solved == 1
    assert solvers[1].calls == 1 and np.all(np.isfinite(out.tau))
    assert out.fallbacks == ("partial",) and c.fallbacks["partial"] == 1


def test_a_step_the_kernel_does_not_solve_sends_the_safe_torque_once(wam) -> None:
    """No second implementation runs it: one fallback, the safe torque, the cause named."""
    pytest.importorskip("wbc.compiled._kernel")
    c = wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", backend="compiled")
    q, v = wam.keyframe("ready"), np.zeros(wam.nv)
    assert c.step(0.0, q, v).fallbacks == ()
    nan_posture(c)
    out = c.step(0.001, q, v)
    assert out.fallbacks == ("safe",) and out.fallback == "safe" and not out.ok
    assert "non-finite task term (task 'posture')" in out.status
    assert c.fallbacks == {**dict.fromkeys(FALLBACKS, 0), "safe": 1}


def test_the_kernel_hands_a_failed_qp_to_daqp_and_keeps_a_hierarchy(wam, monkeypatch) -> None:
    """ProxSuite failing every QP (its tolerance made unreachable): each QP goes to the
    fallback solver (DAQP) inside the kernel's step, counted as ``solver_fallback``, with
    DAQP's solution; DAQP failing too below the first level, the levels above are kept
    (``partial``); at the first level the safe torque, with the hard rows' diagnosis."""
    pytest.importorskip("wbc.compiled._kernel")
    tight = {"limits": {"max_acceleration": 2.0}}  # each level's minimiser out of bounds: QPs
    exact = wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", solver="daqp",
                                backend="python", overrides=tight)
    c = wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", backend="compiled",
                            overrides=tight)
    kernel, damping = c.compiled.kernel, c.formulation.singularity
    kernel.set_formulation(True, damping.threshold, damping.threshold if damping.max_damping
                           is None else damping.max_damping, 0.0, 1, 1)  # ProxSuite never ends
    kernel.set_active_set_steps(0)
    q, v = wam.keyframe("ready"), 0.3 * np.ones(wam.nv)
    out, reference = c.step(0.0, q, v), exact.step(0.0, q, v)
    assert out.ok and out.fallbacks.count("solver_fallback") == c.compiled.levels == 2
    np.testing.assert_allclose(out.tau, reference.tau, atol=1e-5)
    calls = []

    def daqp_fails_below_the_first(level, *qp):
        calls.append(level)
        return None if level >= 1 else daqp(level, *qp)

    daqp = c.compiled.fallback_solver
    kernel.set_fallback_solver(daqp_fails_below_the_first)
    out = c.step(0.001, q, v)
    assert not out.ok and out.fallback == "partial" and out.levels_solved == 1
    assert "level 2" in out.status and np.all(np.isfinite(out.tau)) and calls == [0, 1]
    kernel.set_fallback_solver(lambda *_: None)
    out = c.step(0.002, q, v)
    assert not out.ok and out.fallback == "safe" and "(level 1)" in out.status


def test_the_kernels_own_proxsuite_retries_are_counted(wam, monkeypatch) -> None:
    """The kernel reports ProxSuite's cold retries of a step in ``info[6]`` (0 on a normal
    step); each one is a ``solver_retry`` fallback of that step."""
    pytest.importorskip("wbc.compiled._kernel")
    c = wbc.load_controller("tasks/wam_tool_posture.yaml", wam, "ready", backend="compiled")
    q, v = wam.keyframe("ready"), np.zeros(wam.nv)
    assert c.step(0.0, q, v).fallbacks == () and c.compiled.info.shape == (9,)
    assert c.compiled.info[6] == 0
    kernel_step = c.compiled.step

    def step_with_two_retries(*args):
        status = kernel_step(*args)
        info = np.array(c.compiled.kernel.outputs()[2])
        info[6] = 2
        monkeypatch.setattr(c.compiled, "info", info)
        return status

    monkeypatch.setattr(c.compiled, "step", step_with_two_retries)
    out = c.step(0.001, q, v)
    assert out.ok and out.fallbacks == ("solver_retry", "solver_retry")
    assert c.fallbacks["solver_retry"] == 2


SCENARIO = """\
description: the tool holds its pose; the posture's reference is NaN for 10 steps (the test's)
robot: robots/wam/wam.xml
scene: robots/wam/scene.xml
stack: tasks/wam_tool_posture.yaml
controller: {{backend: {backend}}}
initial: {{q: ready}}
duration: 0.1
expect:
  torques.non_finite_steps: {{max: 0}}
{extra}"""


def run_with_nan_posture(tmp_path: Path, backend: str, extra: str = ""):
    """The run of `SCENARIO` and its record; the posture's reference is NaN at the steps
    t = 51 … 60 ms."""
    from wbc.cases import Outcome, metrics_table
    from wbc.config import load_scenario
    from wbc.results import run_record
    from wbc.scenario import run

    path = tmp_path / "nan_posture.yaml"
    path.write_text(SCENARIO.format(backend=backend, extra=extra))
    scenario = load_scenario(path)
    posture = scenario.controller.task("posture")

    def inject(t, plant, controller, out):
        ms = round(t * 1e3)
        if ms == 50:
            saved["reference"] = posture.reference
            nan_posture(controller)
        elif ms == 60:
            posture.set_reference(saved["reference"])

    saved: dict = {}
    result = run(scenario, on_step=inject)
    record = json.loads(json.dumps(run_record(Outcome(path, None, scenario, result, 0.0))))
    return scenario, result, record, metrics_table(result)


def test_fallbacks_reach_the_metrics_the_json_and_the_table(tmp_path) -> None:
    pytest.importorskip("wbc.compiled._kernel")
    scenario, result, record, table = run_with_nan_posture(tmp_path, "compiled")
    m = result.metrics
    assert m["fallbacks.safe"] == 10 and m["fallbacks.total"] == 10
    assert {f"fallbacks.{k}": v for k, v in scenario.controller.fallbacks.items()} == {
        k: v for k, v in m.items() if k.startswith("fallbacks.") and k != "fallbacks.total"}
    # no faults: fallbacks.total <= 0 is checked, and fails
    check = next(c for c in result.checks if c.expectation.metric == "fallbacks.total")
    assert not check.passed and not result.passed
    assert record["fallbacks"] == {**dict.fromkeys(FALLBACKS, 0), "safe": 10, "total": 10}
    path = record["solver_path"]
    assert path["backend"] == "compiled" and path["formulation"] == "hierarchical"
    assert path["solver"] == "proxsuite" and path["versions"]["wbc"] and path["versions"]["pin"]
    assert set(path["kernel"]) == {"instruction_set", "compiler"}
    rows = {line.split()[0] for line in table.splitlines()[2:]}
    assert {"fallbacks.total", "fallbacks.safe"} <= rows
    assert "fallbacks.partial" not in rows  # zero: not shown


def test_a_scenario_bounds_its_fallbacks_itself(tmp_path) -> None:
    _, result, record, _ = run_with_nan_posture(
        tmp_path, "python", "  fallbacks.total: {max: 10}  # the test's 10 NaN steps\n")
    totals = [c for c in result.checks if c.expectation.metric == "fallbacks.total"]
    assert len(totals) == 1 and totals[0].expectation.max == 10  # no default beside it
    assert result.metrics["fallbacks.safe"] == 10 and result.passed
    assert record["solver_path"]["backend"] == "python" and "kernel" not in record["solver_path"]
    assert not math.isnan(record["fallbacks"]["total"])


def test_only_rows_active_on_both_sides_are_pinned() -> None:
    """z = 0 feasible; rows z₁ ≤ 0 and z₁ ≥ 0 pin z₁; a row with an infinite side is active on
    its finite side only (it once counted as active at −∞ too, and so as pinned)."""
    from wbc.formulations.hierarchical import pinned_rows

    C = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    inf = np.inf
    assert pinned_rows(C, np.array([-inf, 0.0, -inf]), np.array([0.0, inf, 0.0])).tolist() == [0, 1]
    assert pinned_rows(C, np.array([-inf, -1.0, -inf]), np.array([0.0, inf, 0.0])).size == 0
    assert pinned_rows(C[[0, 2]], np.array([-inf, -inf]), np.array([0.0, 0.0])).size == 0
