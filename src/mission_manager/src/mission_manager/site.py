"""Site model: the ordered, linked zones of a site and the files of each zone (thesis section 4.3.3).

A site is a folder: `site.yaml` (zone order, QR payloads, filters; written by hand before any map; format in
docs/ARCHITECTURE.md "File formats"), and per zone what its recognition recorded: `zones/<zone>/map.yaml|pgm`,
`zones/<zone>/waypoints.yaml` and `zones/<zone>/poses.yaml` (the zone's start and end, in the frame of that zone's
own map: gmapping's map frame starts where the odometry started, and zones mapped in separate runs each have their
own). Older site.yaml files giving `start`/`end` are still read: those poses are taken to be in the zone's map frame
and a poses.yaml recorded with the map wins over them. What the recognition and the missions learn about a zone
(mapped date, remapping suggestion) is kept in `<site>/site_state.yaml`, written by this package only.
"""
import dataclasses
import datetime
import math
import os
import tempfile
from typing import Optional

import yaml

from inventory_assessment.zone_result import ZoneFilter, ZoneFilterError, parse_zone_filter
from rfid_driven_nav.config import ConfigError, NavConfig
from rfid_driven_nav.reconfigure import RECONFIGURABLE

STATE_FILE = "site_state.yaml"
POSES_FILE = "poses.yaml"

#: rfid_driven_nav parameters a zone may set for itself (`rfid_nav:` in site.yaml): that node's dynamic_reconfigure
#: parameters, in its units. §5.2.3: the best thresholds change from place to place.
ZONE_RFID_NAV_KEYS = tuple(name for name, _kind, _description in RECONFIGURABLE)


class SiteError(ValueError):
    """A site file is missing or malformed; the message names the file, the key and what was expected."""


@dataclasses.dataclass(frozen=True)
class Pose2D:
    """A planar pose in the zone's map frame: x, y [m], yaw [rad]."""

    x: float
    y: float
    yaw: float


@dataclasses.dataclass
class ZoneState:
    """What is known about a zone beyond site.yaml."""

    mapped_at: Optional[datetime.datetime] = None     # UTC date of the last recognition
    remap_suggested: bool = False                  # "re-run recognition" flag (Reports -> Maps information, 4.4.2)
    remap_reason: str = ""
    last_mission: dict = dataclasses.field(default_factory=dict)  # waypoint counts of the last mission


@dataclasses.dataclass
class Zone:
    """One zone: its QR payload, start and end poses (in its map's frame; None until known), and paths of its
    map, waypoint and pose files."""

    name: str
    qr_payload: str
    start: Optional[Pose2D]
    end: Optional[Pose2D]
    marker: Optional[Pose2D]   # where the code hangs, an old site.yaml's key: read, never used
    directory: str
    state: ZoneState = dataclasses.field(default_factory=ZoneState)
    rfid_nav: dict = dataclasses.field(default_factory=dict)   # this zone's rfid_driven_nav settings, if any
    tune_thresholds: bool = False   # the pair is chosen per mission by mission_manager.tuning (site.yaml)
    # what belongs to the zone (site.yaml `products`, `expected`; inventory_assessment.zone_result)
    filter: ZoneFilter = dataclasses.field(default_factory=ZoneFilter)

    @property
    def map_file(self):
        return os.path.join(self.directory, "map.yaml")

    @property
    def map_basename(self):
        """Basename given to map_saver -f: it writes <basename>.yaml and <basename>.pgm."""
        return os.path.join(self.directory, "map")

    @property
    def waypoints_file(self):
        return os.path.join(self.directory, "waypoints.yaml")

    @property
    def poses_file(self):
        return os.path.join(self.directory, POSES_FILE)

    @property
    def mapped(self):
        """Mapped once a recognition saved the map and the waypoints, and the zone's start and end are known."""
        return (os.path.isfile(self.map_file) and os.path.isfile(self.waypoints_file)
                and self.start is not None and self.end is not None)

    def map_error(self):
        """Why the zone's saved map cannot be loaded (its YAML or the image it names), or '' when it can."""
        return map_file_error(self.map_file, self.name)

    @property
    def mapped_at(self):
        """Date of the last recognition: the state file's record, else the files' modification time."""
        if not self.mapped:
            return None
        if self.state.mapped_at is not None:
            return self.state.mapped_at
        mtime = max(os.path.getmtime(self.map_file), os.path.getmtime(self.waypoints_file))
        return datetime.datetime.fromtimestamp(mtime, tz=datetime.timezone.utc)


