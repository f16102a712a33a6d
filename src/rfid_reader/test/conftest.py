"""Shared fixtures: an emulated LLRP reader on a free port of 127.0.0.1."""
import pytest

from rfid_reader.mock import LlrpEmulator

EPCS = ["3034F4A2C000000000000001", "3034F4A2C000000000000002", "E20000172211010218905A3B"]


@pytest.fixture
def emulator():
    emu = LlrpEmulator(EPCS, antenna_count=4, reader_clock_offset_s=1000.0)
    emu.start()
    yield emu
    emu.stop()
