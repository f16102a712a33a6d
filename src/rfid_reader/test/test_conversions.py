"""Reader report dicts (as sllurp decodes them) -> reads: units, EPC, frames, frequencies, clock sync."""
import math

import pytest

from rfid_reader.conversions import (
    REGION_FREQUENCIES_KHZ,
    ReaderClockSync,
    ReportError,
    antenna_frame,
    epc_to_hex,
    frequency_khz,
    frequency_table_from_capabilities,
    phase_rad,
    raw_read_from_report,
    raw_reads_from_reports,
    rssi_dbm,
)

REPORT = {"EPC-96": b"3034f4a2c000000000000001", "AntennaID": 3, "PeakRSSI": -61, "ChannelIndex": 2,
          "FirstSeenTimestampUTC": 1510944342382526, "TagSeenCount": 1}


def test_report_becomes_raw_read_with_units():
    read = raw_read_from_report(REPORT)
    assert read.epc == "3034F4A2C000000000000001"
    assert read.antenna == 3
    assert read.rssi_dbm == -61.0
    assert math.isnan(read.phase_rad)
    assert read.channel_index == 2
    assert read.reader_time_us == 1510944342382526
    assert read.seen_count == 1


def test_impinj_centi_dbm_preferred_and_phase_in_radians():
    report = dict(REPORT, ImpinjPeakRSSI=-6125, ImpinjRFPhaseAngle=1024)
    assert rssi_dbm(report) == pytest.approx(-61.25)
    assert phase_rad(report) == pytest.approx(math.pi / 2)
    assert phase_rad(dict(REPORT, ImpinjRFPhaseAngle=4095)) < 2 * math.pi
    assert phase_rad(dict(REPORT, ImpinjRFPhaseAngle=0)) == 0.0


def test_missing_fields_are_named():
    for field in ("AntennaID", "FirstSeenTimestampUTC"):
        with pytest.raises(ReportError, match="AntennaID|timestamp"):
            raw_read_from_report({k: v for k, v in REPORT.items() if k != field})
    with pytest.raises(ReportError, match="EPC"):
        raw_read_from_report({k: v for k, v in REPORT.items() if k != "EPC-96"})
    with pytest.raises(ReportError, match="hexadecimal"):
        epc_to_hex(b"30zz")


def test_last_seen_stamp_used_when_first_seen_absent():
    report = {k: v for k, v in REPORT.items() if k != "FirstSeenTimestampUTC"}
    report["LastSeenTimestampUTC"] = 42
    assert raw_read_from_report(report).reader_time_us == 42


def test_bad_reports_are_counted_not_fatal():
    reads, errors = raw_reads_from_reports([REPORT, {"AntennaID": 1}, REPORT])
    assert len(reads) == 2 and len(errors) == 1


def test_frequency_from_channel_index():
    etsi = REGION_FREQUENCIES_KHZ["etsi_302208"]
    assert [frequency_khz(i, etsi) for i in (1, 2, 3, 4)] == [865700, 866300, 866900, 867500]
    assert frequency_khz(5, etsi) == 0 and frequency_khz(0, etsi) == 0
    assert frequency_khz(1, REGION_FREQUENCIES_KHZ["fcc_part15"]) == 902750
    assert frequency_khz(50, REGION_FREQUENCIES_KHZ["fcc_part15"]) == 927250


def test_frequency_table_from_capabilities():
    caps = {"RegulatoryCapabilities": {"UHFBandCapabilities": {"FrequencyInformation": {
        "Hopping": True, "FrequencyHopTable": [{"HopTableId": 1, "Frequency": [865700, 866300]}]}}}}
    assert frequency_table_from_capabilities(caps) == (865700, 866300)
    fixed = {"RegulatoryCapabilities": {"UHFBandCapabilities": {"FrequencyInformation": {
        "Hopping": False, "FixedFrequencyTable": {"Frequency": [866900]}}}}}
    assert frequency_table_from_capabilities(fixed) == (866900,)
    assert frequency_table_from_capabilities({}) == ()


def test_antenna_frames_map_then_default():
    assert antenna_frame({2: "left_top"}, 1, 2) == "left_top"
    assert antenna_frame({2: "left_top"}, 3, 4) == "antenna_3_4"


def test_clock_sync_takes_the_smallest_delay_and_follows_drift_slowly():
    sync = ReaderClockSync(smoothing=0.5)
    reader_us = 1000_000_000  # reader clock 1000 s
    sync.observe(reader_us, 10.3)  # first sample: offset -990 + 0.3 s of delay
    assert sync.offset_s == pytest.approx(-989.7)
    sync.observe(reader_us + 1_000_000, 11.1)  # less delay: the estimate drops at once
    assert sync.offset_s == pytest.approx(-989.9)
    sync.observe(reader_us + 2_000_000, 12.5)  # more delay: moves half-way (smoothing 0.5)
    assert sync.offset_s == pytest.approx(-989.9 + 0.5 * 0.4)
    assert sync.to_local_s(reader_us + 3_000_000) == pytest.approx(1003.0 - 989.7)
    sync.reset()
    with pytest.raises(RuntimeError):
        sync.to_local_s(reader_us)


def test_trusted_reader_clock_is_used_as_is():
    sync = ReaderClockSync(trust_reader_clock=True)
    assert sync.to_local_s(1_500_000) == pytest.approx(1.5)