def _pose(value, where, key, required=True):
    if value is None and not required:
        return None
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise SiteError(f"{where}: key '{key}' must be a list [x, y, yaw] in metres and radians, got {value!r}")
    try:
        x, y, yaw = (float(v) for v in value)
    except (TypeError, ValueError):
        raise SiteError(f"{where}: key '{key}' must hold three numbers [x, y, yaw], got {value!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise SiteError(f"{where}: key '{key}' must hold finite numbers, got {value!r}")
    return Pose2D(x, y, yaw)


def _read_yaml(path, what):
    try:
        with open(path) as f:
            return yaml.safe_load(f)
    except FileNotFoundError:
        raise SiteError(f"{path}: {what} not found; check ~site_dir or run the world generator / recognition") from None
    except yaml.YAMLError as err:
        raise SiteError(f"{path}: not valid YAML ({err}); fix the file") from None


class Site:
    """The zones of a site, in order; loading validates site.yaml and reads the state file."""

    def __init__(self, site_dir, name, zones):
        self.site_dir = site_dir
        self.name = name
        self.zones = zones
        self._by_name = {z.name: z for z in zones}
        self._by_payload = {z.qr_payload: z for z in zones}

    @classmethod
    def load(cls, site_dir):
        path = os.path.join(site_dir, "site.yaml")
        data = _read_yaml(path, "site file")
        if not isinstance(data, dict):
            raise SiteError(f"{path}: expected a mapping with keys 'site' and 'zones', got {type(data).__name__}")
        name = data.get("site")
        if not isinstance(name, str) or not name:
            raise SiteError(f"{path}: key 'site' must be a non-empty string (the site name), got {name!r}")
        raw_zones = data.get("zones")
        if not isinstance(raw_zones, list) or not raw_zones:
            raise SiteError(f"{path}: key 'zones' must be a non-empty list of zones in order, got {raw_zones!r}")
        zones = []
        for i, raw in enumerate(raw_zones):
            where = f"{path}: zones[{i}]"
            if not isinstance(raw, dict):
                raise SiteError(f"{where}: expected a mapping with name, qr_payload, start, end, got {raw!r}")
            zone_name = raw.get("name")
            if not isinstance(zone_name, str) or not zone_name or "/" in zone_name:
                raise SiteError(f"{where}: key 'name' must be a non-empty string without '/', got {zone_name!r}")
            payload = raw.get("qr_payload")
            if not isinstance(payload, str) or not payload:
                raise SiteError(f"{where}: key 'qr_payload' must be a non-empty string, got {payload!r}")
            zones.append(Zone(name=zone_name, qr_payload=payload,
                              start=_pose(raw.get("start"), where, "start", required=False),
                              end=_pose(raw.get("end"), where, "end", required=False),
                              marker=_pose(raw.get("marker"), where, "marker", required=False),
                              directory=os.path.join(site_dir, "zones", zone_name),
                              rfid_nav=_rfid_nav(raw.get("rfid_nav"), where),
                              tune_thresholds=_tune_thresholds(raw, where),
                              filter=_zone_filter(raw, site_dir, where)))
        for key in ("name", "qr_payload"):
            seen = set()
            for i, zone in enumerate(zones):
                value = getattr(zone, key)
                if value in seen:
                    raise SiteError(f"{path}: zones[{i}]: key '{key}' value {value!r} is used by an earlier zone; "
                                    "each zone needs its own")
                seen.add(value)
        for zone in zones:
            if os.path.isfile(zone.poses_file):   # recorded with the zone's map: wins over site.yaml's poses
                zone.start, zone.end = load_zone_poses(zone.poses_file, zone.name)
        site = cls(site_dir, name, zones)
        site._load_state()
        return site

    # ---- lookup
    def zone(self, name):
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"unknown zone {name!r}; the site {self.name} has {self.zone_names()}") from None

    def zone_for_payload(self, payload):
        return self._by_payload.get(payload)

    def zone_names(self):
        return [z.name for z in self.zones]

    def index(self, name):
        return self.zone_names().index(self.zone(name).name)

    def next_zone(self, name):
        """The zone whose start marker ends `name`; the last zone is closed by the first one's marker."""
        i = self.index(name)
        if len(self.zones) < 2:
            return None
        return self.zones[(i + 1) % len(self.zones)]

    # ---- state file
    @property
    def state_file(self):
        return os.path.join(self.site_dir, STATE_FILE)

    def _load_state(self):
        if not os.path.exists(self.state_file):
            return
        data = _read_yaml(self.state_file, "state file") or {}
        zones = data.get("zones", {}) if isinstance(data, dict) else None
        if not isinstance(zones, dict):
            raise SiteError(f"{self.state_file}: key 'zones' must be a mapping zone -> state; "
                            "delete the file to start afresh (map dates then come from file times)")
        for name, raw in zones.items():
            if name not in self._by_name or not isinstance(raw, dict):
                continue
            state = self._by_name[name].state
            mapped_at = raw.get("mapped_at")
            if mapped_at:
                try:
                    state.mapped_at = datetime.datetime.fromisoformat(str(mapped_at))
                except ValueError:
                    raise SiteError(f"{self.state_file}: zones.{name}.mapped_at must be an ISO 8601 date, "
                                    f"got {mapped_at!r}") from None
            state.remap_suggested = bool(raw.get("remap_suggested", False))
            state.remap_reason = str(raw.get("remap_reason", ""))
            state.last_mission = dict(raw.get("last_mission") or {})

    def save_state(self):
        """Write the state file atomically (a crash never leaves half a file)."""
        data = {"site": self.name, "zones": {}}
        for z in self.zones:
            data["zones"][z.name] = {
                "mapped_at": z.state.mapped_at.isoformat() if z.state.mapped_at else None,
                "remap_suggested": z.state.remap_suggested,
                "remap_reason": z.state.remap_reason,
                "last_mission": z.state.last_mission,
            }
        fd, tmp = tempfile.mkstemp(dir=self.site_dir, prefix=".site_state.", suffix=".yaml")
        with os.fdopen(fd, "w") as f:
            yaml.safe_dump(data, f, sort_keys=False)
        os.replace(tmp, self.state_file)

    def mark_mapped(self, name, when):
        """Record a finished recognition of zone `name` at `when` (aware datetime) and clear its remap flag."""
        zone = self.zone(name)
        zone.state.mapped_at = when
        zone.state.remap_suggested = False
        zone.state.remap_reason = ""
        self.save_state()

    def summary(self):
        """The site as plain data, for the `mission_manager/site` topic (Reports -> Maps information)."""
        return {
            "site": self.name,
            "zones": [{
                "name": z.name, "qr_payload": z.qr_payload, "mapped": z.mapped,
                "mapped_at": z.mapped_at.isoformat() if z.mapped_at else None,
                "remap_suggested": z.state.remap_suggested, "remap_reason": z.state.remap_reason,
                "last_mission": z.state.last_mission, "rfid_nav": dict(z.rfid_nav),
                "tune_thresholds": z.tune_thresholds, "filter": z.filter.kind,
            } for z in self.zones],
        }


