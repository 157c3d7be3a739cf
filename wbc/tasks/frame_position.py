"""Position of a frame's origin (3 rows). See `wbc.tasks.frame`."""

from wbc.tasks.base import register_task
from wbc.tasks.frame import FrameTask


@register_task("frame_position")
class FramePositionTask(FrameTask):
    """ẍ* = a_d + K_d (v_d − v) + K_p (p_d − p) on the selected axes of the task frame."""

    components = ("linear",)
