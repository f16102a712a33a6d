"""The simulated robot's geometry: base limits, static frames and antenna ports (config/robot.yaml).

One file describes the reference robot of thesis §4.2 (a 50 cm round differential base, a 270° laser,
a camera on top and 12 antennas on two columns); the base model, the sensors, the RFID readers and
the /tf_static publication all read it from here so that they can never disagree. No rospy here.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Tuple

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

DEFAULT_ROBOT_YAML = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "config", "robot.yaml"))
BASE_FRAME = "base_footprint"
SIDES = ("left", "right")


class RobotModelError(ValueError):
    """An invalid robot description: the message names the file, the key and what was expected."""


@dataclass(frozen=True)
class BaseLimits:
    """Velocity and acceleration limits of the differential base (m, m/s, m/s², rad/s, rad/s²)."""

    radius: float = 0.25
    max_linear_speed: float = 0.5
    max_angular_speed: float = 1.0
    max_linear_accel: float = 0.5
    max_angular_accel: float = 1.5


@dataclass(frozen=True)
class FrameSpec:
    """A static transform parent -> frame: translation xyz [m], fixed-axis roll, pitch, yaw [rad]."""

    frame: str
    parent: str
    xyz: Tuple[float, float, float]
    rpy: Tuple[float, float, float]

    def matrix(self):
        """4x4 homogeneous transform that maps points of `frame` into `parent`."""
        return transform_matrix(self.xyz, self.rpy)


@dataclass(frozen=True)
class AntennaSpec:
    """One antenna port: `reader` port `port` (1-based), its frame, the side it looks to, height [m]."""

    reader: str
    port: int
    frame: str
    side: str
    height: float


def transform_matrix(xyz, rpy):
    """4x4 homogeneous matrix from a translation [m] and fixed-axis roll, pitch, yaw [rad] (URDF convention)."""
    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    m[:3, 3] = xyz
    return m


def planar_matrix(x, y, yaw):
    """4x4 matrix of a planar pose (x, y [m], yaw [rad]) with z = 0."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


