"""LLRP reader driver on sllurp: connect, configure, inventory, stamp reads, reconnect with backoff. No rospy.

sllurp's `LLRPReaderClient` runs the LLRP client state machine in its own socket thread (READER_EVENT_NOTIFICATION
-> GET_READER_CAPABILITIES -> GET_READER_CONFIG -> SET_READER_CONFIG -> DELETE_ACCESSSPEC/DELETE_ROSPEC ->
ADD_ROSPEC -> ENABLE_ROSPEC -> RO_ACCESS_REPORTs). This class adds what a robot needs around it:
- every antenna port in the AISpec and in its own AntennaConfiguration (sllurp does both from `antennas`);
- one report per singulation: the ROReportSpec is rewritten to `Upon_N_Tags_Or_End_Of_AISpec` with N = 1,
  and the TagReportContentSelector enables AntennaID, PeakRSSI, ChannelIndex, FirstSeenTimestamp and
  TagSeenCount (sllurp's defaults report per tag with the last-seen stamp only);
- its own reconnect loop with exponential backoff (sllurp's waits a fixed 60 s), a fresh client per attempt;
- the reader clock turned into local time (conversions.ReaderClockSync), and counters for /diagnostics.
Runs on sllurp 2.0.1 (Python 3.8) and 3.0.5 alike; sllurp is imported through sllurp_compat, which says why.
"""
import collections
import logging
import threading
import time
from dataclasses import dataclass

from rfid_reader.conversions import (
    ReaderClockSync,
    antenna_frame,
    frequency_khz,
    frequency_table_from_capabilities,
    raw_reads_from_reports,
)
from rfid_reader.sllurp_compat import (
    SLLURP_VERSION,
    LLRPError,
    LLRPReaderClient,
    LLRPReaderState,
    ReaderConfigurationError,
    reader_config,
    untested_version_note,
)

RATE_WINDOW_S = 5.0
CLOSE_MARGIN_S = 0.5  # shutdown() waits this much longer than its timeout for the loop to finish closing


@dataclass(frozen=True)
class StampedRead:
    """One read ready to publish: stamp in local time [s], RSSI [dBm], phase [rad], frequency [kHz]."""

    stamp_s: float
    epc: str
    reader: str
    antenna: int
    antenna_frame: str
    rssi_dbm: float
    phase_rad: float
    frequency_khz: int
    seen_count: int


def sllurp_settings(config):
    """ReaderConfig -> the settings dict of sllurp's LLRPReaderConfig (all ports, per-singulation reports, our own
    reconnects)."""
    antennas = list(config.antennas)
    settings = {
        "antennas": antennas,
        "tx_power": 0,  # index 0 = the reader's maximum, unless tx_power_dbm picks the closest table entry
        "session": config.session,
        "mode_identifier": None if config.mode_identifier < 0 else config.mode_identifier,
        "tag_population": config.tag_population,
        "report_every_n_tags": None,  # AISpec runs until stopped; reports are driven by ROReportSpec N = 1
        "tag_content_selector": {
            "EnableROSpecID": False, "EnableSpecIndex": False, "EnableInventoryParameterSpecID": False,
            "EnableAntennaID": True, "EnableChannelIndex": True, "EnablePeakRSSI": True,
            "EnableFirstSeenTimestamp": True, "EnableLastSeenTimestamp": False, "EnableTagSeenCount": True,
            "EnableAccessSpecID": False,
        },
        "keepalive_interval": config.keepalive_ms,
        "reconnect": False,
        "reset_on_connect": True,
        "start_inventory": True,
    }
    if config.tx_power_dbm > 0.0:
        settings["tx_power_dbm"] = {a: float(config.tx_power_dbm) for a in antennas}
    if config.impinj_phase:
        settings["impinj_tag_content_selector"] = {
            "EnableRFPhaseAngle": True, "EnablePeakRSSI": True, "EnableRFDopplerFrequency": False}
    return settings


def sllurp_config(config):
    """ReaderConfig -> sllurp LLRPReaderConfig; SllurpVersionError if the installed sllurp would drop a setting."""
    return reader_config(sllurp_settings(config))


def per_singulation_rospec(llrp_client):
    """Build the client's ROSpec now and make it report every singulation (ROReportSpec N = 1)."""
    rospec = llrp_client.getROSpec(force_new=True)
    rospec["ROReportSpec"]["ROReportTrigger"] = "Upon_N_Tags_Or_End_Of_AISpec"
    rospec["ROReportSpec"]["N"] = 1
    return rospec


