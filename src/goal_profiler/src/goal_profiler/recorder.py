"""Inventory waypoint recording of the goal profiler (thesis §4.3.1), free of ROS.

During recognition an operator drives the robot along the route a person would follow with a
handheld reader; the waypoints recorded here are the locations the robot must visit later when it
takes the inventory on its own. The recorder is fed robot poses (t, x, y, yaw) in the map frame and
keeps a waypoint

- at the start,
- whenever the robot has travelled at least `min_distance_m` or turned at least `min_turn_rad`
  since the last one,
- where it stood still for longer than `dwell_time_s` (the operator stopped to let tags be read),
- at the end.

Redundant points are dropped by a Douglas-Peucker simplification bounded by `simplify_tolerance_m`
(every recorded point stays within that distance of the simplified route, so every aisle driven is
still covered) and by `max_spacing_m` (no two kept waypoints further apart than that, so the planner
cannot cut a corner through a different aisle). Start, end, turn, dwell and operator-added points are
never removed. Order and heading are kept.
"""
import enum
import math
from dataclasses import dataclass


class ConfigError(ValueError):
    """A parameter value is unusable; the message names the parameter."""


class EditError(ValueError):
    """An operator edit cannot be applied; the message says why and what to do."""


@dataclass(frozen=True)
class ProfilerConfig:
    """Validated parameters of the goal profiler (documented in the package README)."""

    min_distance_m: float = 0.5          # d: travel that makes a new waypoint [m]
    min_turn_rad: float = 0.35           # θ: heading change that makes a new waypoint [rad]
    dwell_time_s: float = 3.0            # standing still longer than this makes a dwell waypoint [s]
    dwell_radius_m: float = 0.1          # "standing still": staying within this radius [m]
    simplify_tolerance_m: float = 0.15   # max deviation of a dropped point from the kept route [m]
    max_spacing_m: float = 3.0           # max distance between kept waypoints [m]
    min_motion_m: float = 0.2            # a run that never got this far from its start recorded no motion [m]
    sample_rate_hz: float = 5.0          # tf sampling rate of the node [Hz]
    tf_warn_after_s: float = 2.0         # warn when tf has been missing this long while recording [s]
    map_frame: str = "map"
    robot_frame: str = "base_footprint"
    waypoints_file: str = ""             # default output path; "{zone}" is replaced by the zone name

    def __post_init__(self):
        positive = ("min_distance_m", "min_turn_rad", "dwell_time_s", "dwell_radius_m", "simplify_tolerance_m",
                    "max_spacing_m", "min_motion_m", "sample_rate_hz", "tf_warn_after_s")
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"parameter ~{name} must be a finite number > 0, got {value!r}")
        if self.max_spacing_m < self.min_distance_m:
            raise ConfigError(f"parameter ~max_spacing_m ({self.max_spacing_m}) must be >= ~min_distance_m "
                              f"({self.min_distance_m})")
        for name in ("map_frame", "robot_frame"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name).strip("/"):
                raise ConfigError(f"parameter ~{name} must be a non-empty frame name, got {getattr(self, name)!r}")
        if not isinstance(self.waypoints_file, str):
            raise ConfigError(f"parameter ~waypoints_file must be a path string, got {self.waypoints_file!r}")


class Kind(enum.Enum):
    START = "start"
    DISTANCE = "distance"
    TURN = "turn"
    DWELL = "dwell"
    END = "end"
    MANUAL = "manual"


PROTECTED_KINDS = frozenset({Kind.START, Kind.TURN, Kind.DWELL, Kind.END, Kind.MANUAL})


@dataclass(frozen=True)
class RecordedWaypoint:
    """x, y [m], yaw [rad] in the map frame; `kind` says why it was kept; `protected` survives simplification."""

    x: float
    y: float
    yaw: float
    kind: Kind
    protected: bool


def _angle_gap(a, b):
    return abs(math.atan2(math.sin(a - b), math.cos(a - b)))


