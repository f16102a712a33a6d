"""Unit tests of the service logic (stop, save, no motion, edits) and the waypoints.yaml round trip."""
import math
import os

import pytest
import yaml

from goal_profiler import waypoints_file
from goal_profiler.recorder import ProfilerConfig
from goal_profiler.session import ProfilerSession

STAMP = "2026-12-13T20:00:00Z"


def drive_line(session, length_m=3.0, t0=0.0):
    for i in range(int(length_m / 0.05) + 1):
        session.sample(t0 + 0.1 * i, 0.05 * i, 0.0, 0.0)


def test_round_trip_keeps_zone_frame_time_order_and_heading(tmp_path):
    data = waypoints_file.WaypointsFile(zone="zone_1", frame_id="map", recorded_at=STAMP,
                                        waypoints=((1.0, 2.0, 0.0), (3.25, -1.5, math.pi / 2), (0.0, 0.0, -3.1)))
    path = tmp_path / "deep" / "zones" / "zone_1" / "waypoints.yaml"
    waypoints_file.save(str(path), data)
    loaded = waypoints_file.load(str(path))
    assert (loaded.zone, loaded.frame_id, loaded.recorded_at) == ("zone_1", "map", STAMP)
    assert [pytest.approx(w, abs=1e-4) for w in data.waypoints] == list(loaded.waypoints)
    doc = yaml.safe_load(path.read_text())
    assert list(doc) == ["zone", "frame_id", "recorded_at", "waypoints"]
    assert doc["waypoints"][0] == {"x": 1.0, "y": 2.0, "yaw": 0.0}
    assert [p.name for p in path.parent.iterdir()] == ["waypoints.yaml"]  # no temporary left behind


def test_load_says_what_is_wrong(tmp_path):
    bad = tmp_path / "w.yaml"
    bad.write_text("zone: z\nframe_id: map\nwaypoints:\n  - {x: 1.0, y: .nan, yaw: 0}\n")
    with pytest.raises(waypoints_file.WaypointsFileError, match="waypoint 0 field 'y'"):
        waypoints_file.load(str(bad))
    bad.write_text("zone: z\n")
    with pytest.raises(waypoints_file.WaypointsFileError, match="missing key"):
        waypoints_file.load(str(bad))
    with pytest.raises(waypoints_file.WaypointsFileError, match="cannot read"):
        waypoints_file.load(str(tmp_path / "absent.yaml"))


def test_stop_saves_the_recording(tmp_path):
    s = ProfilerSession(ProfilerConfig())
    assert s.start("zone_2").success
    drive_line(s)
    out = tmp_path / "zone_2" / "waypoints.yaml"
    outcome = s.stop(str(out), STAMP)
    assert outcome.success, outcome.message
    assert outcome.distance_m == pytest.approx(3.0) and outcome.waypoints >= 2
    loaded = waypoints_file.load(str(out))
    assert loaded.zone == "zone_2" and len(loaded.waypoints) == outcome.waypoints
    assert loaded.waypoints[0][:2] == (0.0, 0.0) and loaded.waypoints[-1][0] == pytest.approx(3.0)
    assert not s.sample(100.0, 9.0, 9.0, 0.0)  # stopped: samples are ignored


def test_no_motion_writes_nothing(tmp_path):
    s = ProfilerSession(ProfilerConfig())
    s.start("zone_1")
    for i in range(50):
        s.sample(0.2 * i, 1.0, 1.0, 0.0)
    out = tmp_path / "waypoints.yaml"
    outcome = s.stop(str(out), STAMP)
    assert not outcome.success and outcome.message.startswith("no motion recorded: nothing written")
    assert not out.exists()


def test_no_pose_at_all_names_the_missing_transform(tmp_path):
    s = ProfilerSession(ProfilerConfig())
    s.start("zone_1")
    outcome = s.stop(str(tmp_path / "w.yaml"), STAMP)
    assert not outcome.success and "map→base_footprint" in outcome.message
    assert not (tmp_path / "w.yaml").exists()


def test_a_failed_save_keeps_the_recording_for_a_second_stop(tmp_path):
    s = ProfilerSession(ProfilerConfig())
    s.start("zone_1")
    drive_line(s)
    blocker = tmp_path / "file"
    blocker.write_text("")
    outcome = s.stop(str(blocker / "waypoints.yaml"), STAMP)  # a folder that is a file
    assert not outcome.success and "recording is kept" in outcome.message
    outcome = s.stop("", STAMP)
    assert not outcome.success and "no output file" in outcome.message
    good = tmp_path / "ok.yaml"
    outcome = s.stop(str(good), STAMP)
    assert outcome.success and good.exists()


def test_default_output_file_takes_the_zone(tmp_path):
    s = ProfilerSession(ProfilerConfig(waypoints_file=str(tmp_path / "{zone}" / "waypoints.yaml")))
    s.start("zone_7")
    drive_line(s)
    assert s.stop("", STAMP).success
    assert os.path.exists(tmp_path / "zone_7" / "waypoints.yaml")


def test_edits_before_start_are_refused_and_after_stop_need_a_second_save(tmp_path):
    s = ProfilerSession(ProfilerConfig())
    assert "start a recording first" in s.add(-1, 0, 0, 0).message
    s.start("z")
    drive_line(s)
    out = tmp_path / "w.yaml"
    first = s.stop(str(out), STAMP)
    edit = s.drop(0)
    assert edit.success and "call stop again" in edit.message
    assert s.stop(str(out), STAMP).waypoints == first.waypoints - 1
    assert len(waypoints_file.load(str(out)).waypoints) == first.waypoints - 1
