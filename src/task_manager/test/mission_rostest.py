#!/usr/bin/env python3
"""rostest node of mission.test: an INVENTORY task of zone 1 through the task manager, on the simulated robot.

The TaskAction goal must end SUCCEEDED with items; the task's row and its inventory (one row per EPC, each with a
pose and an antenna frame) must be in the task database, and its bag must hold /rfid/reads.
"""
import contextlib
import os
import shutil
import sqlite3
import sys
import tempfile
import unittest

import actionlib
import rosbag
import rospy
import rostest
import tf2_ros

from advanrobot_common.testing import wait_for
from advanrobot_msgs.msg import TaskAction, TaskGoal


class MissionTest(unittest.TestCase):
    def setUp(self):
        self.work = rospy.get_param("~work")

    def tearDown(self):
        # the run's folder of mission.test (its arg `work`), never anything else
        if os.path.dirname(self.work) == tempfile.gettempdir() and "advanrobot_rostest_mission" in self.work:
            shutil.rmtree(self.work, ignore_errors=True)

    def query(self, sql, *args):
        with contextlib.closing(sqlite3.connect(os.path.join(self.work, "tasks.sqlite"))) as db:
            db.row_factory = sqlite3.Row
            return [dict(r) for r in db.execute(sql, args)]

    def test_inventory_of_zone_1_succeeds_with_its_items(self):
        client = actionlib.SimpleActionClient("task_manager", TaskAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(60)), "the task_manager action server")
        # the stack is up when the managers' interfaces are (under load the last node starts seconds later)
        for service in ("/detect_zone", "/rfid_driven_nav/activate", "/change_map"):
            rospy.wait_for_service(service, timeout=60)
        # the robot is localised before its task starts, as an operator would see to (the task manager stores a
        # read's row without a pose while tf has no map frame)
        buffer = tf2_ros.Buffer()
        listener = tf2_ros.TransformListener(buffer)
        wait_for(lambda: buffer.can_transform("map", "base_footprint", rospy.Time(0)), 60,
                 what="tf map -> base_footprint from the localization stand-in")
        listener.unregister()
        feedback = []
        client.send_goal(TaskGoal(type=TaskGoal.INVENTORY, start_zone="zone_1", zones=["zone_1"],
                                  requested_by="rostest"), feedback_cb=feedback.append)
        self.assertTrue(client.wait_for_result(rospy.Duration(600)), "no result after 600 s of sim time")
        result = client.get_result()
        self.assertEqual((client.get_state(), result.outcome), (actionlib.GoalStatus.SUCCEEDED, "SUCCEEDED"),
                         result.message)
        self.assertGreater(result.items, 0, result.message)
        self.assertGreater(result.distance, 3.0, "zone 1's waypoints and end are metres apart")

        row = self.query("SELECT * FROM tasks WHERE id = ?", result.task_id)[0]
        self.assertEqual((row["type"], row["status"], row["items"]), ("INVENTORY", "SUCCEEDED", result.items))
        inventory = self.query("SELECT * FROM inventories WHERE task_id = ?", result.task_id)
        self.assertEqual(len(inventory), result.items)
        self.assertEqual({r["antenna"][:len("antenna_1_")] for r in inventory}, {"antenna_1_"}, "reader_1 only")
        self.assertEqual({r["zone"] for r in inventory}, {"zone_1"})
        unposed = [r for r in inventory if r["x"] is None]
        self.assertFalse(unposed, "each item has the robot's pose of its first sighting")
        self.assertTrue(all(0.0 < r["x"] < 8.6 and 0.5 < r["y"] < 3.3 for r in inventory), "in zone 1's aisle")
        self.assertTrue(any(f.items > 0 for f in feedback), "feedback counted items during the task")
        wait_for(lambda: os.path.isfile(result.bag_file), 30, what=f"the task's bag {result.bag_file}")
        with rosbag.Bag(result.bag_file) as bag:
            self.assertGreater(bag.get_type_and_topic_info().topics["/rfid/reads"].message_count, 0)


if __name__ == "__main__":
    rospy.init_node("test_mission")
    rostest.rosrun("task_manager", "mission", MissionTest, sys.argv)
