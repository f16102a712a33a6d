"""goal_dispatcher against the fake move_base of goal_dispatcher.mock, under simulated time."""
from tests.harness.plugin import wait_for

# Pace of the fake robot and the dispatcher's timeout model: 0.2 m/s both, factor 1.5, margin 2 s (sim time).
# Slow enough that the test's TWIST lands while the second waypoint is being driven to, even on a loaded machine.
SECONDS_PER_METRE = 5.0
DISPATCHER_PARAMS = ["_average_speed_mps:=0.2", "_timeout_factor:=1.5", "_timeout_margin_s:=2.0",
                     "_passed_radius_m:=0.3", "_pose_check_rate_hz:=10.0", "_move_base_wait_s:=20.0"]


def _client(ros_client, dispatcher):
    import actionlib

    from advanrobot_msgs.msg import DispatchWaypointsAction

    client = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
    assert client.wait_for_server(ros_client.Duration(30)), f"goal_dispatcher did not come up:\n{dispatcher.log_tail()}"
    return client


def test_dispatch_skips_unreachable_flags_passed_and_pauses_on_twist(ros_client, sim_time, spawn, mock_log):
    import actionlib

    from advanrobot_msgs.msg import NavControlState
    from tests.integration.waypoints.conftest import dispatch_goal, nav_state, near

    spawn(["rosrun", "goal_dispatcher", "fake_move_base", f"_seconds_per_metre:={SECONDS_PER_METRE}",
           "_unreachable:=[[3.0, 2.0]]"], name="fake_move_base")
    dispatcher = spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", *DISPATCHER_PARAMS], name="goal_dispatcher")
    state_pub = ros_client.Publisher("/rfid_nav/state", NavControlState, queue_size=1, latch=True)
    state_pub.publish(nav_state(NavControlState.JOURNEY))
    client = _client(ros_client, dispatcher)
    wait_for(lambda: state_pub.get_num_connections() > 0, 20, what="goal_dispatcher subscribed to /rfid_nav/state")

    # waypoint 2 (2, 0) lies on the way from 0 (1, 0) to 1 (3, 0); waypoint 3 (3, 2) is unreachable
    points = [(1, 0), (3, 0), (2, 0), (3, 2), (1, 2)]
    feedback = []
    client.send_goal(dispatch_goal(points), feedback_cb=feedback.append)

    wait_for(lambda: len(mock_log.goals()) >= 2, 30, what="the second waypoint sent to move_base")
    assert near(mock_log.goals()[1], (3, 0))
    state_pub.publish(nav_state(NavControlState.TWIST))
    wait_for(lambda: mock_log.of("cancel"), 20, what="TWIST to cancel the move_base goal")
    wait_for(lambda: any(f.paused for f in feedback), 20, what="feedback saying paused")
    goals_while_paused = len(mock_log.goals())
    state_pub.publish(nav_state(NavControlState.JOURNEY))
    wait_for(lambda: len(mock_log.goals()) > goals_while_paused, 20, what="the waypoint re-sent after JOURNEY")

    assert client.wait_for_result(ros_client.Duration(60)), f"no result:\n{dispatcher.log_tail()}"
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED
    result = client.get_result()
    assert (result.total, result.reached, result.passed, result.skipped) == (5, 3, 1, 1), result.message
    assert list(result.passed_indices) == [2] and list(result.skipped_indices) == [3]
    assert result.paused_time > 0.0
    assert "waypoint 3 skipped: timeout" in result.message

    goals = mock_log.goals()
    assert goals == [(1, 0), (3, 0), (3, 0), (3, 2), (1, 2)], "passed waypoint (2, 0) must never be sent"
    cancels = mock_log.of("cancel")
    assert [(c["x"], c["y"]) for c in cancels] == [(3.0, 0.0), (3.0, 2.0)]  # pause, then the timeout
    sent_unreachable = mock_log.of("goal")[3]
    timeout_s = 1.5 * 2.0 * SECONDS_PER_METRE + 2.0  # 2 m from (3, 0), at 0.2 m/s, factor 1.5, margin 2 s
    waited_s = cancels[1]["t"] - sent_unreachable["t"]
    # skipped by its own timeout (sim seconds): not before it, and not long after it (the allowance covers the
    # 0.1 s check period and the lag of a starved process: 0.5 s of wall time is 5 s at the harness's 10x clock)
    assert timeout_s * 0.95 <= waited_s <= timeout_s + 5.0, waited_s
    assert [e["event"] for e in mock_log.events].count("succeeded") == 3
    assert feedback and all(f.eta >= 0.0 for f in feedback)
    state_pub.unregister()


