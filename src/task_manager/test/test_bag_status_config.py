import datetime
import json
import signal
import subprocess

import pytest

from task_manager.bag import BagRecorder
from task_manager.config import ConfigError, TaskManagerConfig
from task_manager.scheduler import parse_entry
from task_manager.status import diagnostics_summary, status_json


class FakeProc:
    def __init__(self, argv, path_to_write, **_kw):
        self.argv, self.signals, self._rc, self._path = argv, [], None, path_to_write

    def poll(self):
        return self._rc

    def send_signal(self, sig):
        self.signals.append(sig)
        with open(self._path, "w") as f:   # rosbag renames .bag.active to .bag when closed by SIGINT
            f.write("bag")
        self._rc = 0

    def wait(self, _timeout=None):
        return self._rc


def test_bag_recorder_records_the_four_topics_and_stops_with_sigint(tmp_path):
    path = str(tmp_path / "bags" / "task_00003_inventory.bag")
    procs = []

    def popen(argv, **kw):
        procs.append(FakeProc(argv, path, **kw))
        return procs[-1]

    bag = BagRecorder(("rosbag", "record"), popen=popen)
    bag.start(path)
    assert procs[0].argv[:4] == ["rosbag", "record", "-O", path]
    assert procs[0].argv[4:8] == ["/rfid/reads", "/tf", "/tf_static", "/amcl_pose"]
    assert bag.running()
    assert bag.stop() == path
    assert procs[0].signals == [signal.SIGINT]


def test_stop_waits_for_a_wrapper_that_exits_before_the_bag_is_closed(tmp_path):
    path = str(tmp_path / "task.bag")
    clock = {"t": 0.0}

    class WrapperProc(FakeProc):
        def send_signal(self, sig):
            self.signals.append(sig)
            with open(path + ".active", "w") as f:
                f.write("bag")
            self._rc = 0   # the wrapper is gone; its child renames the file a little later

    def sleep(dt):
        clock["t"] += dt
        if clock["t"] >= 0.5:
            (tmp_path / "task.bag.active").rename(path)

    bag = BagRecorder(("rosbag", "record"), popen=lambda argv, **kw: WrapperProc(argv, path),
                      clock=lambda: clock["t"], sleep=sleep)
    bag.start(path)
    assert bag.stop(timeout_s=5.0) == path and clock["t"] >= 0.5


def test_bag_recorder_reports_a_missing_command(tmp_path):
    from task_manager.bag import BagError

    with pytest.raises(BagError, match="check ~bag_cmd"):
        BagRecorder(("/nonexistent/rosbag",), popen=subprocess.Popen).start(str(tmp_path / "x.bag"))


def test_status_sums_up_diagnostics_and_task():
    diags = diagnostics_summary({"reader_1": (0, "ok", 1.0), "battery": (1, "low", 1.0), "lidar": (2, "gone", 1.0)})
    assert diags["level"] == "ERROR" and diags["counts"] == {"OK": 1, "WARN": 1, "ERROR": 1, "STALE": 0}
    assert [p["name"] for p in diags["problems"]] == ["battery", "lidar"]
    entry = parse_entry({"weekday": 0, "time": "09:00", "zones": ["zone_1"]}, 0)
    data = json.loads(status_json(5.0, {"state": "IDLE"}, diags, (100.0, entry)))
    assert data["task"]["state"] == "IDLE" and data["next_schedule"]["zones"] == ["zone_1"]


def _params(**over):
    return lambda name, default: over.get(name, default)


def test_config_defaults_and_refusals(tmp_path):
    cfg = TaskManagerConfig.from_params(_params(), str(tmp_path))
    assert cfg.db_path == str(tmp_path / "advanrobot" / "tasks.sqlite")
    assert cfg.bag_cmd == ("rosrun", "rosbag", "record")
    assert not cfg.sim and not cfg.allow_power_commands and cfg.low_battery_fraction == 0.2
    with pytest.raises(ConfigError, match="~low_battery_fraction"):
        TaskManagerConfig.from_params(_params(low_battery_fraction=1.5), str(tmp_path))
    for bad in ("Mars/Olympus", "", "/etc/localtime", "../zoneinfo/UTC", 3):
        with pytest.raises(ConfigError, match="~timezone"):
            TaskManagerConfig.from_params(_params(timezone=bad), str(tmp_path))
    madrid = TaskManagerConfig.from_params(_params(timezone="Europe/Madrid"), str(tmp_path)).timezone
    assert madrid.utcoffset(datetime.datetime(2026, 7, 1, 12)) == datetime.timedelta(hours=2)  # summer time
    with pytest.raises(ConfigError, match=r"~schedule\[0\]: time"):
        TaskManagerConfig.from_params(_params(schedule=[{"weekday": 0, "time": "9", "zones": ["a"]}]), str(tmp_path))
    with pytest.raises(ConfigError, match="~sim must be true or false"):
        TaskManagerConfig.from_params(_params(sim="yes"), str(tmp_path))
