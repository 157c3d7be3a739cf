"""The controller for a loop of your own (a real robot, your own simulator): docs/api.md.

    controller = wbc.load_controller("tasks/wam_tool_posture.yaml", "robots/wam/wam.xml", q)
    while running:
        out = controller.step(t, q, v, sensors)      # out.tau [N·m], actuated joints
        errors = controller.tracking_errors(t)       # {task: {"position": m, ...}}

`load_controller` builds what a scenario's ``stack:`` and ``controller:`` keys build
(`wbc.config`), without the scenario runner, the plant or the CLI; a controller built in code
from task objects is `wbc.Controller(model, tasks, wbc.make_formulation(...))`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from wbc.controller import Controller
from wbc.formulations import DEFAULT_FORMULATION, SingularityDamping, make_formulation
from wbc.model import RobotModel
from wbc.monitor import MonitorSettings


def load_robot(robot: str | Path | RobotModel) -> RobotModel:
    """A `RobotModel` from an MJCF (``.xml``) or URDF (``.urdf``, fixed base) file, or the
    model itself. A relative path that does not exist is looked up among the robots shipped
    with wbc (``robots/wam/wam.xml``, `wbc.resources`)."""
    if isinstance(robot, RobotModel):
        return robot
    path = _existing(Path(robot))
    if path.suffix.lower() == ".urdf":
        return RobotModel.from_urdf(path)
    from wbc.mjcf import load_robot_model

    return load_robot_model(path)


def load_controller(stack: str | Path, robot: str | Path | RobotModel,
                    q0: np.ndarray | str, *, formulation: str = DEFAULT_FORMULATION,
                    solver: str = "proxsuite", metric: str = "dynamic",
                    dt: float = 1e-3, backend: str | None = None,
                    overrides: Mapping[str, Mapping[str, Any]] | None = None,
                    singularity: SingularityDamping | None = None,
                    monitor: bool | MonitorSettings = False,
                    **controller_options: Any) -> Controller:
    """A controller running the task stack file ``stack`` on ``robot``, initialised at ``q0``.

    ``q0``: the robot's configuration when the loop starts [rad, m] (its measured q, or the
    name of a keyframe of an MJCF robot): targets ``initial`` and the poses frame tasks hold
    until given a reference are taken there. ``formulation`` ("hierarchical", "weighted",
    "osc"), ``solver`` (a QP solver by name), ``metric`` ("dynamic", "kinematic"):
    `wbc.formulations.make_formulation`. ``dt``: the control period [s], which integral action
    and the sensor monitor assume. ``backend``: "python" or "compiled" (default: the
    `Controller`'s). ``overrides``: task parameters by task name, as a scenario's
    ``overrides:`` (``{"tool": {"kp": 1600}}``). ``monitor``: run the sensor monitor
    (`wbc.monitor`) in front of every step. Other keywords go to `Controller`
    (``safe_damping``, ``safe_mode_after``).

    A mistake in the stack file or the overrides raises `wbc.config.ConfigError` (a
    `wbc.errors.WbcError`) naming the file, line and key; a bad option raises `ValueError`.
    """
    from wbc.config import Node, build_stack, load_stack

    model = load_robot(robot)
    _, entries = load_stack(_existing(Path(stack)))
    override_node = (Node(dict(overrides), None, None, "overrides")
                     if overrides is not None else None)
    tasks = build_stack(entries, model, override_node)
    if backend is not None:
        controller_options["backend"] = backend
    controller = Controller(model, tasks,
                            make_formulation(formulation, solver, metric,
                                             singularity=singularity),
                            dt=dt, monitor=monitor, **controller_options)
    controller.initialize(model.keyframe(q0) if isinstance(q0, str) else np.asarray(q0, float))
    return controller


def _existing(path: Path) -> Path:
    """``path`` if it exists, else the shipped file of that relative path (`wbc.resources`)."""
    if path.exists() or path.is_absolute():
        return path
    from wbc.resources import data_root

    shipped = data_root() / path
    return shipped if shipped.exists() else path
