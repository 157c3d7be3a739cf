"""Task types, one per file. Importing this package registers every type for YAML."""

from wbc.tasks import (  # noqa: F401  (imported for their registration)
    com,
    contact,
    contact_wrench,
    force,
    force_regularization,
    frame_orientation,
    frame_pose,
    frame_position,
    joint_limits,
    momentum,
    posture,
    regularization,
    swing,
    torque_limits,
)
from wbc.tasks.base import TASK_TYPES, LinearTerm, Task, TaskContext, VariableLayout, register_task

__all__ = ["TASK_TYPES", "LinearTerm", "Task", "TaskContext", "VariableLayout", "register_task"]
