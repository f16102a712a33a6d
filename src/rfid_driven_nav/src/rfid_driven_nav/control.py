"""The RFID-driven navigation control of thesis §4.3.2 (Algorithm 2), as plain logic without rospy.

Inventory I is the set of EPCs identified so far; N holds the first-seen stamps of the new
identifications of the last T seconds; R = |N| / T. Hysteresis: R >= th_twist enters TWIST (the
goal-based navigation is interrupted), R <= th_journey returns to JOURNEY.

Time semantics (documented in the README, "Time and the window"):
- Reads are timed by their own stamps, never by arrival. The window's "now" is the newest stamp seen
  so far (read stamps and batch header stamps); it never moves backwards.
- A duplicate (EPC already in I) changes nothing but the read count.
- A new EPC whose stamp is inside [now - T, now] counts in N even when it arrives late (out of order);
  a new EPC older than that joins I (it is identified) but not N: it says nothing about what is in
  range now.
- A read stamped 0 (unstamped) is timed by the caller's clock; a stamp more than max_stamp_ahead_s
  after the caller's clock is clamped to it, so one wrong reader clock cannot blind the window.
- The caller's clock (`now` arguments, ROS time in the node) times the safeguards: the longest stop
  (max_twist_s), the cool-down after a forced resume and the no-reads watchdog.

Comparisons: Algorithm 2 writes R > th_twist and R < th_journey, but with the thesis' own pairs
(th_journey = 0, Table 5.3) R < 0 never happens and the robot would never resume; §5.2.2 says "stopping
when just 1 new identification per second is registered and resuming ... when identifications fall
down to none", i.e. R >= th_twist and R <= th_journey. That is what is implemented.

Cost: amortised O(1) per read (a set lookup, a deque append and pops from the left); a new EPC that
arrives k places out of order costs O(k). Memory O(|I|).
"""
import collections
import dataclasses
import enum
import math


class NavState(enum.IntEnum):
    """The values of advanrobot_msgs/NavControlState.state."""

    JOURNEY = 0
    TWIST = 1
    DISABLED = 2


@dataclasses.dataclass(frozen=True)
class StateChange:
    """One transition; `reason` says why, `time_s` is the caller's clock at the decision."""

    previous: NavState
    state: NavState
    reason: str
    time_s: float


@dataclasses.dataclass(frozen=True)
class ControlStatus:
    """A snapshot of the control, what NavControlState carries."""

    state: NavState
    rate_items_s: float
    window_s: float
    th_twist: float
    th_journey: float
    inventory_size: int
    window_new_reads: int
    total_reads: int
    time_in_state_s: float
    reason: str
    newest_stamp_s: float
    no_reads_for_s: float
    watchdog_tripped: bool
    twist_held_off: bool
    late_new_reads: int
    stale_new_reads: int
    unstamped_reads: int
    clamped_reads: int


