#!/usr/bin/env python3
"""rostest node of detect_zone.test: mission_manager's site topic and zone detection on the simulated camera."""
import json
import sys
import unittest

import rospy
import rostest
from std_msgs.msg import String

from advanrobot_common.testing import Recorder, wait_for
from advanrobot_msgs.srv import DetectZone, DetectZoneResponse


class DetectZoneNodeTest(unittest.TestCase):
    def test_site_is_published_and_the_camera_finds_zone_1(self):
        site = Recorder(rospy, "/mission_manager/site", String)
        msg = wait_for(lambda: site.last, 60, what="the latched mission_manager/site")
        data = json.loads(msg.data)
        self.assertEqual(data["site"], "demo_store")
        self.assertEqual([z["name"] for z in data["zones"]], ["zone_1", "zone_2", "zone_3"])
        self.assertFalse(any(z["mapped"] for z in data["zones"]))
        site.close()

        rospy.wait_for_service("/detect_zone", timeout=60)
        detect = rospy.ServiceProxy("/detect_zone", DetectZone)
        # the camera's first image may come after the service: NO_IMAGE until then
        reply = wait_for(lambda: _not_waiting(detect()), 60, period_s=0.5, what="a camera image for detect_zone")
        self.assertEqual(reply.status, DetectZoneResponse.OK, reply.message)
        self.assertEqual((reply.zone.name, reply.payload), ("zone_1", "ADVANROBOT:demo_store:zone_1"))
        pose = reply.pose.pose.pose.position
        self.assertEqual(reply.pose.header.frame_id, "map")
        self.assertAlmostEqual(pose.x, 0.6, places=3)
        self.assertAlmostEqual(pose.y, 1.1, places=3)


def _not_waiting(reply):
    return None if reply.status == DetectZoneResponse.NO_IMAGE else reply


if __name__ == "__main__":
    rospy.init_node("test_detect_zone_node")
    rostest.rosrun("mission_manager", "detect_zone", DetectZoneNodeTest, sys.argv)
