"""Waypoint dispatch bookkeeping of the goal dispatcher (thesis §4.3.1), free of ROS.

The dispatcher passes inventory waypoints to the navigation stack one at a time and monitors
their progress: a timeout proportional to the distance and the average robot speed catches goals
whose planned turnaround has become unacceptably long, an unreachable (ABORTED) goal is cancelled
and the next one dispatched, and waypoints reached unintentionally on the way to another are
flagged so they are not dispatched again. The RFID-driven control (§4.3.2) pauses the dispatch
(TWIST) and resumes it (JOURNEY) without losing its place.

`WaypointDispatch` is driven by events (start, pose, tick, goal done, navigation state, preempt),
each carrying the time `now_s` of an injected clock, and answers with commands (`SendGoal`,
`CancelGoal`, `Finished`) that the ROS wrapper carries out. It never blocks and never reads a clock.
"""
import enum
import math
from dataclasses import dataclass, field


class ConfigError(ValueError):
    """A parameter value is unusable; the message names the parameter."""


class BadWaypointsError(ValueError):
    """The waypoint list cannot be dispatched; the message says which waypoint and why."""


@dataclass(frozen=True)
class Waypoint:
    """A target pose in the map frame: x, y [m], yaw [rad]."""

    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class DispatcherConfig:
    """Validated parameters of the dispatcher (documented in the package README)."""

    timeout_factor: float = 2.0          # dimensionless; multiplies the nominal travel time
    average_speed_mps: float = 0.3       # average robot speed used for timeouts and ETA [m/s]
    timeout_margin_s: float = 10.0       # added to every waypoint timeout [s]
    passed_radius_m: float = 0.3         # a waypoint within this radius of the robot counts as passed [m]
    # ... and only when the robot heads within this of the waypoint's yaw [rad]; pi: any heading. A route out
    # and back along an aisle (a dead end) passes the way back's waypoints on the way out, in the other direction
    passed_yaw_tolerance_rad: float = math.pi / 2
    duplicate_tolerance_m: float = 0.05  # consecutive waypoints closer than this (and with close yaw) merge [m]
    duplicate_yaw_tolerance_rad: float = 0.1  # yaw difference under which two close waypoints are duplicates [rad]
    pose_check_rate_hz: float = 5.0      # how often the robot pose and timeouts are checked [Hz]
    move_base_wait_s: float = 10.0       # how long to wait for the move_base action server [s]
    move_base_action: str = "move_base"  # name of the move_base action server
    map_frame: str = "map"
    robot_frame: str = "base_footprint"
    transform_timeout_s: float = 1.0     # waiting time for a waypoint frame transform [s]

    def __post_init__(self):
        positive = ("timeout_factor", "average_speed_mps", "pose_check_rate_hz", "transform_timeout_s")
        non_negative = ("timeout_margin_s", "passed_radius_m", "passed_yaw_tolerance_rad", "duplicate_tolerance_m",
                        "duplicate_yaw_tolerance_rad", "move_base_wait_s")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"parameter ~{name} must be a finite number > 0, got {value!r}")
        for name in non_negative:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"parameter ~{name} must be a finite number >= 0, got {value!r}")
        if self.passed_yaw_tolerance_rad > math.pi:
            raise ConfigError(f"parameter ~passed_yaw_tolerance_rad must be <= pi (any heading), "
                              f"got {self.passed_yaw_tolerance_rad!r}")
        for name in ("move_base_action", "map_frame", "robot_frame"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value.strip("/"):
                raise ConfigError(f"parameter ~{name} must be a non-empty name, got {value!r}")


def waypoint_timeout_s(distance_m, config):
    """Time allowed to reach a waypoint `distance_m` away: factor × distance ÷ average speed + margin [s]."""
    return config.timeout_factor * max(0.0, distance_m) / config.average_speed_mps + config.timeout_margin_s


@dataclass
class CleanedWaypoints:
    """Waypoints ready for dispatch, the index of each in the input list, and what was changed."""

    waypoints: list
    source_indices: list
    notes: list = field(default_factory=list)


def _yaw_gap(a, b):
    return abs(math.atan2(math.sin(a - b), math.cos(a - b)))


def clean_waypoints(waypoints, duplicate_tolerance_m, duplicate_yaw_tolerance_rad):
    """Refuse what cannot be dispatched and drop consecutive duplicates.

    Raises BadWaypointsError for an empty list or a non-finite coordinate (naming its index). A waypoint
    within `duplicate_tolerance_m` and `duplicate_yaw_tolerance_rad` of the one kept before it is
    dropped: move_base would report it reached at once and it would only inflate the counts.
    """
    if not waypoints:
        raise BadWaypointsError("empty waypoint list: nothing to dispatch (record the zone with goal_profiler first)")
    for i, wp in enumerate(waypoints):
        if not all(math.isfinite(v) for v in (wp.x, wp.y, wp.yaw)):
            raise BadWaypointsError(f"waypoint {i} has a non-finite coordinate (x={wp.x}, y={wp.y}, yaw={wp.yaw}); "
                               "fix or drop it and send the list again")
    kept, indices, dropped = [waypoints[0]], [0], []
    for i, wp in enumerate(waypoints[1:], start=1):
        last = kept[-1]
        if (math.hypot(wp.x - last.x, wp.y - last.y) <= duplicate_tolerance_m
                and _yaw_gap(wp.yaw, last.yaw) <= duplicate_yaw_tolerance_rad):
            dropped.append(i)
            continue
        kept.append(wp)
        indices.append(i)
    notes = []
    if dropped:
        notes.append(f"dropped {len(dropped)} consecutive duplicate(s) at input index(es) "
                     f"{', '.join(map(str, dropped))}")
    return CleanedWaypoints(kept, indices, notes)


class Status(enum.Enum):
    PENDING = "pending"
    ACTIVE = "active"
    REACHED = "reached"
    PASSED = "passed"
    SKIPPED = "skipped"


class GoalOutcome(enum.Enum):
    """How move_base ended a goal (from actionlib's terminal states)."""

    SUCCEEDED = "succeeded"
    ABORTED = "aborted"
    REJECTED = "rejected"
    PREEMPTED = "preempted"  # cancelled by someone else than this dispatcher
    LOST = "lost"


@dataclass(frozen=True)
class SendGoal:
    """Send `waypoint` (position `index` in the cleaned list) to move_base; results carry `token`."""

    token: int
    index: int
    waypoint: Waypoint


@dataclass(frozen=True)
class CancelGoal:
    """Cancel the move_base goal sent with `token`."""

    token: int


@dataclass(frozen=True)
class Finished:
    """The dispatch is over (all waypoints handled, or preempted)."""

    preempted: bool


@dataclass(frozen=True)
class Progress:
    """Feedback: `index` is the source index of the current waypoint (-1 when done); eta [s]."""

    index: int
    reached: int
    passed: int
    skipped: int
    remaining: int
    eta_s: float
    paused: bool


@dataclass(frozen=True)
class Summary:
    """Result of a dispatch; indices are positions in the goal's (uncleaned) waypoint list."""

    total: int
    reached: int
    passed: int
    skipped: int
    skipped_indices: list
    passed_indices: list
    duration_s: float
    paused_time_s: float
    message: str


class WaypointDispatch:
    """One dispatch of an ordered waypoint list; see the module docstring for the event protocol."""

    def __init__(self, cleaned, config):
        self._wps = list(cleaned.waypoints)
        self._src = list(cleaned.source_indices)
        self._notes = list(cleaned.notes)
        self._cfg = config
        self._status = [Status.PENDING] * len(self._wps)
        self._reasons = {}
        self._current = None
        self._token = 0
        self._goal_active = False
        self._paused = False
        self._pause_started_s = None
        self._paused_total_s = 0.0
        self._clock_elapsed_s = 0.0     # active (unpaused) time spent on the current waypoint
        self._clock_started_s = None    # when the timeout clock last (re)started; None while stopped
        self._timeout_s = 0.0
        self._timeout_without_pose = False  # the current timeout was set before any robot pose was known
        self._robot_xy = None
        self._robot_yaw = None          # heading [rad]; None when the pose source gives none
        self._start_s = None
        self._end_s = None
        self._finished = False
        self._preempted = False

    # --- queries -------------------------------------------------------------------------------
    @property
    def finished(self):
        return self._finished

    @property
    def paused(self):
        return self._paused

    @property
    def current_index(self):
        """Position of the current waypoint in the cleaned list, or None."""
        return self._current

    @property
    def current_timeout_s(self):
        return self._timeout_s

    def status(self, index):
        return self._status[index]

    def _count(self, status):
        return sum(1 for s in self._status if s is status)

    def eta_s(self):
        """Distance left along the remaining waypoints (from the robot) ÷ average speed [s]."""
        if self._finished or self._current is None:
            return 0.0
        route = [self._wps[i] for i in range(self._current, len(self._wps))
                 if self._status[i] in (Status.ACTIVE, Status.PENDING)]
        if not route:
            return 0.0
        points = ([self._robot_xy] if self._robot_xy is not None else []) + [(w.x, w.y) for w in route]
        length = sum(math.dist(a, b) for a, b in zip(points, points[1:]))
        return length / self._cfg.average_speed_mps

    def progress(self, now_s):
        del now_s  # the ETA depends on the pose only; kept for a uniform event signature
        remaining = sum(1 for s in self._status if s in (Status.ACTIVE, Status.PENDING))
        index = self._src[self._current] if (self._current is not None and not self._finished) else -1
        return Progress(index=index, reached=self._count(Status.REACHED), passed=self._count(Status.PASSED),
                        skipped=self._count(Status.SKIPPED), remaining=remaining, eta_s=self.eta_s(),
                        paused=self._paused)

    def summary(self, now_s):
        end_s = self._end_s if self._end_s is not None else now_s
        paused = self._paused_total_s
        if self._pause_started_s is not None:
            paused += end_s - self._pause_started_s
        skipped = [i for i, s in enumerate(self._status) if s is Status.SKIPPED]
        passed = [i for i, s in enumerate(self._status) if s is Status.PASSED]
        reached = self._count(Status.REACHED)
        parts = [f"{reached} reached, {len(passed)} passed, {len(skipped)} skipped of {len(self._wps)}"]
        if self._preempted:
            left = sum(1 for s in self._status if s in (Status.ACTIVE, Status.PENDING))
            parts.insert(0, f"preempted with {left} waypoint(s) left")
        if passed:
            parts.append("passed on the way (not sent): " + ", ".join(str(self._src[i]) for i in passed))
        for i in skipped:
            parts.append(f"waypoint {self._src[i]} skipped: {self._reasons.get(i, 'unknown')}")
        parts.extend(self._notes)
        return Summary(total=len(self._wps), reached=reached, passed=len(passed), skipped=len(skipped),
                       skipped_indices=[self._src[i] for i in skipped], passed_indices=[self._src[i] for i in passed],
                       duration_s=max(0.0, end_s - (self._start_s if self._start_s is not None else end_s)),
                       paused_time_s=paused, message="; ".join(parts))

    # --- events --------------------------------------------------------------------------------
    def start(self, now_s, paused=False, robot_xy=None, robot_yaw_rad=None):
        """Begin the dispatch; `paused` is true when the RFID control is in TWIST right now."""
        self._start_s = now_s
        self._robot_xy = robot_xy
        self._robot_yaw = robot_yaw_rad
        if paused:
            self._paused = True
            self._pause_started_s = now_s
        return self._advance(now_s)

    def on_pose(self, now_s, x, y, yaw_rad=None):
        """The robot is at (x, y) heading yaw_rad in the map frame: flag waypoints passed within the radius.

        Without a heading (None) only the position is compared.
        """
        self._robot_xy = (x, y)
        self._robot_yaw = yaw_rad
        if self._finished or self._current is None:
            return []
        if self._timeout_without_pose:
            # no pose when the waypoint was sent: time it from the first pose known
            wp = self._wps[self._current]
            self._timeout_s = waypoint_timeout_s(math.hypot(wp.x - x, wp.y - y), self._cfg)
            self._timeout_without_pose = False
        self._flag_passed()
        if self._paused and self._near(self._current):
            # While paused nobody is driving to it, so reaching it is a pass, not a reach.
            self._status[self._current] = Status.PASSED
            return self._advance(now_s)
        return []

    def on_tick(self, now_s):
        """Check the timeout of the current waypoint."""
        if self._finished or self._paused or not self._goal_active:
            return []
        if self._clock_elapsed_s + (now_s - self._clock_started_s) < self._timeout_s:
            return []
        commands = [CancelGoal(self._token)]
        self._skip(f"timeout after {self._timeout_s:.1f} s")
        return commands + self._advance(now_s)

    def on_goal_done(self, now_s, token, outcome):
        """move_base ended the goal sent with `token`; stale tokens (goals we cancelled) are ignored."""
        if self._finished or not self._goal_active or token != self._token:
            return []
        self._goal_active = False
        if outcome is GoalOutcome.SUCCEEDED:
            self._status[self._current] = Status.REACHED
        else:
            self._skip(f"move_base {outcome.value}")
        return self._advance(now_s)

    def on_nav_state(self, now_s, paused):
        """TWIST (paused true) cancels the goal and stops the timeout clock; JOURNEY/DISABLED resume."""
        if self._finished or paused == self._paused:
            return []
        commands = []
        if paused:
            self._paused = True
            self._pause_started_s = now_s
            self._stop_clock(now_s)
            if self._goal_active:
                commands.append(CancelGoal(self._token))
                self._goal_active = False
            return commands
        self._paused = False
        self._paused_total_s += now_s - self._pause_started_s
        self._pause_started_s = None
        if self._current is None:
            return self._advance(now_s)
        return self._send_current(now_s)

    def preempt(self, now_s):
        """The client cancelled the dispatch: cancel move_base and finish with what was done."""
        if self._finished:
            return []
        commands = [CancelGoal(self._token)] if self._goal_active else []
        self._goal_active = False
        self._preempted = True
        return commands + self._finish(now_s)

    # --- internals -----------------------------------------------------------------------------
    def _near(self, index):
        """The robot stands on waypoint `index`: within the radius, heading its way (a pose, not a point)."""
        if self._robot_xy is None:
            return False
        wp = self._wps[index]
        if math.hypot(wp.x - self._robot_xy[0], wp.y - self._robot_xy[1]) > self._cfg.passed_radius_m:
            return False
        return self._robot_yaw is None or _yaw_gap(wp.yaw, self._robot_yaw) <= self._cfg.passed_yaw_tolerance_rad

    def _flag_passed(self):
        """Later waypoints the robot came within the radius of are passed: they will not be sent (§4.3.1)."""
        start = -1 if self._current is None else self._current
        for j in range(start + 1, len(self._wps)):
            if self._status[j] is Status.PENDING and self._near(j):
                self._status[j] = Status.PASSED

    def _skip(self, reason):
        self._status[self._current] = Status.SKIPPED
        self._reasons[self._current] = reason
        self._goal_active = False

    def _stop_clock(self, now_s):
        if self._clock_started_s is not None:
            self._clock_elapsed_s += now_s - self._clock_started_s
            self._clock_started_s = None

    def _advance(self, now_s):
        self._flag_passed()
        start = 0 if self._current is None else self._current + 1
        nxt = next((j for j in range(start, len(self._wps)) if self._status[j] is Status.PENDING), None)
        if nxt is None:
            return self._finish(now_s)
        origin = self._robot_xy
        if origin is None and self._current is not None:
            origin = (self._wps[self._current].x, self._wps[self._current].y)
        self._current = nxt
        self._status[nxt] = Status.ACTIVE
        wp = self._wps[nxt]
        distance = math.hypot(wp.x - origin[0], wp.y - origin[1]) if origin is not None else 0.0
        self._timeout_s = waypoint_timeout_s(distance, self._cfg)
        self._timeout_without_pose = self._robot_xy is None
        self._clock_elapsed_s = 0.0
        self._clock_started_s = None
        if self._paused:
            return []
        return self._send_current(now_s)

    def _send_current(self, now_s):
        if self._status[self._current] is not Status.ACTIVE:
            return self._advance(now_s)  # passed while paused
        self._token += 1
        self._goal_active = True
        self._clock_started_s = now_s
        return [SendGoal(self._token, self._current, self._wps[self._current])]

    def _finish(self, now_s):
        self._finished = True
        self._end_s = now_s
        if self._pause_started_s is not None:
            self._paused_total_s += now_s - self._pause_started_s
            self._pause_started_s = None
        self._stop_clock(now_s)
        return [Finished(preempted=self._preempted)]
