"""The one arbiter of /cmd_vel through ROS: sim.launch's twist_mux stand-in with the robot's twist_mux.yaml,
the simulated base behind it, and this test playing the three sources and the emergency stop (issue 16):

(a) while the RFID twist is active, navigation's commands do not reach the base;
(b) teleop overrides both;
(c) the emergency stop stops everything: nothing reaches /cmd_vel while it is locked, and the base stands still.

Each source publishes its own recognisable command at 20 Hz (wall; the sim runs at rtf 1, so well inside the
0.5 s timeouts). The mux forwards messages unchanged, so every /cmd_vel message is attributed exactly by its
value. A message reaching /cmd_vel after the winner's first one is checked, so the order TCP keeps makes the
checks exact: nothing is waited for by sleeping. The node's refusal of bad parameters is checked at the end.
"""
import math
import os
import subprocess
import sys
import threading
import time

import pytest

from tests.harness.plugin import wait_for
from tests.integration.sim.conftest import Topic

NAV = (0.1, 0.0)         # (linear.x [m/s], angular.z [rad/s]): what navigation commands
TWIST = (0.0, 0.4)       # the RFID twist turns in place
TELEOP = (0.0, -0.5)     # the operator turns the other way
PERIOD_S = 0.05          # each source's publishing period [s]
WINDOW_S = 2.0           # how long each situation is watched [s]


SOURCE_TOPICS = (("nav", "/nav/cmd_vel"), ("twist", "/rfid_nav/cmd_vel"), ("teleop", "/teleop/cmd_vel"))
SOURCE_VALUES = (("nav", NAV), ("twist", TWIST), ("teleop", TELEOP))


class Sources:
    """The three velocity sources of twist_mux.yaml, each publishing its command while on (one thread)."""


    def __init__(self, rospy):
        from geometry_msgs.msg import Twist

        self._pubs = {k: rospy.Publisher(t, Twist, queue_size=1) for k, t in SOURCE_TOPICS}
        self._msgs = {}
        for k, (lin, ang) in SOURCE_VALUES:
            self._msgs[k] = Twist()
            self._msgs[k].linear.x, self._msgs[k].angular.z = lin, ang
        self._on = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.wait(PERIOD_S):
            with self._lock:
                on = list(self._on)
            for k in on:
                self._pubs[k].publish(self._msgs[k])

    def set(self, *names):
        with self._lock:
            self._on = set(names)

    def connected(self):
        return all(p.get_num_connections() > 0 for p in self._pubs.values())

    def close(self):
        self._stop.set()
        self._thread.join(2.0)
        for p in self._pubs.values():
            p.unregister()


class Commands:
    """/cmd_vel as the base receives it: (wall time, (linear.x, angular.z), callerid)."""

    def __init__(self, rospy):
        from geometry_msgs.msg import Twist

        self._lock = threading.Lock()
        self.rows = []
        self._sub = rospy.Subscriber("/cmd_vel", Twist, self._on, queue_size=500)

    def _on(self, msg):
        with self._lock:
            self.rows.append((time.monotonic(), (msg.linear.x, msg.angular.z),
                              msg._connection_header.get("callerid", "")))

    def since(self, t0):
        with self._lock:
            return [r for r in self.rows if r[0] >= t0]

    def first_of(self, value, t0):
        """Wall time of the first message equal to `value` received at or after t0, else None."""
        return next((t for t, v, _who in self.since(t0) if v == value), None)

    def close(self):
        self._sub.unregister()


@pytest.fixture
def mux_stack(ros_client, sim_launch):
    from nav_msgs.msg import Odometry

    sim_launch(world="demo_store", rtf=1, readers="reader_1", laser_rate=10, camera_rate=0)
    sources, cmds = Sources(ros_client), Commands(ros_client)
    odom = Topic(ros_client, "/odom", Odometry, keep=2000)
    wait_for(sources.connected, 30, what="the twist_mux subscribed to /nav, /rfid_nav and /teleop cmd_vel")
    yield sources, cmds, odom
    sources.close()
    cmds.close()
    odom.close()


