"""Pacing of the simulation loop to a real-time factor, and measurement of the factor reached.

The simulator runs a fixed step in sim time; the pacer sleeps so that sim time advances `rtf` times
faster than the wall clock (rtf 0: as fast as possible). When the loop falls behind it does not
try to catch up in a burst (which would starve the other nodes): it moves its anchor and goes on,
and the meter reports the lower factor actually reached. Wall clock and sleep are injected so the
logic is testable without waiting. No rospy here.
"""
from __future__ import annotations

import collections
import time


class Pacer:
    """Sleeps until wall time catches up with sim time / rtf."""

    def __init__(self, rtf, wall_clock=time.monotonic, sleep=time.sleep, max_lag_s=0.25):
        if rtf < 0:
            raise ValueError(f"rtf must be >= 0 (0: as fast as possible), got {rtf}")
        self.rtf = float(rtf)
        self._wall = wall_clock
        self._sleep = sleep
        self.max_lag_s = max_lag_s
        self._anchor_wall = None
        self._anchor_sim = 0.0

    def wait(self, sim_t_s):
        """Block until the wall clock reaches the time at which sim time `sim_t_s` [s] is due."""
        now = self._wall()
        if self._anchor_wall is None or self.rtf == 0:
            self._anchor_wall, self._anchor_sim = now, sim_t_s
            return 0.0
        due = self._anchor_wall + (sim_t_s - self._anchor_sim) / self.rtf
        if due > now:
            self._sleep(due - now)
            return due - now
        if now - due > self.max_lag_s:
            self._anchor_wall, self._anchor_sim = now, sim_t_s
        return 0.0


class RtfMeter:
    """Real-time factor over a sliding window of wall time: d(sim time) / d(wall time)."""

    def __init__(self, window_s=5.0, wall_clock=time.monotonic):
        self.window_s = window_s
        self._wall = wall_clock
        self._samples = collections.deque()

    def add(self, sim_t_s):
        now = self._wall()
        self._samples.append((now, sim_t_s))
        while len(self._samples) > 2 and now - self._samples[0][0] > self.window_s:
            self._samples.popleft()

    def rtf(self):
        """The factor reached over the window, or 0.0 before two samples."""
        if len(self._samples) < 2:
            return 0.0
        (w0, s0), (w1, s1) = self._samples[0], self._samples[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0
