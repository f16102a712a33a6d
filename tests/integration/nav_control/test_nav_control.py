"""rfid_driven_nav through ROS: TWIST above th_twist, JOURNEY below th_journey, the twist on /rfid_nav/cmd_vel
(the twist_mux's input), the live store, ~enable, ~reset, reconfigure and refusal of bad parameters."""
import itertools

import pytest

from tests.harness.plugin import wait_for

# started active, as a mission manager's ~activate would make it (the node alone starts idle: test below)
NODE = ["rosrun", "rfid_driven_nav", "rfid_driven_nav", "_start_active:=true"]


class Recorder:
    def __init__(self):
        self.items = []

    def __call__(self, msg):
        self.items.append(msg)

    @property
    def last(self):
        return self.items[-1] if self.items else None


@pytest.fixture
def nav(ros_client, spawn, tmp_path):
    from geometry_msgs.msg import Twist
    from std_msgs.msg import String

    from advanrobot_msgs.msg import NavControlState, TagReadArray

    rospy = ros_client
    states, cmds, store = Recorder(), Recorder(), Recorder()
    subs = [rospy.Subscriber("/rfid_nav/state", NavControlState, states),
            rospy.Subscriber("/rfid_nav/cmd_vel", Twist, cmds),
            rospy.Subscriber("/rfid_driven_nav/store_path", String, store)]
    pub = rospy.Publisher("/rfid/reads", TagReadArray, queue_size=100)
    proc = spawn([*NODE, "_th_twist:=5.0", "_th_journey:=2.0", "_window_s:=1.0", "_start_in_twist:=false",
                         "_control_rate_hz:=20.0", "_twist_amplitude_rad:=0.2", "_twist_angular_speed_rad_s:=1.0",
                         "_state_rate_hz:=5.0", f"_store_dir:={tmp_path}"], name="rfid_driven_nav")
    wait_for(lambda: states.last is not None and store.last is not None and pub.get_num_connections() > 0, 30,
             what=f"the node's first state, store path and /rfid/reads subscription\n{proc.log_tail()}")
    yield rospy, pub, states, cmds, store, proc
    for sub in subs:
        sub.unregister()
    pub.unregister()


def batch(rospy, *epcs):
    from advanrobot_msgs.msg import TagRead, TagReadArray

    msg = TagReadArray()
    msg.header.stamp = rospy.Time.now()
    msg.reads = [TagRead(stamp=msg.header.stamp, epc=epc, reader="reader_1", antenna=2, antenna_frame="antenna_1_2",
                         rssi=-60.0, phase=0.0, frequency=865700) for epc in epcs]
    return msg


def publish_until(rospy, pub, make_epcs, predicate, timeout_s, what):
    """Publish one batch every 0.1 s (wall) until `predicate` holds: a controlled read rate."""
    def step():
        pub.publish(batch(rospy, *make_epcs()))
        return predicate()
    return wait_for(step, timeout_s, period_s=0.1, what=what)


