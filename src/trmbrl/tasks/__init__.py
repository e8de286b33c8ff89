"""Per-task pieces (thesis §5.2 steps 4-5): references, objectives and their kinematics."""

from trmbrl.tasks.circle_tracking import Circle, CircleTracking, PlanarArm

__all__ = ["Circle", "CircleTracking", "PlanarArm"]
