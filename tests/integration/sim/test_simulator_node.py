"""The simulator node through sim.launch: clock, sensors, tf, driving, camera QR, faults, bad input."""
import math
import pathlib
import subprocess
import time

import pytest

from tests.harness.plugin import wait_for
from tests.integration.sim.conftest import Topic, yaw_of

ROOT = pathlib.Path(__file__).resolve().parents[3]


def test_simulator_comes_up_with_clock_sensors_and_tf(ros_client, sim_launch):
    import tf2_ros
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import BatteryState, LaserScan

    _proc, clock = sim_launch(world="demo_store")
    scan = Topic(ros_client, "/scan", LaserScan)
    odom = Topic(ros_client, "/odom", Odometry)
    battery = Topic(ros_client, "/battery_state", BatteryState)
    diags = Topic(ros_client, "/diagnostics", DiagnosticArray)
    buffer = tf2_ros.Buffer()
    _listener = tf2_ros.TransformListener(buffer)

    # /clock runs faster than the wall clock (target rtf 10; only "faster than real time" is asserted).
    wall0, sim0 = time.monotonic(), clock.last.clock.to_sec()
    wait_for(lambda: clock.last.clock.to_sec() - sim0 > 2 * (time.monotonic() - wall0) + 1.0, 30,
             what="/clock advancing faster than real time")

    wait_for(lambda: scan.count > 5 and odom.count > 5 and battery.count > 0, 30, what="/scan, /odom, /battery_state")
    s = scan.last
    assert s.header.frame_id == "laser_link" and len(s.ranges) == 1081
    assert math.degrees(s.angle_max - s.angle_min) == pytest.approx(270.0, abs=0.01)
    finite = [r for r in s.ranges if math.isfinite(r)]
    assert finite and min(finite) > 0.02                      # the demo store's racks and walls are seen
    o = odom.last
    assert (o.header.frame_id, o.child_frame_id) == ("odom", "base_footprint")
    assert 0.0 < battery.last.percentage <= 1.0

    def lookup(parent, child):
        try:
            return buffer.lookup_transform(parent, child, ros_client.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException):
            return None

    assert wait_for(lambda: lookup("odom", "base_footprint"), 20, what="tf odom -> base_footprint")
    left = wait_for(lambda: lookup("base_footprint", "antenna_1_2"), 20, what="tf base_footprint -> antenna_1_2")
    assert left.transform.translation.y == pytest.approx(0.22) and left.transform.translation.z == pytest.approx(0.72)
    assert yaw_of(left.transform.rotation) == pytest.approx(math.pi / 2)   # boresight to the robot's left
    assert wait_for(lambda: lookup("base_footprint", "laser_link"), 20, what="tf laser_link")
    assert wait_for(lambda: lookup("base_footprint", "camera_color_optical_frame"), 20, what="tf camera frame")

    def clock_status():
        for msg in diags.messages():
            for st in msg.status:
                if st.name.endswith("clock"):
                    return {kv.key: kv.value for kv in st.values}
        return None

    status = wait_for(clock_status, 30, what="simulator clock status on /diagnostics")
    assert float(status["rtf_target"]) == 10.0 and float(status["rtf_measured"]) >= 0.0
    _listener.unregister()
    for t in (scan, odom, battery, diags):
        t.close()


def test_cmd_vel_moves_the_ground_truth(ros_client, sim_launch):
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    sim_launch(world="demo_store", readers="reader_1", laser_rate=10)   # one reader: a faster run
    truth = Topic(ros_client, "/sim/ground_truth", Odometry)
    wait_for(lambda: truth.last is not None, 20, what="/sim/ground_truth")
    start = truth.last.pose.pose.position
    assert truth.last.header.frame_id == "map"
    assert (start.x, start.y) == pytest.approx((0.6, 1.1))     # the world's start_pose
    pub = ros_client.Publisher("/teleop/cmd_vel", Twist, queue_size=1)  # the operator's input of sim.launch's mux
    cmd = Twist()
    cmd.linear.x = 0.4

    def moved():
        pub.publish(cmd)                                   # keep the command alive (timeouts of 0.5 s sim)
        p = truth.last.pose.pose.position
        return math.hypot(p.x - start.x, p.y - start.y) > 1.0

    wait_for(moved, 30, period_s=0.02, what="the base driving 1 m along /teleop/cmd_vel through the twist_mux")
    p = truth.last.pose.pose.position
    assert p.x > start.x + 0.9 and abs(p.y - start.y) < 0.05      # straight ahead along +x
    assert truth.last.twist.twist.linear.x <= 0.5 + 1e-6         # never above the speed limit
    # Without commands the base stops by itself (the /cmd_vel timeout).
    wait_for(lambda: truth.last.twist.twist.linear.x == 0.0, 20, what="the base stopping after the timeout")
    pub.unregister()
    truth.close()


