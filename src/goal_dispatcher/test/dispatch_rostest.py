#!/usr/bin/env python3
"""rostest node of dispatch.test: goal_dispatcher's DispatchWaypoints action against the fake move_base."""
import sys
import unittest

import actionlib
import rospy
import rostest
from geometry_msgs.msg import PoseStamped

from advanrobot_msgs.msg import DispatchWaypointsAction, DispatchWaypointsGoal

# waypoint 2 (2, 0) lies on the way from 0 (1, 0) to 1 (3, 0), facing the same way; 3 (3, 2) is unreachable
POINTS = [(1.0, 0.0), (3.0, 0.0), (2.0, 0.0), (3.0, 2.0), (1.0, 2.0)]


def goal(points):
    waypoints = []
    for x, y in points:
        p = PoseStamped()
        p.header.frame_id = "map"
        p.pose.position.x, p.pose.position.y = x, y
        p.pose.orientation.w = 1.0   # facing +x
        waypoints.append(p)
    return DispatchWaypointsGoal(waypoints=waypoints, zone="zone_test")


class DispatchTest(unittest.TestCase):
    def test_route_with_a_passed_and_an_unreachable_waypoint(self):
        client = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(30)), "the goal_dispatcher action server")
        feedback = []
        client.send_goal(goal(POINTS), feedback_cb=feedback.append)
        self.assertTrue(client.wait_for_result(rospy.Duration(60)), "no result within 60 s")
        self.assertEqual(client.get_state(), actionlib.GoalStatus.SUCCEEDED)
        result = client.get_result()
        self.assertEqual((result.total, result.reached, result.passed, result.skipped), (5, 3, 1, 1), result.message)
        self.assertEqual((list(result.passed_indices), list(result.skipped_indices)), ([2], [3]))
        self.assertIn("waypoint 3 skipped: timeout", result.message)
        self.assertTrue(feedback and feedback[-1].remaining <= 1, feedback[-1:])


if __name__ == "__main__":
    rospy.init_node("test_dispatch")
    rostest.rosrun("goal_dispatcher", "dispatch", DispatchTest, sys.argv)
