"""An emulated LLRP reader for tests: a TCP server on 127.0.0.1 speaking enough binary LLRP 1.0.1.

Written from the structure of the LLRP 1.0.1 specification (not from any client library):
- message header: 3 reserved bits + 3-bit version + 10-bit type (u16), length of the whole message (u32),
  message id (u32); all big-endian.
- TLV parameter: 6 reserved bits + 10-bit type (u16), length including the 4-byte header (u16), body.
- TV parameter: 1 bit set + 7-bit type (u8), fixed-size body.
- custom (vendor) TLV parameter: type 1023, length, vendor id (u32), subtype (u32), body.

It answers the client's requests in order (capabilities, config, access/ROSpec deletion, ADD/ENABLE/START
ROSpec, keepalive acks), parses the ADD_ROSPEC it receives to learn which antenna ports the ROSpec asks for,
and once the ROSpec is enabled streams one RO_ACCESS_REPORT per inventory cycle with one TagReportData per
(tag, configured port) read. `drop_connection()` closes the socket to emulate a cable pulled.
"""
import socket
import struct
import threading
import time

# message types (LLRP 1.0.1 section 16.1)
GET_READER_CAPABILITIES, GET_READER_CAPABILITIES_RESPONSE = 1, 11
GET_READER_CONFIG, GET_READER_CONFIG_RESPONSE = 2, 12
SET_READER_CONFIG, SET_READER_CONFIG_RESPONSE = 3, 13
CLOSE_CONNECTION, CLOSE_CONNECTION_RESPONSE = 14, 4
ADD_ROSPEC, ADD_ROSPEC_RESPONSE = 20, 30
DELETE_ROSPEC, DELETE_ROSPEC_RESPONSE = 21, 31
START_ROSPEC, START_ROSPEC_RESPONSE = 22, 32
STOP_ROSPEC, STOP_ROSPEC_RESPONSE = 23, 33
ENABLE_ROSPEC, ENABLE_ROSPEC_RESPONSE = 24, 34
DISABLE_ROSPEC, DISABLE_ROSPEC_RESPONSE = 25, 35
DELETE_ACCESSSPEC, DELETE_ACCESSSPEC_RESPONSE = 41, 51
RO_ACCESS_REPORT, KEEPALIVE, READER_EVENT_NOTIFICATION = 61, 62, 63
ENABLE_EVENTS_AND_REPORTS, KEEPALIVE_ACK = 64, 72
ERROR_MESSAGE, CUSTOM_MESSAGE = 100, 1023

RESPONSES = {
    GET_READER_CONFIG: GET_READER_CONFIG_RESPONSE, SET_READER_CONFIG: SET_READER_CONFIG_RESPONSE,
    CLOSE_CONNECTION: CLOSE_CONNECTION_RESPONSE, ADD_ROSPEC: ADD_ROSPEC_RESPONSE,
    DELETE_ROSPEC: DELETE_ROSPEC_RESPONSE, START_ROSPEC: START_ROSPEC_RESPONSE, STOP_ROSPEC: STOP_ROSPEC_RESPONSE,
    ENABLE_ROSPEC: ENABLE_ROSPEC_RESPONSE, DISABLE_ROSPEC: DISABLE_ROSPEC_RESPONSE,
    DELETE_ACCESSSPEC: DELETE_ACCESSSPEC_RESPONSE,
}

