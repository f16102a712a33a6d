"""Mission and recognition logic against fake ports (no ROS)."""
import datetime
import math
import os
import shutil

import pytest
import yaml

from mission_manager.mission import (
    PREEMPTED,
    SUCCEEDED,
    DispatchOutcome,
    MissionError,
    MissionRunner,
    MissionSettings,
    RecognitionRunner,
    plan_mission,
)
from mission_manager.mock import write_map
from mission_manager.qr import Detection, DetectStatus
from mission_manager.site import Pose2D, Site

WHEN = datetime.datetime(2026, 12, 13, 20, 0, tzinfo=datetime.timezone.utc)


class FakePorts:
    def __init__(self, skipped=0, cancel_in_zone=None, fail_map=False):
        self.calls, self.feedback = [], []
        self.t = 0.0
        self.size = 0
        self.skipped = skipped
        self.cancel_in_zone = cancel_in_zone
        self.fail_map = fail_map
        self.preempt = False
        self.scan_disagreement = None
        self.nav_params = {"th_twist": 1.0, "th_journey": 0.0, "twist_amplitude_rad": 0.35}   # rfid_driven_nav's
        self.refuse_nav = False

    def now(self):
        return self.t

    def wall_time(self):
        return WHEN

    def distance(self):
        return self.t * 0.5

    def preempt_requested(self):
        return self.preempt

    def sleep(self, s):
        self.t += s
        return True

    def publish_feedback(self, **kw):
        self.feedback.append(kw)

    def change_map(self, f):
        self.calls.append(("change_map", f.split("/")[-2]))
        return (not self.fail_map), "no such map" if self.fail_map else ""

    def set_initial_pose(self, pose):
        self.calls.append(("initialpose", pose.x))

    def rfid_control(self, active, reset):
        self.calls.append(("rfid", active, reset))
        return True, ""

    def rfid_configure(self, values):
        self.calls.append(("configure", dict(values)))
        if self.refuse_nav:
            return False, "values refused", {}
        previous = {k: self.nav_params[k] for k in values}
        self.nav_params = {**self.nav_params, **values}
        return True, "", previous

    def start_items(self):
        self.size = 0

    def start_layout_check(self, zone):
        self.calls.append(("layout", zone.name))

    def finish_layout_check(self):
        return self.scan_disagreement

    def items_seen(self):
        return self.size

    def start_zone_items(self, collect):
        self.collecting = collect
        self.zone_set = set()

    def zone_items(self):
        return frozenset(self.zone_set)

    def dispatch(self, zone, waypoints, on_feedback):
        self.calls.append(("dispatch", zone, len(waypoints)))
        for i, _ in enumerate(waypoints):
            self.t += 1.0
            self.size += 2
            self.zone_set.update({f"{zone}-{i}-a", f"{zone}-{i}-b"})
            on_feedback(i + 1, 0, 0)
            if zone == self.cancel_in_zone:
                self.preempt = True
                return DispatchOutcome(PREEMPTED, total=len(waypoints), reached=i + 1)
        n = len(waypoints)
        return DispatchOutcome(SUCCEEDED, total=n, reached=n - self.skipped, skipped=self.skipped)

    def drive_to(self, pose, timeout_s):
        self.calls.append(("move_base", pose.x))
        self.t += 2.0
        return (PREEMPTED if self.preempt else SUCCEEDED), ""


def test_plan_crosses_unselected_zones_and_stops_after_the_last_selected(site_dir):
    site = Site.load(str(site_dir))
    plan = plan_mission(site, "zone_1", ["zone_2"])
    assert [(z.name, s) for z, s in plan] == [("zone_1", False), ("zone_2", True)]


@pytest.mark.parametrize(("start", "zones", "expected"), [
    ("zone_2", ["zone_1"], "comes before the start zone"),
    ("zone_1", [], "no zone selected"),
    ("zone_1", ["kitchen"], "not a zone of site"),
    ("nowhere", ["zone_1"], "start zone"),
])
def test_plan_refusals(site_dir, start, zones, expected):
    with pytest.raises(MissionError, match=expected):
        plan_mission(Site.load(str(site_dir)), start, zones)


def test_plan_refuses_unmapped_zones(site_dir):
    (site_dir / "zones" / "zone_2" / "map.yaml").unlink()
    with pytest.raises(MissionError, match=r"\['zone_2'\] have no map"):
        plan_mission(Site.load(str(site_dir)), "zone_1", ["zone_3"])


