"""Issue 4 "Done when": in the simulator the base really stops and turns when R crosses th_twist, and
resumes when R falls to th_journey (thesis §4.3.2, Algorithm 2 lines 9-14).

The full chain runs under sim time (rtf 10): the simulator's readers publish /rfid/reads, rfid_driven_nav
decides, the goal dispatcher cancels and re-sends the move_base goal, the move_base stand-in (/nav/cmd_vel) and
the twist (/rfid_nav/cmd_vel) both command the twist_mux, which alone commands /cmd_vel, and the simulated base
integrates it into /odom.

The world is `library_aisle` with only two 0.6 m stretches of its books kept (CLUSTERS_X_M), and one
DispatchWaypoints goal leads from the zone start (−0.8, 0) through the aisle to the zone end past the racks.
In the full aisle the books keep coming, so a JOURNEY lasts a fraction of a second before R rises again:
whether the base got 0.1 m further in one of them was luck (a CI run under load saw 24 stops and not one
such journey). Here the route goes on 3.4 m past the last stretch, so the journey after the last stop is
long by construction (the 0.9 m between the stretches is not: the readers reach books farther than that).

Every episode is checked, not one chosen: each TWIST was caused by R >= th_twist and each JOURNEY by
R <= th_journey; in every TWIST move_base fell silent within STOP_LATENCY_MAX_S; in every TWIST the base
stood in long enough to see (STOPPED_MIN_S after move_base's last command) it did not travel and its heading
swung both ways, and every command that reached the base (/cmd_vel) was the twist's; in every JOURNEY long
enough to see (RESUME_MIN_S) the base drove on. The evidence is taken from the base, not from the controller:
/odom, and the commands of each source on its own topic (its publisher checked by connection header) next to
what the mux let through to /cmd_vel (forwarded unchanged, so told apart by value).
"""
import math
import threading

import pytest

from tests.harness.plugin import wait_for

WORLD = "library_aisle"
TH_TWIST, TH_JOURNEY = 4.0, 1.0          # items/s; a pair of Fig. 5.8, low enough to stop at every stretch
AMPLITUDE_RAD, OMEGA_RAD_S = 0.3, 0.6    # twist period 4 A / w = 2 s of sim time
SETTLE_S = 1.0                           # sim time for the base to decelerate after move_base's last command [s]
STOP_LATENCY_MAX_S = 10.0                # sim time from TWIST to move_base's last command, at most [s]
CLUSTERS_X_M = ((0.3, 0.9), (1.8, 2.4))  # the stretches of aisle whose books are kept [m]
STOPPED_MIN_S = 2.0                      # a TWIST shows the stop when the base stands this long (a twist period) [s]
RESUME_MIN_S = 4.0                       # a JOURNEY this long shows the base driving on (0.1 m takes < 1 s) [s]
ROUTE_END_X_M = 5.8                      # the zone end, past the racks: 3.4 m without books after the last stretch
NAV_CMD, TWIST_CMD, BASE_CMD = "/nav/cmd_vel", "/rfid_nav/cmd_vel", "/cmd_vel"  # move_base, the twist, the mux
CMD_TOPICS = (NAV_CMD, TWIST_CMD, BASE_CMD)
PUBLISHER = {NAV_CMD: "/move_base", TWIST_CMD: "/rfid_driven_nav", BASE_CMD: "/twist_mux"}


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


def _clustered_world(folder):
    """library_aisle with only the books in CLUSTERS_X_M (along the aisle): a file in `folder`, its path returned."""
    import dataclasses

    from advanrobot_sim.world import dump_world, load_world

    world = load_world(WORLD)
    kept = [item for item in world.items if any(x0 <= item.x <= x1 for x0, x1 in CLUSTERS_X_M)]
    path = folder / "clustered_aisle.yaml"
    dump_world(dataclasses.replace(world, name="clustered_aisle", items=kept), str(path))
    return path


def _map_file():
    import rospkg

    return f"{rospkg.RosPack().get_path('advanrobot_sim')}/maps/{WORLD}/map.yaml"


