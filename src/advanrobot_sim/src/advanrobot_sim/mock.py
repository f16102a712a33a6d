"""Test helpers of the navigation stand-ins: small worlds and a kinematic fake of the simulator.

The fake (`python -m advanrobot_sim.mock world:=<name|path|rack_room>`) has the simulator's
interface as docs/ARCHITECTURE.md states it, and nothing else: it publishes /clock (at `~rtf`
times real time, fixed steps), /odom and tf odom→base_footprint, static tf
base_footprint→base_link→laser_link, /scan (a coarse ray-cast laser) and /sim/ground_truth, and
integrates /cmd_vel without dynamics. It exists so that the stand-ins can be tested before and
independently of the real simulator node; it is not that node.
"""
from __future__ import annotations

import math

import numpy as np

from advanrobot_sim.world import parse_world


def rack_room_world(with_obstacle=False):
    """An 8 m x 5 m room with one 3 m rack across the middle (x = 4 m): a path must go round it."""
    data = {
        "name": "rack_room",
        "floor": {"outline": [[0, 0], [8, 0], [8, 5], [0, 5]]},
        "start_pose": [1.0, 2.5, 0.0],
        "racks": [{"id": "rack_a", "pose": [4.0, 2.2, math.pi / 2], "size": [3.0, 0.6, 2.0],
                   "shelf_heights": [0.3, 1.0]}],
        "obstacles": ([{"id": "box", "pose": [6.0, 4.2, 0.0], "size": [0.6, 1.6], "movable": True}]
                      if with_obstacle else []),
    }
    return parse_world(data, source="<rack_room>")


def resolve_world(name):
    from advanrobot_sim.world import load_world

    if name == "rack_room":
        return rack_room_world()
    return load_world(name)


def raycast(segments, x, y, angles, range_max):
    """Ranges [m] from (x, y) along world angles to the nearest segment (inf when nothing in range)."""
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    x0, y0, x1, y1 = (segments[:, k][None, :] for k in range(4))
    ex, ey = x1 - x0, y1 - y0
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((x0 - x) * ey - (y0 - y) * ex) / denom
        u = ((x0 - x) * dy - (y0 - y) * dx) / denom
    ok = (np.abs(denom) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    t = np.where(ok, t, np.inf).min(axis=1)
    return np.where(t <= range_max, t, np.inf)


class KinematicBase:
    """Unicycle integration of (v, w) with true pose and odometry (odometry = truth from the start pose)."""

    def __init__(self, start_pose):
        self.truth = tuple(float(v) for v in start_pose)
        self.odom = (0.0, 0.0, 0.0)
        self.v = 0.0
        self.w = 0.0

    def step(self, dt):
        for attr in ("truth", "odom"):
            x, y, yaw = getattr(self, attr)
            yaw_mid = yaw + 0.5 * self.w * dt
            setattr(self, attr, (x + self.v * dt * math.cos(yaw_mid), y + self.v * dt * math.sin(yaw_mid),
                                 (yaw + self.w * dt + math.pi) % (2 * math.pi) - math.pi))


def main():
    """The fake simulator node (for integration tests of the stand-ins only)."""
    import sys
    import time

    import rospy
    import tf2_ros
    from geometry_msgs.msg import TransformStamped, Twist
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan

    from advanrobot_common.subscriptions import SubscriptionRepair
    from advanrobot_sim import nav_conversions as conv

    rospy.init_node("sim")
    SubscriptionRepair.for_node(rospy).start()
    world = resolve_world(rospy.get_param("~world", "rack_room"))
    rtf = float(rospy.get_param("~rtf", 5.0))
    step_s = float(rospy.get_param("~step", 0.02))
    start = rospy.get_param("~start", world.start_pose.as_list())
    base = KinematicBase(start)
    segs = world.segments()
    n_beams, fov = 271, math.radians(270)
    angle_min, angle_inc = -fov / 2, fov / (n_beams - 1)
    laser_offset = 0.18
    state = {"cmd": (0.0, 0.0), "cmd_t": 0.0}
    sim_t = 1.0

    def on_cmd(msg):
        state["cmd"] = (msg.linear.x, msg.angular.z)
        state["cmd_t"] = sim_t

    clock_pub = rospy.Publisher("/clock", Clock, queue_size=10)
    odom_pub = rospy.Publisher("/odom", Odometry, queue_size=10)
    gt_pub = rospy.Publisher("/sim/ground_truth", Odometry, queue_size=10)
    scan_pub = rospy.Publisher("/scan", LaserScan, queue_size=10)
    rospy.Subscriber("/cmd_vel", Twist, on_cmd, queue_size=10)
    tfb = tf2_ros.TransformBroadcaster()
    stb = tf2_ros.StaticTransformBroadcaster()
    statics = []
    for parent, child, xyz in (("base_footprint", "base_link", (0, 0, 0.05)),
                               ("base_link", "laser_link", (laser_offset, 0, 0.20))):
        t = TransformStamped()
        t.header.stamp = rospy.Time.from_sec(sim_t)
        t.header.frame_id, t.child_frame_id = parent, child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
        t.transform.rotation.w = 1.0
        statics.append(t)
    stb.sendTransform(statics)
    next_scan = sim_t
    wall_next = time.monotonic()
    while not rospy.is_shutdown():
        sim_t += step_s
        stamp = rospy.Time.from_sec(sim_t)
        clock_pub.publish(Clock(clock=stamp))
        v, w = state["cmd"] if sim_t - state["cmd_t"] < 0.5 else (0.0, 0.0)  # cmd_vel timeout like a base
        base.v, base.w = v, w
        base.step(step_s)
        odom_pub.publish(conv.odometry_msg(base.odom, v, w, "odom", "base_footprint", stamp))
        gt_pub.publish(conv.odometry_msg(base.truth, v, w, "map", "base_footprint", stamp))
        tfb.sendTransform(conv.transform_msg(base.odom, "odom", "base_footprint", stamp))
        if sim_t >= next_scan:
            next_scan += 0.1
            x, y, yaw = base.truth
            lx, ly = x + laser_offset * math.cos(yaw), y + laser_offset * math.sin(yaw)
            ranges = raycast(segs, lx, ly, yaw + angle_min + angle_inc * np.arange(n_beams), 10.0)
            scan = LaserScan(angle_min=angle_min, angle_max=-angle_min, angle_increment=angle_inc,
                             range_min=0.05, range_max=10.0, scan_time=0.1, ranges=ranges.tolist())
            scan.header.stamp, scan.header.frame_id = stamp, "laser_link"
            scan_pub.publish(scan)
        wall_next += step_s / rtf
        delay = wall_next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        else:
            wall_next = time.monotonic()
    sys.exit(0)


if __name__ == "__main__":
    main()
