"""Distance travelled by the robot, for the figures of merit of a task or a mission (thesis Table 5.6, L)."""
import math


class Odometer:
    """Distance travelled [m] from successive planar positions (odometry or tf), ignoring jumps above `max_step_m`.

    A jump larger than `max_step_m` between two successive positions is not motion but a relocalisation
    (amcl correcting the pose, a new zone map, a simulator reset): it moves the reference point without
    adding to the distance.
    """

    def __init__(self, max_step_m=1.0):
        if not (isinstance(max_step_m, (int, float)) and math.isfinite(max_step_m) and max_step_m > 0):
            raise ValueError(f"Odometer max_step_m must be a positive number of metres, got {max_step_m!r}")
        self.distance = 0.0
        self._last = None
        self._max_step = float(max_step_m)

    def update(self, x, y):
        """Add the step from the last position to (x, y) [m]; non-finite positions are ignored."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return
        if self._last is not None:
            step = math.hypot(x - self._last[0], y - self._last[1])
            if step <= self._max_step:
                self.distance += step
        self._last = (x, y)

    def reset(self):
        """Start again from zero at the next position."""
        self.distance = 0.0
        self._last = None