def _switch_to(sources, cmds, names, winner, what):
    """Turn `names` on and wait until `winner`'s command reaches /cmd_vel; returns that moment."""
    t0 = time.monotonic()
    sources.set(*names)
    return wait_for(lambda: cmds.first_of(dict(SOURCE_VALUES)[winner], t0), 10, what=f"{what} on /cmd_vel")


def _watch(cmds, t_first, what):
    """The /cmd_vel messages from t_first over WINDOW_S (waited for by their count: 20 Hz of the winner)."""
    wait_for(lambda: cmds.since(t_first) and cmds.since(t_first)[-1][0] - t_first >= WINDOW_S, WINDOW_S + 10,
             what=what)
    return [r for r in cmds.since(t_first) if r[0] <= t_first + WINDOW_S]


def _odom_between(odom, t0_s, t1_s):
    return [m for m in odom.messages() if t0_s <= m.header.stamp.to_sec() <= t1_s]


def test_navigation_does_not_reach_the_base_while_the_twist_is_active(mux_stack, ros_client):
    sources, cmds, odom = mux_stack
    t_nav = _switch_to(sources, cmds, ["nav"], "nav", "navigation's command alone")
    assert all(v == NAV for _t, v, _who in _watch(cmds, t_nav, "navigation driving")), "navigation alone"

    t_twist = _switch_to(sources, cmds, ["nav", "twist"], "twist", "the twist")
    sim_t0 = odom.last.header.stamp.to_sec()
    rows = _watch(cmds, t_twist, "the twist going on with navigation still publishing")
    assert len(rows) >= WINDOW_S / PERIOD_S / 2, f"{len(rows)} messages in {WINDOW_S} s"
    leaked = [(round(t - t_twist, 3), v) for t, v, _who in rows if v != TWIST]
    assert not leaked, f"navigation's commands reached /cmd_vel during the twist: {leaked}"
    assert {who for _t, _v, who in rows} == {"/twist_mux"}, "the mux is the only publisher of /cmd_vel"
    # the base: it stopped translating and turns, as the twist alone commands (1 s to decelerate)
    turning = _odom_between(odom, sim_t0 + 1.0, odom.last.header.stamp.to_sec())
    assert len(turning) > 10
    assert max(abs(m.twist.twist.linear.x) for m in turning) < 1e-3
    assert min(m.twist.twist.angular.z for m in turning) > 0.3

    # the twist ends (its timeout, 0.5 s): navigation's commands reach the base again
    _switch_to(sources, cmds, ["nav"], "nav", "navigation's command after the twist")


def test_teleop_overrides_the_twist_and_navigation(mux_stack):
    sources, cmds, odom = mux_stack
    _switch_to(sources, cmds, ["nav", "twist"], "twist", "the twist over navigation")
    t_teleop = _switch_to(sources, cmds, ["nav", "twist", "teleop"], "teleop", "the operator's command")
    sim_t0 = odom.last.header.stamp.to_sec()
    rows = _watch(cmds, t_teleop, "teleop going on with both others publishing")
    assert len(rows) >= WINDOW_S / PERIOD_S / 2
    leaked = [(round(t - t_teleop, 3), v) for t, v, _who in rows if v != TELEOP]
    assert not leaked, f"other sources reached /cmd_vel while the operator drove: {leaked}"
    turning = _odom_between(odom, sim_t0 + 1.0, odom.last.header.stamp.to_sec())
    assert len(turning) > 10 and max(m.twist.twist.angular.z for m in turning) < -0.4

    # the operator lets go: the twist takes over again after teleop's timeout, then navigation
    _switch_to(sources, cmds, ["nav", "twist"], "twist", "the twist after teleop")
    _switch_to(sources, cmds, ["nav"], "nav", "navigation after the twist")