def test_mission_dispatches_selected_and_crosses_the_others(site_dir):
    site = Site.load(str(site_dir))
    ports = FakePorts()
    outcome = MissionRunner(site, MissionSettings(settle_s=0.5), ports).run("zone_1", ["zone_1", "zone_3"])
    assert outcome.status == SUCCEEDED
    assert ports.collecting is True   # every zone's raw items are kept (zone_result)
    assert ports.calls == [
        ("change_map", "zone_1"), ("initialpose", 0.0), ("rfid", True, True), ("layout", "zone_1"),
        ("dispatch", "zone_1", 3),
        ("move_base", 4.0),
        ("change_map", "zone_2"), ("initialpose", 4.0), ("rfid", False, False), ("move_base", 8.0),
        ("change_map", "zone_3"), ("initialpose", 8.0), ("rfid", True, True), ("layout", "zone_3"),
        ("dispatch", "zone_3", 3),
        ("move_base", 12.0),
        ("rfid", False, False),
    ]
    assert [(s.zone, s.selected, s.status, s.items) for s in outcome.zones] == [
        ("zone_1", True, "SUCCEEDED", 6), ("zone_2", False, "SUCCEEDED", 0), ("zone_3", True, "SUCCEEDED", 6)]
    # this site has no product filter or expected list: the zones' raw items, said so
    assert [(s.filter, s.items_raw, s.items_own, s.expected) for s in outcome.zones] == [
        ("none", 6, 0, -1), ("none", 0, 0, -1), ("none", 6, 0, -1)]
    assert outcome.items == 12
    stages = [f["stage"] for f in ports.feedback]
    assert stages[:4] == ["SWITCH_MAP", "LOCALISE", "DISPATCH", "DISPATCH"] and stages[-1] == "DONE"
    assert max(f["items"] for f in ports.feedback) == 12
    assert outcome.duration == ports.t


def test_cancel_stops_cleanly_and_disables_the_control(site_dir):
    site = Site.load(str(site_dir))
    ports = FakePorts(cancel_in_zone="zone_1")
    outcome = MissionRunner(site, MissionSettings(), ports).run("zone_1", ["zone_1", "zone_3"])
    assert outcome.status == PREEMPTED
    assert [(s.zone, s.status) for s in outcome.zones] == [("zone_1", "CANCELLED"), ("zone_2", "SKIPPED"),
                                                           ("zone_3", "SKIPPED")]
    assert ports.calls[-1] == ("rfid", False, False)
    assert not any(c[0] == "change_map" and c[1] == "zone_2" for c in ports.calls)


def test_failed_map_switch_aborts_with_the_reason(site_dir):
    outcome = MissionRunner(Site.load(str(site_dir)), MissionSettings(), FakePorts(fail_map=True)).run(
        "zone_1", ["zone_1"])
    assert outcome.status == "ABORTED" and "no such map" in outcome.message


def test_many_skipped_waypoints_suggest_remapping(site_dir):
    site = Site.load(str(site_dir))
    MissionRunner(site, MissionSettings(remap_skip_fraction=0.3), FakePorts(skipped=1)).run("zone_1", ["zone_1"])
    state = Site.load(str(site_dir)).zone("zone_1").state
    assert state.remap_suggested and "1 of 3 waypoints skipped" in state.remap_reason
    assert state.last_mission["skipped"] == 1
    MissionRunner(site, MissionSettings(remap_skip_fraction=0.5), FakePorts(skipped=1)).run("zone_2", ["zone_2"])
    assert not Site.load(str(site_dir)).zone("zone_2").state.remap_suggested


def test_laser_disagreeing_with_the_map_suggests_remapping(site_dir):
    site = Site.load(str(site_dir))
    ports = FakePorts()
    ports.scan_disagreement = 0.4
    MissionRunner(site, MissionSettings(remap_scan_fraction=0.25), ports).run("zone_1", ["zone_1"])
    state = Site.load(str(site_dir)).zone("zone_1").state
    assert state.remap_suggested and "40% of the laser returns fall where the map is free" in state.remap_reason
    assert state.last_mission["scan_disagreement"] == 0.4
    ports.scan_disagreement = 0.1
    MissionRunner(site, MissionSettings(remap_scan_fraction=0.25), ports).run("zone_2", ["zone_2"])
    assert not Site.load(str(site_dir)).zone("zone_2").state.remap_suggested


