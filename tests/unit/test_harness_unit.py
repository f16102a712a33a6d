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


def test_wait_for_describes_the_failure_when_it_happens():
    from tests.harness.plugin import wait_for

    seen = []
    with pytest.raises(AssertionError) as failure:
        wait_for(lambda: seen.append(1) and False, 0.12, period_s=0.05, what=lambda: f"{len(seen)} polls")
    # evaluated at the timeout, after the polls (at the start of the wait it would have said 0)
    assert str(failure.value).endswith(f"waiting for {len(seen)} polls") and seen
