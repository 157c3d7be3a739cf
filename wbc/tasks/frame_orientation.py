"""Orientation of a frame (3 rows, log-map error). See `wbc.tasks.frame`."""

from wbc.tasks.base import register_task
from wbc.tasks.frame import FrameTask


@register_task("frame_orientation")
class FrameOrientationTask(FrameTask):
    """α* = α_d + K_d (ω_d − ω) + K_p log(R_d Rᵀ), world axes rotated into the task frame."""

    components = ("angular",)
