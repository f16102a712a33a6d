"""Fault injection bookkeeping: which faults are active, validated requests, and their history.

Issue 3 item 7: a reader disconnects and comes back, an aisle gets blocked, the battery drains fast,
localization jumps, the camera fails. A request comes from the `sim/inject_fault` service or from
the `~faults` parameter at start; the FaultBook checks it against the world and the robot (reader
names, obstacle ids, value counts), keeps the resulting state, and the Simulator applies that state
to the sensors and the world. No rospy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Dict, List, Set, Tuple

from advanrobot_sim.world import Obstacle, Pose2D

FAULTS = ("reader_disconnect", "block_aisle", "move_obstacle", "battery_drain", "localization_jump", "camera_fail")

#: What each fault expects, for messages and the README.
USAGE = {
    "reader_disconnect": "target: reader name; enable true disconnects it, false brings it back; no values",
    "block_aisle": "target: obstacle id; enable true/false shows/removes a movable obstacle; "
                   "values [x, y, yaw, length, width] place (or create) a box with that id",
    "move_obstacle": "target: obstacle id; values [x, y, yaw] or [x, y, yaw, length, width]",
    "battery_drain": "enable true with values [factor > 0] multiplies the power drawn; false restores 1",
    "localization_jump": "values [dx, dy, dyaw] [m, m, rad]: offset the localization stand-in adds; "
                         "enable false clears it",
    "camera_fail": "enable true stops the camera stream, false restores it; no values",
}


@dataclass(frozen=True)
class FaultRequest:
    fault: str
    target: str = ""
    enable: bool = True
    values: Tuple[float, ...] = ()


@dataclass(frozen=True)
class FaultResult:
    success: bool
    message: str
    obstacles_changed: bool = False
    localization_changed: bool = False
    readers_changed: bool = False


@dataclass
class FaultBook:
    """The active faults. `obstacles` is the run-time copy of the world's obstacles, by id."""

    readers: Tuple[str, ...]
    obstacles: Dict[str, Obstacle]
    disconnected_readers: Set[str] = field(default_factory=set)
    camera_failed: bool = False
    battery_drain_factor: float = 1.0
    localization_offset: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))
    history: List[Tuple[float, FaultRequest, FaultResult]] = field(default_factory=list)

    @classmethod
    def for_world(cls, world, readers):
        return cls(readers=tuple(readers), obstacles={o.id: o for o in world.obstacles})

    def active(self):
        """Human-readable list of the faults in force, for /diagnostics."""
        out = [f"reader_disconnect {r}" for r in sorted(self.disconnected_readers)]
        if self.camera_failed:
            out.append("camera_fail")
        if self.battery_drain_factor != 1.0:
            out.append(f"battery_drain x{self.battery_drain_factor:g}")
        o = self.localization_offset
        if (o.x, o.y, o.yaw) != (0.0, 0.0, 0.0):
            out.append(f"localization_jump ({o.x:g}, {o.y:g}, {o.yaw:g})")
        return out

    def apply(self, req, t_s=0.0):
        """Validate and apply one request; never raises on bad input, the result says what was wrong."""
        result = self._apply(req)
        self.history.append((t_s, req, result))
        return result

    def _apply(self, req):
        if req.fault not in FAULTS:
            return FaultResult(False, f"unknown fault '{req.fault}'; known: {', '.join(FAULTS)}")
        values = tuple(req.values)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
            return FaultResult(False, f"{req.fault}: values must be finite numbers, got {list(values)}")

        def bad(what):
            return FaultResult(False, f"{req.fault}: {what} (usage: {USAGE[req.fault]})")

        if req.fault == "reader_disconnect":
            if req.target not in self.readers:
                return bad(f"unknown reader '{req.target}'; known: {', '.join(self.readers)}")
            if req.enable:
                self.disconnected_readers.add(req.target)
            else:
                self.disconnected_readers.discard(req.target)
            state = "disconnected" if req.enable else "connected again"
            return FaultResult(True, f"reader {req.target} {state}", readers_changed=True)
        if req.fault == "camera_fail":
            self.camera_failed = bool(req.enable)
            return FaultResult(True, "camera failed" if req.enable else "camera restored")
        if req.fault == "battery_drain":
            if not req.enable:
                self.battery_drain_factor = 1.0
                return FaultResult(True, "battery drain back to normal")
            if len(values) != 1 or values[0] <= 0:
                return bad(f"expected values [factor > 0], got {list(values)}")
            self.battery_drain_factor = float(values[0])
            return FaultResult(True, f"battery drains x{values[0]:g}")
        if req.fault == "localization_jump":
            if not req.enable:
                self.localization_offset = Pose2D(0.0, 0.0, 0.0)
                return FaultResult(True, "localization offset cleared", localization_changed=True)
            if len(values) != 3:
                return bad(f"expected values [dx, dy, dyaw], got {list(values)}")
            self.localization_offset = Pose2D(*map(float, values))
            return FaultResult(True, f"localization jumps by {list(values)}", localization_changed=True)
        return self._obstacle(req, values, bad)

    def _obstacle(self, req, values, bad):
        if not req.target:
            return bad("a target obstacle id is required")
        current = self.obstacles.get(req.target)
        if current is not None and not current.movable:
            movable = ", ".join(o.id for o in self.obstacles.values() if o.movable) or "none"
            return bad(f"obstacle '{req.target}' is not movable; movable ones: {movable}")
        if values:
            if len(values) not in (3, 5) or (req.fault == "block_aisle" and len(values) != 5):
                return bad(f"got {len(values)} values {list(values)}")
            size = (float(values[3]), float(values[4])) if len(values) == 5 else None
            if size is not None and min(size) <= 0:
                return bad(f"length and width must be positive, got {list(size)}")
            if current is None and size is None:
                return bad(f"obstacle '{req.target}' does not exist; give [x, y, yaw, length, width] to create it")
            pose = Pose2D(float(values[0]), float(values[1]), float(values[2]))
            if current is None:
                current = Obstacle(id=req.target, pose=pose, size=size, movable=True)
            current = replace(current, pose=pose, size=size or current.size)
        elif current is None:
            known = ", ".join(self.obstacles) or "none"
            return bad(f"unknown obstacle '{req.target}' (known: {known}); give values to create a box")
        enabled = bool(req.enable) if req.fault == "block_aisle" else True
        self.obstacles[req.target] = replace(current, enabled=enabled)
        o = self.obstacles[req.target]
        state = "in place" if enabled else "removed"
        return FaultResult(True, f"obstacle {o.id} {state} at ({o.pose.x:g}, {o.pose.y:g}, {o.pose.yaw:g}) "
                                 f"size {o.size[0]:g} x {o.size[1]:g} m", obstacles_changed=True)
