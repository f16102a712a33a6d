"""`map_truth`: the simulator's ground truth in the frame of the map being served (simulation only).

The amcl stand-in takes its estimate from a ground truth; real amcl localises against the map, in that map's frame,
whatever its origin. This node gives the stand-in that: it follows /map (map_server's, after each change_map),
takes where the map's frame lies in the world from the simulator's record of it, and republishes /sim/ground_truth
expressed in that frame. The record: the mapping stand-in knows its frame exactly, map_saver keeps it beside the
map (`<map>.sim_frame.yaml`), and map_server's stand-in publishes it with each map it serves
(`/sim/served_map_frame`, stamped as that /map). Only a map without a record (a map made by the real gmapping;
a world plan is found at the identity at once) is laid on the world by a search (`map_alignment.MapAligner`, around
the last accepted pose or the one an /initialpose implies). While the believed frame fits the
served map, an /initialpose changes nothing here (a wrong one is the amcl stand-in's to converge from); when it does
not (a map of another mapping run), the frame the /initialpose implies is believed at once (the truth is then given
as if the robot were where it says, as amcl believes it) until the alignment, about a second of wall time,
corrects it. Before any map fits and any
/initialpose came, nothing is published.

| kind | name | type | notes |
|---|---|---|---|
| sub | `map` | nav_msgs/OccupancyGrid | the map being served |
| sub | `initialpose` | geometry_msgs/PoseWithCovarianceStamped | where the robot is said to be, in the map frame |
| sub | `/sim/ground_truth` | nav_msgs/Odometry | world frame |
| sub | `/sim/served_map_frame` | geometry_msgs/PoseStamped | the served map's frame in the world, stamped as its /map |
| pub | `~output` (`/sim/ground_truth_map`) | nav_msgs/Odometry | the truth in the map's frame (frame `map`) |
| param | `~world` | str | the world (default: the simulator's `/simulator/world`) |
"""
from __future__ import annotations

import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_sim import nav_conversions as conv
from advanrobot_sim.map_alignment import MapAligner, hint_from_initial_pose
from advanrobot_sim.se2 import compose, inverse
from advanrobot_sim.world import WorldError, load_world


