"""The task state machine (thesis 4.3.4): one task at a time, inventories stopped by battery and e-stop."""
import math

import pytest

from task_manager.machine import CANCELLING, IDLE, RUNNING, TaskMachine


@pytest.fixture
def machine():
    return TaskMachine(low_battery_fraction=0.2)


def test_a_second_task_while_one_runs_is_refused(machine):
    assert machine.request("INVENTORY").accepted
    machine.started(7)
    refused = machine.request("INVENTORY")
    assert not refused.accepted
    assert "task 7 (INVENTORY) is running" in refused.reason and "cancel it first" in refused.reason
    assert not machine.request("TELEOP").accepted
    assert machine.state == RUNNING and machine.task_id == 7
    machine.finish()
    assert machine.state == IDLE and machine.request("TELEOP").accepted


def test_low_battery_cancels_an_inventory_with_the_reason(machine):
    machine.request("INVENTORY")
    machine.started(1)
    assert machine.on_battery(0.5) is None
    reason = machine.on_battery(0.15)
    assert reason == "low battery: 15% < 20%"
    assert machine.state == CANCELLING
    assert machine.outcome(succeeded=False) == ("CANCELLED", reason)
    assert machine.on_battery(0.1) is None  # already cancelling: asked once


def test_low_battery_does_not_cancel_teleop_but_refuses_inventories(machine):
    machine.request("TELEOP")
    assert machine.on_battery(0.1) is None and machine.state == RUNNING
    machine.finish()
    refused = machine.request("MANUAL_INVENTORY")
    assert not refused.accepted and "charge the robot" in refused.reason
    assert machine.request("DIAGNOSE").accepted


def test_emergency_stop_cancels_and_blocks_inventories(machine):
    machine.request("MANUAL_INVENTORY")
    assert machine.on_estop(True) == "emergency stop pressed"
    assert machine.outcome(succeeded=True) == ("CANCELLED", "emergency stop pressed")
    machine.finish()
    assert "release it" in machine.request("INVENTORY").reason
    machine.on_estop(False)
    assert machine.request("INVENTORY").accepted


def test_unknown_battery_reading_is_ignored(machine):
    assert machine.on_battery(math.nan) is None and machine.battery_fraction is None
    assert not machine.battery_low


def test_outcome_without_cancel(machine):
    machine.request("INVENTORY")
    assert machine.outcome(True) == ("SUCCEEDED", "")
    assert machine.outcome(False, "zone_2 failed") == ("FAILED", "zone_2 failed")


def test_unknown_type_and_bad_threshold():
    assert not TaskMachine(0.2).request("DANCE").accepted
    with pytest.raises(ValueError, match="low_battery_fraction"):
        TaskMachine(1.5)


def test_snapshot_for_the_status_topic(machine):
    machine.on_battery(0.8)
    machine.request("INVENTORY")
    machine.started(3)
    machine.on_progress(progress=1.7, items=12, message="DISPATCH zone_1")
    snap = machine.snapshot()
    assert snap["progress"] == 1.0 and snap["items"] == 12 and snap["task_id"] == 3 and snap["battery"] == 0.8