class LlrpDriver:
    """One reader. `on_reads(list of StampedRead)` is called from sllurp's socket thread, once per report.

    `now_s()` gives the local (ROS) time [s] the reads are stamped against. The constructor does not block;
    it raises sllurp_compat.SllurpVersionError if the installed sllurp cannot carry out `config`.
    `setup(timeout_s)` starts the connection loop and waits for the first inventory.
    """

    def __init__(self, config, on_reads, now_s, logger=None, client_factory=LLRPReaderClient):
        self.config = config
        self._on_reads = on_reads
        self._now_s = now_s
        self._log = logger or logging.getLogger(__name__)
        sllurp_config(config)  # an unfit sllurp is refused here, not later in the connection thread
        note = untested_version_note()
        if note:
            self._log.warning("reader %s: %s", config.name, note)
        self._client_factory = client_factory
        self._clock = ReaderClockSync(config.trust_reader_clock, config.clock_smoothing)
        self._frequencies_khz = tuple(config.frequency_table_khz)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._inventorying = threading.Event()
        self._stop_lock = threading.Lock()
        self._thread = None
        self._shutdown_timeout_s = 2.0
        self._connected = False
        self._sessions = 0
        self._session_inventoried = False  # whether the current connection reached inventory (resets backoff)
        self._attempts = 0
        self._reads_total = 0
        self._reads_by_antenna = collections.Counter()
        self._aggregated_reports = 0
        self._bad_reports = 0
        self._last_error = ""
        self._recent = collections.deque()  # (receive time [s], reads)

    # -- lifecycle ---------------------------------------------------------------------------------------
    def setup(self, timeout_s):
        """Start connecting; True once the reader inventories within `timeout_s`, else False (keeps trying)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._supervise, name=f"llrp-{self.config.name}", daemon=True)
            self._thread.start()
        deadline = time.monotonic() + timeout_s
        # short waits: shutdown() (the node's Ctrl-C) must end the wait at once, not after the connect timeout
        while not self._inventorying.wait(0.05):
            if self._stop.is_set() or time.monotonic() >= deadline:
                return self._inventorying.is_set()
        return True

    def shutdown(self, timeout_s=2.0):
        """Stop the loop; its client deletes the ROSpec politely (DELETE_ACCESSSPEC, DELETE_ROSPEC) and closes.

        The connection loop's thread does the disconnect (see _close), so a client whose connect() returns after
        this call is closed too: sllurp's socket thread is not a daemon and would keep the process alive.
        Returns within about `timeout_s`.
        """
        self._shutdown_timeout_s = float(timeout_s)
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s + CLOSE_MARGIN_S)

    # -- state for /diagnostics -------------------------------------------------------------------------
    def stats(self):
        """A snapshot: connected, reads per second over the last 5 s, per-antenna counts, last error."""
        now = self._now_s()
        with self._lock:
            self._trim(now)
            rate = sum(n for _, n in self._recent) / RATE_WINDOW_S
            return {
                "connected": self._connected and self._inventorying.is_set(),
                "reads_per_second": rate,
                "reads_total": self._reads_total,
                "reads_by_antenna": {a: self._reads_by_antenna.get(a, 0) for a in self.config.antennas},
                "sessions": self._sessions,
                "connection_attempts": self._attempts,
                "aggregated_reports": self._aggregated_reports,
                "bad_reports": self._bad_reports,
                "last_error": self._last_error,
                "clock_offset_s": self._clock.offset_s,
            }

    def _trim(self, now):
        while self._recent and self._recent[0][0] < now - RATE_WINDOW_S:
            self._recent.popleft()

    def _error(self, text):
        with self._lock:
            self._last_error = text
        self._log.warning("reader %s (%s:%d): %s", self.config.name, self.config.host, self.config.port, text)

    # -- connection loop ---------------------------------------------------------------------------------
    def _supervise(self):
        delay_s = self.config.reconnect_initial_s
        while not self._stop.is_set():
            client = self._new_client()
            self._session_inventoried = False
            with self._lock:
                self._attempts += 1
            try:
                client.connect()
            except (OSError, LLRPError, ReaderConfigurationError) as err:
                self._error(f"cannot connect: {err}; retrying in {delay_s:.1f} s (check the reader's address "
                            "and that no other client holds its LLRP connection)")
            else:
                with self._lock:
                    self._connected = True
                while client.is_alive() and not self._stop.is_set():
                    client.join(0.1)
                if self._stop.is_set():
                    self._close(client)
                    with self._lock:
                        self._connected = False
                    return
                with self._lock:
                    self._connected = False
                self._inventorying.clear()
                self._clock.reset()  # the reader may have rebooted: re-estimate its clock
                if self._session_inventoried:
                    delay_s = self.config.reconnect_initial_s
                self._error(f"connection lost; reconnecting in {delay_s:.1f} s")
            if self._stop.wait(delay_s):
                return
            delay_s = min(2.0 * delay_s, self.config.reconnect_max_s)

    def _close(self, client):
        """Polite stop once sllurp's handshake is settled, else (or if that stalls) close the socket.

        sllurp's stop (DELETE_ACCESSSPEC, then DELETE_ROSPEC) runs its own chain of request/response states; sent
        while the connection handshake is still in flight, the two chains interleave and a reply arrives in a
        state that refuses it (sllurp 2.0.1 and 3.0.5 alike: "unexpected response DELETE_ACCESSSPEC_RESPONSE when
        adding ROSpec"), leaving the ROSpec on the reader. So wait, for half the budget, for inventory first; a
        reader that never gets there has its socket closed (the next connection's reset deletes its ROSpecs).
        """
        deadline = time.monotonic() + self._shutdown_timeout_s
        if client.is_alive() and self._inventorying.wait(self._shutdown_timeout_s / 2.0):
            try:
                # sllurp sends DELETE_ACCESSSPEC before it registers the handler of the response, from this
                # thread while its socket thread handles replies: hold the response back until it is registered
                with self._stop_lock:
                    client.disconnect(timeout=0)
                client.join(max(0.0, deadline - time.monotonic()))
            except (OSError, LLRPError, ReaderConfigurationError) as err:
                self._log.warning("reader %s: polite disconnect failed (%s); closing the socket", self.config.name,
                                  err)
        elif client.is_alive():
            self._log.warning("reader %s: shut down before inventory started; closing the socket without "
                              "deleting the ROSpec", self.config.name)
        if client.is_alive():
            client.hard_disconnect()
            client.join(max(0.0, deadline - time.monotonic()))

    def _new_client(self):
        client = self._client_factory(self.config.host, self.config.port, sllurp_config(self.config),
                                      timeout=self.config.connect_timeout_s)
        client.add_tag_report_callback(self._tag_report)
        for response in ("DELETE_ACCESSSPEC_RESPONSE", "DELETE_ROSPEC_RESPONSE"):
            client.add_message_callback(response, self._hold_while_stopping)
        client.add_state_callback(LLRPReaderState.STATE_CONNECTED, self._capabilities_known)
        client.add_state_callback(LLRPReaderState.STATE_SENT_SET_CONFIG, self._prepare_rospec)
        client.add_state_callback(LLRPReaderState.STATE_INVENTORYING, self._inventory_started)
        return client

    # -- sllurp callbacks (socket thread) ----------------------------------------------------------------
    def _capabilities_known(self, client, _state):
        if self.config.use_reader_frequency_table:
            table = frequency_table_from_capabilities(client.llrp.capabilities)
            if table:
                self._frequencies_khz = table

    def _hold_while_stopping(self, _client, _message):
        with self._stop_lock:  # runs before sllurp's state machine sees the response (see shutdown())
            pass

    def _prepare_rospec(self, client, _state):
        per_singulation_rospec(client.llrp)

    def _inventory_started(self, _client, _state):
        self._session_inventoried = True
        with self._lock:
            self._sessions += 1
        self._inventorying.set()
        self._log.info("reader %s: inventory started on ports %s (sllurp %s)", self.config.name,
                       list(self.config.antennas), SLLURP_VERSION)

    def _tag_report(self, _client, reports):
        receive_s = self._now_s()
        raw_reads, errors = raw_reads_from_reports(reports)
        if errors:
            with self._lock:
                self._bad_reports += len(errors)
            self._error(f"dropped {len(errors)} tag report(s): {errors[0]}")
        for raw in raw_reads:
            self._clock.observe(raw.reader_time_us, receive_s)
        reads = [
            StampedRead(
                stamp_s=self._clock.to_local_s(raw.reader_time_us), epc=raw.epc, reader=self.config.name,
                antenna=raw.antenna,
                antenna_frame=antenna_frame(self.config.antenna_frames, self.config.reader_index, raw.antenna),
                rssi_dbm=raw.rssi_dbm, phase_rad=raw.phase_rad,
                frequency_khz=frequency_khz(raw.channel_index, self._frequencies_khz), seen_count=raw.seen_count)
            for raw in raw_reads
        ]
        with self._lock:
            self._reads_total += len(reads)
            self._reads_by_antenna.update(r.antenna for r in reads)
            self._aggregated_reports += sum(1 for r in reads if r.seen_count > 1)
            self._recent.append((receive_s, len(reads)))
            self._trim(receive_s)
        if reads:
            self._on_reads(reads)