# parameter types (section 16.2)
P_UTC_TIMESTAMP, P_GENERAL_DEVICE_CAPS, P_REGULATORY_CAPS, P_UHF_BAND_CAPS = 128, 137, 143, 144
P_TX_POWER_ENTRY, P_FREQUENCY_INFORMATION, P_FREQUENCY_HOP_TABLE = 145, 146, 147
P_ROSPEC, P_ROBOUNDARY_SPEC, P_AISPEC, P_INVENTORY_PARAMETER_SPEC = 177, 178, 183, 186
P_ANTENNA_CONFIGURATION, P_RF_TRANSMITTER, P_ROREPORT_SPEC = 222, 224, 237
P_TAG_REPORT_DATA, P_READER_EVENT_NOTIFICATION_DATA, P_CONNECTION_ATTEMPT_EVENT = 240, 246, 256
P_LLRP_STATUS, P_C1G2_INVENTORY_COMMAND, P_C1G2_RF_MODE_TABLE, P_C1G2_RF_MODE_ENTRY = 287, 330, 328, 329
P_C1G2_SINGULATION_CONTROL, P_CUSTOM = 336, 1023
# TV parameters (section 16.2.7.3)
TV_ANTENNA_ID, TV_FIRST_SEEN_UTC, TV_PEAK_RSSI, TV_CHANNEL_INDEX, TV_TAG_SEEN_COUNT, TV_EPC96 = 1, 2, 6, 7, 8, 13
IMPINJ_VENDOR_ID, IMPINJ_PHASE_SUBTYPE, IMPINJ_PEAK_RSSI_SUBTYPE = 25882, 56, 57
IMPINJ_ENABLE_EXTENSIONS, IMPINJ_ENABLE_EXTENSIONS_RESPONSE = 21, 22  # custom message subtypes

LLRP_VERSION = 1
ETSI_FREQUENCIES_KHZ = (865700, 866300, 866900, 867500)
# the fixed bodies of container parameters, to walk a client's ROSpec (None: leaf, body not descended into)
_FIXED_BODY = {P_ROSPEC: 6, P_ROBOUNDARY_SPEC: 0, P_INVENTORY_PARAMETER_SPEC: 3, P_ANTENNA_CONFIGURATION: 2,
               P_C1G2_INVENTORY_COMMAND: 1, P_ROREPORT_SPEC: 3}


def encode_message(msg_type, msg_id, body=b""):
    """Message header (version 1, 10-bit type, total length, id) + body."""
    return struct.pack("!HII", (LLRP_VERSION << 10) | (msg_type & 0x3FF), 10 + len(body), msg_id) + body


def encode_custom_message(vendor_id, subtype, msg_id, body=b""):
    """Vendor message: the header of type 1023 followed by vendor id (u32) and subtype (u8)."""
    return encode_message(CUSTOM_MESSAGE, msg_id, struct.pack("!IB", vendor_id, subtype) + body)


def tlv(param_type, body=b""):
    """TLV parameter: type (u16, 10 bits used), length including the header (u16), body."""
    return struct.pack("!HH", param_type & 0x3FF, 4 + len(body)) + body


def custom_tlv(vendor_id, subtype, body=b""):
    return tlv(P_CUSTOM, struct.pack("!II", vendor_id, subtype) + body)


def tv(param_type, fmt, value):
    """TV parameter: 0x80 | type (u8) and a fixed-size value."""
    return struct.pack("!B", 0x80 | param_type) + struct.pack(fmt, value)


def llrp_status(code=0, description=b""):
    return tlv(P_LLRP_STATUS, struct.pack("!HH", code, len(description)) + description)


def connection_attempt_notification(msg_id, reader_time_us, status=0):
    """READER_EVENT_NOTIFICATION a reader sends first on each connection (status 0 = Success)."""
    data = tlv(P_UTC_TIMESTAMP, struct.pack("!Q", reader_time_us)) + tlv(P_CONNECTION_ATTEMPT_EVENT,
                                                                         struct.pack("!H", status))
    return encode_message(READER_EVENT_NOTIFICATION, msg_id, tlv(P_READER_EVENT_NOTIFICATION_DATA, data))