def _rfid_nav(raw, where):
    """A zone's optional `rfid_nav` mapping, checked by rfid_driven_nav's own NavConfig (types, ranges, hysteresis)
    so that a site is refused at load rather than a zone failing in mid-mission."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise SiteError(f"{where}: key 'rfid_nav' must be a mapping of rfid_driven_nav parameters "
                        f"({', '.join(ZONE_RFID_NAV_KEYS)}), got {raw!r}")
    unknown = sorted(str(k) for k in set(raw) - set(ZONE_RFID_NAV_KEYS))
    if unknown:
        raise SiteError(f"{where}: rfid_nav: unknown key {unknown[0]!r}; "
                        f"expected some of {', '.join(ZONE_RFID_NAV_KEYS)}")
    if ("th_twist" in raw) != ("th_journey" in raw):
        raise SiteError(f"{where}: rfid_nav: give th_twist and th_journey together (a pair of Algorithm 2)")
    try:
        checked = NavConfig().replace(**raw)
    except ConfigError as exc:
        raise SiteError(f"{where}: rfid_nav: {exc}") from None
    return {key: getattr(checked, key) for key in raw}


def _zone_filter(raw, site_dir, where):
    """A zone's optional `products` / `expected` (the rule: inventory_assessment.zone_result)."""
    try:
        return parse_zone_filter(raw, site_dir, where)
    except ZoneFilterError as err:
        raise SiteError(str(err)) from None


