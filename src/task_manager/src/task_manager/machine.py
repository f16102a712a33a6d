"""The task state machine (thesis section 4.3.4, Fig. 4.10), without ROS.

"Task manager works as a simple finite state machine ... it keeps the state of the robot to prevent the
interference of tasks. For instance, while the robot is inventorying, it is not possible to trigger a second
inventory ... if the battery is too low, an ongoing inventory mission is cancelled."

States: IDLE -> RUNNING -> (CANCELLING ->) IDLE. One task at a time: a request while a task runs is REFUSED.
Inventories (autonomous or manual) are refused and cancelled on low battery and on emergency stop.
"""
import dataclasses
import math

TASK_TYPES = ("RECOGNITION", "INVENTORY", "MANUAL_INVENTORY", "TELEOP", "HALT", "REBOOT", "DIAGNOSE")
INVENTORY_TYPES = frozenset({"INVENTORY", "MANUAL_INVENTORY"})
IDLE, RUNNING, CANCELLING = "IDLE", "RUNNING", "CANCELLING"


@dataclasses.dataclass(frozen=True)
class Decision:
    accepted: bool
    reason: str = ""


class TaskMachine:
    def __init__(self, low_battery_fraction):
        if not 0.0 <= low_battery_fraction < 1.0:
            raise ValueError(f"low_battery_fraction must be in [0, 1), got {low_battery_fraction}")
        self.low_battery_fraction = low_battery_fraction
        self.state = IDLE
        self.task_id = None
        self.task_type = None
        self.cancel_reason = ""
        self.battery_fraction = None    # latest /battery_state percentage, 0..1; None until known
        self.estop = False
        self.progress = 0.0
        self.items = 0
        self.message = ""

    @property
    def battery_low(self):
        return self.battery_fraction is not None and self.battery_fraction < self.low_battery_fraction

    def request(self, task_type):
        """Decides whether a new task may start; accepting it moves the machine to RUNNING."""
        if task_type not in TASK_TYPES:
            return Decision(False, f"unknown task type {task_type!r}; expected one of {TASK_TYPES}")
        if self.state != IDLE:
            return Decision(False, f"task {self.task_id} ({self.task_type}) is {self.state.lower()}; "
                                   "wait for it to end or cancel it first")
        if task_type in INVENTORY_TYPES:
            if self.estop:
                return Decision(False, "the emergency stop is pressed; release it before starting an inventory")
            if self.battery_low:
                return Decision(False, f"battery at {self.battery_fraction:.0%}, below "
                                       f"{self.low_battery_fraction:.0%}; charge the robot first")
        self.state, self.task_type, self.cancel_reason = RUNNING, task_type, ""
        self.task_id, self.progress, self.items, self.message = None, 0.0, 0, "starting"
        return Decision(True)

    def started(self, task_id):
        self.task_id = task_id

    def cancel(self, reason):
        """Asks the running task to stop; returns True when there was one to stop."""
        if self.state != RUNNING:
            return False
        self.state, self.cancel_reason = CANCELLING, reason
        return True

    def on_battery(self, fraction):
        """A /battery_state percentage (0..1, NaN unknown); returns the cancel reason when it stops the task."""
        if fraction is None or not math.isfinite(fraction):
            return None
        self.battery_fraction = fraction
        if self.battery_low and self.task_type in INVENTORY_TYPES and self.cancel(
                f"low battery: {fraction:.0%} < {self.low_battery_fraction:.0%}"):
            return self.cancel_reason
        return None

    def on_estop(self, pressed):
        self.estop = bool(pressed)
        if self.estop and self.task_type in INVENTORY_TYPES and self.cancel("emergency stop pressed"):
            return self.cancel_reason
        return None

    def on_progress(self, progress=None, items=None, message=None):
        if progress is not None:
            self.progress = min(max(progress, 0.0), 1.0)
        if items is not None:
            self.items = items
        if message is not None:
            self.message = message

    def finish(self):
        """The task ended (whatever its outcome); back to IDLE."""
        self.state, self.task_id, self.task_type = IDLE, None, None

    def outcome(self, succeeded, failed_reason=""):
        """Outcome name for the history: CANCELLED (with the cancel reason) wins over the runner's own view."""
        if self.cancel_reason:
            return "CANCELLED", self.cancel_reason
        return ("SUCCEEDED", "") if succeeded else ("FAILED", failed_reason)

    def snapshot(self):
        return {"state": self.state, "task_id": self.task_id, "task_type": self.task_type,
                "progress": round(self.progress, 3), "items": self.items, "message": self.message,
                "cancel_reason": self.cancel_reason,
                "battery": None if self.battery_fraction is None else round(self.battery_fraction, 3),
                "battery_low": self.battery_low, "emergency_stop": self.estop}
