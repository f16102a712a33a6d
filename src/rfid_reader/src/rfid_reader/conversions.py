"""Reader reports (dicts as sllurp decodes them) to reads: pure functions, no rospy.

sllurp hands a tag-report callback the list of `TagReportData` dicts of one RO_ACCESS_REPORT. Each dict
holds the TV/TLV parameters the ROSpec's TagReportContentSelector enabled, e.g.
`{"EPC-96": b"3034...", "AntennaID": 2, "PeakRSSI": -61, "ChannelIndex": 3,
"FirstSeenTimestampUTC": 1510944342382526, "TagSeenCount": 1, "ImpinjRFPhaseAngle": 1024}`.

Units (LLRP 1.0.1 and the Impinj Octane LLRP extensions):
- `PeakRSSI` (LLRP TV 6): signed 8-bit, whole dBm.
- `ImpinjPeakRSSI` (Impinj custom 57): signed 16-bit, centi-dBm (dBm * 100); preferred when present (finer).
- `ImpinjRFPhaseAngle` (Impinj custom 56): 12-bit, 0..4095 for 0..2*pi rad.
- `FirstSeenTimestampUTC` / `LastSeenTimestampUTC`: microseconds since the Unix epoch, reader clock.
- `ChannelIndex`: 1-based index into the reader's frequency table (hop table or fixed-frequency table).
"""
import math
import re
from dataclasses import dataclass

# ETSI EN 302 208 (Europe, where the thesis ran): 4 high-power channels [kHz]. FCC part 15: 50 channels of
# 500 kHz from 902.75 MHz. LLRP ChannelIndex is 1-based into such a table.
REGION_FREQUENCIES_KHZ = {
    "etsi_302208": (865700, 866300, 866900, 867500),
    "fcc_part15": tuple(902750 + 500 * i for i in range(50)),
}

IMPINJ_PHASE_UNITS_PER_TURN = 4096.0
CENTI_DBM_PER_DBM = 100.0
_HEX_EPC = re.compile(r"^[0-9A-F]+$")


class ReportError(ValueError):
    """A tag report that cannot be turned into a read (says which field and why)."""


@dataclass(frozen=True)
class RawRead:
    """One TagReportData of a reader, in SI-ish units but still on the reader clock.

    `seen_count` is the reader's TagSeenCount: 1 when the ROSpec reports every singulation (as this driver
    configures it); a reader that still accumulates reports > 1, and the read then stands for that many
    singulations sharing one RSSI/phase/stamp (the driver counts such reports on /diagnostics).
    """

    epc: str
    antenna: int
    rssi_dbm: float
    phase_rad: float
    channel_index: int
    reader_time_us: int
    seen_count: int


def epc_to_hex(value):
    """EPC as sllurp gives it (hex bytes or str) -> upper-case hex string without separators."""
    text = value.decode("ascii") if isinstance(value, (bytes, bytearray)) else str(value)
    text = text.upper()
    if not text or not _HEX_EPC.match(text):
        raise ReportError(f"EPC {value!r} is not hexadecimal")
    return text


def rssi_dbm(report):
    """Peak RSSI [dBm]: Impinj centi-dBm when reported, else the LLRP whole-dBm PeakRSSI; NaN if neither."""
    if "ImpinjPeakRSSI" in report:
        return report["ImpinjPeakRSSI"] / CENTI_DBM_PER_DBM
    if "PeakRSSI" in report:
        return float(report["PeakRSSI"])
    return math.nan


def phase_rad(report):
    """Backscatter phase [rad] in [0, 2*pi) from Impinj's 0..4095 units; NaN when the reader does not report it."""
    if "ImpinjRFPhaseAngle" not in report:
        return math.nan
    units = int(report["ImpinjRFPhaseAngle"]) % int(IMPINJ_PHASE_UNITS_PER_TURN)
    return 2.0 * math.pi * units / IMPINJ_PHASE_UNITS_PER_TURN


def frequency_khz(channel_index, table_khz):
    """Carrier frequency [kHz] of a 1-based LLRP ChannelIndex in `table_khz`; 0 when unknown (documented)."""
    if channel_index is None or not table_khz or not 1 <= channel_index <= len(table_khz):
        return 0
    return int(table_khz[channel_index - 1])