def _tune_thresholds(raw, where):
    """A zone's optional `tune_thresholds` flag; a zone either tunes its pair or fixes it in `rfid_nav`."""
    value = raw.get("tune_thresholds", False)
    if not isinstance(value, bool):
        raise SiteError(f"{where}: key 'tune_thresholds' must be true or false, got {value!r}")
    fixed = raw.get("rfid_nav")
    if value and isinstance(fixed, dict) and "th_twist" in fixed:
        raise SiteError(f"{where}: 'tune_thresholds: true' chooses th_twist and th_journey per mission; remove them "
                        "from 'rfid_nav' (or set tune_thresholds false to keep the fixed pair)")
    return value


def _pose_list(pose):
    return [round(pose.x, 4), round(pose.y, 4), round(pose.yaw, 4)]


def save_zone_poses(zone, start, end, when):
    """Write `zones/<zone>/poses.yaml` atomically (what a recognition recorded, in the frame of the map it saved) and
    take the poses for the zone. `when`: aware datetime."""
    data = {"zone": zone.name, "frame_id": "map", "map": "map.yaml", "recorded_at": when.isoformat(),
            "start": _pose_list(start), "end": _pose_list(end)}
    os.makedirs(zone.directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=zone.directory, prefix=".poses.", suffix=".yaml")
    with os.fdopen(fd, "w") as f:
        f.write("# Written by mission_manager's recognition: robot poses in the frame of map.yaml beside it\n")
        yaml.safe_dump(data, f, sort_keys=False, default_flow_style=None)
    os.replace(tmp, zone.poses_file)
    zone.start, zone.end = start, end


def load_zone_poses(path, zone_name):
    """(start, end) of a zone's poses.yaml; SiteError naming the file and key otherwise."""
    data = _read_yaml(path, "zone poses file")
    if not isinstance(data, dict):
        raise SiteError(f"{path}: expected a mapping with zone, frame_id, start, end; re-run the recognition of "
                        f"{zone_name}")
    if data.get("zone") != zone_name:
        raise SiteError(f"{path}: key 'zone' is {data.get('zone')!r}, but the file is in zone {zone_name!r}'s folder; "
                        "a zone folder copied from another zone? re-run the recognition")
    frame = data.get("frame_id", "map")
    if frame != "map":
        raise SiteError(f"{path}: key 'frame_id' must be 'map' (the frame of the zone's map.yaml), got {frame!r}")
    return _pose(data.get("start"), path, "start"), _pose(data.get("end"), path, "end")


def _map_image(map_yaml):
    """(metadata, its `image:`) of a map_server YAML; raises OSError or yaml.YAMLError when it cannot be read, and
    gives image None when the key is missing or not a non-empty string."""
    with open(map_yaml) as f:
        meta = yaml.safe_load(f)
    image = meta.get("image") if isinstance(meta, dict) else None
    return meta, (image if isinstance(image, str) and image else None)


