#!/usr/bin/env python3
"""rostest node of sim_reads.test: the simulated readers' /rfid/reads, rate and content.

Checked over a window of sim time: one batch per reader per simulator step; reads at >= ~min_rate_hz [reads per
sim s]; every read names a reader and port of robot.yaml with that port's antenna frame, an EPC of the world's
items (upper-case hex), RSSI between the reader sensitivity and the transmit power of the RFID model, a phase in
[0, 2 pi), a carrier of the model's channel table, and a stamp inside its batch's step.
"""
import math
import os
import sys
import unittest

import rospkg
import rospy
import rostest
import yaml

from advanrobot_common.testing import Recorder, wait_for
from advanrobot_msgs.msg import TagReadArray
from advanrobot_sim.rfid_model import RfidConfig
from advanrobot_sim.world import load_world

WINDOW_S = 5.0      # sim seconds of reads checked
STEP_S = 0.05       # the simulator's ~step (config/sim.yaml)


class SimReadsTest(unittest.TestCase):
    def setUp(self):
        self.world = load_world(rospy.get_param("~world"))
        self.min_rate_hz = float(rospy.get_param("~min_rate_hz"))
        robot_yaml = os.path.join(rospkg.RosPack().get_path("advanrobot_sim"), "config", "robot.yaml")
        with open(robot_yaml) as f:
            robot = yaml.safe_load(f)
        self.frames = {(name, port["port"]): port["frame"] for name, ports in robot["readers"].items()
                       for port in ports}
        self.reads = Recorder(rospy, "/rfid/reads", TagReadArray, keep=100000, queue_size=1000)

    def tearDown(self):
        self.reads.close()

    def test_reads_rate_and_content(self):
        wait_for(lambda: self.reads.count > 0 and rospy.get_rostime().to_sec() > 1.0, 60, what="/rfid/reads")
        start = rospy.get_rostime().to_sec() + 0.5   # batches from here on (the subscription is settled)
        wait_for(lambda: any(m.header.stamp.to_sec() > start + WINDOW_S for m in self.reads.messages()), 60,
                 what=f"{WINDOW_S} s of sim time of /rfid/reads")
        window = [m for m in self.reads.messages() if start < m.header.stamp.to_sec() <= start + WINDOW_S]
        readers = sorted({name for name, _port in self.frames})

        # one batch per reader per step (an empty batch still counts: the reader is connected)
        per_reader = {name: 0 for name in readers}
        batches_without_reads = 0
        for m in window:
            names = {r.reader for r in m.reads}
            self.assertLessEqual(len(names), 1, "a batch holds the reads of one reader")
            if names:
                per_reader[names.pop()] += 1
            else:
                batches_without_reads += 1
        steps = WINDOW_S / STEP_S
        self.assertAlmostEqual(len(window) / (len(readers) * steps), 1.0, delta=0.05,
                               msg=f"{len(window)} batches in {WINDOW_S} s from {len(readers)} readers")
        self.assertTrue(all(n > 0 for n in per_reader.values()), f"batches with reads per reader: {per_reader}")

        reads = [(m, r) for m in window for r in m.reads]
        rate = len(reads) / WINDOW_S
        self.assertGreaterEqual(rate, self.min_rate_hz, f"{rate:.1f} reads per sim s")

        cfg = RfidConfig()
        epcs = {item.epc for item in self.world.items}
        for m, r in reads:
            self.assertIn(r.epc, epcs)
            self.assertTrue(len(r.epc) == 24 and r.epc == r.epc.upper() and int(r.epc, 16) >= 0, r.epc)
            self.assertEqual(r.antenna_frame, self.frames.get((r.reader, r.antenna)), (r.reader, r.antenna))
            self.assertTrue(cfg.reader_sensitivity_dbm <= r.rssi <= cfg.tx_power_dbm, r.rssi)
            self.assertTrue(0.0 <= r.phase < 2 * math.pi, r.phase)
            self.assertIn(r.frequency, cfg.channels_khz)
            stamp, batch = r.stamp.to_sec(), m.header.stamp.to_sec()
            self.assertTrue(batch - STEP_S - 1e-6 <= stamp <= batch + 1e-6, (stamp, batch))
        # both columns of antennas read: the robot stands in an aisle with shelves on either side
        self.assertTrue({r.antenna_frame for _m, r in reads} >= {"antenna_1_2", "antenna_3_1"},
                        sorted({r.antenna_frame for _m, r in reads}))


if __name__ == "__main__":
    rospy.init_node("test_sim_reads")
    rostest.rosrun("advanrobot_sim", "sim_reads", SimReadsTest, sys.argv)
