"""goal_profiler fed by a scripted tf pose: records and saves waypoints; no motion writes nothing."""
import math

import pytest

from tests.harness.plugin import wait_for

PROFILER = ["rosrun", "goal_profiler", "goal_profiler", "_sample_rate_hz:=20.0", "_dwell_time_s:=1.0",
            "_min_distance_m:=0.5", "_tf_warn_after_s:=0.5"]


def _services(ros_client, profiler):
    from advanrobot_msgs.srv import EditWaypoint, SetRecording

    for name in ("/goal_profiler/recording", "/goal_profiler/edit"):
        try:
            ros_client.wait_for_service(name, timeout=30)
        except ros_client.ROSException as exc:
            raise AssertionError(f"{name} did not come up:\n{profiler.log_tail()}") from exc
    return (ros_client.ServiceProxy("/goal_profiler/recording", SetRecording),
            ros_client.ServiceProxy("/goal_profiler/edit", EditWaypoint))


def test_records_a_driven_route_and_writes_waypoints_yaml(ros_client, spawn, tmp_path):
    from geometry_msgs.msg import PoseStamped
    from visualization_msgs.msg import Marker

    from advanrobot_msgs.srv import EditWaypointRequest
    from goal_profiler import waypoints_file
    from tests.integration.waypoints.conftest import PathWatcher, ScriptedPose, l_route

    profiler = spawn(PROFILER, name="goal_profiler")
    recording, edit = _services(ros_client, profiler)
    watcher = PathWatcher(ros_client)
    pose = ScriptedPose(l_route(speed_mps=2.0)).start()
    try:
        assert recording(start=True, zone="zone_1").success
        wait_for(lambda: watcher.path is not None and len(watcher.path.poses) == 1, 20, what="the start waypoint")
        pose.go()
        wait_for(lambda: watcher.path.poses and watcher.path.poses[-1].pose.position.y > 2.9, 30,
                 what="waypoints along the second leg")
        # operator adds a point 1 m beside the start, by pose
        extra = PoseStamped()
        extra.header.frame_id = "map"
        extra.pose.position.y = -1.0
        extra.pose.orientation.w = 1.0
        added = edit(operation=EditWaypointRequest.ADD, index=1, pose=extra)
        assert added.success, added.message
        # ... appends the robot's own pose (empty frame), then drops that one again
        here = edit(operation=EditWaypointRequest.ADD, index=-1, pose=PoseStamped())
        assert here.success and here.count == added.count + 1, here.message
        wait_for(lambda: len(watcher.path.poses) == here.count, 10, what="the path with the appended pose")
        last = watcher.path.poses[-1].pose.position
        assert math.dist((last.x, last.y), (4.0, 3.0)) < 0.2
        dropped = edit(operation=EditWaypointRequest.DROP, index=here.count - 1)
        assert dropped.success and dropped.count == added.count, dropped.message
        refused = edit(operation=EditWaypointRequest.DROP, index=99)
        assert not refused.success and "out of range" in refused.message
        out = tmp_path / "site" / "zones" / "zone_1" / "waypoints.yaml"
        stopped = recording(start=False, output_file=str(out))
        assert stopped.success, stopped.message
    finally:
        pose.stop()
    assert stopped.distance == pytest.approx(7.0, abs=0.3)
    saved = waypoints_file.load(str(out))
    assert saved.zone == "zone_1" and saved.frame_id == "map" and saved.recorded_at.endswith("Z")
    assert len(saved.waypoints) == stopped.waypoints >= 4
    xy = [(x, y) for x, y, _ in saved.waypoints]
    assert math.dist(xy[0], (0, 0)) < 0.15 and math.dist(xy[1], (0, -1)) < 1e-3
    assert math.dist(xy[-1], (4, 3)) < 0.15
    assert min(math.dist(p, (4, 0)) for p in xy) < 0.15, "the corner must be kept"
    assert any(abs(yaw - math.pi / 2) < 0.05 for _, _, yaw in saved.waypoints), "heading along the second leg kept"
    wait_for(lambda: len(watcher.path.poses) == stopped.waypoints, 10, what="published path of the saved list")
    strips = [m for m in watcher.markers.markers if m.type == Marker.LINE_STRIP]
    assert strips and len(strips[0].points) == stopped.waypoints
    watcher.close()


def test_missing_tf_is_waited_for_and_no_motion_writes_nothing(ros_client, spawn, tmp_path):
    from tests.integration.waypoints.conftest import PathWatcher, ScriptedPose

    profiler = spawn(PROFILER, name="goal_profiler")
    recording, _edit = _services(ros_client, profiler)
    watcher = PathWatcher(ros_client)
    out = tmp_path / "waypoints.yaml"
    assert recording(start=True, zone="zone_1").success
    wait_for(lambda: "no tf map→base_footprint" in profiler.log_tail(), 20, what="the missing-tf warning")
    assert profiler.running()
    pose = ScriptedPose(lambda t: (1.0, 2.0, 0.5)).start()
    try:
        wait_for(lambda: watcher.path is not None and len(watcher.path.poses) == 1, 20, what="the first sample")
        stopped = recording(start=False, output_file=str(out))
    finally:
        pose.stop()
    assert not stopped.success
    assert stopped.message.startswith("no motion recorded: nothing written")
    assert not out.exists() and not list(tmp_path.iterdir())
    assert profiler.running()
    watcher.close()
