"""Issue 5 end to end in the simulated demo_store (sim.launch with the navigation stand-ins).

A scripted operator drives a recognition run of zone_1 through /cmd_vel while goal_profiler records;
the operator adds a point the robot will pass anyway; waypoints.yaml is written. The robot is driven
back to the zone start, an obstacle is injected over the zone's last waypoint (sim/inject_fault,
block_aisle), and goal_dispatcher runs over the file against the move_base stand-in: the blocked
waypoint is skipped within its timeout, the others are reached, the passed one is never sent, and a
TWIST published in between pauses the dispatch (move_base goal cancelled) and JOURNEY resumes it
(same waypoint re-sent).
"""
import math
import sys
import threading

import pytest

from tests.harness.plugin import wait_for

SIM_ARGS = ["world:=demo_store", "nav:=amcl", "rtf:=10", "laser_rate:=10", "camera_rate:=0", "readers:=reader_1"]
DISPATCH = {"average_speed_mps": 0.25, "timeout_factor": 2.5, "timeout_margin_s": 20.0, "passed_radius_m": 0.3,
            "pose_check_rate_hz": 5.0, "move_base_wait_s": 60.0}
ZONE_1_END = (8.1, 2.7)
BLOCK = [ZONE_1_END[0], ZONE_1_END[1], 0.0, 0.4, 0.4]  # a 40 cm box between the rack ends and the wall
ROBOT_RADIUS_M = 0.25  # advanrobot_sim config/nav_standins.yaml, move_base robot_radius


class MoveBaseTraffic:
    """What the dispatcher sent to move_base and what came back (actionlib topics of the stand-in)."""

    def __init__(self, rospy):
        from actionlib_msgs.msg import GoalID
        from move_base_msgs.msg import MoveBaseActionGoal, MoveBaseActionResult

        self._lock = threading.Lock()
        self.goals, self.cancels, self.results = [], [], []
        self._subs = [rospy.Subscriber("/move_base/goal", MoveBaseActionGoal, self._on(self.goals), queue_size=50),
                      rospy.Subscriber("/move_base/cancel", GoalID, self._on(self.cancels), queue_size=50),
                      rospy.Subscriber("/move_base/result", MoveBaseActionResult, self._on(self.results),
                                       queue_size=50)]

    def _on(self, bucket):
        def cb(msg):
            with self._lock:
                bucket.append(msg)
        return cb

    def goal_xy(self):
        with self._lock:
            return [(g.goal.target_pose.pose.position.x, g.goal.target_pose.pose.position.y) for g in self.goals]

    def close(self):
        for s in self._subs:
            s.unregister()


def _operator(spawn, route, name):
    return spawn([sys.executable, "-m", "tests.integration.waypoints.scripted_operator", f"_route:={route!r}"],
                 name=name)


def _wait_done(proc, timeout_s, what):
    wait_for(lambda: not proc.running(), timeout_s, what=what)
    assert proc.returncode() == 0, f"{what} failed:\n{proc.log_tail(20)}"


