"""The llrp_reader node (and readers.launch) against emulated LLRP readers, through a private ROS master."""
import threading

import pytest
import yaml

from rfid_reader.mock import LlrpEmulator, emulated_rssi_dbm
from tests.harness.plugin import wait_for

EPCS = ["3034F4A2C000000000000001", "3034F4A2C000000000000002", "E20000172211010218905A3B"]


class ReadsListener:
    """Collects /rfid/reads and the reader statuses on /diagnostics."""

    def __init__(self, rospy):
        from diagnostic_msgs.msg import DiagnosticArray

        from advanrobot_msgs.msg import TagReadArray

        self._lock = threading.Lock()
        self.reads, self.statuses = [], {}
        self._subs = [rospy.Subscriber("/rfid/reads", TagReadArray, self._on_reads, queue_size=1000),
                      rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diagnostics, queue_size=100)]

    def _on_reads(self, msg):
        with self._lock:
            self.reads.extend(msg.reads)

    def _on_diagnostics(self, msg):
        with self._lock:
            for status in msg.status:
                self.statuses[status.name] = {kv.key: kv.value for kv in status.values}

    def snapshot(self):
        with self._lock:
            return list(self.reads)

    def status(self, suffix):
        with self._lock:
            return next((v for k, v in self.statuses.items() if k.endswith(suffix)), None)

    def close(self):
        for sub in self._subs:
            sub.unregister()


@pytest.fixture
def listener(ros_client):
    reads = ReadsListener(ros_client)
    yield reads
    reads.close()


def reader_node(port, name="reader_3", *extra):
    return ["rosrun", "rfid_reader", "llrp_reader", f"__name:={name}", "_host:=127.0.0.1", f"_port:={port}",
            "_reconnect_initial_s:=0.1", "_reconnect_max_s:=0.5", "_connect_timeout_s:=60.0", *extra]


def test_reads_arrive_on_rfid_reads_and_survive_a_dropped_connection(emulator, spawn, listener):
    proc = spawn(reader_node(emulator.port), name="llrp_reader")
    wait_for(lambda: len(listener.snapshot()) >= 48 or not proc.running(), 90.0, what="48 reads on /rfid/reads")
    assert proc.running(), proc.log_tail()
    sent = emulator.reads_snapshot()
    received = listener.snapshot()[:48]
    for got, expected in zip(received, sent[:48]):  # one report -> one message, order kept
        assert got.epc == expected["epc"]
        assert got.antenna == expected["antenna"]
        assert got.rssi == pytest.approx(emulated_rssi_dbm(EPCS.index(got.epc), got.antenna))
        assert got.reader == "reader_3" and got.antenna_frame == f"antenna_3_{got.antenna}"
        true_local_s = expected["reader_time_us"] * 1e-6 - emulator.reader_clock_offset_s  # reader 1000 s ahead
        assert got.stamp.to_sec() == pytest.approx(true_local_s, abs=0.5)
    assert {r.antenna for r in received} == {1, 2, 3, 4}

    wait_for(lambda: (listener.status("reader_3") or {}).get("connected") == "True", 30.0, what="diagnostics")
    status = listener.status("reader_3")
    assert all(int(status[f"reads antenna {port}"]) > 0 for port in (1, 2, 3, 4))

    emulator.drop_connection()
    wait_for(lambda: emulator.connections >= 2, 30.0, what="the node to reconnect")
    sent_first = sum(1 for r in emulator.reads_snapshot() if r["connection"] == 1)
    wait_for(lambda: len(listener.snapshot()) >= sent_first + 24, 30.0, what="reads after the reconnect")
    assert {r.antenna for r in listener.snapshot()[sent_first:]} == {1, 2, 3, 4}


@pytest.mark.parametrize("param, value", [("session", "7")])  # the other parameters: test_config.py
def test_bad_parameter_is_refused_naming_it(spawn, param, value):
    proc = spawn(["rosrun", "rfid_reader", "llrp_reader", "__name:=reader_bad", "_host:=127.0.0.1",
                  f"_{param}:={value}"], name="llrp_reader_bad")
    wait_for(lambda: not proc.running(), 90.0, what="the node to exit")  # generous: rospy starts slowly under load
    assert proc.returncode() == 2
    assert f"~{param}" in proc.log_tail()


def test_readers_launch_starts_one_node_per_reader(spawn, listener, tmp_path):
    emulators = [LlrpEmulator(EPCS[:1]), LlrpEmulator(EPCS[1:2])]
    try:
        ports = [emu.start() for emu in emulators]
        config = tmp_path / "readers.yaml"
        config.write_text(yaml.safe_dump({
            "defaults": {"host": "127.0.0.1", "reconnect_initial_s": 0.1, "connect_timeout_s": 60.0},
            "readers": [{"name": "reader_1", "port": ports[0], "ports": [1, 2, 3, 4]},
                        {"name": "reader_2", "port": ports[1], "ports": [1, 2]}]}))
        proc = spawn(["roslaunch", "rfid_reader", "readers.launch", f"config:={config}"], name="readers_launch")
        wait_for(lambda: {(r.reader, r.antenna) for r in listener.snapshot()} >= {
            ("reader_1", 1), ("reader_1", 2), ("reader_1", 3), ("reader_1", 4), ("reader_2", 1), ("reader_2", 2)}
            or not proc.running(), 90.0, what="reads from both readers on all their ports")
        assert proc.running(), proc.log_tail()
        reads = listener.snapshot()
        assert {r.epc for r in reads if r.reader == "reader_1"} == {EPCS[0]}
        assert {r.antenna for r in reads if r.reader == "reader_2"} == {1, 2}
        assert {r.antenna_frame for r in reads if r.reader == "reader_2"} == {"antenna_2_1", "antenna_2_2"}
    finally:
        for emu in emulators:
            emu.stop()