@pytest.fixture
def aisle_stack(ros_client, spawn, tmp_path):
    """sim.launch (the clustered aisle, navigation stand-ins), goal_dispatcher, rfid_driven_nav, the recorders."""
    import actionlib
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from advanrobot_common.geometry import yaw_from_quaternion
    from advanrobot_msgs.msg import DispatchWaypointsAction, NavControlState

    rospy = ros_client
    clock_s = [0.0]
    states, odom, cmds = Log(), Log(), Log()

    def on_cmd(topic):  # Twist has no stamp: time it by the latest /clock; keep the topic and who sent it
        return lambda msg: cmds.add(clock_s[0], (topic, msg._connection_header.get("callerid", ""),
                                                 msg.linear.x, msg.angular.z))

    subs = [rospy.Subscriber("/clock", Clock, lambda m: clock_s.__setitem__(0, m.clock.to_sec()), queue_size=10),
            rospy.Subscriber("/rfid_nav/state", NavControlState, lambda m: states.add(m.header.stamp.to_sec(), m),
                             queue_size=100),
            rospy.Subscriber("/odom", Odometry, lambda m: odom.add(m.header.stamp.to_sec(), (
                m.pose.pose.position.x, m.pose.pose.position.y, yaw_from_quaternion(m.pose.pose.orientation),
                m.twist.twist.linear.x)),
                queue_size=200),
            *(rospy.Subscriber(topic, Twist, on_cmd(topic), queue_size=200) for topic in CMD_TOPICS)]
    world_file = _clustered_world(tmp_path)
    sim = spawn(["roslaunch", "advanrobot_sim", "sim.launch", f"world:={world_file}", f"map_file:={_map_file()}",
                 "nav:=amcl", "rtf:=10", "seed:=2", "camera_rate:=0"], name="sim")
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
    yield rospy, client, states, odom, cmds, nav, dispatcher, sim
    client.cancel_all_goals()
    for sub in subs:
        sub.unregister()


def _waypoints(xs, step_m=0.5):
    """Waypoints every step_m along y = 0 through the x's in turn (the first x is the start, not a waypoint)."""
    from geometry_msgs.msg import PoseStamped

    from goal_dispatcher.conversions import quaternion_from_yaw

    poses = []
    for x_from, x_to in zip(xs, xs[1:]):
        n = int(round(abs(x_to - x_from) / step_m))
        heading = 0.0 if x_to >= x_from else math.pi
        for k in range(1, n + 1):
            pose = PoseStamped()
            pose.header.frame_id = "map"
            pose.pose.position.x = x_from + math.copysign(k * step_m, x_to - x_from)
            pose.pose.orientation = quaternion_from_yaw(heading)
            poses.append(pose)
    return poses


def _travel_m(rows):
    """Path length of /odom rows (t, (x, y, yaw, v)) [m]."""
    return sum(math.hypot(b[1][0] - a[1][0], b[1][1] - a[1][1]) for a, b in zip(rows, rows[1:]))


def _transitions(states):
    """(sim time, state msg) at each change of state."""
    out, previous = [], None
    for t, msg in states.rows():
        if msg.state != previous:
            out.append((t, msg))
            previous = msg.state
    return out


def _episodes(changes, t_done):
    """(t_twist, twist msg, t_journey, journey msg, t_next) for every TWIST followed by a JOURNEY; t_next is
    the next change of state, or t_done (the end of the goal) after the last one."""
    from advanrobot_msgs.msg import NavControlState

    out = []
    for i, (t_twist, msg) in enumerate(changes):
        if msg.state != NavControlState.TWIST or i + 1 >= len(changes):
            continue
        t_journey, after = changes[i + 1]
        if after.state == NavControlState.JOURNEY:
            t_next = changes[i + 2][0] if i + 2 < len(changes) else t_done
            out.append((t_twist, msg, t_journey, after, t_next))
    return out


