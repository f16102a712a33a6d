#!/usr/bin/env python3
"""rostest node of hri_server.test: hri_server's login and REST reports fed from ROS topics."""
import json
import os
import shutil
import sys
import tempfile
import unittest
import urllib.error
import urllib.request

import rospy
import rostest
from std_msgs.msg import String

from advanrobot_common.testing import wait_for

SITE = {"site": "rostest_store", "zones": [{"name": "zone_1", "qr_payload": "ADVANROBOT:rostest_store:zone_1",
                                           "mapped": False}]}


class HriServerNodeTest(unittest.TestCase):
    def setUp(self):
        self.url = f"http://127.0.0.1:{int(rospy.get_param('~port'))}"
        self.work = rospy.get_param("~work")
        self.site_pub = rospy.Publisher("/mission_manager/site", String, queue_size=1, latch=True)
        self.token = None

    def tearDown(self):
        self.site_pub.unregister()
        if os.path.dirname(self.work) == tempfile.gettempdir() and "advanrobot_rostest_hri" in self.work:
            shutil.rmtree(self.work, ignore_errors=True)

    def call(self, path, body=None):
        """(HTTP status, JSON body) of a GET, or of a POST of `body`; None while nothing listens."""
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, headers={"Content-Type": "application/json"})
        if self.token:
            req.add_header("Authorization", f"Bearer {self.token}")
        try:
            with urllib.request.urlopen(req, timeout=5) as resp:
                return resp.status, json.loads(resp.read() or b"null")
        except urllib.error.HTTPError as err:
            return err.code, json.loads(err.read() or b"null")
        except OSError:
            return None

    def test_login_and_reports_from_ros(self):
        status, _ = wait_for(lambda: self.call("/api/site"), 90, period_s=0.2, what="hri_server answering")
        self.assertEqual(status, 401, "reports need a login")
        status, body = self.call("/api/login", {"username": "admin", "password": "wrong"})
        self.assertEqual(status, 401, body)
        status, body = self.call("/api/login", {"username": "admin", "password": "admin-demo"})
        self.assertEqual(status, 200, body)
        self.token = body["token"]

        self.site_pub.publish(String(data=json.dumps(SITE)))
        status, site = wait_for(lambda: _ok(self.call("/api/site")), 30, period_s=0.2,
                                what=lambda: f"the published site served on /api/site, got {self.call('/api/site')}")
        self.assertEqual(site, SITE)

        def own_status():
            ok = _ok(self.call("/api/diagnostics"))
            return ok and next((v for name, v in ok[1]["status"].items() if name.endswith("HRI server")), None)

        status = wait_for(own_status, 30, period_s=0.5, what=lambda: "the server's own /diagnostics status on "
                          f"/api/diagnostics, got {self.call('/api/diagnostics')}")
        self.assertEqual(status["values"]["websocket clients"], "0")


def _ok(reply):
    return reply if reply and reply[0] == 200 else None


if __name__ == "__main__":
    rospy.init_node("test_hri_server_node")
    rostest.rosrun("advanrobot_hri", "hri_server_rest", HriServerNodeTest, sys.argv)