@pytest.mark.slow
def test_recognition_then_dispatch_with_blocked_waypoint_pass_and_twist(ros_client, spawn, tmp_path):
    import actionlib
    from geometry_msgs.msg import PoseStamped

    from advanrobot_msgs.msg import DispatchWaypointsAction, NavControlState
    from advanrobot_msgs.srv import EditWaypoint, EditWaypointRequest, InjectFault, SetRecording
    from goal_dispatcher.dispatcher import DispatcherConfig, waypoint_timeout_s
    from goal_profiler import waypoints_file
    from tests.integration.waypoints.conftest import dispatch_goal, nav_state

    sim = spawn(["roslaunch", "advanrobot_sim", "sim.launch", *SIM_ARGS], name="sim_demo_store")
    wait_for(lambda: ros_client.has_param("/use_sim_time") or not sim.running(), 60, what="sim.launch up")
    assert sim.running(), sim.log_tail(40)
    profiler = spawn(["rosrun", "goal_profiler", "goal_profiler", "_sample_rate_hz:=5.0"], name="goal_profiler")
    dispatcher = spawn(["rosrun", "goal_dispatcher", "goal_dispatcher",
                        *[f"_{k}:={v}" for k, v in DISPATCH.items()]], name="goal_dispatcher")
    for service in ("/goal_profiler/recording", "/sim/inject_fault"):
        try:
            ros_client.wait_for_service(service, timeout=60)
        except ros_client.ROSException as exc:
            raise AssertionError(f"{service} missing:\n{sim.log_tail(30)}\n{profiler.log_tail(10)}") from exc
    recording = ros_client.ServiceProxy("/goal_profiler/recording", SetRecording)
    edit = ros_client.ServiceProxy("/goal_profiler/edit", EditWaypoint)
    inject = ros_client.ServiceProxy("/sim/inject_fault", InjectFault)

    # --- recognition of zone_1: along aisle 1, a stop half way, up to the zone end, facing zone_2 ---
    from nav_msgs.msg import Path

    first_paths = []
    first_sub = ros_client.Subscriber("/goal_profiler/waypoints", Path, first_paths.append, queue_size=5)
    started = recording(start=True, zone="zone_1")
    assert started.success, started.message
    # the operator sets off only once the profiler holds the start pose (at 10x a late first sample is metres away)
    wait_for(lambda: any(len(m.poses) >= 1 for m in first_paths), 30, what="the profiler's first waypoint")
    first_sub.unregister()
    route = [[4.35, 1.1], ["dwell", 4.0], [8.1, 1.1], [8.1, 2.7, math.pi]]
    _wait_done(_operator(spawn, route, "operator_recognition"), 150, "the recognition drive")
    path_msgs = []
    sub = ros_client.Subscriber("/goal_profiler/waypoints", Path, path_msgs.append, queue_size=5)
    wait_for(lambda: path_msgs, 20, what="the recorded path")
    sub.unregister()
    recorded = [(p.pose.position.x, p.pose.position.y) for p in path_msgs[-1].poses]
    # the operator adds a point half way between two aisle waypoints, after them in the list: it will be passed
    aisle = [i for i in range(len(recorded) - 1)
             if abs(recorded[i][1] - 1.1) < 0.1 and abs(recorded[i + 1][1] - 1.1) < 0.1
             and recorded[i + 1][0] - recorded[i][0] > 1.0]
    assert aisle, f"no two aisle waypoints 1 m apart in {recorded}"
    a, b = recorded[aisle[0]], recorded[aisle[0] + 1]
    extra = PoseStamped()
    extra.header.frame_id = "map"
    extra.pose.position.x, extra.pose.position.y = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
    extra.pose.orientation.w = 1.0
    added = edit(operation=EditWaypointRequest.ADD, index=aisle[0] + 2, pose=extra)
    assert added.success, added.message
    out = tmp_path / "demo_store" / "zones" / "zone_1" / "waypoints.yaml"
    stopped = recording(start=False, output_file=str(out))
    assert stopped.success, stopped.message
    saved = waypoints_file.load(str(out))
    assert saved.zone == "zone_1" and len(saved.waypoints) == stopped.waypoints >= 5
    xy = [(x, y) for x, y, _ in saved.waypoints]
    assert math.dist(xy[0], (0.6, 1.1)) < 0.2 and math.dist(xy[-1], ZONE_1_END) < 0.2
    assert stopped.distance == pytest.approx(7.5 + 1.6, abs=0.8), saved.waypoints
    passed_index = aisle[0] + 2
    # waypoints the robot centre cannot reach once the box is there: within half the box + the robot radius
    reach_limit_m = BLOCK[3] / 2 + ROBOT_RADIUS_M
    blocked = [i for i, p in enumerate(xy)
               if max(abs(p[0] - BLOCK[0]), abs(p[1] - BLOCK[1])) <= reach_limit_m]
    assert blocked, f"no recorded waypoint under the box at {BLOCK[:2]}: {xy}"

    # --- back to the zone start through aisle 2, then block the zone end ---
    _wait_done(_operator(spawn, [[0.6, 2.7], [0.6, 1.1, 0.0]], "operator_back"), 150, "the drive back")
    fault = inject(fault="block_aisle", target="blocker_waypoints_test", enable=True, values=BLOCK)
    assert fault.success, fault.message

    # --- dispatch over the recorded file ---
    traffic = MoveBaseTraffic(ros_client)
    state_pub = ros_client.Publisher("/rfid_nav/state", NavControlState, queue_size=1, latch=True)
    state_pub.publish(nav_state(NavControlState.JOURNEY))
    client = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
    assert client.wait_for_server(ros_client.Duration(60)), dispatcher.log_tail()
    wait_for(lambda: state_pub.get_num_connections() > 0, 20, what="goal_dispatcher on /rfid_nav/state")
    goal = dispatch_goal([(x, y) for x, y, _ in saved.waypoints], zone="zone_1")
    for wp, (_x, _y, yaw) in zip(goal.waypoints, saved.waypoints):
        wp.pose.orientation.z, wp.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    feedback = []
    client.send_goal(goal, feedback_cb=feedback.append)

    # a TWIST while the robot drives down the aisle (third goal), then JOURNEY
    wait_for(lambda: len(traffic.goals) >= 3, 120, what="the third waypoint sent to move_base")
    paused_goal = traffic.goal_xy()[-1]
    state_pub.publish(nav_state(NavControlState.TWIST))
    wait_for(lambda: traffic.cancels, 30, what="TWIST to cancel the move_base goal")
    wait_for(lambda: any(f.paused for f in feedback), 30, what="feedback saying paused")
    sent_before = len(traffic.goals)
    state_pub.publish(nav_state(NavControlState.JOURNEY))
    wait_for(lambda: len(traffic.goals) > sent_before, 30, what="the waypoint re-sent after JOURNEY")
    assert math.dist(traffic.goal_xy()[sent_before], paused_goal) < 1e-3, "resume must re-send the same waypoint"

    assert client.wait_for_result(ros_client.Duration(300)), f"no result:\n{dispatcher.log_tail(20)}"
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED, client.get_goal_status_text()
    result = client.get_result()
    print(f"demo_store dispatch: {len(saved.waypoints)} waypoints {saved.waypoints}; {result.message}; "
          f"duration {result.duration:.1f} s, paused {result.paused_time:.1f} s (sim time)")
    n = len(saved.waypoints)
    assert result.total == n, result.message
    assert list(result.skipped_indices) == blocked, result.message
    assert passed_index in result.passed_indices, result.message
    assert result.reached == n - result.passed - result.skipped, result.message
    assert result.paused_time > 0.0
    sent = traffic.goal_xy()
    for i in result.passed_indices:
        assert all(math.dist(s, xy[i]) > 1e-3 for s in sent), f"passed waypoint {i} was sent to move_base"

    # the blocked waypoint was given up within its timeout (sim time: move_base goal stamp to its result)
    cfg = DispatcherConfig(**DISPATCH)
    ids = {g.goal_id.id: g for g in traffic.goals}
    for i in blocked:
        goal_msg = next(g for g in traffic.goals if math.dist(
            (g.goal.target_pose.pose.position.x, g.goal.target_pose.pose.position.y), xy[i]) < 1e-3)
        ended = next(r for r in traffic.results if r.status.goal_id.id == goal_msg.goal_id.id)
        # the robot stood near the last waypoint reached before it when the goal was sent
        last_reached = max(j for j in range(i) if j not in result.skipped_indices and j not in result.passed_indices)
        leg_m = math.dist(xy[last_reached], xy[i]) + 0.5
        limit_s = waypoint_timeout_s(leg_m, cfg) + 2.0 / cfg.pose_check_rate_hz + 1.0
        held_s = (ended.header.stamp - ids[goal_msg.goal_id.id].header.stamp).to_sec()
        assert held_s <= limit_s, (held_s, limit_s, result.message)
    state_pub.unregister()
    traffic.close()