def test_camera_at_the_zone_start_decodes_to_the_zone_payload(ros_client, sim_launch):
    import cv2
    from sensor_msgs.msg import CameraInfo, Image

    from advanrobot_sim.conversions import image_array

    sim_launch(world="demo_store", camera_rate=4, readers="reader_1", laser_rate=10)
    image = Topic(ros_client, "/camera/color/image_raw", Image, keep=3)
    info = Topic(ros_client, "/camera/color/camera_info", CameraInfo, keep=3)
    wait_for(lambda: image.count > 1 and info.count > 0, 30, what="camera images")
    msg = image.last
    assert (msg.encoding, msg.width, msg.height) == ("bgr8", 640, 480)
    assert info.last.K[0] > 0 and info.last.header.frame_id == msg.header.frame_id
    text, _pts, _code = cv2.QRCodeDetector().detectAndDecode(image_array(msg))
    assert text == "ADVANROBOT:demo_store:zone_1"
    image.close()
    info.close()


def test_reader_disconnect_stops_its_reads_and_they_come_back(ros_client, sim_launch, tmp_path):
    import yaml

    from advanrobot_msgs.msg import TagReadArray
    from advanrobot_msgs.srv import InjectFault

    # Session S1: a standing robot keeps reading the same tags (their flags reset after ~2 s). Under the
    # default S2 the tags in reach fall silent once read, and a subscriber that connects after that first
    # burst would see some readers read nothing at all.
    config = yaml.safe_load((ROOT / "src/advanrobot_sim/config/sim.yaml").read_text())
    config["rfid"] = dict(config.get("rfid") or {}, session="S1")
    (tmp_path / "sim_s1.yaml").write_text(yaml.safe_dump(config))
    # In the first aisle, between the racks S01 and S02: every reader's antennas face shelved items.
    _sim, clock = sim_launch(world="demo_store", start_pose="[2.5, 1.1, 0.0]", laser_rate=10,
                             config=tmp_path / "sim_s1.yaml")
    reads = Topic(ros_client, "/rfid/reads", TagReadArray, keep=300)
    ros_client.wait_for_service("sim/inject_fault", 20)
    inject = ros_client.ServiceProxy("sim/inject_fault", InjectFault)

    def readers_seen():
        return {m.reads[0].reader for m in reads.messages() if m.reads}

    wait_for(lambda: {"reader_1", "reader_2", "reader_3"} <= readers_seen(), 60, what="reads from all readers")
    res = inject(fault="reader_disconnect", target="reader_2", enable=True, values=[])
    assert res.success, res.message
    # Reads made before the fault may still be in flight (how many depends on the machine's load): only reads
    # stamped well after it count (sim time; the last /clock seen here lags the simulator's: a margin is kept).
    after_s = clock.last.clock.to_sec() + 2.0
    reads.clear()

    def later():   # batches made after the fault
        return [m for m in reads.messages() if m.header.stamp.to_sec() > after_s]

    wait_for(lambda: len(later()) >= 60 and any(r.reader != "reader_2" for m in later() for r in m.reads), 60,
             what="reads of the other readers after the disconnect")
    assert all(r.reader != "reader_2" for m in later() for r in m.reads)
    res = inject(fault="reader_disconnect", target="reader_2", enable=False, values=[])
    assert res.success
    wait_for(lambda: "reader_2" in {r.reader for m in reads.messages()[-30:] for r in m.reads}, 30,
             what="reader_2 reading again")
    bad = inject(fault="reader_disconnect", target="reader_9", enable=True, values=[])
    assert not bad.success and "reader_9" in bad.message and "reader_1" in bad.message
    reads.close()

    # The fault's localization offset is latched on /sim/localization_offset (the amcl stand-in jumps by its
    # changes): none at start, the values while enabled, none again after.
    from geometry_msgs.msg import Pose2D

    offsets = Topic(ros_client, "/sim/localization_offset", Pose2D)

    def told():
        return [(m.x, m.y, m.theta) for m in offsets.messages()]

    wait_for(lambda: told()[:1] == [(0.0, 0.0, 0.0)], 20, what=lambda: f"the latched start offset, got {told()}")
    assert inject(fault="localization_jump", target="", enable=True, values=[0.5, -0.2, 0.1]).success
    assert inject(fault="localization_jump", target="", enable=False, values=[]).success
    wait_for(lambda: len(told()) >= 3 and told()[-1] == (0.0, 0.0, 0.0), 20,
             what=lambda: f"two changes of the offset, got {told()}")
    assert any(t == pytest.approx((0.5, -0.2, 0.1)) for t in told()[1:-1]), told()
    offsets.close()


def _run_node(ros_master, name, *args):
    import os
    import sys

    import rospkg

    node = os.path.join(rospkg.RosPack().get_path("advanrobot_sim"), "nodes", "simulator")
    return subprocess.run([sys.executable, node, f"__name:={name}", *args], env=ros_master.env(),
                          capture_output=True, text=True, timeout=60)


def test_unknown_world_exits_non_zero_listing_the_known_ones(ros_master):
    proc = _run_node(ros_master, "sim_unknown_world", "_world:=atlantis")
    assert proc.returncode != 0
    assert "unknown world 'atlantis'; known worlds:" in proc.stderr and "library_aisle" in proc.stderr


def test_bad_parameter_exits_non_zero_naming_it(ros_master, tmp_path):
    proc = _run_node(ros_master, "sim_bad_step", "_world:=demo_store", "_step:=-1")
    assert proc.returncode != 0 and "~step" in proc.stderr
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\nfloor: {outline: [[0, 0], [1, 0]]}\n")
    proc = _run_node(ros_master, "sim_broken_world", f"_world:={broken}")
    assert proc.returncode != 0 and str(broken) in proc.stderr and "floor.outline" in proc.stderr
