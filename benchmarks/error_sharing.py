"""How each formulation shares an unavoidable error between position and orientation.

The WAM at `ready` is asked for a tool acceleration (10 mm and 0.05 rad away, kp 400) that a
box |v̇_j| ≤ 10 rad/s² on every joint cannot give. Printed per formulation and characteristic
length L: the tool term's residual A v̇ − b, linear [m/s²] and angular [rad/s²], the angular
one times 0.3 m (a yardstick, to compare with the linear one), and the largest |v̇_j|.
The analytic OSC ignores the box (it models no limits):
it meets the task and leaves the box. Run: python benchmarks/error_sharing.py
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.api import load_robot
from wbc.controller import Controller, ControlOutput
from wbc.formulations import make_formulation
from wbc.model import RobotModel
from wbc.references import FixedOrientation, SetPoint
from wbc.resources import shipped
from wbc.tasks.base import LinearTerm, Task, TaskContext, VariableLayout
from wbc.tasks.frame import PoseReference
from wbc.tasks.frame_pose import FramePoseTask
from wbc.tasks.posture import PostureTask

BOX = 10.0  # rad/s²


class AccelerationBox(Task):
    """|v̇_j| ≤ BOX on every joint (level 0)."""

    is_constraint = True

    def compute(self, ctx: TaskContext) -> LinearTerm:
        n = ctx.layout.n
        return LinearTerm.ineq(np.eye(n), np.full(n, -BOX), np.full(n, BOX))


def compromise(wam: RobotModel, formulation: str, length: float, backend: str = "auto"
               ) -> tuple[Controller, FramePoseTask, ControlOutput]:
    """One step of the WAM at `ready`, tool 10 mm and 0.05 rad from its reference under the
    box, posture in the null space: (controller, tool task, the step's output)."""
    tool = FramePoseTask("tool", "ee", kp=400.0, kd=40.0, level=1,
                         characteristic_length=length)
    tasks = [AccelerationBox("box", level=0), tool,
             PostureTask("posture", kp=25.0, target="ready", level=2)]
    c = Controller(wam, tasks, make_formulation(formulation), dt=1e-3, backend=backend)
    q0 = wam.keyframe("ready")
    c.initialize(q0)
    wam.update(q0, np.zeros(7))
    R = wam.frame_rotation("ee") @ pin.exp3(np.array([0.05, 0.0, 0.0]))
    tool.set_reference(PoseReference(SetPoint(wam.frame_position("ee") + [0.0, 0.01, 0.0]),
                                     FixedOrientation(R)))
    return c, tool, c.step(0.0, q0, np.zeros(7))


def tool_residuals(wam: RobotModel, tool: FramePoseTask, dv: np.ndarray) -> tuple[float, float]:
    """(‖linear‖ [m/s²], ‖angular‖ [rad/s²]) of the tool term's residual A v̇ − b at `ready`."""
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(7))
    term = tool.compute(TaskContext(wam, VariableLayout(7), 0.0, 1e-3))
    r = term.A @ dv - term.b
    return float(np.linalg.norm(r[:3])), float(np.linalg.norm(r[3:]))


def share(formulation: str, length: float) -> tuple[float, float, float]:
    """The residuals at the plant's v̇ = M⁻¹ (τ − h), and its largest |v̇_j|."""
    wam = load_robot(shipped("robots") / "wam/wam.xml")
    _, tool, out = compromise(wam, formulation, length)
    q0 = wam.keyframe("ready")
    wam.update(q0, np.zeros(7))
    dv = np.linalg.solve(wam.M, out.tau - wam.h)
    return (*tool_residuals(wam, tool, dv), float(np.max(np.abs(dv))))


def main() -> None:
    print(f"{'formulation':13} {'L [m]':>5}  {'linear [m/s²]':>13}  {'angular [rad/s²]':>16}"
          f"  {'0.3 m·angular':>13}  {'max |v̇| [rad/s²]':>17}")
    for formulation in ("weighted", "hierarchical", "osc"):
        for length in (0.0, 0.1, 0.3):
            lin, ang, top = share(formulation, length)
            print(f"{formulation:13} {length:5.1f}  {lin:13.3f}  {ang:16.3f}  "
                  f"{0.3 * ang:13.3f}  {top:17.2f}")


if __name__ == "__main__":
    main()