def _point_segment_distance(p, a, b):
    """Distance [m] from point p to segment a–b (2-tuples)."""
    sx, sy = b[0] - a[0], b[1] - a[1]
    length2 = sx * sx + sy * sy
    u = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((p[0] - a[0]) * sx + (p[1] - a[1]) * sy) / length2))
    return math.hypot(p[0] - (a[0] + u * sx), p[1] - (a[1] + u * sy))


def simplify(waypoints, tolerance_m, max_spacing_m):
    """Douglas-Peucker keeping protected points, every dropped point within `tolerance_m` of the route,
    and kept points at most `max_spacing_m` apart (where the input allows it).

    Plain Python on purpose: the node runs under the system interpreter of a robot, and a zone has
    at most a few hundred candidate points.
    """
    n = len(waypoints)
    if n <= 2:
        return list(waypoints)
    xy = [(w.x, w.y) for w in waypoints]
    keep = [i == 0 or i == n - 1 or w.protected for i, w in enumerate(waypoints)]
    anchors = [i for i in range(n) if keep[i]]
    stack = list(zip(anchors, anchors[1:]))
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        k, worst = max(((i, _point_segment_distance(xy[i], xy[a], xy[b])) for i in range(a + 1, b)),
                       key=lambda item: item[1])
        if worst <= tolerance_m:
            if math.dist(xy[a], xy[b]) <= max_spacing_m:
                continue
            # straight but too long: split at the interior point nearest the middle of the segment
            mid = ((xy[a][0] + xy[b][0]) / 2.0, (xy[a][1] + xy[b][1]) / 2.0)
            k = min(range(a + 1, b), key=lambda i: math.dist(xy[i], mid))
        keep[k] = True
        stack.extend([(a, k), (k, b)])
    return [w for w, kept in zip(waypoints, keep) if kept]


