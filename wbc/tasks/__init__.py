"""Task types, one per file. Importing this package registers every type for YAML."""

from wbc.tasks import (  # noqa: F401  (imported for their registration)
    angular_momentum,
    capture_point,
    capture_step,
    com,
    contact_force_share,
    contact_wrench,
    force,
    frame_orientation,
    frame_pose,
    frame_position,
    joint_limits,
    limit_margin,
    point_contact,
    posture,
    regularization,
    swing_foot,
    torque_limits,
)
from wbc.tasks.base import TASK_TYPES, LinearTerm, Task, TaskContext, VariableLayout, register_task

__all__ = ["TASK_TYPES", "LinearTerm", "Task", "TaskContext", "VariableLayout", "register_task"]
