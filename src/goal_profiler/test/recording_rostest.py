#!/usr/bin/env python3
"""rostest node of recording.test: goal_profiler records a route driven on the simulated robot and saves it."""
import math
import os
import shutil
import sys
import tempfile
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry, Path

from advanrobot_common.testing import Recorder, wait_for
from advanrobot_msgs.srv import SetRecording
from goal_profiler import waypoints_file

DRIVE_M = 2.0


class RecordingNodeTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="goal_profiler_rostest_")
        self.truth = Recorder(rospy, "/sim/ground_truth", Odometry, keep=10)
        self.path = Recorder(rospy, "/goal_profiler/waypoints", Path, keep=10)
        self.cmd = rospy.Publisher("/teleop/cmd_vel", Twist, queue_size=1)  # the twist_mux teleop input

    def tearDown(self):
        self.cmd.publish(Twist())
        self.truth.close()
        self.path.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def position(self):
        p = self.truth.last.pose.pose.position
        return p.x, p.y

    def test_records_a_driven_route_and_saves_it(self):
        rospy.wait_for_service("/goal_profiler/recording", timeout=60)
        recording = rospy.ServiceProxy("/goal_profiler/recording", SetRecording)
        start = wait_for(lambda: self.truth.last and self.position(), 60, what="/sim/ground_truth")
        started = recording(start=True, zone="zone_1")
        self.assertTrue(started.success, started.message)
        wait_for(lambda: self.path.last is not None and len(self.path.last.poses) == 1, 30,
                 what="the start waypoint on goal_profiler/waypoints")
        drive = Twist()
        drive.linear.x = 0.4

        def driven():
            self.cmd.publish(drive)   # kept alive: the simulator brakes 0.5 s of sim time after the last command
            return math.dist(self.position(), start) >= DRIVE_M

        wait_for(driven, 60, period_s=0.02, what=f"the robot driving {DRIVE_M} m")
        self.cmd.publish(Twist())
        wait_for(lambda: self.truth.last.twist.twist.linear.x == 0.0, 20, what="the robot standing")
        end = self.position()
        out = os.path.join(self.tmp, "zones", "zone_1", "waypoints.yaml")
        stopped = recording(start=False, output_file=out)
        self.assertTrue(stopped.success, stopped.message)
        self.assertAlmostEqual(stopped.distance, math.dist(start, end), delta=0.2)
        saved = waypoints_file.load(out)
        self.assertEqual((saved.zone, saved.frame_id), ("zone_1", "map"))
        self.assertEqual(len(saved.waypoints), stopped.waypoints)
        self.assertGreaterEqual(stopped.waypoints, 2)
        first, last = saved.waypoints[0], saved.waypoints[-1]
        self.assertLess(math.dist(first[:2], start), 0.2, (first, start))
        self.assertLess(math.dist(last[:2], end), 0.2, (last, end))
        self.assertTrue(all(abs(yaw) < 0.2 for _x, _y, yaw in saved.waypoints), "facing along the aisle (+x)")


if __name__ == "__main__":
    rospy.init_node("test_recording_node")
    rostest.rosrun("goal_profiler", "recording", RecordingNodeTest, sys.argv)