#: robot poses from tf during a recognition, in gmapping's map frame: it starts where the odometry started, so the zone
#: start is near its origin, whatever site.yaml says (the fixture's site.yaml puts zone_1 at (0, 0) .. (4, 0))
MAP_START, MAP_END = Pose2D(0.0, 0.0, 0.0), Pose2D(3.8, -0.6, 2.9)


class FakeRecognitionPorts(FakePorts):
    def __init__(self, site, closing_after, save_ok=True, poses=(MAP_START, MAP_END)):
        super().__init__()
        self.site, self.closing_after, self.save_ok = site, closing_after, save_ok
        self.polls = 0
        self.poses = list(poses)

    def robot_pose(self):
        self.calls.append(("pose",))
        pose = self.poses.pop(0) if self.poses else None
        return pose, "" if pose is not None else "no tf map -> base_footprint"

    def start_recording(self, zone):
        self.calls.append(("start", zone))
        return True, ""

    def detect(self):
        self.polls += 1
        if self.polls >= self.closing_after:
            return Detection(DetectStatus.OK, "", zone=self.site.zone("zone_2"))
        return Detection(DetectStatus.OK, "", zone=self.site.zone("zone_1")) if self.polls == 1 else \
            Detection(DetectStatus.NO_CODE, "")

    def save_map(self, basename):
        self.calls.append(("save_map", basename.split("/")[-2]))
        if self.save_ok:   # as map_saver -f <absolute basename>: `image:` is that absolute path
            write_map(basename)
            with open(basename + ".yaml") as f:
                meta = yaml.safe_load(f)
            meta["image"] = basename + ".pgm"
            with open(basename + ".yaml", "w") as f:
                yaml.safe_dump(meta, f)
        return self.save_ok, "" if self.save_ok else "no /map"

    def stop_recording(self, path):
        self.calls.append(("stop", path.split("/")[-2]))
        return True, "", 7, 3.0


def test_recognition_ends_at_the_next_zone_code_and_marks_the_zone(unmapped_site_dir):
    site = Site.load(str(unmapped_site_dir))
    ports = FakeRecognitionPorts(site, closing_after=4)
    outcome = RecognitionRunner(site, ports, poll_s=0.5).run("zone_1")
    assert outcome.success and outcome.status == SUCCEEDED, outcome.message
    assert ports.polls == 4  # its own code (poll 1) does not end it
    assert ports.calls == [("pose",), ("start", "zone_1"), ("pose",), ("save_map", "zone_1"), ("stop", "zone_1")]
    assert outcome.waypoints == 7 and "reached the code of the next zone zone_2" in outcome.message
    assert Site.load(str(unmapped_site_dir)).zone("zone_1").state.mapped_at == WHEN


def test_recognition_records_the_zone_poses_in_its_map_frame_over_site_yaml(unmapped_site_dir):
    site = Site.load(str(unmapped_site_dir))
    assert site.zone("zone_1").start == Pose2D(0.0, 0.0, 0.0) and site.zone("zone_1").end == Pose2D(4.0, 0.0, 0.0)
    start, end = Pose2D(0.0, 0.0, 0.0), Pose2D(3.8, -0.6, 2.9)
    outcome = RecognitionRunner(site, FakeRecognitionPorts(site, closing_after=3, poses=(start, end))).run("zone_1")
    assert outcome.success, outcome.message
    saved = yaml.safe_load((unmapped_site_dir / "zones" / "zone_1" / "poses.yaml").read_text())
    assert saved["zone"] == "zone_1" and saved["frame_id"] == "map" and saved["map"] == "map.yaml"
    assert saved["start"] == [0.0, 0.0, 0.0] and saved["end"] == [3.8, -0.6, 2.9]
    (unmapped_site_dir / "zones" / "zone_1" / "waypoints.yaml").write_text(yaml.safe_dump(   # the profiler's
        {"zone": "zone_1", "frame_id": "map", "waypoints": [{"x": 1.0, "y": 0.0, "yaw": 0.0}]}))
    again = Site.load(str(unmapped_site_dir)).zone("zone_1")
    assert (again.start, again.end) == (start, end) and again.mapped
    # the mission uses them through that zone's map: /initialpose at its start, move_base to its end
    ports = FakePorts()
    outcome = MissionRunner(Site.load(str(unmapped_site_dir)), MissionSettings(), ports).run("zone_1", ["zone_1"])
    assert outcome.status == SUCCEEDED, outcome.message
    assert ("initialpose", 0.0) in ports.calls and ("move_base", 3.8) in ports.calls


