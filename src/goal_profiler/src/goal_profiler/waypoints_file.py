"""The zone's waypoints.yaml (docs/ARCHITECTURE.md, "File formats"): written atomically, read with checks.

```yaml
zone: zone_1
frame_id: map
recorded_at: "2026-12-13T20:00:00Z"
waypoints:                  # in order, heading kept
  - {x: 1.0, y: 2.0, yaw: 0.0}     # [m, m, rad]
```
"""
import contextlib
import math
import os
import tempfile
from dataclasses import dataclass

import yaml


class WaypointsFileError(ValueError):
    """A waypoints file cannot be read or written; the message names the file and the problem."""


@dataclass(frozen=True)
class WaypointsFile:
    """Contents of a waypoints.yaml: waypoints are (x, y, yaw) tuples [m, m, rad] in `frame_id`."""

    zone: str
    frame_id: str
    recorded_at: str
    waypoints: tuple


def to_yaml_text(data):
    """YAML text of a WaypointsFile, one flow mapping per waypoint (mm / mrad resolution)."""
    body = {
        "zone": data.zone,
        "frame_id": data.frame_id,
        "recorded_at": data.recorded_at,
        "waypoints": [{"x": round(float(x), 4), "y": round(float(y), 4), "yaw": round(float(yaw), 4)}
                      for x, y, yaw in data.waypoints],
    }
    header = "# Inventory waypoints recorded by goal_profiler (thesis 4.3.1); x, y [m], yaw [rad].\n"
    return header + yaml.safe_dump(body, sort_keys=False, default_flow_style=None, allow_unicode=True)


def save(path, data):
    """Write `data` to `path` atomically (temporary file in the same folder, then rename); makes folders."""
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".waypoints-", suffix=".yaml.tmp", dir=folder)
    except OSError as exc:
        raise WaypointsFileError(f"cannot write {path}: {exc.strerror}; choose a writable output_file") from exc
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(to_yaml_text(data))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise WaypointsFileError(f"cannot write {path}: {exc.strerror}; choose a writable output_file") from exc


def _number(value, path, i, key):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise WaypointsFileError(f"{path}: waypoint {i} field '{key}' must be a finite number, got {value!r}")
    return float(value)


def load(path):
    """Read and check a waypoints.yaml; raises WaypointsFileError saying what is wrong where."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except OSError as exc:
        raise WaypointsFileError(f"cannot read {path}: {exc.strerror}") from exc
    except yaml.YAMLError as exc:
        raise WaypointsFileError(f"{path} is not valid YAML: {exc}") from exc
    if not isinstance(doc, dict):
        raise WaypointsFileError(f"{path}: expected a mapping with zone, frame_id, recorded_at, waypoints")
    missing = [k for k in ("zone", "frame_id", "waypoints") if k not in doc]
    if missing:
        raise WaypointsFileError(f"{path}: missing key(s) {', '.join(missing)}")
    if not isinstance(doc["waypoints"], list):
        raise WaypointsFileError(f"{path}: 'waypoints' must be a list of {{x, y, yaw}}")
    waypoints = []
    for i, wp in enumerate(doc["waypoints"]):
        if not isinstance(wp, dict) or not {"x", "y"} <= set(wp):
            raise WaypointsFileError(f"{path}: waypoint {i} must be a mapping with x, y and yaw, got {wp!r}")
        waypoints.append((_number(wp["x"], path, i, "x"), _number(wp["y"], path, i, "y"),
                          _number(wp.get("yaw", 0.0), path, i, "yaw")))
    return WaypointsFile(zone=str(doc["zone"]), frame_id=str(doc["frame_id"]),
                         recorded_at=str(doc.get("recorded_at", "")), waypoints=tuple(waypoints))