def test_route_out_and_back_drives_back_to_the_waypoints_it_passed_facing_away(ros_client, sim_time, spawn,
                                                                               mock_log):
    """A dead-end aisle: on the way out the robot passes (2, 0), a waypoint of the way back facing the other
    way; it is not flagged passed, so the robot comes back through it to the exit (0, 0)."""
    import math

    import actionlib

    from advanrobot_msgs.msg import NavControlState
    from tests.integration.waypoints.conftest import dispatch_goal, nav_state

    spawn(["rosrun", "goal_dispatcher", "fake_move_base", f"_seconds_per_metre:={SECONDS_PER_METRE}"],
          name="fake_move_base")
    dispatcher = spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", *DISPATCHER_PARAMS], name="goal_dispatcher")
    state_pub = ros_client.Publisher("/rfid_nav/state", NavControlState, queue_size=1, latch=True)
    state_pub.publish(nav_state(NavControlState.JOURNEY))
    client = _client(ros_client, dispatcher)
    client.send_goal(dispatch_goal([(1, 0, 0.0), (3, 0, 0.0), (2, 0, math.pi), (0, 0, math.pi)]))
    assert client.wait_for_result(ros_client.Duration(120)), f"no result:\n{dispatcher.log_tail()}"
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED
    result = client.get_result()
    assert (result.reached, result.passed, result.skipped) == (4, 0, 0), result.message
    assert mock_log.goals() == [(1, 0), (3, 0), (2, 0), (0, 0)]


def test_aborted_goal_is_skipped_and_preemption_cancels_move_base(ros_client, sim_time, spawn, mock_log):
    import actionlib

    from tests.integration.waypoints.conftest import dispatch_goal

    spawn(["rosrun", "goal_dispatcher", "fake_move_base", "_seconds_per_metre:=1.0", "_abort:=[[1.0, 0.0]]",
           "_unreachable:=[[4.0, 0.0]]"], name="fake_move_base")
    dispatcher = spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", *DISPATCHER_PARAMS], name="goal_dispatcher")
    client = _client(ros_client, dispatcher)
    client.send_goal(dispatch_goal([(1, 0), (4, 0), (5, 0)]))
    wait_for(lambda: len(mock_log.goals()) >= 2, 30, what="the unreachable waypoint sent after the aborted one")
    assert mock_log.of("aborted"), "the first goal should have been aborted by the fake"
    client.cancel_goal()
    assert client.wait_for_result(ros_client.Duration(30)), f"no result:\n{dispatcher.log_tail()}"
    assert client.get_state() == actionlib.GoalStatus.PREEMPTED
    result = client.get_result()
    assert (result.total, result.reached, result.skipped, list(result.skipped_indices)) == (3, 0, 1, [0])
    assert "preempted with 2 waypoint(s) left" in result.message
    assert "waypoint 0 skipped: move_base aborted" in result.message
    wait_for(lambda: mock_log.of("cancel"), 10, what="move_base goal cancelled")
    assert mock_log.goals() == [(1, 0), (4, 0)]


def test_bad_input_and_missing_move_base_abort_with_clear_messages(ros_client, spawn):
    import actionlib

    from advanrobot_msgs.msg import DispatchWaypointsGoal
    from tests.integration.waypoints.conftest import dispatch_goal

    dispatcher = spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", "_move_base_action:=no_such_move_base",
                        "_move_base_wait_s:=1.0", "_transform_timeout_s:=0.5"], name="goal_dispatcher")
    client = _client(ros_client, dispatcher)

    def outcome(goal):
        client.send_goal(goal)
        assert client.wait_for_result(ros_client.Duration(30)), f"no result:\n{dispatcher.log_tail()}"
        return client.get_state(), client.get_result().message

    state, message = outcome(DispatchWaypointsGoal(zone="z", waypoints=[]))
    assert state == actionlib.GoalStatus.ABORTED and "empty waypoint list" in message
    nan_goal = dispatch_goal([(1, 0), (2, 0)])
    nan_goal.waypoints[1].pose.position.y = float("nan")
    state, message = outcome(nan_goal)
    assert state == actionlib.GoalStatus.ABORTED and "waypoint 1 " in message
    state, message = outcome(dispatch_goal([(1, 0)], frame_id="odom"))
    assert state == actionlib.GoalStatus.ABORTED and "'odom'" in message
    state, message = outcome(dispatch_goal([(1, 0), (1, 0), (2, 0)]))
    assert state == actionlib.GoalStatus.ABORTED
    assert "move_base action server 'no_such_move_base' not available" in message
    # a frame that tf can transform passes the checks (and meets the missing move_base)
    import tf2_ros
    from geometry_msgs.msg import TransformStamped

    static = TransformStamped()
    static.header.stamp = ros_client.Time.now()
    static.header.frame_id, static.child_frame_id = "map", "odom"
    static.transform.translation.x = 1.0
    static.transform.rotation.w = 1.0
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform(static)
    state, message = outcome(dispatch_goal([(1, 0)], frame_id="odom"))
    assert state == actionlib.GoalStatus.ABORTED and "no_such_move_base" in message, message
