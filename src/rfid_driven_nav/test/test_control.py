"""Algorithm 2 and its safeguards: thresholds, window, duplicates, out-of-order and stale reads."""
import pytest

from rfid_driven_nav.config import NavConfig
from rfid_driven_nav.control import NavControl, NavState
from rfid_driven_nav.reads import Read


def cfg(**changes):
    base = {"th_twist": 2.0, "th_journey": 1.0, "window_s": 1.0, "start_in_twist": False, "max_twist_s": 100.0,
            "cooldown_s": 5.0, "watchdog_s": 50.0}
    return NavConfig(**{**base, **changes})


def reads(stamp, *epcs):
    return [Read(epc, stamp) for epc in epcs]


def test_starts_in_twist_as_algorithm_2_line_1_and_leaves_on_low_rate():
    control = NavControl(cfg(start_in_twist=True), now_s=0.0)
    assert control.state == NavState.TWIST
    assert "line 1" in control.status(0.0).reason
    _new, change = control.process(reads(0.5, "A"), now_s=0.5)  # R = 1 <= th_journey
    assert change.state == NavState.JOURNEY and change.previous == NavState.TWIST


def test_twist_exactly_at_th_twist_not_below():
    control = NavControl(cfg(), now_s=0.0)
    _new, change = control.process(reads(10.0, "A"), now_s=10.0)
    assert change is None and control.state == NavState.JOURNEY  # R = 1 < 2
    _new, change = control.process(reads(10.1, "B"), now_s=10.1)  # R = 2 = th_twist
    assert change.state == NavState.TWIST
    assert "R=2 items/s >= th_twist=2" in change.reason


def test_hysteresis_holds_between_thresholds_and_journey_exactly_at_th_journey():
    control = NavControl(cfg(th_twist=3.0, th_journey=1.0), now_s=0.0)
    control.process(reads(10.0, "A", "B", "C"), now_s=10.0)
    assert control.state == NavState.TWIST
    # at 11.0 the reads of 10.0 are still in (t_i - t_n <= T, line 7 inclusive); one more new EPC: R = 4
    _new, change = control.process(reads(11.0, "D"), now_s=11.0)
    assert change is None and control.rate_items_s == 4.0
    # at 11.5 the 10.0 reads expired; N = {D, E}: R = 2, between the thresholds -> stays TWIST
    _new, change = control.process(reads(11.5, "E"), now_s=11.5)
    assert change is None and control.state == NavState.TWIST and control.rate_items_s == 2.0
    # at 12.2 only E remains: R = 1 = th_journey -> JOURNEY
    _new, change = control.process(reads(12.2, "A"), now_s=12.2)
    assert change.state == NavState.JOURNEY and "<= th_journey=1" in change.reason
    # R = 2 again, between thresholds: stays JOURNEY
    _new, change = control.process(reads(12.3, "F"), now_s=12.3)
    assert change is None and control.state == NavState.JOURNEY and control.rate_items_s == 2.0


def test_window_expiry_by_stamps_not_arrival():
    control = NavControl(cfg(), now_s=0.0)
    control.process(reads(5.0, "A", "B", "C"), now_s=100.0)  # arrival time is irrelevant
    assert control.status(100.0).window_new_reads == 3
    control.process(reads(6.0, "A"), now_s=100.0)  # duplicate at exactly T later: still inside
    assert control.status(100.0).window_new_reads == 3
    _new, change = control.process(reads(6.01, "B"), now_s=100.0)
    assert control.status(100.0).window_new_reads == 0
    assert change.state == NavState.JOURNEY


def test_empty_batch_header_stamp_rolls_the_window():
    control = NavControl(cfg(), now_s=0.0)
    control.process(reads(5.0, "A", "B", "C"), now_s=5.0)
    assert control.state == NavState.TWIST
    _new, change = control.process([], now_s=6.5, batch_stamp_s=6.5)
    assert change.state == NavState.JOURNEY and control.rate_items_s == 0.0


def test_duplicates_count_once_in_inventory_and_window():
    control = NavControl(cfg(), now_s=0.0)
    new, _ = control.process(reads(1.0, "A", "A", "A"), now_s=1.0)
    assert [r.epc for r in new] == ["A"]
    assert control.inventory_size == 1 and control.rate_items_s == 1.0
    new, _ = control.process(reads(1.2, "A"), now_s=1.2)
    assert new == [] and control.status(1.2).total_reads == 4


def test_late_new_read_inside_window_counts_and_keeps_order():
    control = NavControl(cfg(th_twist=3.0), now_s=0.0)
    control.process(reads(10.0, "A") + reads(10.8, "B"), now_s=10.8)
    new, change = control.process(reads(10.3, "C"), now_s=10.9)  # late but inside [9.8, 10.8]
    assert [r.epc for r in new] == ["C"] and change.state == NavState.TWIST
    status = control.status(10.9)
    assert status.late_new_reads == 1 and status.window_new_reads == 3
    # rolling to 11.35 must expire A (10.0) and C (10.3) but not B: the deque stayed sorted
    control.process(reads(11.35, "B"), now_s=11.35)
    assert control.status(11.35).window_new_reads == 1


def test_new_read_older_than_window_joins_inventory_not_window():
    control = NavControl(cfg(), now_s=0.0)
    control.process(reads(20.0, "A"), now_s=20.0)
    new, change = control.process(reads(18.5, "OLD"), now_s=20.1)
    assert [r.epc for r in new] == ["OLD"] and "OLD" in control
    status = control.status(20.1)
    assert status.window_new_reads == 1 and status.stale_new_reads == 1 and change is None