def test_recognition_writes_a_relative_image_so_the_site_folder_can_move(unmapped_site_dir, tmp_path):
    site = Site.load(str(unmapped_site_dir))
    assert RecognitionRunner(site, FakeRecognitionPorts(site, closing_after=3)).run("zone_1").success
    meta = yaml.safe_load((unmapped_site_dir / "zones" / "zone_1" / "map.yaml").read_text())
    assert meta["image"] == "map.pgm" and meta["resolution"] == 0.05
    moved = tmp_path / "another_robot" / "site"
    shutil.copytree(unmapped_site_dir, moved)
    shutil.rmtree(unmapped_site_dir / "zones")
    assert Site.load(str(moved)).zone("zone_1").map_error() == ""


def test_a_moved_site_whose_map_names_an_absolute_image_is_refused_clearly(site_dir, tmp_path):
    map_yaml = site_dir / "zones" / "zone_1" / "map.yaml"
    meta = yaml.safe_load(map_yaml.read_text())
    meta["image"] = "/home/robot/old_site/zones/zone_1/map.pgm"   # as map_saver wrote it on the first robot
    map_yaml.write_text(yaml.safe_dump(meta))
    why = Site.load(str(site_dir)).zone("zone_1").map_error()
    assert "image '/home/robot/old_site/zones/zone_1/map.pgm' does not exist" in why
    assert "set 'image: map.pgm'" in why
    with pytest.raises(MissionError, match="zone zone_1: .*does not exist"):
        plan_mission(Site.load(str(site_dir)), "zone_1", ["zone_1"])


def test_recognition_without_a_pose_at_the_start_records_nothing(unmapped_site_dir):
    site = Site.load(str(unmapped_site_dir))
    ports = FakeRecognitionPorts(site, closing_after=3, poses=())
    outcome = RecognitionRunner(site, ports).run("zone_1")
    assert outcome.status == "ABORTED" and not outcome.success
    assert "no robot pose at the zone start: no tf map -> base_footprint" in outcome.message
    assert ports.calls == [("pose",)]


def test_recognition_without_a_pose_at_the_end_is_not_mapped(unmapped_site_dir):
    site = Site.load(str(unmapped_site_dir))
    outcome = RecognitionRunner(site, FakeRecognitionPorts(site, closing_after=3, poses=(MAP_START,))).run("zone_1")
    assert not outcome.success and "no robot pose at the zone end" in outcome.message
    assert not (unmapped_site_dir / "zones" / "zone_1" / "poses.yaml").exists()


def test_recognition_preempted_still_saves(unmapped_site_dir):
    site = Site.load(str(unmapped_site_dir))
    ports = FakeRecognitionPorts(site, closing_after=99)
    ports.preempt = True
    outcome = RecognitionRunner(site, ports).run("zone_1")
    assert outcome.status == PREEMPTED and outcome.success
    assert "finished by the operator" in outcome.message


def test_recognition_reports_a_failed_map_save(unmapped_site_dir):
    site = Site.load(str(unmapped_site_dir))
    outcome = RecognitionRunner(site, FakeRecognitionPorts(site, closing_after=2, save_ok=False)).run("zone_1")
    assert not outcome.success and outcome.status == "ABORTED" and "map not saved: no /map" in outcome.message
    assert Site.load(str(unmapped_site_dir)).zone("zone_1").state.mapped_at is None


def _set_zone_nav(site_dir, settings):
    import yaml

    path = site_dir / "site.yaml"
    data = yaml.safe_load(path.read_text())
    for zone in data["zones"]:
        if zone["name"] in settings:
            zone["rfid_nav"] = settings[zone["name"]]
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def test_zone_rfid_nav_settings_apply_in_their_zone_and_are_restored(site_dir):
    # §5.2.3: the best pair depends on the place; zone 1 is dense (thorough pair), zone 3 sparse (coarse pair)
    _set_zone_nav(site_dir, {"zone_1": {"th_twist": 2, "th_journey": 1}, "zone_3": {"th_twist": 16, "th_journey": 8,
                                                                                    "twist_amplitude_rad": 0.7}})
    site = Site.load(str(site_dir))
    assert site.zone("zone_1").rfid_nav == {"th_twist": 2.0, "th_journey": 1.0} and site.zone("zone_2").rfid_nav == {}
    ports = FakePorts()
    outcome = MissionRunner(site, MissionSettings(), ports).run("zone_1", ["zone_1", "zone_3"])
    assert outcome.status == SUCCEEDED
    configured = [(i, c[1]) for i, c in enumerate(ports.calls) if c[0] == "configure"]
    activations = [i for i, c in enumerate(ports.calls) if c == ("rfid", True, True)]
    # each inventoried zone gets its settings before the control is activated there
    assert [c for _i, c in configured] == [{"th_twist": 2.0, "th_journey": 1.0},
                                           {"th_twist": 16.0, "th_journey": 8.0, "twist_amplitude_rad": 0.7},
                                           {"th_twist": 1.0, "th_journey": 0.0, "twist_amplitude_rad": 0.35}]
    assert configured[0][0] < activations[0] and configured[1][0] < activations[1]
    # and the mission leaves rfid_driven_nav as it found it
    assert ports.nav_params == {"th_twist": 1.0, "th_journey": 0.0, "twist_amplitude_rad": 0.35}


