"""Fakes of the nodes the mission manager talks to, for tests (never used on a robot).

`python -m mission_manager.mock nav_stack [_param:=value ...]` runs, in one node:
- `goal_dispatcher` (DispatchWaypointsAction): "reaches" each waypoint after ~waypoint_s [s], skipping every
  ~skip_every-th one (0: none), moving the fake robot there;
- `move_base` (MoveBaseAction): reaches the target after ~cross_s [s];
- `change_map` (nav_msgs/LoadMap), `rfid_driven_nav/activate` (SetBool), `rfid_driven_nav/reset` (Trigger), and
  rfid_driven_nav's dynamic_reconfigure server (its parameters and defaults; every change is an event);
- `/rfid_nav/state` with inventory_size = distinct EPCs on /rfid/reads since the last reset (JOURNEY/DISABLED);
- when ~reads is true, one batch on /rfid/reads per reached waypoint (~tags_per_waypoint new EPCs; with
  ~same_tags true the same EPCs for the same zone and waypoint in every mission, as a store's shelves);
- the fake robot pose as tf map->base_footprint, /odom and /amcl_pose;
- `fake_nav/events` (std_srvs/Trigger): message = JSON list of the calls received, in order.
`python -m mission_manager.mock goal_profiler [_pose:=[x, y, yaw]]` fakes `goal_profiler/recording` (writes 3
waypoints) and the mapping node's robot pose: tf map->base_footprint at ~pose (static, default the origin);
`python -m mission_manager.mock camera _payload:=P _delay_s:=D` publishes a blank image, then P's QR code;
`python -m mission_manager.mock map_saver -f BASENAME` writes a 10 x 10 map_server map; its `image:` is BASENAME.pgm
as given (absolute when BASENAME is), as map_saver writes it.
"""
import json
import math
import os
import sys
import threading
import zlib

import cv2
import numpy as np
import yaml


def render_qr(payload, size_px=(640, 480), code_px=200, centre=(0.5, 0.5), angle_deg=0.0, blur_sigma=0.0):
    """A grey image of a wall with the QR code of `payload` at `centre` (fractions of width and height)."""
    width, height = size_px
    image = np.full((height, width), 190, np.uint8)
    if payload:
        code = cv2.QRCodeEncoder.create().encode(payload)
        code = cv2.resize(code, (code_px, code_px), interpolation=cv2.INTER_NEAREST)
        code = cv2.copyMakeBorder(code, 16, 16, 16, 16, cv2.BORDER_CONSTANT, value=255)
        side = code.shape[0]
        x0 = int(round(centre[0] * width - side / 2))
        y0 = int(round(centre[1] * height - side / 2))
        if x0 < 0 or y0 < 0 or x0 + side > width or y0 + side > height:
            raise ValueError("the code does not fit in the image at that centre")
        image[y0:y0 + side, x0:x0 + side] = code
        if angle_deg:
            rot = cv2.getRotationMatrix2D((centre[0] * width, centre[1] * height), angle_deg, 1.0)
            image = cv2.warpAffine(image, rot, (width, height), borderValue=190)
    if blur_sigma:
        image = cv2.GaussianBlur(image, (0, 0), blur_sigma)
    return image