def test_unstamped_read_uses_clock_and_future_stamp_is_clamped():
    control = NavControl(cfg(max_stamp_ahead_s=2.0), now_s=0.0)
    control.process(reads(0.0, "A"), now_s=7.0)
    assert control.status(7.0).newest_stamp_s == 7.0 and control.status(7.0).unstamped_reads == 1
    control.process(reads(1e9, "B"), now_s=8.0)
    status = control.status(8.0)
    assert status.newest_stamp_s == 10.0 and status.clamped_reads == 1
    control.process(reads(9.5, "C"), now_s=9.5)  # a sane reader is not blinded by the bad one
    assert control.status(9.5).window_new_reads == 2


def test_max_twist_time_forces_journey_then_holds_until_rate_falls():
    control = NavControl(cfg(max_twist_s=3.0, cooldown_s=100.0), now_s=0.0)
    control.process(reads(1.0, "A", "B", "C"), now_s=1.0)
    assert control.state == NavState.TWIST
    assert control.tick(3.9) is None
    change = control.tick(4.0)
    assert change.state == NavState.JOURNEY and "max_twist_s=3" in change.reason
    # dense spot: R stays >= th_twist but TWIST is held off
    for i in range(5):
        t = 4.1 + 0.1 * i
        _new, change = control.process(reads(t, f"D{i}", f"E{i}"), now_s=t)
        assert change is None and control.state == NavState.JOURNEY
    assert control.status(4.5).twist_held_off
    # R falls to th_journey: the hold is released; a new dense spot then twists again
    control.process(reads(6.0, "A"), now_s=6.0)
    assert not control.status(6.0).twist_held_off
    _new, change = control.process(reads(6.1, "X", "Y"), now_s=6.1)
    assert change.state == NavState.TWIST


def test_cooldown_releases_the_hold():
    control = NavControl(cfg(max_twist_s=1.0, cooldown_s=2.0), now_s=0.0)
    control.process(reads(0.5, "A", "B"), now_s=0.5)
    assert control.tick(1.5).state == NavState.JOURNEY
    _new, change = control.process(reads(2.0, "C", "D"), now_s=2.0)
    assert change is None
    _new, change = control.process(reads(3.5, "E", "F"), now_s=3.5)
    assert change.state == NavState.TWIST


def test_watchdog_releases_twist_and_reports():
    control = NavControl(cfg(watchdog_s=2.0, start_in_twist=True), now_s=0.0)
    assert control.state == NavState.TWIST
    assert control.tick(1.9) is None
    change = control.tick(2.0)
    assert change.state == NavState.JOURNEY and "watchdog" in change.reason
    assert control.status(2.0).watchdog_tripped
    control.process(reads(2.5, "A"), now_s=2.5)
    assert not control.status(2.5).watchdog_tripped


def test_disabled_never_interrupts_but_inventory_grows():
    control = NavControl(cfg(enabled=False), now_s=0.0)
    assert control.state == NavState.DISABLED
    _new, change = control.process(reads(1.0, *"ABCDEFG"), now_s=1.0)
    assert change is None and control.state == NavState.DISABLED and control.inventory_size == 7
    change = control.set_enabled(True, now_s=1.1)
    assert change.state == NavState.TWIST
    change = control.set_enabled(False, now_s=1.2)
    assert change.state == NavState.DISABLED and change.previous == NavState.TWIST
    assert control.set_enabled(False, now_s=1.3) is None


def test_reset_empties_inventory_and_window():
    control = NavControl(cfg(), now_s=0.0)
    control.process(reads(1.0, "A", "B"), now_s=1.0)
    change = control.reset(now_s=2.0)
    assert control.inventory_size == 0 and control.rate_items_s == 0.0 and change.state == NavState.JOURNEY
    new, _ = control.process(reads(2.1, "A"), now_s=2.1)
    assert [r.epc for r in new] == ["A"]


def test_reconfigure_shrinking_window_expires_and_decides():
    control = NavControl(cfg(window_s=2.0, th_twist=2.0, th_journey=0.5), now_s=0.0)
    control.process(reads(1.0, "A", "B", "C", "D") + reads(2.5, "E"), now_s=2.5)
    assert control.state == NavState.TWIST
    change = control.reconfigure(cfg(window_s=1.0, th_twist=2.0, th_journey=1.0), now_s=2.6)
    assert control.status(2.6).window_new_reads == 1
    assert change.state == NavState.JOURNEY


@pytest.mark.parametrize("rate_new", [0, 1, 2, 3])
def test_status_fields_match_window(rate_new):
    control = NavControl(cfg(), now_s=0.0)
    control.process(reads(1.0, *[f"E{i}" for i in range(rate_new)]), now_s=1.0)
    status = control.status(1.5)
    assert status.window_new_reads == rate_new and status.rate_items_s == rate_new / 1.0
    assert status.time_in_state_s == 1.5 or status.state == NavState.TWIST


def test_reconfigure_of_twist_only_keeps_initial_twist():
    control = NavControl(cfg(start_in_twist=True), now_s=0.0)
    assert control.reconfigure(cfg(start_in_twist=True, twist_amplitude_rad=0.1), now_s=0.1) is None
    assert control.state == NavState.TWIST
