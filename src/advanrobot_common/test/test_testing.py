"""advanrobot_common.testing.wait_for: returns the predicate's value, fails naming what it waited for."""
import itertools

import pytest

from advanrobot_common.testing import wait_for


def test_returns_the_first_true_value():
    calls = itertools.count()
    assert wait_for(lambda: next(calls) >= 3 and "ready", 5.0, period_s=0.001) == "ready"


def test_a_timeout_names_what_was_awaited_as_seen_at_the_failure():
    seen = []
    with pytest.raises(AssertionError, match=r"timed out after 0.05 s waiting for the reads, 3 seen"):
        wait_for(lambda: seen.append(1), 0.05, period_s=0.01, what=lambda: f"the reads, {min(len(seen), 3)} seen")
    assert len(seen) >= 2   # polled, and once more at the deadline


def test_the_predicate_is_checked_once_even_with_no_time_left():
    assert wait_for(lambda: 7, 0.0) == 7