def frequency_table_from_capabilities(capabilities):
    """The reader's own frequency table [kHz] from GET_READER_CAPABILITIES_RESPONSE, or () if absent.

    LLRP reports frequencies in kHz: the first FrequencyHopTable when hopping, else the FixedFrequencyTable.
    """
    try:
        info = capabilities["RegulatoryCapabilities"]["UHFBandCapabilities"]["FrequencyInformation"]
    except (KeyError, TypeError):
        return ()
    hop_tables = info.get("FrequencyHopTable") or []
    if info.get("Hopping") and hop_tables:
        return tuple(int(f) for f in hop_tables[0].get("Frequency", ()))
    fixed = info.get("FixedFrequencyTable") or {}
    if fixed.get("Frequency"):
        return tuple(int(f) for f in fixed["Frequency"])
    if hop_tables:
        return tuple(int(f) for f in hop_tables[0].get("Frequency", ()))
    return ()


def raw_read_from_report(report):
    """One sllurp TagReportData dict -> RawRead; ReportError naming the missing field otherwise."""
    epc = report.get("EPC-96", report.get("EPC"))
    if epc is None:
        raise ReportError("tag report has no EPC (enable EPC in the TagReportContentSelector)")
    if "AntennaID" not in report:
        raise ReportError("tag report has no AntennaID (EnableAntennaID must be set in the ROSpec)")
    stamp = report.get("FirstSeenTimestampUTC", report.get("LastSeenTimestampUTC"))
    if stamp is None:
        raise ReportError("tag report has no UTC timestamp (enable FirstSeenTimestamp in the ROSpec)")
    return RawRead(
        epc=epc_to_hex(epc),
        antenna=int(report["AntennaID"]),
        rssi_dbm=rssi_dbm(report),
        phase_rad=phase_rad(report),
        channel_index=int(report.get("ChannelIndex", 0)),
        reader_time_us=int(stamp),
        seen_count=int(report.get("TagSeenCount", 1)),
    )


def raw_reads_from_reports(reports):
    """All TagReportData of one RO_ACCESS_REPORT -> (reads in reader order, list of error strings)."""
    reads, errors = [], []
    for report in reports:
        try:
            reads.append(raw_read_from_report(report))
        except (ReportError, ValueError, TypeError) as err:
            errors.append(str(err))
    return reads, errors


def default_antenna_frame(reader_index, port):
    """Frame name of the architecture: antenna_<reader>_<port> (docs/ARCHITECTURE.md, Frames)."""
    return f"antenna_{reader_index}_{port}"


def antenna_frame(frames_by_port, reader_index, port):
    """tf frame of an antenna port: the configured map first, else the default name."""
    return frames_by_port.get(int(port)) or default_antenna_frame(reader_index, port)


class ReaderClockSync:
    """Reader clock (µs UTC) -> local time [s].

    Offset = local receive time - reader stamp. A report arrives after the read by the transport delay plus
    the reader's batching, so every sample is an upper bound of the true offset plus that delay: the estimate
    starts at the first sample, drops at once to any smaller sample (less delay), and otherwise rises slowly
    by `smoothing` * (sample - estimate) to follow clock drift. With `trust_reader_clock` the reader stamp is
    used as is (reader on NTP/PTP with the robot).
    """

    def __init__(self, trust_reader_clock=False, smoothing=0.01):
        self.trust_reader_clock = bool(trust_reader_clock)
        self.smoothing = float(smoothing)
        self.offset_s = None

    def reset(self):
        """Forget the offset (after a reconnect the reader may have been rebooted and its clock reset)."""
        self.offset_s = None

    def observe(self, reader_time_us, receive_time_s):
        """Update the offset with one report received at `receive_time_s` [s, local clock]."""
        sample = receive_time_s - reader_time_us * 1e-6
        if self.offset_s is None or sample < self.offset_s:
            self.offset_s = sample
        else:
            self.offset_s += self.smoothing * (sample - self.offset_s)

    def to_local_s(self, reader_time_us):
        """Local time [s] of a reader stamp; needs at least one observe() unless the reader clock is trusted."""
        if self.trust_reader_clock:
            return reader_time_us * 1e-6
        if self.offset_s is None:
            raise RuntimeError("clock offset unknown: observe() a report first")
        return reader_time_us * 1e-6 + self.offset_s