class NavControl:
    """Algorithm 2 with its safeguards. Not thread-safe: the node serialises calls.

    `config` is a NavConfig; `now_s` is the caller's clock [s].
    """

    def __init__(self, config, now_s):
        self._config = config
        self._enabled = config.enabled
        self._disabled_reason = "control disabled (configuration A or ~enable false)"
        self._inventory = set()
        self._window = collections.deque()  # first-seen stamps of new EPCs, ascending [s]
        self._reset_counters(now_s)

    def _reset_counters(self, now_s):
        self._inventory.clear()
        self._window.clear()
        self._newest_s = -math.inf
        self._total_reads = 0
        self._late_new = 0
        self._stale_new = 0
        self._unstamped = 0
        self._clamped = 0
        self._last_read_clock_s = now_s
        self._watchdog_tripped = False
        self._hold_since_s = None  # set while TWIST is held off after a forced resume
        if not self._enabled:
            self._set(NavState.DISABLED, self._disabled_reason, now_s)
        elif self._config.start_in_twist:
            self._set(NavState.TWIST, "start of inventory: Algorithm 2 line 1 (State <- Twist)", now_s)
        else:
            self._set(NavState.JOURNEY, "start of inventory (start_in_twist false)", now_s)

    def _set(self, state, reason, now_s):
        self._state = state
        self._reason = reason
        self._entered_s = now_s

    def _change(self, state, reason, now_s):
        previous = self._state
        self._set(state, reason, now_s)
        return StateChange(previous, state, reason, now_s)

    # --- properties -------------------------------------------------------------------------------------
    @property
    def config(self):
        return self._config

    @property
    def state(self):
        return self._state

    @property
    def enabled(self):
        return self._enabled

    @property
    def inventory_size(self):
        return len(self._inventory)

    def __contains__(self, epc):
        return epc in self._inventory

    @property
    def rate_items_s(self):
        return len(self._window) / self._config.window_s  # Algorithm 2 line 8

    # --- inputs -----------------------------------------------------------------------------------------
    def process(self, reads, now_s, batch_stamp_s=0.0):
        """Process one batch S_i (Algorithm 2 lines 5-15); reads have `.epc` and `.stamp` [s].

        Returns (new_reads, change): the reads that were first identifications, in order, and the
        StateChange or None. `batch_stamp_s` (the batch header stamp, 0 if unknown) also moves the
        window's now: an empty batch from a live reader lets the window roll.
        """
        window = self._window
        inventory = self._inventory
        window_s = self._config.window_s
        ahead_limit_s = now_s + self._config.max_stamp_ahead_s
        newest_s = self._newest_s
        new_reads = []
        count = 0
        for read in reads:
            count += 1
            stamp_s = read.stamp
            if stamp_s <= 0.0:
                stamp_s = now_s
                self._unstamped += 1
            elif stamp_s > ahead_limit_s:
                stamp_s = ahead_limit_s
                self._clamped += 1
            if stamp_s > newest_s:
                newest_s = stamp_s
            epc = read.epc
            if epc in inventory:  # Algorithm 2 line 5: S_i \ I
                continue
            inventory.add(epc)  # line 15 (done per read so a duplicate inside the batch is not new twice)
            new_reads.append(read)
            if stamp_s < newest_s - window_s:  # older than the window: identified, but not in N
                self._stale_new += 1
                continue
            if not window or stamp_s >= window[-1]:  # line 6: N <- N_i U N, kept sorted
                window.append(stamp_s)
            else:
                self._late_new += 1
                displaced = 0
                for later_s in reversed(window):
                    if later_s <= stamp_s:
                        break
                    displaced += 1
                window.insert(len(window) - displaced, stamp_s)
        if 0.0 < batch_stamp_s <= ahead_limit_s and batch_stamp_s > newest_s:
            newest_s = batch_stamp_s
        self._newest_s = newest_s
        cutoff_s = newest_s - window_s
        while window and window[0] < cutoff_s:  # line 7: keep (t_i - t_n) <= T
            window.popleft()
        self._total_reads += count
        if count:
            self._last_read_clock_s = now_s
            self._watchdog_tripped = False
        change = self._safeguards(now_s) or self._decide(now_s)
        return new_reads, change

    def _decide(self, now_s):
        """Algorithm 2 lines 9-14, with the hold-off after a forced resume."""
        if not self._enabled:
            return None
        cfg = self._config
        rate = self.rate_items_s
        if self._hold_since_s is not None:
            if rate <= cfg.th_journey:
                self._hold_since_s = None  # the dense spot is behind: normal hysteresis again
            elif now_s - self._hold_since_s >= cfg.cooldown_s:
                self._hold_since_s = None
            else:
                return None
        if rate >= cfg.th_twist and self._state != NavState.TWIST:
            return self._change(NavState.TWIST, f"R={rate:.3g} items/s >= th_twist={cfg.th_twist:g}", now_s)
        if rate <= cfg.th_journey and self._state != NavState.JOURNEY:
            return self._change(NavState.JOURNEY, f"R={rate:.3g} items/s <= th_journey={cfg.th_journey:g}", now_s)
        return None

    def _safeguards(self, now_s):
        cfg = self._config
        if self._state != NavState.TWIST:
            return None
        if now_s - self._entered_s >= cfg.max_twist_s:
            self._hold_since_s = now_s
            return self._change(
                NavState.JOURNEY,
                f"max_twist_s={cfg.max_twist_s:g} s reached in TWIST (R={self.rate_items_s:.3g} items/s); journey "
                f"resumes, TWIST held off until R <= th_journey or cooldown_s={cfg.cooldown_s:g} s", now_s)
        if self._watchdog_tripped:
            return self._change(NavState.JOURNEY, f"no reads for {now_s - self._last_read_clock_s:.1f} s "
                                                  f"(watchdog_s={cfg.watchdog_s:g}): never stay stopped", now_s)
        return None

    def tick(self, now_s):
        """Time-driven safeguards (call periodically): longest stop, watchdog. Returns StateChange or None."""
        if now_s - self._last_read_clock_s >= self._config.watchdog_s:
            self._watchdog_tripped = True
        return self._safeguards(now_s)

    def set_enabled(self, enabled, now_s, reason="control disabled (~enable false)"):
        """~enable: disabled means DISABLED, nothing is interrupted; the inventory keeps growing.

        `reason` says why it is disabled (kept for the DISABLED of a later reset too)."""
        if not enabled:
            self._disabled_reason = reason
            if self._state == NavState.DISABLED:
                self._reason = reason   # still DISABLED, for another reason (no state change to report)
        if enabled == self._enabled:
            return None
        self._enabled = enabled
        self._hold_since_s = None
        if not enabled:
            return self._change(NavState.DISABLED, reason, now_s)
        rate = self.rate_items_s
        if rate >= self._config.th_twist:
            return self._change(NavState.TWIST, f"control enabled; R={rate:.3g} items/s >= th_twist", now_s)
        return self._change(NavState.JOURNEY, f"control enabled; R={rate:.3g} items/s < th_twist", now_s)

    def reset(self, now_s):
        """~reset: a new inventory (empty I and N). Returns the StateChange (always reported)."""
        previous = self._state
        self._reset_counters(now_s)
        return StateChange(previous, self._state, self._reason, now_s)

    def reconfigure(self, config, now_s):
        """Replace the thresholds, window and safeguards; `enabled` stays as set by ~enable.

        Algorithm 2 is re-evaluated only when the thresholds or the window changed, so a reconfigure that
        touches the twist alone does not end the initial TWIST of line 1.
        """
        old = self._config
        self._config = config
        if (old.th_twist, old.th_journey, old.window_s) == (config.th_twist, config.th_journey, config.window_s):
            return self._safeguards(now_s)
        cutoff_s = self._newest_s - config.window_s
        while self._window and self._window[0] < cutoff_s:
            self._window.popleft()
        return self._safeguards(now_s) or self._decide(now_s)

    def status(self, now_s):
        cfg = self._config
        return ControlStatus(
            state=self._state, rate_items_s=self.rate_items_s, window_s=cfg.window_s, th_twist=cfg.th_twist,
            th_journey=cfg.th_journey, inventory_size=len(self._inventory), window_new_reads=len(self._window),
            total_reads=self._total_reads, time_in_state_s=max(0.0, now_s - self._entered_s), reason=self._reason,
            newest_stamp_s=self._newest_s, no_reads_for_s=max(0.0, now_s - self._last_read_clock_s),
            watchdog_tripped=self._watchdog_tripped, twist_held_off=self._hold_since_s is not None,
            late_new_reads=self._late_new, stale_new_reads=self._stale_new, unstamped_reads=self._unstamped,
            clamped_reads=self._clamped)
