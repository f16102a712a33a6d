"""The twist_mux stand-in's selection (no ROS): priorities, timeouts, locks, and the parameters it refuses.

The expected behaviour is the stock twist_mux's (ros-teleop/twist_mux noetic-devel, topic_handle.h and
twist_mux.cpp): see advanrobot_sim/twist_mux.py.
"""
import os

import pytest
import yaml

from advanrobot_sim.twist_mux import MuxConfig, MuxConfigError, TwistMux


def entry(name, topic, timeout, priority):
    return {"name": name, "topic": topic, "timeout": timeout, "priority": priority}


TOPICS = [entry("navigation", "/nav/cmd_vel", 0.5, 10), entry("rfid_twist", "/rfid_nav/cmd_vel", 0.5, 50),
          entry("teleop", "/teleop/cmd_vel", 0.5, 100)]
LOCKS = [entry("e_stop", "/emergency_stop", 0.0, 255)]


def mux(topics=None, locks=None):
    return TwistMux(MuxConfig.from_params(TOPICS if topics is None else topics, LOCKS if locks is None else locks))


def test_a_single_fresh_source_is_forwarded_and_nothing_is_selected_once_it_expired():
    m = mux()
    assert m.selected(10.0) is None
    assert m.on_twist("navigation", 10.0)
    assert m.selected(10.5) == "navigation"          # exactly the timeout old: not yet expired
    assert m.selected(10.51) is None                  # older than the timeout: expired


def test_higher_priority_masks_lower_until_it_times_out():
    m = mux()
    assert m.on_twist("navigation", 10.0)
    assert m.on_twist("rfid_twist", 10.05)
    assert not m.on_twist("navigation", 10.1), "navigation must not reach the base while the twist is fresh"
    assert m.on_twist("teleop", 10.15), "teleop overrides the twist"
    assert not m.on_twist("rfid_twist", 10.2)
    assert not m.on_twist("navigation", 10.2)
    # teleop silent: after its timeout the twist wins again, then navigation once the twist is old too
    assert m.on_twist("rfid_twist", 10.7)
    assert not m.on_twist("navigation", 10.75)
    assert m.on_twist("navigation", 11.25)


def test_a_topic_never_heard_from_counts_from_time_zero():
    """As in the real node (stamps start at 0): early on (now < timeout) a silent topic is not expired."""
    m = mux()
    assert not m.on_twist("navigation", 0.2), "teleop, never heard from, still counts as fresh at t = 0.2 s"
    assert m.on_twist("navigation", 0.6)


def test_a_timeout_of_zero_never_expires_even_without_any_message():
    m = mux(topics=[entry("low", "low", 0.5, 10), entry("sticky", "sticky", 0.0, 20)])
    assert not m.on_twist("low", 100.0), "a timeout-0 topic of higher priority blocks for ever"
    assert m.selected(1e6) == "sticky"


def test_lock_true_blocks_lower_priorities_and_false_releases_them():
    m = mux()
    m.on_lock("e_stop", True, 10.0)
    for name in ("navigation", "rfid_twist", "teleop"):
        assert not m.on_twist(name, 10.1), name
    assert m.selected(10.1) is None and m.lock_priority(10.1) == 255
    assert m.lock_priority(1e6) == 255, "a lock without timeout stays engaged until told otherwise"
    m.on_lock("e_stop", False, 20.0)
    assert m.lock_priority(20.0) == 0
    assert m.on_twist("navigation", 20.1)


def test_lock_masks_strictly_lower_priorities_only():
    """The real isMasked(): priority < lock priority. A topic of the lock's own priority passes."""
    m = mux(locks=[entry("pause", "pause", 0.0, 50)])
    m.on_lock("pause", True, 1.0)
    assert not m.on_twist("navigation", 1.0)
    assert m.on_twist("rfid_twist", 1.1), "priority 50 is not below the lock's 50"
    assert m.on_twist("teleop", 1.2)


def test_lock_with_timeout_engages_when_its_publisher_falls_silent():
    m = mux(locks=[entry("heartbeat", "alive", 0.5, 255)])
    assert m.lock_priority(0.4) == 0, "not expired yet: counts from time 0"
    assert m.lock_priority(0.6) == 255, "never heard from, expired: locked"
    m.on_lock("heartbeat", False, 1.0)
    assert m.lock_priority(1.5) == 0
    assert m.on_twist("navigation", 1.5)
    assert m.lock_priority(1.51) == 255, "silent for more than its timeout: locked"
    assert not m.on_twist("navigation", 1.6)
    m.on_lock("heartbeat", True, 2.0)
    assert m.lock_priority(2.2) == 255, "fresh and true: locked"


def test_the_highest_engaged_lock_sets_the_lock_priority():
    m = mux(locks=[entry("low", "low_lock", 0.0, 60), entry("high", "high_lock", 0.0, 200)])
    m.on_lock("low", True, 1.0)
    assert m.lock_priority(1.0) == 60
    assert m.on_twist("teleop", 1.0) and not m.on_twist("rfid_twist", 1.0)
    m.on_lock("high", True, 1.1)
    assert m.lock_priority(1.1) == 200 and not m.on_twist("teleop", 1.1)
    m.on_lock("high", False, 1.2)
    assert m.lock_priority(1.2) == 60


