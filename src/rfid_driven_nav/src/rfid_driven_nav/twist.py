"""The twist of thesis §4.3.2: while stopped in TWIST the base turns in place back and forth.

"Even small movements help in overcoming the negative effects of multipath RFID interference and
blind spots." The yaw offset from the heading at the stop follows a triangle wave of amplitude A
[rad] at constant angular speed w [rad/s]: 0 -> +A -> -A -> 0, so the period is 4 A / w [s] and the
sweep is centred on the heading the robot had when it stopped.

Commands are the exact mean angular velocity over each command interval (yaw difference / dt), so
sampling at any rate does not make the heading drift: after a whole number of periods the commanded
yaw is back at the start.
"""


class TwistGenerator:
    """Angular velocity over time for one stop; pure logic (time is passed in)."""

    def __init__(self, amplitude_rad, angular_speed_rad_s):
        if amplitude_rad < 0:
            raise ValueError(f"amplitude_rad must be >= 0, got {amplitude_rad!r}")
        if angular_speed_rad_s <= 0:
            raise ValueError(f"angular_speed_rad_s must be > 0, got {angular_speed_rad_s!r}")
        self.amplitude_rad = float(amplitude_rad)
        self.angular_speed_rad_s = float(angular_speed_rad_s)

    @property
    def period_s(self):
        """4 A / w [s]; 0 when the amplitude is 0 (no twist)."""
        return 4.0 * self.amplitude_rad / self.angular_speed_rad_s

    def yaw_offset(self, elapsed_s):
        """Commanded yaw relative to the heading at the stop, `elapsed_s` after the stop [rad]."""
        period = self.period_s
        if period <= 0.0 or elapsed_s <= 0.0:
            return 0.0
        quarter = period / 4.0
        phase = elapsed_s % period
        amplitude = self.amplitude_rad
        if phase < quarter:  # 0 -> +A
            return amplitude * phase / quarter
        if phase < 3.0 * quarter:  # +A -> -A
            return amplitude * (1.0 - (phase - quarter) / quarter)
        return -amplitude * (1.0 - (phase - 3.0 * quarter) / quarter)  # -A -> 0

    def angular_velocity(self, elapsed_s, dt_s):
        """Mean angular velocity over [elapsed_s, elapsed_s + dt_s] [rad/s], |value| <= w."""
        if dt_s <= 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s!r}")
        return (self.yaw_offset(elapsed_s + dt_s) - self.yaw_offset(elapsed_s)) / dt_s