def map_file_error(map_yaml, zone_name):
    """Why a zone's map_server YAML cannot be served (missing, unreadable, or its image missing), or ''.

    map_server resolves a relative `image:` against the YAML's folder; the real map_saver writes the path it was given,
    absolute, so a site folder moved or copied to another robot keeps pointing at the old place."""
    if not os.path.isfile(map_yaml):
        return f"{map_yaml}: no map; run the recognition of {zone_name}"
    try:
        _meta, image = _map_image(map_yaml)
    except (OSError, yaml.YAMLError) as err:
        return f"{map_yaml}: not a readable map_server YAML file ({err}); re-run the recognition of {zone_name}"
    if image is None:
        return f"{map_yaml}: key 'image' must name the map's image file; re-run the recognition of {zone_name}"
    folder = os.path.dirname(os.path.abspath(map_yaml))
    path = image if os.path.isabs(image) else os.path.join(folder, image)
    if os.path.isfile(path):
        return ""
    hint = ""
    beside = os.path.join(folder, os.path.basename(image))
    if os.path.isabs(image) and os.path.isfile(beside):
        hint = (f" (an absolute path written by map_saver where the site was recognised; the site folder has moved: "
                f"set 'image: {os.path.basename(image)}', the file beside it)")
    return f"{map_yaml}: its image '{image}' does not exist{hint}; or re-run the recognition of {zone_name}"


def relative_map_image(map_yaml):
    """Rewrite a saved map's `image:` to a path relative to its YAML's folder (map_saver writes the absolute path it
    was given), so that the site folder can be moved or copied to another robot. Returns '' or why it could not."""
    try:
        meta, image = _map_image(map_yaml)
    except (OSError, yaml.YAMLError) as err:
        return f"{map_yaml}: cannot be read ({err})"
    if image is None:
        return f"{map_yaml}: key 'image' is missing"
    folder = os.path.dirname(os.path.abspath(map_yaml))
    if not os.path.isabs(image):
        return "" if os.path.isfile(os.path.join(folder, image)) else f"{map_yaml}: image '{image}' not found"
    if not os.path.isfile(image):
        return f"{map_yaml}: image '{image}' not found"
    meta["image"] = os.path.relpath(image, folder)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".map.", suffix=".yaml")
    with os.fdopen(fd, "w") as f:
        yaml.safe_dump(meta, f, sort_keys=False, default_flow_style=None)
    os.replace(tmp, map_yaml)
    return ""


def load_waypoints(path):
    """Waypoints of a zone as a list of Pose2D (format: docs/ARCHITECTURE.md "File formats")."""
    data = _read_yaml(path, "waypoints file")
    if not isinstance(data, dict) or not isinstance(data.get("waypoints"), list):
        raise SiteError(f"{path}: key 'waypoints' must be a list of {{x, y, yaw}}; re-run the recognition")
    frame = data.get("frame_id", "map")
    if frame != "map":
        raise SiteError(f"{path}: key 'frame_id' must be 'map', got {frame!r}")
    out = []
    for i, wp in enumerate(data["waypoints"]):
        if not isinstance(wp, dict):
            raise SiteError(f"{path}: waypoints[{i}] must be a mapping {{x, y, yaw}}, got {wp!r}")
        try:
            pose = Pose2D(float(wp["x"]), float(wp["y"]), float(wp.get("yaw", 0.0)))
        except KeyError as err:
            raise SiteError(f"{path}: waypoints[{i}] lacks key {err}; expected {{x, y, yaw}} [m, m, rad]") from None
        except (TypeError, ValueError):
            raise SiteError(f"{path}: waypoints[{i}] must hold numbers x, y, yaw, got {wp!r}") from None
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.yaw)):
            raise SiteError(f"{path}: waypoints[{i}] must hold finite numbers, got {wp!r}")
        out.append(pose)
    return out