class MapTruthNode:
    def __init__(self):
        self._lock = threading.Lock()
        self._align_lock = threading.Lock()   # one alignment at a time (map and initialpose callbacks)
        self._frame = None       # pose of the served map's frame in the world, None while unknown
        self._last_frame = (0.0, 0.0, 0.0)   # hint for the next map: a plan in the world frame fits at once
        self._map = None
        self._truth = None
        self._pose_hint = None   # the map frame's pose in the world implied by the last /initialpose
        self._records = {}       # /map stamp (s) -> the served map frame's recorded pose in the world, or None
        self._recorded = False   # the current frame is the simulator's record (exact: no search, no hints)
        self._waiting = None     # (map, stamp) still waiting for its record
        self._map_stamp = None   # stamp (s) of the map being served

    def setup(self, wait_s=60.0):
        self._guard = ShutdownGuard.for_node(rospy)
        # the simulator's launch (robot.launch) may still be setting its parameters when this stage's launch starts
        deadline = time.monotonic() + wait_s
        while not rospy.has_param("~world") and not rospy.has_param("/simulator/world") \
                and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.1)
        name = rospy.get_param("~world", rospy.get_param("/simulator/world", ""))
        if not isinstance(name, str) or not name:
            raise ValueError(f"parameter '~world' (or the simulator's /simulator/world, waited for {wait_s:g} s) must "
                             "name the world")
        try:
            world = load_world(name)
        except WorldError as e:
            raise ValueError(f"parameter '~world': {e}") from e
        self.aligner = MapAligner(world)
        self.record_wait_s = float(rospy.get_param("~record_wait", 5.0))   # before any callback can run
        if self.record_wait_s < 0:
            raise ValueError("parameter '~record_wait' must not be negative [s]")
        self.pub = rospy.Publisher(rospy.get_param("~output", "/sim/ground_truth_map"), Odometry, queue_size=5)
        rospy.Subscriber("/sim/ground_truth", Odometry, self._guard(self._on_truth), queue_size=5)
        rospy.Subscriber("map", OccupancyGrid, self._guard(self._on_map), queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber("initialpose", PoseWithCovarianceStamped, self._guard(self._on_initial_pose), queue_size=1)
        rospy.Subscriber(conv.SERVED_MAP_FRAME_TOPIC, PoseStamped, self._guard(self._on_record), queue_size=5)

    def _adopt(self, occ, hints, why):
        """Align `occ` trying each hint in turn; the first fit becomes the map's frame. Without a fit the current
        guess stays (amcl keeps tracking where it believes it is)."""
        with self._align_lock:
            frame, score = None, None
            for hint in hints:
                frame, score = self.aligner.align(occ, hint)
                if frame is not None:
                    break
            with self._lock:
                if occ is not self._map or self._recorded:
                    return   # a newer map came meanwhile (its own alignment has the hints), or its record came
                if frame is not None:
                    self._frame = self._last_frame = frame
        if frame is None:
            rospy.logwarn(f"map_truth: the map does not fit the world near {why} (mean distance {score:.2f} m); the "
                          "truth stays in the frame believed so far until an /initialpose places the robot")
        else:
            rospy.loginfo(f"map_truth: the map's frame lies at ({frame[0]:.3f}, {frame[1]:.3f}, {frame[2]:.3f}) in "
                          f"the world (mean distance {score:.3f} m)")

    def _on_record(self, msg):
        stamp = msg.header.stamp.to_sec()
        with self._lock:
            self._records[stamp] = conv.map_frame_from_msg(msg)
            while len(self._records) > 8:
                del self._records[min(self._records)]
            current = (self._map, self._map_stamp)
        if current[0] is not None and current[1] == stamp:
            # also when it comes after the wait (a loaded machine): the record is exact, a search may not be
            self._use_record(*current)

    def _use_record(self, occ, stamp):
        """The served map's recorded frame, when map_server sent one for this map: True when it was used."""
        with self._lock:
            if occ is not self._map or stamp not in self._records:
                return False
            self._waiting = None
            frame = self._records[stamp]
            if frame is None:
                return False
            self._frame = self._last_frame = frame
            self._recorded = True
        rospy.loginfo(f"map_truth: the map's frame lies at ({frame[0]:.3f}, {frame[1]:.3f}, {frame[2]:.3f}) in the "
                      "world (the mapping stand-in's record)")
        return True

    def _on_map(self, msg):
        occ = conv.occupancy_map_from_msg(msg)
        stamp = msg.header.stamp.to_sec()
        with self._lock:
            self._map, self._map_stamp = occ, stamp
            self._recorded = False
            self._waiting = (occ, stamp)
        # map_server's stand-in publishes the record just before the map; a map from elsewhere has none
        deadline = time.monotonic() + self.record_wait_s
        while True:
            if self._use_record(occ, stamp):
                return
            with self._lock:
                if occ is not self._map or (stamp in self._records and self._records[stamp] is None):
                    break   # a newer map, or map_server says this one has no record
            if time.monotonic() >= deadline or rospy.is_shutdown():
                break
            time.sleep(0.02)
        with self._lock:
            if occ is not self._map:
                return
            self._waiting = None
            # the last map's frame (a zone of the same mapping run), then where the last /initialpose put the robot
            # (it may arrive before this map: change_map answers, then the mission sends it)
            hints = [self._last_frame] + ([self._pose_hint] if self._pose_hint is not None else [])
        self._adopt(occ, hints, "the last map's frame or the last /initialpose")

    def _on_initial_pose(self, msg):
        with self._lock:
            truth = self._truth
        if truth is None:
            return
        hint = hint_from_initial_pose(truth, conv.pose_to_tuple(msg.pose.pose))
        with self._lock:
            self._pose_hint = hint
            occ, frame = self._map, self._frame
            if self._recorded:
                return   # the frame is the simulator's record: a wrong initial pose is amcl's to converge from
        if occ is None:
            return
        if frame is not None and self.aligner.score(occ, frame) <= self.aligner.config.accept_m:
            return   # the believed frame fits the served map: a wrong initial pose is amcl's to converge from
        with self._lock:
            if occ is self._map:
                self._frame = hint   # believed at once, as amcl believes an initial pose; the alignment corrects it
        self._adopt(occ, [hint], "where the /initialpose puts the robot")

    def _on_truth(self, msg):
        pose = conv.pose_to_tuple(msg.pose.pose)
        with self._lock:
            self._truth, frame = pose, self._frame
        if frame is None:
            return
        out = Odometry()
        out.header.stamp, out.header.frame_id, out.child_frame_id = msg.header.stamp, "map", msg.child_frame_id
        out.pose.pose = conv.tuple_to_pose(compose(inverse(frame), pose))
        out.twist = msg.twist   # body frame: unchanged
        self.pub.publish(out)


def main():
    rospy.init_node("map_truth", disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    node = MapTruthNode()
    try:
        node.setup()
    except ValueError as e:
        rospy.logfatal(f"map_truth: {e}")
        raise SystemExit(1) from None
    spin(rospy)