def test_a_zone_without_settings_gets_the_mission_start_values_back(site_dir):
    _set_zone_nav(site_dir, {"zone_1": {"th_twist": 4, "th_journey": 2}})
    ports = FakePorts()
    MissionRunner(Site.load(str(site_dir)), MissionSettings(), ports).run("zone_1", ["zone_1", "zone_3"])
    assert [c[1] for c in ports.calls if c[0] == "configure"] == [{"th_twist": 4.0, "th_journey": 2.0},
                                                                 {"th_twist": 1.0, "th_journey": 0.0}]
    assert ports.nav_params["th_twist"] == 1.0


def test_refused_zone_settings_fail_the_zone_with_the_reason(site_dir):
    _set_zone_nav(site_dir, {"zone_1": {"th_twist": 4, "th_journey": 2}})
    ports = FakePorts()
    ports.refuse_nav = True
    outcome = MissionRunner(Site.load(str(site_dir)), MissionSettings(), ports).run("zone_1", ["zone_1"])
    assert outcome.zones[0].status == "FAILED" and "refused zone zone_1's settings" in outcome.zones[0].message
    assert ("rfid", True, True) not in ports.calls


@pytest.mark.parametrize(("nav", "expected"), [   # checked by rfid_driven_nav's NavConfig, as the node checks them
    ({"th_twist": 1, "th_journey": 2}, "parameter 'th_journey': must be < th_twist"),
    ({"speed": 1}, "unknown key 'speed'"),
    ({"th_twist": 4}, "give th_twist and th_journey together"),
    ({"window_s": -1}, "parameter 'window_s': must be > 0"),
    ({"window_s": True}, "parameter 'window_s': must be a finite float"),
    ([1, 2], "must be a mapping"),
])
def test_bad_zone_rfid_nav_is_refused_naming_the_zone_and_key(site_dir, nav, expected):
    from mission_manager.site import SiteError

    _set_zone_nav(site_dir, {"zone_2": nav})
    with pytest.raises(SiteError, match=r"zones\[1\].*" + expected.replace("(", r"\(")):
        Site.load(str(site_dir))


class TaggedPorts(FakePorts):
    """FakePorts whose zone inventories read given EPC sets (one per mission)."""

    def __init__(self, reads):
        super().__init__()
        self.reads = reads

    def wall_time(self):
        return WHEN + datetime.timedelta(days=10)

    def zone_items(self):
        return frozenset(self.reads)


def _tune(site_dir, zones):
    import yaml

    path = site_dir / "site.yaml"
    data = yaml.safe_load(path.read_text())
    for zone in data["zones"]:
        if zone["name"] in zones:
            zone["tune_thresholds"] = True
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def test_tuned_zone_runs_the_pair_its_history_chooses_and_records_the_mission(site_dir):
    from mission_manager.tuning import TuningHistory

    _tune(site_dir, ["zone_1"])
    site = Site.load(str(site_dir))
    history = TuningHistory(site.zone("zone_1").directory)
    every = {f"E{i:03d}" for i in range(100)}
    for day in range(3):   # three clean missions at (1,0): the middle one is judged, clean
        history.append((1.0, 0.0), every, WHEN + datetime.timedelta(days=day))
    ports = TaggedPorts(every - {"E000"})
    outcome = MissionRunner(site, MissionSettings(), ports).run("zone_1", ["zone_1"])
    assert outcome.status == SUCCEEDED
    # nothing missed at all: two rungs coarser
    assert next(c[1] for c in ports.calls if c[0] == "configure") == {"th_twist": 4.0, "th_journey": 2.0}
    assert "thresholds (4,2): (1,0): missed 0.00%" in outcome.zones[0].message
    records = history.load(MissionSettings().tuner.ladder, 10)
    assert len(records) == 4 and records[-1].rung == 2 and records[-1].epcs == frozenset(every - {"E000"})
    assert ports.nav_params["th_twist"] == 1.0   # restored after the mission
    assert ports.collecting is True   # the zone's EPCs are collected only for a tuned zone
    last = site.zone("zone_1").state.last_mission
    assert last["pair"] == [4.0, 2.0] and "missed 0.00%" in last["tuning"]


