"""Full 6-D pose of a frame: position and orientation (log-map error). See `wbc.tasks.frame`."""

from wbc.tasks.base import register_task
from wbc.tasks.frame import FrameTask


@register_task("frame_pose")
class FramePoseTask(FrameTask):
    """ẍ* for (a; α) of a frame; mask and gains have 6 entries (x y z rx ry rz)."""

    components = ("linear", "angular")
