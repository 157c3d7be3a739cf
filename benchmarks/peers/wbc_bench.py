#!/usr/bin/env python3
"""Time wbc on the matched peer stacks (run with the wbc venv's python), as the peers are timed.

The wbc side of `wbc bench --peers`: the stacks of ``stacks.py`` (``panda_arm``,
``talos_humanoid``, ``talos_humanoid_bounds``) built from wbc's own tasks, on the same URDF
files as TSID and placo (example-robot-data 6.0.0 inside a peer env, located by
``setup_env``), timed by the same loop (``stacks.time_stack``) with the same state advance
(``stacks.IntegratedState``: v ← v + v̇ Δt, q ← pinocchio.integrate(q, v Δt)), so that all
three libraries see the same sequence of problems. For each stack it prints one JSON object on
stdout, the peers' fields plus ``phases`` (wbc's own model / tasks / solve / total split of the
same steps: median, p99, max in µs) and ``solver`` / ``formulation``.

The timed control step is one ``Controller.step(t, q, v)``: model update (Pinocchio), every
task's term (references sampled inside), the weighted QP, τ; v̇ is read from the solution.

How each stack is made equal to the peers' (``README.md``, "The stacks"):

- weighted QP with hard constraints at level 0, task residuals in the **kinematic** metric
  (Euclidean ‖A x − b‖², as TSID and placo; wbc's default "dynamic" metric weights by Λ);
- ``panda_arm``: ``frame_pose`` on ``panda_hand_tcp`` (world axes, kp 400, kd 40, weight 1)
  following the same circle (`wbc.references.Circle` centred at p₀ − r e_x in the x-z plane)
  with R(q₀) held; ``posture`` (kp 25, kd 10, weight 1e-3, target q₀); ``joint_limits``
  (URDF range and velocity, ā = 20 rad/s², Δt = 1 ms: position after one step, viability,
  velocity after one step, |v̇| ≤ ā, as TSID's TaskJointPosVelAccBounds); ``torque_limits``
  (URDF effort);
- ``talos_humanoid``: four ``point_contact`` tasks per foot at the sole corners
  (x ± 0.10, y ± 0.065 m in the sole frame: TSID's Contact6d points), μ = 0.3 outer pyramid,
  0 ≤ f_z ≤ 1e4 N per corner, kc = 10 (a = −kc J v: TSID's kp 0 / kd 10); the floating-base
  rows of the equation of motion (added by the controller); ``com`` (kp 100, kd 20, weight
  1) on c₀ + 0.03 sin(ωt) e_y (`wbc.references.Sinusoid`); ``posture`` on the 32 actuated
  joints (kp 10, kd 2√10, weight 1e-3, half-sitting); and `ContactWrenchTask`
  1e-5 ‖w‖² on each foot's 6-D wrench about the sole frame (`contact_wrench`, TSID's force
  regularisation with axis weights 1). ``talos_humanoid_bounds`` adds ``joint_limits`` (ā = 20) and
  ``torque_limits`` on the 32 joints.

Usage: python wbc_bench.py --robots ROBOTS_JSON [--stacks a,b] [--steps N] [--warmup N]
                           [--solver proxsuite]
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

# One thread, as the peers (and a control loop); set before numpy loads its BLAS
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))
import stacks  # noqa: E402

PHASES = ("model", "tasks", "solve", "total")


class _Common(stacks.IntegratedState):
    """A wbc `Controller` on a matched stack; ``self.model`` is the Pinocchio model (advance)."""

    def _finish(self, robot, tasks, solver: str) -> None:
        import numpy as np

        from wbc.controller import Controller
        from wbc.formulations import make_formulation

        self.robot = robot
        self.model = robot.pin_model
        self.nq, self.nv = robot.nq, robot.nv
        self.v = np.zeros(robot.nv)
        solver, _, backend = solver.partition(" ")  # "proxsuite compiled": the C++ backend
        formulation = make_formulation("weighted", solver, "kinematic")
        self.controller = Controller(robot, tasks, formulation, dt=stacks.DT,
                                     backend=backend or "python")
        self.controller.initialize(self.q)
        self.timings: list[dict[str, float]] = []
        self.t = 0.0
        self.solver_name = solver
        self._np = np

    def step(self, t: float):
        out = self.controller.step(t, self.q, self.v)
        self.t = t
        self.timings.append(out.timing_us)
        if not out.ok or out.solution is None:
            return out.ok, out.tau, None
        if out.solution.x is not None:
            return True, out.tau, out.solution.x[:self.nv]
        # the analytic OSC gives τ only (and no contacts): v̇ = M⁻¹ (Sᵀ τ − h), untimed
        robot = self.robot
        generalized = -robot.h
        generalized[robot.actuated] += out.tau
        return True, out.tau, self._np.linalg.solve(robot.M, generalized)

    def sizes(self) -> dict[str, int]:
        from wbc.tasks.base import TaskContext

        c, robot = self.controller, self.robot
        robot.update(self.q, self.v)
        ctx = TaskContext(model=robot, layout=c.layout, t=self.t, dt=c.dt, bias=robot.h.copy())
        terms = c._evaluate(ctx)
        rows = [term for _, term in terms.hard] + [t for lv in terms.levels for _, t in lv]
        return {"n_variables": int(c.layout.n),
                "n_equalities": int(sum(t.rows for _, t in terms.hard if t.equality)),
                "n_inequalities": int(sum(t.rows for t in rows if not t.equality))}

    def phases(self, steps: int) -> dict[str, list[float]]:
        """(median, p99, max) [µs] of every phase over the last ``steps`` steps."""
        np = self._np
        last = self.timings[-steps:]
        return {p: [round(float(np.median(x)), 2), round(float(np.percentile(x, 99)), 2),
                    round(float(np.max(x)), 2)]
                for p in PHASES for x in [np.array([s[p] for s in last])]}


class PandaArm(_Common):
    """7-DOF Panda: TCP pose (world), posture, joint pos/vel/acc bounds, torque bounds."""

    def __init__(self, robots: dict[str, str], solver: str, bounds: bool = True) -> None:
        import numpy as np

        from wbc.model import RobotModel
        from wbc.references import Circle, FixedOrientation
        from wbc.tasks.frame import PoseReference
        from wbc.tasks.frame_pose import FramePoseTask
        from wbc.tasks.joint_limits import JointLimitsTask
        from wbc.tasks.posture import PostureTask
        from wbc.tasks.torque_limits import TorqueLimitsTask

        cfg = stacks.PANDA_ARM
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "panda.urdf"
            path.write_text(stacks.panda_arm_urdf(Path(robots["panda"]).read_text()))
            robot = RobotModel.from_urdf(path, root="fixed")
        q = np.zeros(robot.nq)
        for name, val in zip(cfg["joints"], cfg["q0"], strict=True):
            q[robot.joint_index(name)[0]] = val
        self.q = q
        robot.update(q, np.zeros(robot.nv))
        p0 = robot.frame_position(cfg["ee_frame"]).copy()
        R0 = robot.frame_rotation(cfg["ee_frame"]).copy()
        c = cfg["circle"]
        center = p0 - np.array([c["radius"], 0.0, 0.0])
        ee = FramePoseTask("ee", cfg["ee_frame"], kp=cfg["ee"]["kp"], kd=cfg["ee"]["kd"],
                           level=1, weight=cfg["ee"]["weight"])
        ee.set_reference(PoseReference(Circle(center, c["radius"], c["plane"],
                                              c["frequency_hz"]), FixedOrientation(R0)))
        posture = PostureTask("posture", kp=cfg["posture"]["kp"], kd=cfg["posture"]["kd"],
                              target="initial", level=2, weight=cfg["posture"]["weight"])
        tasks = [ee, posture]
        notes = ["fixed-base model (RobotModel.from_urdf of the 7-DOF URDF)",
                 "weighted QP, kinematic (Euclidean) residual metric"]
        if bounds:
            tasks += [JointLimitsTask("limits", max_acceleration=cfg["joint_bounds"]
                                      ["max_acceleration"]), TorqueLimitsTask("torques")]
            notes.append("joint_limits (position, viability, velocity, |dv|<=20; dt 1 ms) + "
                         "torque_limits (URDF effort), level 0")
        self.ee = ee
        self._finish(robot, tasks, solver)
        notes.append(f"solver {solver}")
        self.notes = notes

    def track(self) -> dict[str, float]:
        e = self.ee.tracking_errors(self.controller.model, self.t)  # step's state
        return {"ee_position_mm": 1e3 * e["position"],
                "ee_orientation_deg": float(self._np.degrees(e["orientation"]))}


class TalosHumanoid(_Common):
    """Talos (talos_reduced, free flyer): 2 × 4 sole-corner point contacts, CoM, posture."""

    def __init__(self, robots: dict[str, str], solver: str, bounds: bool = False) -> None:
        import numpy as np
        import pinocchio as pin

        from wbc.model import RobotModel
        from wbc.references import Sinusoid
        from wbc.tasks.com import CoMTask
        from wbc.tasks.contact_wrench import ContactWrenchTask
        from wbc.tasks.joint_limits import JointLimitsTask
        from wbc.tasks.point_contact import PointContactTask
        from wbc.tasks.posture import PostureTask
        from wbc.tasks.torque_limits import TorqueLimitsTask

        cfg = stacks.TALOS
        base = RobotModel.from_urdf(robots["talos"], root="free")
        pm = base.pin_model
        foot = cfg["foot"]
        corners = [(-foot["lxn"], -foot["lyn"]), (-foot["lxn"], foot["lyp"]),
                   (foot["lxp"], -foot["lyn"]), (foot["lxp"], foot["lyp"])]
        corner_frames: dict[str, list[str]] = {}
        for sole in cfg["feet"]:
            fid = pm.getFrameId(sole)
            parent = pm.frames[fid]
            corner_frames[sole] = []
            for i, (x, y) in enumerate(corners):
                name = f"{sole}_corner{i}"
                placement = parent.placement * pin.SE3(np.eye(3), np.array([x, y, -foot["lz"]]))
                pm.addFrame(pin.Frame(name, parent.parentJoint, fid, placement,
                                      pin.FrameType.OP_FRAME))
                corner_frames[sole].append(name)
        robot = RobotModel(pm, base.actuators, [], base.q_min, base.q_max, base.v_max,
                           source=base.source)
        q = pin.neutral(pm)
        half = stacks.srdf_state(robots["talos_srdf"], cfg["q0"])
        for name, val in half.items():
            if pm.existJointName(name) and pm.joints[pm.getJointId(name)].nq == 1:
                q[robot.joint_index(name)[0]] = val
        robot.update(q, np.zeros(robot.nv))
        q[2] -= robot.frame_position(cfg["feet"][0])[2]
        self.q = q
        robot.update(q, np.zeros(robot.nv))
        self.feet0 = {s: robot.frame_position(s).copy() for s in cfg["feet"]}

        tasks = []
        for sole in cfg["feet"]:
            for frame in corner_frames[sole]:
                tasks.append(PointContactTask(frame, frame, friction=cfg["mu"], fz_min=0.0,
                                              fz_max=cfg["fz_max"], kc=cfg["contact"]["kd"],
                                              level=0))
            tasks.append(ContactWrenchTask(f"{sole}_wrench", sole, corner_frames[sole],
                                           level=1, weight=cfg["force_regularization"]))
        c0 = robot.com.copy()
        s = cfg["sway"]
        amplitude = np.zeros(3)
        amplitude[s["axis"]] = s["amplitude"]
        com = CoMTask("com", kp=cfg["com"]["kp"], kd=cfg["com"]["kd"], level=1,
                      weight=cfg["com"]["weight"])
        com.set_reference(Sinusoid(c0, amplitude, s["frequency_hz"]))
        posture = PostureTask("posture", kp=cfg["posture"]["kp"], kd=cfg["posture"]["kd"],
                              target="initial", level=2, weight=cfg["posture"]["weight"])
        tasks += [com, posture]
        notes = ["4 point_contact per foot at the sole corners (x +-0.10, y +-0.065), mu=0.3 "
                 "outer pyramid per corner, 0 <= fz <= 1e4 N per corner, kc 10 (level 0); "
                 "1e-5 ||w||^2 of each foot's 6-D wrench (contact_wrench)",
                 "weighted QP, kinematic (Euclidean) residual metric; equalities: 6 "
                 "floating-base rows + 8 x 3 corner rows (rank 18: the corners of a foot are "
                 "one rigid body; wbc projects them onto a consistent right-hand side)"]
        if bounds:
            tasks += [JointLimitsTask("limits", max_acceleration=cfg["joint_bounds"]
                                      ["max_acceleration"]), TorqueLimitsTask("torques")]
            notes.append("joint_limits (|dv|<=20, dt 1 ms) + torque_limits, level 0")
        self.com = com
        self._finish(robot, tasks, solver)
        notes.append(f"solver {solver}")
        self.notes = notes

    def track(self) -> dict[str, float]:
        model = self.controller.model  # at the step's state
        return {"com_mm": 1e3 * self.com.tracking_errors(model, self.t)["position"]}

    def final(self) -> dict[str, float]:
        """Drift of the soles over the run [mm] (the contacts hold them by velocity damping)."""
        np = self._np
        self.robot.update(self.q, self.v)
        d = [np.linalg.norm(self.robot.frame_position(f) - p0) for f, p0 in self.feet0.items()]
        return {"feet_drift_max_mm": round(1e3 * float(max(d)), 3)}


BUILDERS = {
    "panda_arm": lambda r, s: PandaArm(r, s, bounds=True),
    "talos_humanoid": lambda r, s: TalosHumanoid(r, s, bounds=False),
    "talos_humanoid_bounds": lambda r, s: TalosHumanoid(r, s, bounds=True),
}


def run_stack(name: str, robots: dict[str, str], steps: int, warmup: int,
              solver: str = "proxsuite") -> dict:
    """Build and time one stack; the peers' result fields plus ``phases``."""
    bench = BUILDERS[name](robots, solver)
    res = {"peer": "wbc", "stack": name, **stacks.time_stack(bench, steps, warmup)}
    res["phases"] = bench.phases(steps)
    res["solver"], res["formulation"] = solver, "weighted"
    return res


def main(argv: list[str] | None = None) -> int:
    return stacks.peer_main("wbc", BUILDERS, run_stack, ("wbc", "pin", "proxsuite"), argv,
                            description=__doc__.split("\n\n")[0], solver_option=True)


if __name__ == "__main__":
    sys.exit(main())
