#!/usr/bin/env python3
"""rostest node of control.test: rfid_driven_nav's states, twist and live store on the simulated robot."""
import contextlib
import os
import shutil
import sqlite3
import sys
import tempfile
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from std_msgs.msg import String
from std_srvs.srv import SetBool

from advanrobot_common.testing import Recorder, wait_for
from advanrobot_msgs.msg import NavControlState


class ControlNodeTest(unittest.TestCase):
    def setUp(self):
        self.work = rospy.get_param("~work")
        self.state = Recorder(rospy, "/rfid_nav/state", NavControlState)
        self.cmd = Recorder(rospy, "/rfid_nav/cmd_vel", Twist)
        self.store = Recorder(rospy, "/rfid_driven_nav/store_path", String)

    def tearDown(self):
        for rec in (self.state, self.cmd, self.store):
            rec.close()
        if os.path.dirname(self.work) == tempfile.gettempdir() and "advanrobot_rostest_control" in self.work:
            shutil.rmtree(self.work, ignore_errors=True)

    def states(self):
        return [m.state for m in self.state.messages()]

    def test_idle_then_twist_then_journey_with_a_live_inventory(self):
        wait_for(lambda: self.state.last is not None, 60, what="/rfid_nav/state")
        self.assertEqual(self.state.last.state, NavControlState.DISABLED, "idle until ~activate")
        rospy.wait_for_service("/rfid_driven_nav/activate", timeout=30)
        reply = rospy.ServiceProxy("/rfid_driven_nav/activate", SetBool)(True)
        self.assertTrue(reply.success, reply.message)

        wait_for(lambda: NavControlState.TWIST in self.states(), 30, what=lambda: f"TWIST, saw {self.states()}")
        wait_for(lambda: any(abs(m.angular.z) > 0.0 and m.linear.x == 0.0 for m in self.cmd.messages()), 30,
                 what="a twist in place on /rfid_nav/cmd_vel")
        # standing still (default session S2): new identifications dry up, R falls to th_journey (0) -> JOURNEY
        wait_for(lambda: self.states()[-1:] == [NavControlState.JOURNEY] and NavControlState.TWIST in self.states(),
                 60, what=lambda: f"JOURNEY after TWIST, saw {self.states()[-5:]}")
        last = self.state.last
        self.assertGreater(last.inventory_size, 10, "items identified in an aisle of shelves")
        self.assertGreaterEqual(last.total_reads, last.inventory_size)

        path = wait_for(lambda: self.store.last and self.store.last.data, 20, what="~store_path")
        self.assertTrue(path.startswith(self.work), path)

        def stored():
            with contextlib.closing(sqlite3.connect(path)) as db:
                return db.execute("SELECT COUNT(DISTINCT epc) FROM inventories").fetchone()[0]

        # the store is flushed every ~store_flush_s: one row per identified item arrives there
        wait_for(lambda: stored() >= last.inventory_size, 30,
                 what=lambda: f"{last.inventory_size} items in the live store {path}, has {stored()}")


if __name__ == "__main__":
    rospy.init_node("test_control_node")
    rostest.rosrun("rfid_driven_nav", "control", ControlNodeTest, sys.argv)