def capabilities_response(msg_id, antenna_count, power_table_centi_dbm, frequencies_khz, mode_identifiers):
    """GET_READER_CAPABILITIES_RESPONSE: device, regulatory (power table, hop table, C1G2 modes)."""
    firmware = b"emu-1.0"
    general = struct.pack("!HHIIH", antenna_count, 0x4000, 0, 0, len(firmware)) + firmware  # 0x4000: UTC clock
    powers = b"".join(tlv(P_TX_POWER_ENTRY, struct.pack("!HH", i + 1, p))
                      for i, p in enumerate(power_table_centi_dbm))
    hop = tlv(P_FREQUENCY_HOP_TABLE, struct.pack("!BBH", 1, 0, len(frequencies_khz))
              + b"".join(struct.pack("!I", f) for f in frequencies_khz))
    freq_info = tlv(P_FREQUENCY_INFORMATION, struct.pack("!B", 0x80) + hop)  # 0x80: hopping
    modes = tlv(P_C1G2_RF_MODE_TABLE, b"".join(
        tlv(P_C1G2_RF_MODE_ENTRY, struct.pack("!IBBBBIIIII", mode, 0x80, 1, 0, 4, 256000, 1500, 6250, 25000, 0))
        for mode in mode_identifiers))
    band = tlv(P_UHF_BAND_CAPS, powers + freq_info + modes)
    regulatory = tlv(P_REGULATORY_CAPS, struct.pack("!HH", 724, 0) + band)
    body = llrp_status() + tlv(P_GENERAL_DEVICE_CAPS, general) + regulatory
    return encode_message(GET_READER_CAPABILITIES_RESPONSE, msg_id, body)


def tag_report_data(epc_hex, antenna, rssi_dbm, channel_index, reader_time_us, phase_units=None, seen_count=1):
    """TagReportData of one singulation: EPC-96, AntennaID, PeakRSSI, ChannelIndex, FirstSeenUTC, TagSeenCount."""
    body = (tv(TV_EPC96, "!12s", bytes.fromhex(epc_hex)) + tv(TV_ANTENNA_ID, "!H", antenna)
            + tv(TV_PEAK_RSSI, "!b", int(round(rssi_dbm))) + tv(TV_CHANNEL_INDEX, "!H", channel_index)
            + tv(TV_FIRST_SEEN_UTC, "!Q", reader_time_us) + tv(TV_TAG_SEEN_COUNT, "!H", seen_count))
    if phase_units is not None:
        body += custom_tlv(IMPINJ_VENDOR_ID, IMPINJ_PHASE_SUBTYPE, struct.pack("!H", phase_units))
        body += custom_tlv(IMPINJ_VENDOR_ID, IMPINJ_PEAK_RSSI_SUBTYPE, struct.pack("!h", int(round(rssi_dbm * 100))))
    return tlv(P_TAG_REPORT_DATA, body)


def walk_parameters(data):
    """Yield (type, body) of the TLV parameters in `data`, depth first through known containers."""
    pos = 0
    while pos + 1 <= len(data):
        if data[pos] & 0x80:  # TV parameters only appear in reports, never in what a client sends us
            return
        if pos + 4 > len(data):
            return
        ptype, length = struct.unpack_from("!HH", data, pos)
        ptype &= 0x3FF
        if length < 4:
            return
        body = data[pos + 4:pos + length]
        yield ptype, body
        if ptype == P_AISPEC:
            (count,) = struct.unpack_from("!H", body, 0)
            yield from walk_parameters(body[2 + 2 * count:])
        elif ptype in _FIXED_BODY:
            yield from walk_parameters(body[_FIXED_BODY[ptype]:])
        pos += length


def parse_rospec(body):
    """What the emulator needs from an ADD_ROSPEC body: AISpec ports, per-port config, report trigger."""
    spec = {"aispec_antennas": [], "antenna_configs": {}, "report_trigger": None, "report_n": None}
    current_antenna = None
    for ptype, pbody in walk_parameters(body):
        if ptype == P_AISPEC:
            (count,) = struct.unpack_from("!H", pbody, 0)
            spec["aispec_antennas"].extend(struct.unpack_from(f"!{count}H", pbody, 2))
        elif ptype == P_ANTENNA_CONFIGURATION:
            (current_antenna,) = struct.unpack_from("!H", pbody, 0)
            spec["antenna_configs"][current_antenna] = {}
        elif ptype == P_RF_TRANSMITTER and current_antenna is not None:
            hop, channel, power = struct.unpack_from("!HHH", pbody, 0)
            spec["antenna_configs"][current_antenna]["tx_power_index"] = power
        elif ptype == P_C1G2_SINGULATION_CONTROL and current_antenna is not None:
            spec["antenna_configs"][current_antenna]["session"] = pbody[0] >> 6
        elif ptype == P_ROREPORT_SPEC:
            spec["report_trigger"], spec["report_n"] = struct.unpack_from("!BH", pbody, 0)
    return spec