def test_base_stops_and_turns_above_th_twist_and_resumes_below_th_journey(aisle_stack):
    from actionlib_msgs.msg import GoalStatus

    from advanrobot_msgs.msg import DispatchWaypointsGoal, NavControlState

    rospy, client, states, odom, cmds, nav, dispatcher, sim = aisle_stack
    assert states.rows()[-1][1].state == NavControlState.JOURNEY
    client.send_goal(DispatchWaypointsGoal(waypoints=_waypoints([-0.8, ROUTE_END_X_M]), zone="aisle"))

    def seen():
        rows = odom.rows()
        last = f"x {rows[-1][1][0]:.2f} m (odom) at {rows[-1][0]:.1f} s" if rows else "no /odom"
        changes = "\n".join(f"  {t:7.2f} s {m.state} R {m.new_read_rate:.1f} ({m.reason})"
                            for t, m in _transitions(states))
        return (f"goal state {client.get_state()}, {last}; state changes:\n{changes}\n"
                f"rfid_driven_nav:\n{nav.log_tail()}\ngoal_dispatcher:\n{dispatcher.log_tail(40)}\n"
                f"sim.launch:\n{sim.log_tail(40)}")

    # the result, not the state: the status topic can report the end before the result message has come
    result = wait_for(client.get_result, 240, what=lambda: f"the goal's result; {seen()}")
    assert client.get_state() == GoalStatus.SUCCEEDED and result.skipped == 0, f"{result}\n{seen()}"
    t_done = odom.rows()[-1][0]
    episodes = _episodes(_transitions(states), t_done)
    assert len(episodes) >= len(CLUSTERS_X_M), f"fewer stops than stretches of books:\n{seen()}"

    strangers = [(t, row) for t, row in cmds.rows() if row[1] != PUBLISHER[row[0]]]
    assert not strangers, f"a command topic with another publisher than expected: {strangers[:5]}"

    def on(topic, t0, t1):
        """(t, lin, ang) of the commands on `topic` between t0 and t1."""
        return [(t, lin, ang) for t, (name, _who, lin, ang) in cmds.rows(t0, t1) if name == topic]

    def drove_by_move_base(t0, t1):
        return [(t, lin, ang) for t, lin, ang in on(NAV_CMD, t0, t1) if abs(lin) > 0.01 or abs(ang) > 0.01]

    stops, resumes = 0, 0
    for t_twist, twist, t_journey, journey, t_next in episodes:
        at = f"TWIST at {t_twist:.2f} s, JOURNEY at {t_journey:.2f} s, next change at {t_next:.2f} s"
        # The decisions: TWIST because R crossed th_twist, JOURNEY because R fell to th_journey.
        assert twist.new_read_rate >= TH_TWIST and "th_twist" in twist.reason, f"{at}: {twist.reason}"
        assert journey.new_read_rate <= TH_JOURNEY and "th_journey" in journey.reason, f"{at}: {journey.reason}"

        # move_base falls silent soon after the decision (the cancel goes in wall time while sim time runs 10x).
        drove = drove_by_move_base(t_twist, t_journey)
        t_last_command = max(t for t, _lin, _ang in drove) if drove else t_twist
        assert t_last_command - t_twist < STOP_LATENCY_MAX_S, f"{at}: move_base drove until {t_last_command:.2f} s"

        # The base in TWIST, once it has decelerated: no travel, but the heading swings both ways, turned by
        # rfid_driven_nav alone. Looked at where the base was moving before and then stood long enough.
        before = odom.rows(t_twist - 1.0, t_twist)
        t_settled = t_last_command + SETTLE_S
        if before and max(v for _t, (_x, _y, _yaw, v) in before) > 0.1 and t_journey - t_settled >= STOPPED_MIN_S:
            stops += 1
            stopped = odom.rows(t_settled, t_journey)
            assert len(stopped) > 10, f"{at}: {len(stopped)} /odom messages while stopped"
            x0, y0 = stopped[0][1][0], stopped[0][1][1]
            travel_m = max(math.hypot(x - x0, y - y0) for _t, (x, y, _yaw, _v) in stopped)
            assert travel_m < 0.05, f"{at}: the base travelled {travel_m:.3f} m while in TWIST"
            assert max(abs(v) for _t, (_x, _y, _yaw, v) in stopped) < 0.02, f"{at}: the base moved in TWIST"
            yaws = [yaw for _t, (_x, _y, yaw, _v) in stopped]
            assert max(yaws) - min(yaws) > AMPLITUDE_RAD, f"{at}: yaw swing {max(yaws) - min(yaws):.3f} rad"
            steps = [b - a for a, b in zip(yaws, yaws[1:])]
            assert max(steps) > 0.005 and min(steps) < -0.005, (
                f"{at}: the twist did not turn both ways; yaw from {t_settled:.2f} s: "
                f"{[(round(t, 2), round(yaw, 3)) for t, (_x, _y, yaw, _v) in stopped]}; commands: "
                f"{[(round(t, 2), name, round(ang, 3)) for t, (name, _who, _l, ang) in cmds.rows(t_twist, t_journey)]}")
            # (the twist's commands are looked at over the whole TWIST: /cmd_vel has no stamp, and on a loaded
            # machine this test's /clock, which times them, lags the simulator's)
            mine = [(lin, ang) for _t, lin, ang in on(TWIST_CMD, t_twist, t_journey)]
            assert mine and all(lin == 0.0 and abs(ang) <= OMEGA_RAD_S + 1e-6 for lin, ang in mine), at
            assert max(ang for _lin, ang in mine) > 0.1 and min(ang for _lin, ang in mine) < -0.1, at
            # what reached the base while it stood: the twist's commands only (or a stop), never move_base's
            base = on(BASE_CMD, t_settled, t_journey)
            assert base, f"{at}: nothing reached /cmd_vel while twisting"
            foreign = [(round(t, 2), lin, ang) for t, lin, ang in base if (lin, ang) not in set(mine) | {(0.0, 0.0)}]
            assert not foreign, f"{at}: commands other than the twist's reached the base: {foreign}"

        # After JOURNEY the base drives on: move_base commands forward motion and /odom advances.
        if t_next - t_journey >= RESUME_MIN_S:
            resumes += 1
            assert _travel_m(odom.rows(t_journey, t_next)) > 0.1, f"{at}: the base did not move on after JOURNEY"
            assert any(lin > 0.05 for _t, lin, _ang in drove_by_move_base(t_journey, t_next)), at
            assert any(lin > 0.05 for _t, lin, _ang in on(BASE_CMD, t_journey, t_next)), f"{at}: the mux held move_base"
    assert stops >= 1 and resumes >= 1, f"{stops} stop(s) and {resumes} journey(s) long enough to see:\n{seen()}"
    assert nav.running()