def test_twist_journey_cycle_store_enable_reset(nav):
    from std_srvs.srv import SetBool, Trigger

    from advanrobot_msgs.msg import NavControlState
    from rfid_driven_nav.store import read_inventory

    rospy, pub, states, cmds, store, proc = nav
    assert states.last.state == NavControlState.JOURNEY
    serial = itertools.count()
    new_epcs = lambda: [f"E{next(serial):023d}"]  # noqa: E731 - one new EPC per batch: R = 10 items/s
    publish_until(rospy, pub, new_epcs, lambda: states.last.state == NavControlState.TWIST, 20,
                  "TWIST with R = 10 items/s > th_twist = 5")
    twist = states.last
    assert twist.new_read_rate >= 5.0 and "th_twist=5" in twist.reason
    # while twisting, /rfid_nav/cmd_vel (the twist_mux input) turns in place both ways (period 0.8 s)
    start = len(cmds.items)
    publish_until(rospy, pub, new_epcs, lambda: {(c.angular.z > 0) - (c.angular.z < 0) for c in cmds.items[start:]}
                  >= {1, -1}, 10, "the twist to turn both ways on /rfid_nav/cmd_vel")
    assert all(c.linear.x == 0.0 and abs(c.angular.z) <= 1.0 + 1e-6 for c in cmds.items[start:])
    # duplicates only: R falls to 0 <= th_journey -> JOURNEY, and the last command is a stop
    publish_until(rospy, pub, lambda: ["E" + "0" * 23], lambda: states.last.state == NavControlState.JOURNEY, 20,
                  "JOURNEY with R = 0 < th_journey = 2")
    wait_for(lambda: cmds.last.angular.z == 0.0, 5, what="a zero Twist on leaving TWIST")
    seen = states.last.inventory_size
    rows = read_inventory(store.last.data)
    assert len(rows) == seen and rows[0].epc == "E" + "0" * 23 and rows[0].antenna == "antenna_1_2"
    # the duplicates are counted too, batched at most store_flush_s = 1 s
    wait_for(lambda: read_inventory(store.last.data)[0].count > 1, 5, what="duplicate reads counted in the store")

    enable = rospy.ServiceProxy("/rfid_driven_nav/enable", SetBool)
    assert enable(False).success
    wait_for(lambda: states.last.state == NavControlState.DISABLED, 5, what="DISABLED after ~enable false")
    burst = itertools.count()
    publish_until(rospy, pub, lambda: [f"D{next(burst):023d}" for _ in range(5)],
                  lambda: states.last.inventory_size >= seen + 50, 20, "reads counted while disabled")
    assert states.last.state == NavControlState.DISABLED

    old_path = store.last.data
    reply = rospy.ServiceProxy("/rfid_driven_nav/reset", Trigger)()
    assert reply.success and reply.message != old_path
    wait_for(lambda: store.last.data == reply.message and states.last.inventory_size == 0, 5, what="reset")
    assert len(read_inventory(old_path)) >= seen + 50  # the old inventory stays on disk
    assert proc.running()


def test_idle_until_activated_and_configuration_a_survives_a_mission(ros_client, spawn, tmp_path):
    """Started alone (no mission yet) the node never moves the base, however many new tags it reads; ~activate
    (the mission manager entering a zone) starts the decisions; with ~enable false (configuration A, the
    operator's setting) an activated zone stays DISABLED: a mission does not turn A into C."""
    from geometry_msgs.msg import Twist
    from std_srvs.srv import SetBool

    from advanrobot_msgs.msg import NavControlState, TagReadArray

    rospy = ros_client
    states, cmds = Recorder(), Recorder()
    subs = [rospy.Subscriber("/rfid_nav/state", NavControlState, states),
            rospy.Subscriber("/rfid_nav/cmd_vel", Twist, cmds)]
    pub = rospy.Publisher("/rfid/reads", TagReadArray, queue_size=100)
    proc = spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", "_th_twist:=5.0", "_th_journey:=2.0",
                  "_control_rate_hz:=20.0", f"_store_dir:={tmp_path}"], name="rfid_driven_nav_idle")
    try:
        wait_for(lambda: states.last is not None and pub.get_num_connections() > 0, 30,
                 what=lambda: f"the node's first state and /rfid/reads subscription\n{proc.log_tail()}")
        assert states.last.state == NavControlState.DISABLED and "~activate" in states.last.reason
        serial = itertools.count()
        new_epcs = lambda: [f"F{next(serial):023d}"]  # noqa: E731 - R = 10 items/s > th_twist
        publish_until(rospy, pub, new_epcs, lambda: states.last.inventory_size >= 20, 20, "reads while idle")
        assert all(m.state == NavControlState.DISABLED for m in states.items)   # reads counted, never a TWIST
        assert not [c for c in cmds.items if c.angular.z != 0.0 or c.linear.x != 0.0]

        activate = rospy.ServiceProxy("/rfid_driven_nav/activate", SetBool)
        enable = rospy.ServiceProxy("/rfid_driven_nav/enable", SetBool)
        assert activate(True).success
        publish_until(rospy, pub, new_epcs, lambda: states.last.state == NavControlState.TWIST, 20,
                      "TWIST once activated")
        assert activate(False).success
        wait_for(lambda: states.last.state == NavControlState.DISABLED, 5, what="DISABLED after ~activate false")
        wait_for(lambda: cmds.last is not None and cmds.last.angular.z == 0.0, 5, what="a stop on leaving TWIST")

        assert enable(False).success             # the operator chooses configuration A
        assert activate(True).success            # then a mission enters a zone
        start = len(states.items)
        publish_until(rospy, pub, new_epcs, lambda: len(states.items) > start + 10, 20, "states in the zone")
        assert all(m.state == NavControlState.DISABLED for m in states.items[start:])
        assert "configuration A" in states.last.reason
        assert proc.running()
    finally:
        for sub in subs:
            sub.unregister()
        pub.unregister()


