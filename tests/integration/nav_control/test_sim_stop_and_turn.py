"""Issue 4 "Done when": in the simulator the base really stops and turns when R crosses th_twist, and
resumes when R falls to th_journey (thesis §4.3.2, Algorithm 2 lines 9-14).

The full chain runs on `library_aisle` under sim time (rtf 10): the simulator's readers publish
/rfid/reads, rfid_driven_nav decides, the goal dispatcher cancels and re-sends the move_base goal, the
move_base stand-in and the twist both command /cmd_vel, and the simulated base integrates it into /odom.
One DispatchWaypoints goal leads from the zone start (−0.8, 0) along the aisle and back; the books raise R on
the way out, and on the way back (the books already read) the journey after the last stop is long, so a clean
episode (drive, stop and turn, resume and drive on) comes in every run, not only when two stops happen to be
far enough apart on the way out.
The evidence is taken from the base, not from the controller: /odom shows no forward motion and a yaw
swing while the state is TWIST, and forward motion after the JOURNEY the rate caused. /cmd_vel is
attributed to its publisher (connection header), so the twist and move_base's commands are told apart.
"""
import itertools
import math
import threading

import pytest

from tests.harness.plugin import wait_for

WORLD = "library_aisle"
TH_TWIST, TH_JOURNEY = 4.0, 1.0          # items/s; a pair of Fig. 5.8, low enough to stop at the first shelves
AMPLITUDE_RAD, OMEGA_RAD_S = 0.3, 0.6    # twist period 4 A / w = 2 s of sim time
SETTLE_S = 1.0                           # sim time for the base to decelerate after move_base's last command [s]
STOP_LATENCY_MAX_S = 10.0                # sim time from TWIST to move_base's last command, at most [s]
STOPPED_MIN_S = 2.0                      # an episode shows the stop when the base stands this long (a twist period)


def _yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


class Log:
    """Thread-safe record of (sim time [s], value) pairs for one topic."""

    def __init__(self):
        self._lock = threading.Lock()
        self._rows = []

    def add(self, t_s, value):
        with self._lock:
            self._rows.append((t_s, value))

    def rows(self, t0_s=-math.inf, t1_s=math.inf):
        with self._lock:
            return [(t, v) for t, v in self._rows if t0_s <= t <= t1_s]


@pytest.fixture
def aisle_stack(ros_client, spawn, tmp_path):
    """sim.launch (library_aisle, navigation stand-ins), goal_dispatcher and rfid_driven_nav, and the recorders."""
    import actionlib
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from advanrobot_msgs.msg import DispatchWaypointsAction, NavControlState

    rospy = ros_client
    clock_s = [0.0]
    states, odom, cmds = Log(), Log(), Log()

    def on_cmd(msg):  # Twist has no stamp: time it by the latest /clock; keep who sent it
        cmds.add(clock_s[0], (msg._connection_header.get("callerid", ""), msg.linear.x, msg.angular.z))

    subs = [rospy.Subscriber("/clock", Clock, lambda m: clock_s.__setitem__(0, m.clock.to_sec()), queue_size=10),
            rospy.Subscriber("/rfid_nav/state", NavControlState, lambda m: states.add(m.header.stamp.to_sec(), m),
                             queue_size=100),
            rospy.Subscriber("/odom", Odometry, lambda m: odom.add(m.header.stamp.to_sec(), (
                m.pose.pose.position.x, m.pose.pose.position.y, _yaw(m.pose.pose.orientation), m.twist.twist.linear.x)),
                queue_size=200),
            rospy.Subscriber("/cmd_vel", Twist, on_cmd, queue_size=200)]
    sim = spawn(["roslaunch", "advanrobot_sim", "sim.launch", f"world:={WORLD}", "nav:=amcl", "rtf:=10", "seed:=2",
                 "camera_rate:=0"], name="sim")
    wait_for(lambda: clock_s[0] > 0.5 or not sim.running(), 60, what="/clock from the simulator")
    assert sim.running(), f"sim.launch exited:\n{sim.log_tail(40)}"
    dispatcher = spawn(["rosrun", "goal_dispatcher", "goal_dispatcher"], name="goal_dispatcher")
    nav = spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", "_start_active:=true",
                 f"_th_twist:={TH_TWIST}", f"_th_journey:={TH_JOURNEY}",
                 "_start_in_twist:=false", "_max_twist_s:=60.0", f"_twist_amplitude_rad:={AMPLITUDE_RAD}",
                 f"_twist_angular_speed_rad_s:={OMEGA_RAD_S}", f"_store_dir:={tmp_path}"], name="rfid_driven_nav")
    client = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
    assert client.wait_for_server(rospy.Duration(60)), f"goal_dispatcher did not come up:\n{dispatcher.log_tail()}"
    wait_for(lambda: states.rows(), 30, what=f"/rfid_nav/state\n{nav.log_tail()}")
    yield rospy, client, states, odom, cmds, nav
    client.cancel_all_goals()
    for sub in subs:
        sub.unregister()


