"""Automatic thresholds per zone (issue item 8, beyond the thesis): th_twist / th_journey from what is measured.

Why: §5.2.3 finds that the best pair depends on the place (item density, how the tags answer) and must be
set up for each zone. A fixed pair that suits a dense library shelf stops the robot nearly everywhere
in the first pass, and one that suits the first pass is too coarse for the few items left in the second.

What is measured: the *density of new identifications along the path*, rho [items/m] = the new EPCs
identified while the last `horizon_m` metres were travelled, divided by those metres, and the journey
speed v [m/s] (distance / time spent in JOURNEY over the same metres). rho * v is the rate of new
identifications a cruise would meet over ground like the last metres. The thresholds follow it:

    th_twist = clamp(twist_fraction * rho * v, min_th_twist, max_th_twist),  th_journey = journey_ratio * th_twist

Why this statistic: it counts every first identification, whether it came while moving or while
stopped, against the distance travelled, so it is not censored by the thresholds themselves (the rate R
seen while journeying is: the control stops as soon as R reaches th_twist, and a quantile of it would
ratchet the thresholds down). On fresh, dense ground rho is high and the robot stops only where new
identifications come much faster than the cruise alone brings them; on ground already inventoried
(a second pass, a sparse shelf) rho falls and the pair falls towards (min_th_twist, ...), so the
robot stops for the few items that are left — the thesis' "high pair plus two passes" without
choosing the pair by hand.

Until `horizon_m` metres have been travelled in a zone the configured fixed pair applies. `reset()`
(rfid_driven_nav/reset, called by the mission manager per zone) starts the measurement again.
Also reported: the fraction of the horizon's time spent in TWIST (diagnostics).
Positions are planar [m] in any fixed frame; steps below `deadband_m` are localisation jitter, not travel.
"""
import collections
import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class AutoEstimate:
    """What the automatic mode measured over the horizon, and the pair it chose."""

    th_twist: float            # [items/s]
    th_journey: float          # [items/s]
    density_items_m: float     # rho, new identifications per metre travelled [items/m]; nan before the horizon
    journey_speed_m_s: float   # v, mean speed while in JOURNEY [m/s]; nan before the horizon
    paused_fraction: float     # time in TWIST / time over the horizon [0..1]; nan before the horizon
    distance_m: float          # travelled in this zone since the last reset [m]
    calibrated: bool           # False while the fixed pair applies (less than horizon_m travelled)


class AutoThresholds:
    """Per-zone automatic th_twist / th_journey; pure logic, the caller passes time, position and counts.

    Memory O(horizon_m / deadband_m); O(1) amortised per observation.
    """

    def __init__(self, config):
        self._config = config
        self._samples = collections.deque()  # (distance [m], new ids, journey time [s], twist time [s], clock [s])
        self.reset()

    def reset(self):
        """A new zone: forget the measurement, the configured fixed pair applies again."""
        self._samples.clear()
        self._ref = None            # last accepted position (x, y)
        self._distance_m = 0.0
        self._journey_s = 0.0
        self._twist_s = 0.0
        self._last_s = None
        self._last_twisting = False
        self._inventory0 = None
        self._new_ids = 0
        self._pair = (self._config.th_twist, self._config.th_journey)

    def reconfigure(self, config):
        """New parameters (the measurement is kept)."""
        self._config = config
        if not self.calibrated:
            self._pair = (config.th_twist, config.th_journey)

    @property
    def calibrated(self):
        return self._distance_m >= self._config.auto_horizon_m

    def observe(self, now_s, x_m, y_m, inventory_size, twisting):
        """One observation (the node calls it at control_rate_hz); returns the (th_twist, th_journey) to apply.

        `inventory_size` is |I| (only its growth counts: the new identifications); `twisting` is True while
        the control is in TWIST. A non-finite position (pose unknown) adds no distance.
        """
        cfg = self._config
        if self._last_s is not None and now_s > self._last_s:
            dt_s = now_s - self._last_s
            if self._last_twisting:
                self._twist_s += dt_s
            else:
                self._journey_s += dt_s
        self._last_s = max(now_s, self._last_s) if self._last_s is not None else now_s
        self._last_twisting = twisting
        if self._inventory0 is None or inventory_size < self._inventory0 + self._new_ids:
            self._inventory0 = inventory_size - self._new_ids  # first call, or the inventory was reset under us
        self._new_ids = inventory_size - self._inventory0
        if math.isfinite(x_m) and math.isfinite(y_m):
            if self._ref is None:
                self._ref = (x_m, y_m)
            else:
                step_m = math.hypot(x_m - self._ref[0], y_m - self._ref[1])
                if step_m >= cfg.auto_deadband_m:
                    # a jump (relocalisation) is not travel: it only moves the reference
                    if step_m <= cfg.auto_max_step_m:
                        self._distance_m += step_m
                    self._ref = (x_m, y_m)
        samples = self._samples
        sample = (self._distance_m, self._new_ids, self._journey_s, self._twist_s, self._last_s)
        if not samples or sample[0] > samples[-1][0]:
            samples.append(sample)
        # keep one sample at least horizon_m behind the newest distance
        while len(samples) >= 2 and self._distance_m - samples[1][0] >= cfg.auto_horizon_m:
            samples.popleft()
        if self.calibrated:
            self._pair = self._choose()
        return self._pair

    def _span(self):
        """(metres, new ids, journey seconds, twist seconds) from the oldest kept sample to now."""
        d0, n0, j0, w0, _t0 = self._samples[0]
        return self._distance_m - d0, self._new_ids - n0, self._journey_s - j0, self._twist_s - w0

    def _choose(self):
        cfg = self._config
        metres, new_ids, journey_s, _twist_s = self._span()
        if metres <= 0.0 or journey_s <= 0.0:
            return self._pair
        density = new_ids / metres
        speed = metres / journey_s  # the base travels only in JOURNEY; turning in place adds no metres
        th_twist = min(max(cfg.auto_twist_fraction * density * speed, cfg.auto_min_th_twist), cfg.auto_max_th_twist)
        return th_twist, cfg.auto_journey_ratio * th_twist

    def estimate(self):
        """The current measurement and pair, for /diagnostics and the experiments."""
        nan = math.nan
        if not self.calibrated or not self._samples:
            return AutoEstimate(*self._pair, nan, nan, nan, self._distance_m, False)
        metres, new_ids, journey_s, twist_s = self._span()
        total_s = journey_s + twist_s
        return AutoEstimate(*self._pair, new_ids / metres if metres > 0 else nan,
                            metres / journey_s if journey_s > 0 else nan,
                            twist_s / total_s if total_s > 0 else nan, self._distance_m, True)