def emulated_rssi_dbm(tag_index, antenna):
    """Deterministic RSSI [dBm] of tag `tag_index` on `antenna`, so tests can check each read."""
    return -40 - 3 * antenna - (tag_index % 7)


class LlrpEmulator:
    """An LLRP reader on 127.0.0.1: one client at a time, reads of `epcs` on every port of the ROSpec.

    `reader_clock_offset_s` puts the reader's UTC clock ahead of (or behind) the local clock, to test the
    clock sync. `cycle_period_s` is the wall time between inventory cycles (one RO_ACCESS_REPORT each).
    """

    def __init__(self, epcs, antenna_count=4, reader_clock_offset_s=0.0, cycle_period_s=0.02,
                 phase=False, power_table_centi_dbm=(1000, 2000, 3000), modes=(0, 1, 2, 1000, 1002),
                 keepalive_period_s=None):
        self.epcs = list(epcs)
        self.antenna_count = antenna_count
        self.reader_clock_offset_s = reader_clock_offset_s
        self.cycle_period_s = cycle_period_s
        self.phase = phase
        self.power_table_centi_dbm = tuple(power_table_centi_dbm)
        self.modes = tuple(modes)
        self.keepalive_period_s = keepalive_period_s  # None: no KEEPALIVE messages
        self.unanswered = set()  # message types received but never answered (a reader stalled mid-handshake)
        self.reply_delays_s = {}  # message type -> time the reader takes to answer it [s] (a slow reader)
        self.port = None
        self.connections = 0
        self.disconnections = 0  # connections ended (by either side)
        self.rospecs = []  # parse_rospec() of every ADD_ROSPEC received
        self.received_types = []  # message types received, in order, all connections
        self.idle_accepts = 0  # accept() timeouts while no client was connected (the listener outlives them)
        self.reads_sent = []  # dicts: epc, antenna, rssi_dbm, reader_time_us, channel_index, phase_units, connection
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._drop = threading.Event()
        self._server = None
        self._thread = None
        self._msg_id = 1000

    def start(self, port=0):
        """Listen on `port` of 127.0.0.1 (0: a free one; a rostest names a fixed one in its .test); returns the port."""
        self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1", port))
        self._server.listen(4)
        self._server.settimeout(0.1)
        self.port = self._server.getsockname()[1]
        self._thread = threading.Thread(target=self._serve, name="llrp-emulator", daemon=True)
        self._thread.start()
        return self.port

    def stop(self):
        self._stop.set()
        if self._thread:
            self._thread.join(5.0)
        if self._server:
            self._server.close()

    def drop_connection(self):
        """Close the current connection abruptly (no CLOSE_CONNECTION), as a lost link would."""
        self._drop.set()

    def reads_snapshot(self):
        with self._lock:
            return list(self.reads_sent)

    def _next_id(self):
        self._msg_id += 1
        return self._msg_id

    def _reader_time_us(self):
        return int((time.time() + self.reader_clock_offset_s) * 1e6)

    def _serve(self):
        while not self._stop.is_set():
            try:
                conn, _ = self._server.accept()
            except socket.timeout:  # not TimeoutError: on Python < 3.10 socket.timeout is a distinct OSError
                with self._lock:
                    self.idle_accepts += 1
                continue
            except OSError:
                return
            self._drop.clear()
            with self._lock:
                self.connections += 1
            try:
                self._session(conn)
            except OSError:
                pass
            finally:
                conn.close()
                with self._lock:
                    self.disconnections += 1

    def _session(self, conn):
        conn.settimeout(0.01)
        conn.sendall(connection_attempt_notification(self._next_id(), self._reader_time_us()))
        buffer = b""
        inventorying = False
        antennas = []
        next_cycle = next_keepalive = time.monotonic()
        cycle = 0
        while not self._stop.is_set() and not self._drop.is_set():
            try:
                chunk = conn.recv(65536)
                if not chunk:
                    return
                buffer += chunk
            except socket.timeout:  # (see _serve) else on Python 3.8 every idle 10 ms would end the session
                pass
            while len(buffer) >= 10:
                type_word, length, msg_id = struct.unpack_from("!HII", buffer, 0)
                if len(buffer) < length:
                    break
                body, buffer = buffer[10:length], buffer[length:]
                msg_type = type_word & 0x3FF
                with self._lock:
                    self.received_types.append(msg_type)
                if msg_type == ADD_ROSPEC:
                    spec = parse_rospec(body)
                    with self._lock:
                        self.rospecs.append(spec)
                    antennas = [a for a in spec["aispec_antennas"] if 1 <= a <= self.antenna_count]
                    if 0 in spec["aispec_antennas"]:  # 0 = all antennas of the reader
                        antennas = list(range(1, self.antenna_count + 1))
                if msg_type in (ENABLE_ROSPEC, START_ROSPEC):
                    inventorying = True  # the ROSpec's start trigger is Immediate
                if msg_type in (DELETE_ROSPEC, DISABLE_ROSPEC, STOP_ROSPEC):
                    inventorying = False
                reply = b"" if msg_type in self.unanswered else self._reply(msg_type, msg_id, body)
                if reply and msg_type in self.reply_delays_s:
                    time.sleep(self.reply_delays_s[msg_type])  # a reader busy on it; later requests wait, in order
                if reply:
                    conn.sendall(reply)
                if msg_type == CLOSE_CONNECTION:
                    return
            if self.keepalive_period_s and time.monotonic() >= next_keepalive:
                conn.sendall(encode_message(KEEPALIVE, self._next_id()))
                next_keepalive = time.monotonic() + self.keepalive_period_s
            if inventorying and time.monotonic() >= next_cycle:
                message, sent = self._report(antennas, cycle)
                conn.sendall(message)
                with self._lock:
                    self.reads_sent.extend(dict(read, connection=self.connections) for read in sent)
                cycle += 1
                next_cycle = time.monotonic() + self.cycle_period_s

    def _reply(self, msg_type, msg_id, body):
        if msg_type == GET_READER_CAPABILITIES:
            return capabilities_response(msg_id, self.antenna_count, self.power_table_centi_dbm,
                                         ETSI_FREQUENCIES_KHZ, self.modes)
        if msg_type in RESPONSES:
            return encode_message(RESPONSES[msg_type], msg_id, llrp_status())
        if msg_type == CUSTOM_MESSAGE and len(body) >= 5:
            vendor, subtype = struct.unpack_from("!IB", body, 0)
            if vendor == IMPINJ_VENDOR_ID and subtype == IMPINJ_ENABLE_EXTENSIONS:
                return encode_custom_message(IMPINJ_VENDOR_ID, IMPINJ_ENABLE_EXTENSIONS_RESPONSE, msg_id,
                                             llrp_status())
        if msg_type in (KEEPALIVE_ACK, ENABLE_EVENTS_AND_REPORTS):
            return b""
        return encode_message(ERROR_MESSAGE, msg_id, llrp_status(109, b"unsupported by the emulator"))

    def _report(self, antennas, cycle):
        """One RO_ACCESS_REPORT: every tag once on every port, each with its own stamp (1 ms apart)."""
        base_us = self._reader_time_us()
        parts, sent = [], []
        k = 0
        for antenna in antennas:
            for tag_index, epc in enumerate(self.epcs):
                stamp = base_us - 1000 * (len(antennas) * len(self.epcs) - k)
                channel = 1 + (cycle + k) % len(ETSI_FREQUENCIES_KHZ)
                phase_units = (tag_index * 512 + antenna * 100 + cycle) % 4096 if self.phase else None
                rssi = emulated_rssi_dbm(tag_index, antenna)
                parts.append(tag_report_data(epc, antenna, rssi, channel, stamp, phase_units))
                sent.append({"epc": epc.upper(), "antenna": antenna, "rssi_dbm": rssi, "reader_time_us": stamp,
                             "channel_index": channel, "phase_units": phase_units})
                k += 1
        return encode_message(RO_ACCESS_REPORT, self._next_id(), b"".join(parts)), sent
