"""Harness pieces that need no master."""
import socket

import pytest

from tests.harness.clock import ClockHelper
from tests.harness.master import free_port, processes_using_master


def test_free_port_is_bindable():
    port = free_port()
    with socket.socket() as s:
        s.bind(("127.0.0.1", port))


def test_no_process_uses_an_unused_master_uri():
    assert processes_using_master("http://localhost:1/") == []


@pytest.mark.parametrize(("rtf", "rate"), [(0, 10), (1, 0), (-1, 5)])
def test_clock_helper_refuses_bad_rates(rtf, rate):
    with pytest.raises(ValueError):
        ClockHelper(rtf=rtf, rate_hz=rate)