def test_reconfigure_applies_valid_and_refuses_invalid(nav):
    import dynamic_reconfigure.client

    rospy, _pub, states, _cmds, _store, _proc = nav
    client = dynamic_reconfigure.client.Client("/rfid_driven_nav", timeout=10)
    applied = client.update_configuration({"th_twist": 16.0, "th_journey": 8.0})
    assert (applied["th_twist"], applied["th_journey"]) == (16.0, 8.0)
    wait_for(lambda: (states.last.th_twist, states.last.th_journey) == (16.0, 8.0), 5, what="new thresholds")
    refused = client.update_configuration({"th_journey": 20.0})
    assert refused["th_journey"] == 8.0
    refused = client.update_configuration({"window_s": -1.0})
    assert refused["window_s"] == 1.0
    client.close()


def test_bad_parameter_exits_non_zero_naming_it(ros_client, spawn, tmp_path):
    proc = spawn([*NODE, "_th_twist:=1.0", "_th_journey:=3.0", f"_store_dir:={tmp_path}"], name="bad_nav")
    wait_for(lambda: not proc.running(), 30, what="the node to refuse th_journey >= th_twist")
    assert proc.returncode() == 2
    assert "parameter 'th_journey'" in proc.log_tail()


def test_auto_thresholds_follow_the_measured_density(ros_client, spawn, tmp_path):
    """threshold_mode auto: after auto_horizon_m of travel (tf map -> base_footprint) th_twist = f * rho * v."""
    import tf2_ros
    from geometry_msgs.msg import TransformStamped

    from advanrobot_msgs.msg import NavControlState, TagReadArray

    rospy = ros_client
    states = Recorder()
    sub = rospy.Subscriber("/rfid_nav/state", NavControlState, states)
    pub = rospy.Publisher("/rfid/reads", TagReadArray, queue_size=100)
    proc = spawn([*NODE, "_threshold_mode:=auto", "_th_twist:=1000.0", "_th_journey:=999.0", "_start_in_twist:=false",
                  "_auto_twist_fraction:=2.0", "_auto_journey_ratio:=0.25", "_auto_horizon_m:=0.5",
                  f"_store_dir:={tmp_path}"], name="rfid_driven_nav_auto")
    wait_for(lambda: states.last is not None and pub.get_num_connections() > 0, 30,
             what=f"the node's first state\n{proc.log_tail()}")
    assert (states.last.th_twist, states.last.th_journey) == (1000.0, 999.0)  # the fixed pair before calibration
    broadcaster = tf2_ros.TransformBroadcaster()
    serial = itertools.count()
    t0 = rospy.get_time()

    def step():
        # the base moves along x at 0.5 m/s; 2 new EPCs per 0.1 s = 40 new ids per metre
        transform = TransformStamped()
        transform.header.stamp = rospy.Time.now()
        transform.header.frame_id, transform.child_frame_id = "map", "base_footprint"
        transform.transform.translation.x = 0.5 * (rospy.get_time() - t0)
        transform.transform.rotation.w = 1.0
        broadcaster.sendTransform(transform)
        pub.publish(batch(rospy, *[f"F{next(serial):023d}" for _ in range(2)]))
        return states.last.th_twist < 1000.0

    wait_for(step, 30, period_s=0.1, what=f"automatic thresholds after 0.5 m of travel\n{proc.log_tail()}")
    wait_for(lambda: step() and rospy.get_time() - t0 > 3.0, 10, period_s=0.1, what="3 s of travel")
    # rho = 40 items/m, v = 0.5 m/s: th_twist = 2 * 40 * 0.5 = 40 items/s, above R = 20: the base never stops
    assert 30.0 < states.last.th_twist < 50.0, states.last
    assert states.last.state == NavControlState.JOURNEY
    assert abs(states.last.th_journey - 0.25 * states.last.th_twist) < 1e-3
    sub.unregister()
    pub.unregister()