def test_equal_priorities_the_first_listed_wins():
    m = mux(topics=[entry("first", "a", 0.5, 10), entry("second", "b", 0.5, 10)], locks=[])
    assert m.on_twist("second", 10.0), "alone, the second is forwarded"
    assert m.on_twist("first", 10.1)
    assert not m.on_twist("second", 10.2), "while the first is fresh, the second is not"
    assert m.on_twist("second", 10.7)


def test_priority_zero_never_wins():
    m = mux(topics=[entry("zero", "z", 0.5, 0)], locks=[])
    assert not m.on_twist("zero", 1.0)
    assert m.selected(1.0) is None


def test_status_reports_masked_and_locked_like_the_real_diagnostics():
    m = mux()
    m.on_twist("navigation", 10.0)
    m.on_lock("e_stop", True, 10.0)
    priority, rows = m.status(10.1)
    assert priority == 255
    assert [(r.kind, r.input.name, r.state) for r in rows] == [
        ("velocity", "navigation", "masked"), ("velocity", "rfid_twist", "masked"),
        ("velocity", "teleop", "masked"), ("lock", "e_stop", "locked")]
    m.on_lock("e_stop", False, 10.2)
    _priority, rows = m.status(10.2)
    assert [r.state for r in rows] == ["unmasked", "masked", "masked", "free"]


def test_the_robot_config_file_is_valid_and_ordered_as_designed():
    path = os.path.join(os.path.dirname(__file__), "..", "..", "advanrobot_bringup", "config", "twist_mux.yaml")
    with open(path) as f:
        raw = yaml.safe_load(f)
    config = MuxConfig.from_params(raw["topics"], raw["locks"])
    prio = {t.topic: t.priority for t in config.topics}
    assert prio["/teleop/cmd_vel"] > prio["/rfid_nav/cmd_vel"] > prio["/nav/cmd_vel"] > 0
    (e_stop,) = config.locks
    assert e_stop.topic == "/emergency_stop" and e_stop.priority > max(prio.values())
    assert e_stop.timeout_s == 0.0, "no heartbeat on /emergency_stop: a timeout would lock for good"
    # each timeout is well above the source's period: move_base and the twist at 10 Hz, the pad at 5 Hz
    periods = {"/nav/cmd_vel": 0.1, "/rfid_nav/cmd_vel": 0.1, "/teleop/cmd_vel": 0.2}
    for t in config.topics:
        assert t.timeout_s >= 2 * periods[t.topic], t


@pytest.mark.parametrize("topics, locks, message", [
    (None, LOCKS, "'~topics' is not set"),
    (TOPICS, None, "'~locks' is not set"),
    ("nav", LOCKS, "'~topics' must be a list"),
    (["nav"], LOCKS, "'~topics[0]' must be a dict"),
    ([{"name": "n", "topic": "t", "priority": 1}], LOCKS, "'~topics[0]' lacks timeout"),
    ([{**TOPICS[0], "timout": 0.5}], LOCKS, "unknown members timout"),
    ([entry("n", "t", 1, 10)], LOCKS, "'~topics[0].timeout' must be a float"),
    ([entry("n", "t", -0.5, 10)], LOCKS, "'~topics[0].timeout' must be finite and >= 0"),
    ([entry("n", "t", float("nan"), 10)], LOCKS, "'~topics[0].timeout' must be finite"),
    ([entry("n", "t", 0.5, 10.0)], LOCKS, "'~topics[0].priority' must be an int"),
    ([entry("n", "t", 0.5, True)], LOCKS, "'~topics[0].priority' must be an int"),
    ([entry("n", "t", 0.5, 256)], LOCKS, "'~topics[0].priority' must be in [0, 255]"),
    ([entry("n", "t", 0.5, -1)], LOCKS, "'~topics[0].priority' must be in [0, 255]"),
    ([entry("", "t", 0.5, 1)], LOCKS, "'~topics[0].name' must be a non-empty string"),
    ([entry("n", "t", 0.5, 1), entry("n", "u", 0.5, 2)], LOCKS, "'~topics[1].name': 'n' is used twice"),
    ([entry("n", "", 0.5, 1)], LOCKS, "'~topics[0].topic' must be a ROS topic name"),
    ([entry("n", "bad name", 0.5, 1)], LOCKS, "'~topics[0].topic' must be a ROS topic name"),
    ([entry("n", 3, 0.5, 1)], LOCKS, "'~topics[0].topic' must be a ROS topic name"),
    (TOPICS, [entry("e", "/emergency_stop", 0, 255)], "'~locks[0].timeout' must be a float"),
])
def test_bad_parameters_are_refused_naming_the_entry(topics, locks, message):
    with pytest.raises(MuxConfigError) as err:
        MuxConfig.from_params(topics, locks)
    assert message in str(err.value)


def test_empty_lists_are_accepted_as_by_the_real_node():
    m = mux(topics=[], locks=[])
    assert m.selected(1.0) is None and m.lock_priority(1.0) == 0