def _waypoints(xs, step_m=0.5):
    """Waypoints every step_m along y = 0 through the x's in turn (the first x is the start, not a waypoint)."""
    from geometry_msgs.msg import PoseStamped

    poses = []
    for x_from, x_to in itertools.pairwise(xs):
        n = int(round(abs(x_to - x_from) / step_m))
        heading = 0.0 if x_to >= x_from else math.pi
        for k in range(1, n + 1):
            pose = PoseStamped()
            pose.header.frame_id = "map"
            pose.pose.position.x = x_from + math.copysign(k * step_m, x_to - x_from)
            pose.pose.orientation.z, pose.pose.orientation.w = math.sin(heading / 2), math.cos(heading / 2)
            poses.append(pose)
    return poses


def _travel_m(rows):
    """Path length of /odom rows (t, (x, y, yaw, v)) [m]."""
    return sum(math.hypot(b[1][0] - a[1][0], b[1][1] - a[1][1]) for a, b in itertools.pairwise(rows))


def _transitions(states):
    """(sim time, state msg) at each change of state."""
    out, previous = [], None
    for t, msg in states.rows():
        if msg.state != previous:
            out.append((t, msg))
            previous = msg.state
    return out


def test_base_stops_and_turns_above_th_twist_and_resumes_below_th_journey(aisle_stack):
    from advanrobot_msgs.msg import DispatchWaypointsGoal, NavControlState

    rospy, client, states, odom, cmds, nav = aisle_stack
    assert states.rows()[-1][1].state == NavControlState.JOURNEY
    client.send_goal(DispatchWaypointsGoal(waypoints=_waypoints([-0.8, 4.7, 0.0]), zone="aisle"))

    latencies = {}   # TWIST stamp -> sim time until move_base's last command in it, for every episode looked at

    def settled_at(t_twist, t_journey):
        """When the base has stopped in this TWIST: move_base's last command in it, plus SETTLE_S."""
        drove = [t for t, (who, lin, ang) in cmds.rows(t_twist, t_journey)
                 if not who.endswith("rfid_driven_nav") and (abs(lin) > 0.01 or abs(ang) > 0.01)]
        latencies[t_twist] = (max(drove) if drove else t_twist) - t_twist
        return (max(drove) if drove else t_twist) + SETTLE_S

    def twist_then_rate_journey_then_moved():
        # an episode: the base drives, R crosses th_twist (TWIST), R falls to th_journey (JOURNEY) and the base
        # drives on 0.1 m before the next state change (a new TWIST may come soon after: the books keep coming).
        # On a loaded machine the dispatcher's re-sent goal and the planner take a while, so wait for the motion
        # rather than for a fixed sim time. The goal is cancelled in wall time while the simulator runs 10x
        # faster, so on a loaded machine move_base's last command can come seconds of sim time after the
        # decision (that latency is bounded below, for every episode looked at): the episode shown is one where
        # the base then stood at least STOPPED_MIN_S before JOURNEY.
        changes = _transitions(states)
        for i, (t_twist, msg) in enumerate(changes):
            if msg.state != NavControlState.TWIST or i + 1 >= len(changes):
                continue
            t_journey, after = changes[i + 1]
            if after.state == NavControlState.JOURNEY and "th_journey" in after.reason and t_journey - t_twist > 3.0:
                before = odom.rows(t_twist - 1.0, t_twist)
                if not before or max(v for _t, (_x, _y, _yaw, v) in before) <= 0.1:
                    continue  # a stop that came before the base had got going again: not a clean episode
                if t_journey - settled_at(t_twist, t_journey) < STOPPED_MIN_S:
                    continue  # move_base's cancel took most of this TWIST: the stop cannot be seen in it
                t_end = changes[i + 2][0] if i + 2 < len(changes) else math.inf
                journey_odom = odom.rows(t_journey, t_end)
                if _travel_m(journey_odom) > 0.1:
                    return t_twist, msg, t_journey, after, t_end
        return None

    def seen():
        rows = odom.rows()
        last = f"x {rows[-1][1][0]:.2f} m at {rows[-1][0]:.1f} s" if rows else "no /odom"
        changes = "\n".join(f"  {t:7.2f} s {m.state} R {m.new_read_rate:.1f} ({m.reason})"
                            for t, m in _transitions(states))
        return (f"a TWIST of > 3 s ended by R <= th_journey, then 0.1 m of journey; goal state {client.get_state()}, "
                f"{last}; move_base's last command after TWIST (at [s]: after [s]): "
                f"{ {round(t, 2): round(v, 2) for t, v in latencies.items()} }; "
                f"state changes:\n{changes}\n{nav.log_tail()}")

    found = wait_for(twist_then_rate_journey_then_moved, 120, what=seen)
    t_twist, twist, t_journey, journey, t_journey_end = found
    client.cancel_all_goals()

    # The decisions: TWIST because R crossed th_twist, JOURNEY because R fell to th_journey.
    assert twist.new_read_rate >= TH_TWIST and "th_twist" in twist.reason, twist.reason
    assert journey.new_read_rate <= TH_JOURNEY, journey.reason
    before = odom.rows(t_twist - 1.0, t_twist)
    assert before and max(v for _t, (_x, _y, _yaw, v) in before) > 0.1, "the base was not moving before the stop"

    # The base in TWIST (after the cancel has taken effect): no travel, but the heading swings both ways.
    # In every episode looked at, move_base fell silent within STOP_LATENCY_MAX_S of the decision.
    slow = {round(t, 2): round(lat, 2) for t, lat in latencies.items() if lat >= STOP_LATENCY_MAX_S}
    assert not slow, f"move_base still drove this long [s] after TWIST (at [s]): {slow}"
    t_settled = settled_at(t_twist, t_journey)
    stopped = odom.rows(t_settled, t_journey)
    assert len(stopped) > 10, f"{len(stopped)} /odom messages while stopped in {t_journey - t_settled:.1f} s"
    x0, y0 = stopped[0][1][0], stopped[0][1][1]
    travel_m = max(math.hypot(x - x0, y - y0) for _t, (x, y, _yaw, _v) in stopped)
    assert travel_m < 0.05, f"the base travelled {travel_m:.3f} m while in TWIST"
    assert max(abs(v) for _t, (_x, _y, _yaw, v) in stopped) < 0.02
    yaws = [yaw for _t, (_x, _y, yaw, _v) in stopped]
    assert max(yaws) - min(yaws) > AMPLITUDE_RAD, f"yaw swing {max(yaws) - min(yaws):.3f} rad in TWIST"
    steps = [b - a for a, b in itertools.pairwise(yaws)]
    assert max(steps) > 0.005 and min(steps) < -0.005, "the twist did not turn both ways"

    # /cmd_vel in TWIST: rfid_driven_nav turns in place both ways, within the angular speed; move_base is silent.
    # (the twist's commands are looked at over the whole TWIST: /cmd_vel has no stamp, and on a loaded machine
    # this test's /clock, which times them, lags the simulator's)
    mine = [(lin, ang) for _t, (who, lin, ang) in cmds.rows(t_twist, t_journey) if who.endswith("rfid_driven_nav")]
    in_twist = cmds.rows(t_settled, t_journey)
    assert mine and all(lin == 0.0 and abs(ang) <= OMEGA_RAD_S + 1e-6 for lin, ang in mine)
    assert max(ang for _lin, ang in mine) > 0.1 and min(ang for _lin, ang in mine) < -0.1
    others = [(who, lin, ang) for _t, (who, lin, ang) in in_twist
              if not who.endswith("rfid_driven_nav") and (abs(lin) > 0.01 or abs(ang) > 0.01)]
    assert not others, f"another node drove the base during TWIST: {others[:3]}"

    # After JOURNEY the base drives on: move_base commands forward motion and /odom advances along the aisle.
    resumed = odom.rows(t_journey, t_journey_end)
    assert _travel_m(resumed) > 0.1, "the base did not move on after JOURNEY"
    assert any(lin > 0.05 for t, (who, lin, _ang) in cmds.rows(t_journey, t_journey_end)
               if not who.endswith("rfid_driven_nav"))
    assert nav.running()
