"""The driver on sllurp against the emulated LLRP reader: handshake, ROSpec, reads, reconnect, shutdown."""
import math
import socket
import threading
import time

import pytest

from rfid_reader.config import config_from_params
from rfid_reader.driver import LlrpDriver
from rfid_reader.mock import (
    ADD_ROSPEC,
    DELETE_ACCESSSPEC,
    DELETE_ROSPEC,
    ENABLE_ROSPEC,
    ETSI_FREQUENCIES_KHZ,
    KEEPALIVE_ACK,
    emulated_rssi_dbm,
)
from tests.harness.plugin import wait_for

EPCS = ["3034F4A2C000000000000001", "3034F4A2C000000000000002", "E20000172211010218905A3B"]


class Collector:
    def __init__(self):
        self.reads = []
        self._lock = threading.Lock()

    def __call__(self, reads):
        with self._lock:
            self.reads.extend(reads)

    def snapshot(self):
        with self._lock:
            return list(self.reads)


@pytest.fixture
def run_driver(emulator):
    drivers = []

    def _run(**params):
        collector = Collector()
        full = {"host": "127.0.0.1", "port": emulator.port, "name": "reader_2", "reconnect_initial_s": 0.05,
                "reconnect_max_s": 0.2, "connect_timeout_s": 2.0}
        full.update(params)
        driver = LlrpDriver(config_from_params(full), collector, now_s=time.time)
        drivers.append(driver)
        assert driver.setup(30.0), f"no inventory: {driver.stats()}"
        return driver, collector

    yield _run
    for driver in drivers:
        driver.shutdown()


def test_rospec_configures_every_port_and_reports_every_singulation(emulator, run_driver):
    run_driver(session=1, tx_power_dbm=20.0)
    spec = emulator.rospecs[-1]
    assert spec["aispec_antennas"] == [1, 2, 3, 4]
    assert sorted(spec["antenna_configs"]) == [1, 2, 3, 4]
    assert all(c["session"] == 1 for c in spec["antenna_configs"].values())
    assert all(c["tx_power_index"] == 2 for c in spec["antenna_configs"].values())  # 20 dBm in the power table
    assert spec["report_trigger"] == 1 and spec["report_n"] == 1  # Upon_N_Tags_Or_End_Of_AISpec, N = 1


def test_reads_arrive_with_epc_antenna_rssi_frequency_and_frame(emulator, run_driver):
    driver, collector = run_driver()
    wait_for(lambda: min(len(collector.snapshot()), len(emulator.reads_snapshot())) >= 48, 30.0, what="48 reads")
    received, sent = collector.snapshot(), emulator.reads_snapshot()
    for got, expected in zip(received[:48], sent[:48]):
        assert got.epc == expected["epc"]
        assert got.antenna == expected["antenna"]
        assert got.rssi_dbm == expected["rssi_dbm"] == emulated_rssi_dbm(EPCS.index(got.epc), got.antenna)
        assert got.frequency_khz == ETSI_FREQUENCIES_KHZ[expected["channel_index"] - 1]
        assert got.antenna_frame == f"antenna_2_{got.antenna}"
        assert got.reader == "reader_2" and got.seen_count == 1 and math.isnan(got.phase_rad)
    assert {r.antenna for r in received} == {1, 2, 3, 4}
    stats = driver.stats()
    assert all(stats["reads_by_antenna"][port] > 0 for port in (1, 2, 3, 4))
    assert stats["connected"] and stats["aggregated_reports"] == 0


def test_antenna_frames_from_the_parameter_map(emulator, run_driver):
    _, collector = run_driver(antenna_frames={"1": "left_top", "3": "right_top"})
    wait_for(lambda: {r.antenna for r in collector.snapshot()} == {1, 2, 3, 4}, 30.0, what="reads on all ports")
    frames = {r.antenna: r.antenna_frame for r in collector.snapshot()}
    assert frames == {1: "left_top", 2: "antenna_2_2", 3: "right_top", 4: "antenna_2_4"}


def test_reader_clock_is_turned_into_local_time(emulator, run_driver):
    _, collector = run_driver()
    wait_for(lambda: min(len(collector.snapshot()), len(emulator.reads_snapshot())) >= 24, 30.0, what="24 reads")
    for got, expected in zip(collector.snapshot()[:24], emulator.reads_snapshot()[:24]):
        true_local_s = expected["reader_time_us"] * 1e-6 - emulator.reader_clock_offset_s
        assert got.stamp_s == pytest.approx(true_local_s, abs=0.5)  # the reader runs 1000 s ahead
        assert got.stamp_s <= time.time()


def test_trusted_reader_clock_keeps_reader_stamps(emulator, run_driver):
    _, collector = run_driver(trust_reader_clock=True)
    wait_for(lambda: min(len(collector.snapshot()), len(emulator.reads_snapshot())) >= 12, 30.0, what="12 reads")
    for got, expected in zip(collector.snapshot()[:12], emulator.reads_snapshot()[:12]):
        assert got.stamp_s == pytest.approx(expected["reader_time_us"] * 1e-6, abs=1e-6)