class WaypointRecorder:
    """One recording: feed `add_sample(t, x, y, yaw)`, call `finish()`, read `waypoints()`."""

    def __init__(self, config, zone=""):
        self._cfg = config
        self.zone = zone
        self._candidates = []
        self._first = None        # first sample (x, y)
        self._prev = None         # previous sample (t, x, y, yaw)
        self._ref = None          # pose of the last sampled waypoint (x, y, yaw)
        self._travel_since_ref = 0.0
        self._anchor = None       # (t, x, y) where the robot started standing still
        self._dwell_done = False
        self._distance_m = 0.0
        self._max_displacement_m = 0.0
        self._samples = 0
        self._finished = False

    # --- queries -------------------------------------------------------------------------------
    @property
    def samples(self):
        return self._samples

    @property
    def distance_m(self):
        """Path length driven during the recording [m]."""
        return self._distance_m

    @property
    def finished(self):
        return self._finished

    def has_motion(self):
        """True once the robot got at least `min_motion_m` away from where the recording started."""
        return self._max_displacement_m >= self._cfg.min_motion_m

    def waypoints(self):
        """The simplified waypoint list (what is published, edited and saved)."""
        return simplify(self._candidates, self._cfg.simplify_tolerance_m, self._cfg.max_spacing_m)

    # --- recording -----------------------------------------------------------------------------
    def add_sample(self, t, x, y, yaw):
        """Feed one pose sample [s, m, m, rad]; returns True when the waypoint list changed."""
        if self._finished or not all(math.isfinite(v) for v in (t, x, y, yaw)):
            return False
        if self._prev is not None and t <= self._prev[0]:
            return False  # same tf sample again, or time went backwards
        self._samples += 1
        if self._prev is None:
            self._first = (x, y)
            self._prev = (t, x, y, yaw)
            self._anchor = (t, x, y)
            self._append(x, y, yaw, Kind.START)
            return True
        step = math.hypot(x - self._prev[1], y - self._prev[2])
        self._prev = (t, x, y, yaw)
        self._distance_m += step
        self._travel_since_ref += step
        self._max_displacement_m = max(self._max_displacement_m, math.hypot(x - self._first[0], y - self._first[1]))
        changed = self._check_dwell(t, x, y, yaw)
        turned = _angle_gap(yaw, self._ref[2]) >= self._cfg.min_turn_rad
        if turned or self._travel_since_ref >= self._cfg.min_distance_m:
            last = self._candidates[-1]
            if (turned and last.kind in (Kind.TURN, Kind.DWELL)
                    and math.hypot(last.x - x, last.y - y) <= self._cfg.dwell_radius_m):
                # turning on the spot: one waypoint there, holding the latest heading, not one per θ
                self._candidates[-1] = RecordedWaypoint(last.x, last.y, yaw, last.kind, True)
                self._ref = (x, y, yaw)
                self._travel_since_ref = 0.0
            else:
                self._append(x, y, yaw, Kind.TURN if turned else Kind.DISTANCE)
            changed = True
        return changed

    def _check_dwell(self, t, x, y, yaw):
        ax, ay = self._anchor[1], self._anchor[2]
        if math.hypot(x - ax, y - ay) > self._cfg.dwell_radius_m:
            self._anchor = (t, x, y)
            self._dwell_done = False
            return False
        if self._dwell_done or t - self._anchor[0] < self._cfg.dwell_time_s:
            return False
        self._dwell_done = True
        last = self._candidates[-1] if self._candidates else None
        if last is not None and math.hypot(last.x - x, last.y - y) <= self._cfg.dwell_radius_m:
            # the robot stopped where a waypoint already is: that waypoint becomes the dwell point
            self._candidates[-1] = RecordedWaypoint(last.x, last.y, last.yaw, Kind.DWELL, True)
        else:
            self._append(x, y, yaw, Kind.DWELL)
        return True

    def _append(self, x, y, yaw, kind):
        self._candidates.append(RecordedWaypoint(x, y, yaw, kind, kind in PROTECTED_KINDS))
        self._ref = (x, y, yaw)
        self._travel_since_ref = 0.0

    def finish(self):
        """End the recording: the last pose becomes the end waypoint. Further samples are ignored."""
        if self._finished:
            return
        self._finished = True
        if self._prev is None:
            return
        _t, x, y, yaw = self._prev
        last = self._candidates[-1]
        same_place = math.hypot(last.x - x, last.y - y) <= self._cfg.dwell_radius_m
        if same_place and (_angle_gap(last.yaw, yaw) < self._cfg.min_turn_rad or last.kind in (Kind.TURN, Kind.DWELL)):
            # the robot ends where the last waypoint is: that one takes the final heading
            kind = last.kind if last.protected else Kind.END
            self._candidates[-1] = RecordedWaypoint(last.x, last.y, yaw, kind, True)
            return
        self._candidates.append(RecordedWaypoint(x, y, yaw, Kind.END, True))

    # --- operator edits ------------------------------------------------------------------------
    def _freeze(self):
        """Edits refer to the list the operator sees: make it the candidate list, all protected."""
        self._candidates = [RecordedWaypoint(w.x, w.y, w.yaw, w.kind, True) for w in self.waypoints()]

    def add(self, index, x, y, yaw):
        """Insert an operator waypoint before `index` (-1 appends); returns the new count."""
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            raise EditError(f"pose ({x}, {y}, {yaw}) is not finite: give a valid pose")
        self._freeze()
        n = len(self._candidates)
        if index == -1:
            index = n
        if not 0 <= index <= n:
            raise EditError(f"index {index} out of range: use 0..{n} to insert, or -1 to append")
        self._candidates.insert(index, RecordedWaypoint(x, y, yaw, Kind.MANUAL, True))
        return len(self._candidates)

    def drop(self, index):
        """Remove the waypoint at `index` of the current list; returns the new count."""
        self._freeze()
        n = len(self._candidates)
        if not 0 <= index < n:
            raise EditError(f"index {index} out of range: there are {n} waypoint(s), indices 0..{n - 1}"
                            if n else "no waypoints to drop yet")
        del self._candidates[index]
        return len(self._candidates)