def write_map(basename, size_cells=10, resolution_m=0.05):
    """A small free map in map_server format: <basename>.pgm and <basename>.yaml."""
    cv2.imwrite(basename + ".pgm", np.full((size_cells, size_cells), 254, np.uint8))
    with open(basename + ".yaml", "w") as f:
        yaml.safe_dump({"image": os.path.basename(basename) + ".pgm", "resolution": resolution_m,
                        "origin": [0.0, 0.0, 0.0], "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}, f)


def write_site(root, zones=("zone_1", "zone_2", "zone_3"), mapped=True, waypoints_per_zone=3, site="test_store"):
    """A site folder under `root` (pathlib.Path): zones 4 m long along x; maps and waypoints when `mapped`."""
    data = {"site": site, "zones": []}
    for i, name in enumerate(zones):
        data["zones"].append({"name": name, "qr_payload": f"ADVANROBOT:{site}:{name}",
                              "start": [4.0 * i, 0.0, 0.0], "end": [4.0 * (i + 1), 0.0, 0.0],
                              "marker": [4.0 * i, -1.0, 1.57]})
        if mapped:
            folder = root / "zones" / name
            folder.mkdir(parents=True, exist_ok=True)
            write_map(str(folder / "map"))
            wps = [{"x": 4.0 * i + 1.0 + k, "y": 0.5, "yaw": 0.0} for k in range(waypoints_per_zone)]
            (folder / "waypoints.yaml").write_text(yaml.safe_dump({"zone": name, "frame_id": "map",
                                                                   "recorded_at": "2026-12-13T20:00:00Z",
                                                                   "waypoints": wps}))
    (root / "site.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return root


class _FakeNavStack:
    def __init__(self):
        import actionlib
        import rospy
        import tf2_ros
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from move_base_msgs.msg import MoveBaseAction
        from nav_msgs.msg import Odometry
        from nav_msgs.srv import LoadMap
        from std_srvs.srv import SetBool, Trigger

        from advanrobot_common.shutdown import stop_action_status_at_shutdown
        from advanrobot_msgs.msg import DispatchWaypointsAction, NavControlState, TagReadArray

        self.rospy = rospy
        self.waypoint_s = float(rospy.get_param("~waypoint_s", 0.2))
        self.cross_s = float(rospy.get_param("~cross_s", 0.2))
        self.skip_every = int(rospy.get_param("~skip_every", 0))
        self.reads = bool(rospy.get_param("~reads", True))
        self.tags_per_waypoint = int(rospy.get_param("~tags_per_waypoint", 2))
        self.same_tags = bool(rospy.get_param("~same_tags", False))
        self.events = []
        self.lock = threading.Lock()
        self.pose = (0.0, 0.0, 0.0)
        self._last_stamp = None
        self.enabled = False
        self.seen = set()
        self.tag_serial = 0
        self._nav_config = _nav_defaults()
        self.tf = tf2_ros.TransformBroadcaster()
        self.odom_pub = rospy.Publisher("/odom", Odometry, queue_size=10)
        self.amcl_pub = rospy.Publisher("/amcl_pose", PoseWithCovarianceStamped, queue_size=10)
        self.state_pub = rospy.Publisher("/rfid_nav/state", NavControlState, queue_size=10)
        self.reads_pub = rospy.Publisher("/rfid/reads", TagReadArray, queue_size=50)
        rospy.Subscriber("/rfid/reads", TagReadArray, self._on_reads, queue_size=50)
        rospy.Subscriber("/initialpose", PoseWithCovarianceStamped, self._on_initial_pose, queue_size=5)
        rospy.Service("change_map", LoadMap, self._on_change_map)
        rospy.Service("rfid_driven_nav/activate", SetBool, self._on_activate)
        rospy.Service("rfid_driven_nav/reset", Trigger, self._on_reset)
        rospy.Service("fake_nav/events", Trigger, self._on_events)
        self._reconfigure = _reconfigure_server(self._on_reconfigure)
        self.dispatcher = actionlib.SimpleActionServer("goal_dispatcher", DispatchWaypointsAction, self._dispatch,
                                                       auto_start=False)
        self.move_base = actionlib.SimpleActionServer("move_base", MoveBaseAction, self._move_base, auto_start=False)
        self.dispatcher.start()
        self.move_base.start()
        for server in (self.dispatcher, self.move_base):
            stop_action_status_at_shutdown(rospy, server)
        rospy.Timer(rospy.Duration(0.1), self._tick)

    def _event(self, *event):
        with self.lock:
            self.events.append(list(event))

    # services and topics
    def _on_change_map(self, req):
        from nav_msgs.srv import LoadMapResponse

        self._event("change_map", req.map_url)
        ok = os.path.isfile(req.map_url)
        return LoadMapResponse(result=0 if ok else 1)

    def _on_initial_pose(self, msg):
        p = msg.pose.pose
        yaw = 2.0 * math.atan2(p.orientation.z, p.orientation.w)
        self.pose = (p.position.x, p.position.y, yaw)
        self._event("initialpose", round(p.position.x, 3), round(p.position.y, 3), round(yaw, 3))

    def _on_activate(self, req):
        from std_srvs.srv import SetBoolResponse

        self.enabled = req.data
        self._event("rfid_activate", bool(req.data))
        return SetBoolResponse(success=True, message="active" if req.data else "idle")

    def _on_reset(self, _req):
        from std_srvs.srv import TriggerResponse

        with self.lock:
            self.seen.clear()
        self._event("rfid_reset")
        return TriggerResponse(success=True, message="inventory cleared")

    def _on_reconfigure(self, config, _level):
        changed = {k: config[k] for k in config if k in self._nav_config and config[k] != self._nav_config[k]}
        self._nav_config.update(changed)
        if changed:
            self._event("rfid_configure", changed)
        return config

    def _on_events(self, _req):
        from std_srvs.srv import TriggerResponse

        with self.lock:
            return TriggerResponse(success=True, message=json.dumps(self.events))

    def _on_reads(self, msg):
        with self.lock:
            self.seen.update(r.epc for r in msg.reads)

    # fake robot motion and readers
    def _tick(self, _event):
        from advanrobot_msgs.msg import NavControlState

        self._publish_pose()
        with self.lock:
            size = len(self.seen)
        self.state_pub.publish(NavControlState(state=NavControlState.JOURNEY if self.enabled else
                                               NavControlState.DISABLED, inventory_size=size))

    def _publish_pose(self):
        from geometry_msgs.msg import PoseWithCovarianceStamped, Quaternion, TransformStamped
        from nav_msgs.msg import Odometry

        rospy = self.rospy
        x, y, yaw = self.pose
        now = rospy.Time.now()
        if now == self._last_stamp:   # sim time may not have moved since the last tick
            return
        self._last_stamp = now
        q = Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = now, "map", "base_footprint"
        t.transform.translation.x, t.transform.translation.y, t.transform.rotation = x, y, q
        self.tf.sendTransform(t)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = now, "odom", "base_footprint"
        odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.orientation = x, y, q
        self.odom_pub.publish(odom)
        amcl = PoseWithCovarianceStamped()
        amcl.header.stamp, amcl.header.frame_id = now, "map"
        amcl.pose.pose = odom.pose.pose
        self.amcl_pub.publish(amcl)

    def _emit_reads(self, zone="", index=0):
        from advanrobot_msgs.msg import TagRead, TagReadArray

        rospy = self.rospy
        batch = TagReadArray()
        batch.header.stamp = rospy.Time.now()
        for k in range(self.tags_per_waypoint):
            if self.same_tags:   # the zone's shelves: the same tags at the same waypoint in every mission
                epc = f"3034{zlib.crc32(zone.encode()):08X}{index * self.tags_per_waypoint + k:012X}"
            else:
                self.tag_serial += 1
                epc = f"30340000000000000000{self.tag_serial:04X}"
            for rssi in (-60.0, -52.5):
                batch.reads.append(TagRead(stamp=rospy.Time.now(), epc=epc,
                                           reader="reader_1", antenna=1, antenna_frame="antenna_1_1", rssi=rssi,
                                           phase=1.0, frequency=865700))
        self.reads_pub.publish(batch)

    def _wait(self, server, seconds):
        """Sleeps `seconds` of ROS time; False when preempted."""
        rospy = self.rospy
        end = rospy.get_time() + seconds
        while rospy.get_time() < end and not rospy.is_shutdown():
            if server.is_preempt_requested():
                return False
            rospy.sleep(0.02)
        return not server.is_preempt_requested()

    def _dispatch(self, goal):
        from advanrobot_msgs.msg import DispatchWaypointsFeedback, DispatchWaypointsResult

        n = len(goal.waypoints)
        self._event("dispatch", goal.zone, n)
        reached, skipped = 0, []
        for i, wp in enumerate(goal.waypoints):
            if not self._wait(self.dispatcher, self.waypoint_s):
                self._event("dispatch_cancelled", goal.zone, i)
                self.dispatcher.set_preempted(DispatchWaypointsResult(total=n, reached=reached, skipped=len(skipped),
                                                                      skipped_indices=skipped, message="cancelled"))
                return
            if self.skip_every and (i + 1) % self.skip_every == 0:
                skipped.append(i)
            else:
                reached += 1
                p = wp.pose
                self.pose = (p.position.x, p.position.y, 2.0 * math.atan2(p.orientation.z, p.orientation.w))
                # at once, not at the next 0.1 s tick: two waypoints within one tick would make one 2 m step,
                # which the mission manager's odometer takes for a relocalisation and does not count
                self._publish_pose()
                if self.reads:
                    self._emit_reads(goal.zone, i)
            self.dispatcher.publish_feedback(DispatchWaypointsFeedback(index=i, reached=reached, skipped=len(skipped),
                                                                       remaining=n - i - 1))
        self.dispatcher.set_succeeded(DispatchWaypointsResult(total=n, reached=reached, skipped=len(skipped),
                                                              skipped_indices=skipped, message=f"fake: {goal.zone}"))

    def _move_base(self, goal):
        p = goal.target_pose.pose
        yaw = 2.0 * math.atan2(p.orientation.z, p.orientation.w)
        self._event("move_base", round(p.position.x, 3), round(p.position.y, 3), round(yaw, 3))
        if not self._wait(self.move_base, self.cross_s):
            self._event("move_base_cancelled")
            self.move_base.set_preempted()
            return
        self.pose = (p.position.x, p.position.y, yaw)
        self.move_base.set_succeeded()


def _nav_defaults():
    from rfid_driven_nav.reconfigure import config_type

    return dict(config_type().defaults)


def _reconfigure_server(callback):
    """rfid_driven_nav's dynamic_reconfigure server, under its name, with its parameters and defaults."""
    from dynamic_reconfigure.server import Server

    from rfid_driven_nav.reconfigure import config_type

    return Server(config_type(), callback, namespace="/rfid_driven_nav")


def _fake_goal_profiler():
    import rospy
    import tf2_ros
    from geometry_msgs.msg import TransformStamped

    from advanrobot_msgs.srv import SetRecording, SetRecordingResponse

    state = {"zone": None}
    x, y, yaw = (float(v) for v in rospy.get_param("~pose", [0.0, 0.0, 0.0]))
    pose = TransformStamped()
    pose.header.stamp, pose.header.frame_id, pose.child_frame_id = rospy.Time.now(), "map", "base_footprint"
    pose.transform.translation.x, pose.transform.translation.y = x, y
    pose.transform.rotation.z, pose.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    state["tf"] = tf2_ros.StaticTransformBroadcaster()
    state["tf"].sendTransform(pose)

    def on_recording(req):
        if req.start:
            state["zone"] = req.zone
            return SetRecordingResponse(success=True, message=f"recording {req.zone}")
        if state["zone"] is None:
            return SetRecordingResponse(success=False, message="not recording")
        waypoints = [{"x": float(i), "y": 0.5, "yaw": 0.0} for i in range(3)]
        with open(req.output_file, "w") as f:
            yaml.safe_dump({"zone": state["zone"], "frame_id": "map", "recorded_at": "2026-12-13T20:00:00Z",
                            "waypoints": waypoints}, f)
        state["zone"] = None
        return SetRecordingResponse(success=True, message="saved", waypoints=len(waypoints), distance=2.0)

    rospy.Service("goal_profiler/recording", SetRecording, on_recording)


def _fake_camera():
    import rospy
    from sensor_msgs.msg import Image

    from mission_manager.conversions import array_to_image

    payload = rospy.get_param("~payload", "")
    delay_s = float(rospy.get_param("~delay_s", 1.0))
    pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=1)
    blank, coded = array_to_image(render_qr("")), array_to_image(render_qr(payload))
    start = rospy.get_time()

    def tick(_event):
        pub.publish(coded if rospy.get_time() - start >= delay_s else blank)

    rospy.Timer(rospy.Duration(0.2), tick)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        sys.exit("usage: python -m mission_manager.mock {nav_stack|goal_profiler|camera|map_saver -f BASENAME}")
    if argv[0] == "map_saver":
        if len(argv) < 3 or argv[1] != "-f":
            sys.exit("usage: python -m mission_manager.mock map_saver -f BASENAME")
        write_map(argv[2])
        with open(argv[2] + ".yaml") as f:
            meta = yaml.safe_load(f)
        meta["image"] = argv[2] + ".pgm"
        with open(argv[2] + ".yaml", "w") as f:
            yaml.safe_dump(meta, f)
        return
    import rospy

    from advanrobot_common.subscriptions import SubscriptionRepair

    rospy.init_node(f"fake_{argv[0]}", argv=argv)
    SubscriptionRepair.for_node(rospy).start()
    {"nav_stack": _FakeNavStack, "goal_profiler": _fake_goal_profiler, "camera": _fake_camera}[argv[0]]()
    rospy.spin()


if __name__ == "__main__":
    main()