def test_impinj_phase_and_centi_dbm(emulator, run_driver):
    emulator.phase = True
    _, collector = run_driver(impinj_phase=True)
    wait_for(lambda: min(len(collector.snapshot()), len(emulator.reads_snapshot())) >= 12, 30.0, what="12 reads")
    for got, expected in zip(collector.snapshot()[:12], emulator.reads_snapshot()[:12]):
        assert got.phase_rad == pytest.approx(2 * math.pi * expected["phase_units"] / 4096)
        assert got.rssi_dbm == pytest.approx(expected["rssi_dbm"])


def test_dropped_connection_reconnects_and_reads_resume(emulator, run_driver):
    driver, collector = run_driver()
    wait_for(lambda: len(collector.snapshot()) >= 12, 30.0, what="reads before the drop")
    emulator.drop_connection()
    wait_for(lambda: emulator.connections >= 2, 30.0, what="a second connection")
    # final once the second connection exists; the driver cannot have received more than this from the first
    sent_first = sum(1 for r in emulator.reads_snapshot() if r["connection"] == 1)
    wait_for(lambda: len(collector.snapshot()) >= sent_first + 24, 30.0, what="reads after the reconnect")
    after = collector.snapshot()[sent_first:]
    assert {r.antenna for r in after} == {1, 2, 3, 4}
    stats = driver.stats()
    assert stats["connected"] and stats["sessions"] == 2 and "connection lost" in stats["last_error"]


def test_keepalives_are_acknowledged_while_inventorying(emulator, run_driver):
    emulator.keepalive_period_s = 0.05
    _, collector = run_driver()
    wait_for(lambda: emulator.received_types.count(KEEPALIVE_ACK) >= 3, 30.0, what="3 KEEPALIVE_ACKs")
    wait_for(lambda: collector.snapshot(), 30.0, what="reads alongside keepalives")


def test_shutdown_deletes_the_rospec(emulator, run_driver):
    driver, collector = run_driver()
    wait_for(lambda: collector.snapshot(), 30.0, what="reads")
    before = len(emulator.received_types)
    driver.shutdown()
    after = emulator.received_types[before:]
    assert DELETE_ACCESSSPEC in after and DELETE_ROSPEC in after


def _handshake_driver(emulator):
    """A driver whose handshake is left in flight: it waits for the ADD_ROSPEC_RESPONSE when this returns."""
    driver = LlrpDriver(config_from_params({"host": "127.0.0.1", "port": emulator.port, "connect_timeout_s": 2.0}),
                        lambda reads: None, now_s=time.time)
    assert not driver.setup(0.0)
    wait_for(lambda: ADD_ROSPEC in emulator.received_types, 30.0, what="the ADD_ROSPEC")
    return driver


def test_shutdown_during_the_handshake_still_deletes_the_rospec(emulator):
    emulator.reply_delays_s = {ADD_ROSPEC: 0.5}  # a slow reader: the stop is asked for while ADD_ROSPEC is pending
    driver = _handshake_driver(emulator)
    driver.shutdown(timeout_s=4.0)
    after_add = emulator.received_types[emulator.received_types.index(ADD_ROSPEC) + 1:]
    # the handshake ran to its end before the stop: no request of the stop was interleaved with it
    assert after_add[:3] == [ENABLE_ROSPEC, DELETE_ACCESSSPEC, DELETE_ROSPEC]
    wait_for(lambda: emulator.disconnections == 1, 5.0, what="the connection closed")


def test_shutdown_of_a_stalled_handshake_closes_the_connection_in_time(emulator):
    emulator.unanswered = {ADD_ROSPEC}  # the reader never answers: no inventory, no polite stop possible
    driver = _handshake_driver(emulator)
    start = time.monotonic()
    driver.shutdown(timeout_s=1.0)
    assert time.monotonic() - start < 1.5
    wait_for(lambda: emulator.disconnections == 1, 5.0, what="the connection closed")
    after_add = emulator.received_types[emulator.received_types.index(ADD_ROSPEC) + 1:]
    assert DELETE_ACCESSSPEC not in after_add  # nothing sent into the pending handshake


def _driver_of_an_unreachable_reader():
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    return LlrpDriver(config_from_params({"host": "127.0.0.1", "port": port, "reconnect_initial_s": 0.05}),
                      lambda reads: None, now_s=time.time)


def test_unreachable_reader_fails_setup_and_says_why():
    driver = _driver_of_an_unreachable_reader()
    try:
        assert not driver.setup(0.5)
        assert "cannot connect" in driver.stats()["last_error"]
        assert driver.stats()["connection_attempts"] >= 2  # it keeps trying with backoff
    finally:
        driver.shutdown()


def test_shutdown_ends_a_setup_still_waiting_for_the_reader():
    """Ctrl-C while connecting (the node's shutdown hook calls shutdown()) must not wait out connect_timeout_s."""
    driver = _driver_of_an_unreachable_reader()
    outcome = []
    waiter = threading.Thread(target=lambda: outcome.append(driver.setup(60.0)), daemon=True)
    waiter.start()
    wait_for(lambda: driver.stats()["connection_attempts"] >= 1, 10.0, what="a connection attempt")
    stopped = time.monotonic()
    driver.shutdown()
    waiter.join(5.0)
    assert outcome == [False]
    assert time.monotonic() - stopped < 1.0  # not the 60 s of the timeout