class RobotModel:
    """Base limits, the static frame tree under base_footprint and the antenna ports, validated."""

    def __init__(self, limits, frames, antennas, antenna_offset, source="<memory>"):
        self.limits = limits
        self.antennas = list(antennas)
        self.antenna_offset = antenna_offset
        self.source = source
        self.frames = list(frames) + [self._antenna_frame(a, frames) for a in self.antennas]
        self._in_base = self._resolve()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_yaml(cls, path=DEFAULT_ROBOT_YAML):
        try:
            with open(path) as f:
                data = yaml.safe_load(f)
        except OSError as e:
            raise RobotModelError(f"robot description '{path}' cannot be read: {e}") from e
        except yaml.YAMLError as e:
            raise RobotModelError(f"{path}: not valid YAML: {e}") from e
        return cls.from_dict(data, source=path)

    @classmethod
    def from_dict(cls, data, source="<memory>"):
        def fail(key, expected, got):
            raise RobotModelError(f"{source}: key '{key}': expected {expected}, got {got!r}")

        def number(d, key, path, positive=True):
            v = d.get(key) if isinstance(d, dict) else None
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or (positive and v <= 0):
                fail(f"{path}.{key}" if path else key, "a positive number" if positive else "a number", v)
            return float(v)

        def triple(v, key):
            if not isinstance(v, (list, tuple)) or len(v) != 3 or not all(
                    isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in v):
                fail(key, "a list of 3 numbers", v)
            return tuple(float(a) for a in v)

        if not isinstance(data, dict):
            raise RobotModelError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
        base = data.get("base")
        if not isinstance(base, dict):
            fail("base", "a mapping with radius and the speed and acceleration limits", base)
        limits = BaseLimits(**{k: number(base, k, "base") for k in BaseLimits.__dataclass_fields__})
        frames = []
        raw_frames = data.get("frames", [])
        if not isinstance(raw_frames, list):
            fail("frames", "a list of {frame, parent, xyz, rpy}", raw_frames)
        for i, fr in enumerate(raw_frames):
            key = f"frames[{i}]"
            if not (isinstance(fr, dict) and isinstance(fr.get("frame"), str) and isinstance(fr.get("parent"), str)):
                fail(key, "a mapping with string 'frame' and 'parent'", fr)
            frames.append(FrameSpec(fr["frame"], fr["parent"], triple(fr.get("xyz"), f"{key}.xyz"),
                                    triple(fr.get("rpy", [0, 0, 0]), f"{key}.rpy")))
        readers = data.get("readers")
        if not isinstance(readers, dict) or not readers:
            fail("readers", "a mapping reader name -> list of ports", readers)
        antennas = []
        for reader, ports in readers.items():
            if not isinstance(ports, list) or not ports:
                fail(f"readers.{reader}", "a non-empty list of ports", ports)
            for j, p in enumerate(ports):
                key = f"readers.{reader}[{j}]"
                if not isinstance(p, dict):
                    fail(key, "a mapping {port, frame, side, height}", p)
                port = p.get("port")
                if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 4:
                    fail(f"{key}.port", "an integer port number 1-4", port)
                if not isinstance(p.get("frame"), str) or not p["frame"]:
                    fail(f"{key}.frame", "a frame name", p.get("frame"))
                if p.get("side") not in SIDES:
                    fail(f"{key}.side", f"one of {SIDES}", p.get("side"))
                antennas.append(AntennaSpec(str(reader), port, p["frame"], p["side"], number(p, "height", key)))
        names = [f.frame for f in frames] + [a.frame for a in antennas]
        if len(set(names)) != len(names):
            fail("frames/readers", "unique frame names", names)
        offset = number(data, "antenna_offset", "", positive=False)
        return cls(limits, frames, antennas, offset, source=source)

    def _antenna_frame(self, a, frames):
        """An antenna frame under base_link: boresight (+x) to the robot's left (+y) or right (-y)."""
        parent = "base_link" if any(f.frame == "base_link" for f in frames) else BASE_FRAME
        parent_z = next((f.xyz[2] for f in frames if f.frame == parent), 0.0)
        y = self.antenna_offset if a.side == "left" else -self.antenna_offset
        yaw = math.pi / 2 if a.side == "left" else -math.pi / 2
        return FrameSpec(a.frame, parent, (0.0, y, a.height - parent_z), (0.0, 0.0, yaw))

    def _resolve(self):
        by_name = {f.frame: f for f in self.frames}
        out = {BASE_FRAME: np.eye(4)}

        def resolve(name, chain=()):
            if name in out:
                return out[name]
            if name not in by_name or name in chain:
                raise RobotModelError(f"{self.source}: frame '{name}' does not chain up to {BASE_FRAME}")
            f = by_name[name]
            out[name] = resolve(f.parent, (*chain, name)) @ f.matrix()
            return out[name]

        for f in self.frames:
            resolve(f.frame)
        return out

    # ------------------------------------------------------------------ queries
    @property
    def readers(self):
        """Reader names in the order of the description."""
        return list(dict.fromkeys(a.reader for a in self.antennas))

    def in_base(self, frame):
        """4x4 transform frame -> base_footprint."""
        return self._in_base[frame]

    def planar_offset(self, frame):
        """(x, y [m], yaw [rad], z [m]) of `frame` in base_footprint, for planar sensors."""
        m = self._in_base[frame]
        return float(m[0, 3]), float(m[1, 3]), math.atan2(m[1, 0], m[0, 0]), float(m[2, 3])

    def antenna_poses(self, x, y, yaw):
        """Antenna frame -> 4x4 antenna->world transform for the base at (x, y, yaw) in the world."""
        world_base = planar_matrix(x, y, yaw)
        return {a.frame: world_base @ self._in_base[a.frame] for a in self.antennas}
