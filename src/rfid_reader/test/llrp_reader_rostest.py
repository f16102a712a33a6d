#!/usr/bin/env python3
"""rostest node of llrp_reader.test: serves an emulated LLRP reader and checks what llrp_reader publishes.

Each emulated report becomes one TagReadArray, in order: EPC, antenna port and frame, reader name, RSSI and a
stamp on the local clock although the reader's clock runs 1000 s ahead; /diagnostics says connected.
"""
import sys
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray

from advanrobot_common.testing import Recorder, wait_for
from advanrobot_msgs.msg import TagReadArray
from rfid_reader.mock import LlrpEmulator, emulated_rssi_dbm

EPCS = ["3034F4A2C000000000000001", "3034F4A2C000000000000002", "E20000172211010218905A3B"]
COUNT = 48


class LlrpReaderNodeTest(unittest.TestCase):
    def setUp(self):
        self.reads = Recorder(rospy, "/rfid/reads", TagReadArray, keep=10000, queue_size=1000)
        self.diagnostics = Recorder(rospy, "/diagnostics", DiagnosticArray)
        self.emulator = LlrpEmulator(EPCS, antenna_count=4, reader_clock_offset_s=1000.0)
        self.emulator.start(int(rospy.get_param("~port")))

    def tearDown(self):
        self.emulator.stop()
        self.reads.close()
        self.diagnostics.close()

    def received(self):
        return [r for m in self.reads.messages() for r in m.reads]

    def status(self):
        for msg in reversed(self.diagnostics.messages()):
            for st in msg.status:
                if st.name.endswith("reader_3"):
                    return {kv.key: kv.value for kv in st.values}
        return None

    def test_reads_of_the_emulated_reader_arrive_on_rfid_reads(self):
        wait_for(lambda: len(self.received()) >= COUNT, 60, what=f"{COUNT} reads on /rfid/reads")
        sent = self.emulator.reads_snapshot()
        received = self.received()[:COUNT]
        self.assertGreaterEqual(len(sent), COUNT)
        for i, got in enumerate(received):   # one report -> one message, order kept
            expected = sent[i]
            self.assertEqual((got.epc, got.antenna), (expected["epc"], expected["antenna"]))
            self.assertAlmostEqual(got.rssi, emulated_rssi_dbm(EPCS.index(got.epc), got.antenna), places=3)
            self.assertEqual((got.reader, got.antenna_frame), ("reader_3", f"antenna_3_{got.antenna}"))
            true_local_s = expected["reader_time_us"] * 1e-6 - self.emulator.reader_clock_offset_s
            self.assertAlmostEqual(got.stamp.to_sec(), true_local_s, delta=0.5)
        self.assertEqual({r.antenna for r in received}, {1, 2, 3, 4})
        wait_for(lambda: (self.status() or {}).get("connected") == "True", 30,
                 what="reader_3 connected on /diagnostics")


if __name__ == "__main__":
    rospy.init_node("test_llrp_reader_node")
    rostest.rosrun("rfid_reader", "llrp_reader", LlrpReaderNodeTest, sys.argv)