def test_cancelled_tuned_zone_writes_no_record(site_dir):
    from mission_manager.tuning import TuningHistory

    _tune(site_dir, ["zone_1"])
    site = Site.load(str(site_dir))
    ports = TaggedPorts({"E1"})
    ports.cancel_in_zone = "zone_1"
    MissionRunner(site, MissionSettings(), ports).run("zone_1", ["zone_1"])
    assert TuningHistory(site.zone("zone_1").directory).load(MissionSettings().tuner.ladder, 10) == []


def test_unreadable_tuning_record_does_not_stop_the_inventory(site_dir):
    _tune(site_dir, ["zone_1"])
    site = Site.load(str(site_dir))
    tuning = site_dir / "zones" / "zone_1" / "tuning"
    tuning.mkdir()
    (tuning / "20261201T000000000000Z.json").write_text("{not json")
    ports = TaggedPorts({"E1"})
    outcome = MissionRunner(site, MissionSettings(), ports).run("zone_1", ["zone_1"])
    assert outcome.status == SUCCEEDED
    assert next(c[1] for c in ports.calls if c[0] == "configure") == {"th_twist": 1.0, "th_journey": 0.0}
    assert "tuning history not used" in outcome.zones[0].message and "unreadable" in outcome.zones[0].message


@pytest.mark.parametrize(("zone", "expected"), [
    ({"tune_thresholds": "yes"}, "'tune_thresholds' must be true or false"),
    ({"tune_thresholds": True, "rfid_nav": {"th_twist": 4, "th_journey": 2}}, "remove them from 'rfid_nav'"),
])
def test_bad_tune_thresholds_is_refused(site_dir, zone, expected):
    import yaml

    from mission_manager.site import SiteError

    path = site_dir / "site.yaml"
    data = yaml.safe_load(path.read_text())
    data["zones"][0].update(zone)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(SiteError, match=r"zones\[0\].*" + expected.replace("(", r"\(")):
        Site.load(str(site_dir))


class EpcPorts(FakePorts):
    """FakePorts whose zones read given EPC sets: zone -> EPCs read while in it."""

    def __init__(self, reads):
        super().__init__()
        self.reads, self._zone = reads, None

    def change_map(self, map_file):
        self._zone = os.path.basename(os.path.dirname(map_file))
        return super().change_map(map_file)

    def zone_items(self):
        return frozenset(self.reads.get(self._zone, ()))


def test_each_zone_s_result_follows_the_site_filter(site_dir):
    # issue 18: zone 1 lists its products and an expected list, zone 2 nothing; the rule is zone_result's
    import yaml

    from inventory_assessment.epc import decode_epc, sgtin96_hex

    a = [sgtin96_hex("8410000", "000001", s) for s in range(4)]
    b = [sgtin96_hex("9788400", "000051", s) for s in range(2)]
    (site_dir / "expected_1.csv").write_text("epc\n" + "\n".join(a) + "\n")
    path = site_dir / "site.yaml"
    data = yaml.safe_load(path.read_text())
    data["zones"][0].update(products=[decode_epc(a[0]).sku], expected="expected_1.csv")
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    ports = EpcPorts({"zone_1": a[:3] + b, "zone_2": b[:1] + a[:1]})
    outcome = MissionRunner(Site.load(str(site_dir)), MissionSettings(), ports).run("zone_1", ["zone_1", "zone_2"])
    z1, z2 = outcome.zones
    assert (z1.filter, z1.items_raw, z1.items_own, z1.items_other, z1.items) == ("products", 5, 3, 2, 3)
    assert (z1.expected, z1.found) == (4, 3) and z1.accuracy == pytest.approx(75.0)
    assert z1.epcs == tuple(sorted(a[:3] + b)) and '"products"' in z1.filter_spec
    # no filter: the raw count is reported as such, no own items, no accuracy
    assert (z2.filter, z2.items_raw, z2.items_own, z2.items, z2.expected) == ("none", 2, 0, 2, -1)
    assert math.isnan(z2.accuracy)