def _mux_priority(diags):
    """The twist_mux's 'current priority' of its last /diagnostics report, None before the first."""
    for msg in reversed(diags.messages()):
        for st in msg.status:
            if st.name == "twist_mux: Twist mux status":
                values = {kv.key: kv.value for kv in st.values}
                return int(values["current priority"])
    return None


def test_the_emergency_stop_stops_everything(mux_stack, ros_client):
    from diagnostic_msgs.msg import DiagnosticArray
    from std_msgs.msg import Bool

    sources, cmds, odom = mux_stack
    diags = Topic(ros_client, "/diagnostics", DiagnosticArray, keep=50)
    estop = ros_client.Publisher("/emergency_stop", Bool, queue_size=1, latch=True)
    try:
        _switch_to(sources, cmds, ["nav", "twist", "teleop"], "teleop", "the operator's command")
        wait_for(lambda: _mux_priority(diags) == 0, 10, what="the mux's diagnostics, no lock engaged")
        wait_for(lambda: any(abs(m.twist.twist.angular.z) > 0.4 for m in odom.messages()[-5:]), 10,
                 what="the base turning under teleop")

        estop.publish(Bool(data=True))
        diags.clear()
        wait_for(lambda: _mux_priority(diags) == 255, 10, what="the mux reporting the e-stop lock (priority 255)")
        t_locked = time.monotonic()
        sim_locked = odom.last.header.stamp.to_sec()
        # all three keep publishing; watch 3 s (sim = wall at rtf 1): the base brakes within its 0.5 s command
        # timeout plus the deceleration (0.5 rad/s at 1.5 rad/s^2), then stands still
        wait_for(lambda: odom.last.header.stamp.to_sec() >= sim_locked + 3.0, 20, what="3 s of /odom while locked")
        moving = [(round(t - t_locked, 3), v) for t, v, _who in cmds.since(t_locked) if v != (0.0, 0.0)]
        assert not moving, f"commands reached /cmd_vel while the e-stop was pressed: {moving}"
        still = _odom_between(odom, sim_locked + 1.5, sim_locked + 3.0)
        assert len(still) > 10
        assert max(abs(m.twist.twist.linear.x) + abs(m.twist.twist.angular.z) for m in still) == 0.0
        x0, y0 = still[0].pose.pose.position.x, still[0].pose.pose.position.y
        assert max(math.hypot(m.pose.pose.position.x - x0, m.pose.pose.position.y - y0) for m in still) < 1e-6

        # released: the operator's commands reach the base again
        t_release = time.monotonic()
        estop.publish(Bool(data=False))
        wait_for(lambda: cmds.first_of(TELEOP, t_release), 10, what="teleop after the e-stop was released")
    finally:
        estop.unregister()
        diags.close()


def _run_mux(ros_master, name, *args):
    import rospkg

    node = os.path.join(rospkg.RosPack().get_path("advanrobot_sim"), "nodes", "twist_mux")
    return subprocess.run([sys.executable, node, f"__name:={name}", *args], env=ros_master.env(),
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("name, args, message", [
    ("mux_no_topics", ["_locks:=[]"], "'/mux_no_topics/topics' is not set"),
    ("mux_int_timeout", ["_topics:=[{name: nav, topic: /nav/cmd_vel, timeout: 1, priority: 10}]", "_locks:=[]"],
     "'/mux_int_timeout/topics[0].timeout' must be a float"),
    ("mux_lock_no_timeout", ["_topics:=[{name: nav, topic: /nav/cmd_vel, timeout: 0.5, priority: 10}]",
                             "_locks:=[{name: e, topic: /emergency_stop, priority: 255}]"],
     "'/mux_lock_no_timeout/locks[0]' lacks timeout"),
])
def test_bad_parameters_stop_the_node_naming_them(ros_master, name, args, message):
    proc = _run_mux(ros_master, name, *args)
    assert proc.returncode == 1 and message in proc.stderr, proc.stderr
