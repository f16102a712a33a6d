"""2D laser range finder like the Hokuyo UST-10LX of the reference robot (thesis §4.2.2, Figure 4.3).

270° aperture, 0.25° resolution (1081 beams), 25 ms scan (40 Hz), ranges 0.02-10 m, ray cast against
the world's obstacle segments. The cast is one numpy broadcast over beams x segments; segments that
cannot be hit within range are culled first, which keeps a scan well under a millisecond in an aisle
so that the simulator keeps its real-time factor. No rospy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LaserConfig:
    angle_min_rad: float = -2.356194490192345  # -135°
    angle_max_rad: float = 2.356194490192345  # 135°
    angle_increment_rad: float = 0.004363323129985824  # 0.25°
    range_min_m: float = 0.02
    range_max_m: float = 10.0
    noise_std_m: float = 0.01      # the UST-10LX datasheet gives ±40 mm accuracy; 1 cm is its typical repeatability
    rate_hz: float = 40.0

    @property
    def n_beams(self):
        return int(round((self.angle_max_rad - self.angle_min_rad) / self.angle_increment_rad)) + 1

    @property
    def scan_time_s(self):
        return 1.0 / self.rate_hz


class LaserScanner:
    """Ray caster: `scan(x, y, yaw)` of the laser frame in the world -> ranges [m], +inf for no return."""

    def __init__(self, config, segments, rng):
        self.config = config
        self.rng = rng
        angles = config.angle_min_rad + np.arange(config.n_beams) * config.angle_increment_rad
        self._angles = angles
        self._cos = np.cos(angles)
        self._sin = np.sin(angles)
        self.set_segments(segments)

    def set_segments(self, segments):
        """Obstacle segments (n, 4) x0, y0, x1, y1 [m] in the world frame; call again when the world changes."""
        segs = np.asarray(segments, dtype=float).reshape(-1, 4)
        self._segs = segs
        self._mid = (segs[:, :2] + segs[:, 2:]) / 2.0
        self._half_len = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]) / 2.0

    def _visible_segments(self, x, y):
        """Segments that may be hit within range: any point of the segment closer than range_max."""
        if not len(self._segs):
            return self._segs
        reach = np.hypot(self._mid[:, 0] - x, self._mid[:, 1] - y) - self._half_len
        return self._segs[reach <= self.config.range_max_m]

    def scan(self, x, y, yaw):
        """Ranges [m] of one scan from the laser at (x, y) [m] with heading `yaw` [rad] in the world."""
        cfg = self.config
        segs = self._visible_segments(x, y)
        ranges = np.full(cfg.n_beams, np.inf)
        if len(segs):
            c, s = math.cos(yaw), math.sin(yaw)
            # Beam directions in the world frame: rotate the precomputed unit vectors by yaw.
            dx = (c * self._cos - s * self._sin)[:, None]
            dy = (s * self._cos + c * self._sin)[:, None]
            px, py = segs[:, 0] - x, segs[:, 1] - y
            ex, ey = segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]
            denom = dx * ey - dy * ex                       # d x e
            with np.errstate(divide="ignore", invalid="ignore"):
                r = (px * ey - py * ex) / denom             # (p - o) x e / (d x e)
                t = (px * dy - py * dx) / denom             # (p - o) x d / (d x e)
            hit = (np.abs(denom) > 1e-12) & (t >= 0.0) & (t <= 1.0) & (r > 0.0)
            r = np.where(hit, r, np.inf).min(axis=1)
            ranges = r
        finite = np.isfinite(ranges)
        if cfg.noise_std_m > 0 and finite.any():
            ranges[finite] += self.rng.normal(0.0, cfg.noise_std_m, int(finite.sum()))
        # REP 117: readings out of range are +inf (too far) or -inf (too close).
        ranges[finite & (ranges > cfg.range_max_m)] = np.inf
        ranges[finite & (ranges < cfg.range_min_m)] = -np.inf
        return ranges.astype(np.float32)
