"""One bag per inventory task, for later location studies (thesis chapter 6): a `rosbag record` subprocess.

The recorder stays in the task manager's process group, so whoever stops the task manager's group also stops
the recorder; `stop()` sends SIGINT to the recorder alone, which makes rosbag close the bag properly
(<name>.bag.active becomes <name>.bag), and waits for that. A bag left `.active` by a killed task manager can be
repaired with `rosbag reindex`.
"""
import os
import signal
import subprocess
import time

TOPICS = ("/rfid/reads", "/tf", "/tf_static", "/amcl_pose")


class BagError(RuntimeError):
    """The recorder could not start."""


class BagRecorder:
    def __init__(self, command, topics=TOPICS, popen=subprocess.Popen, clock=time.monotonic, sleep=time.sleep):
        """command: argv of the recorder, e.g. ("rosrun", "rosbag", "record"); popen, clock and sleep injected for
        tests."""
        self._command = tuple(command)
        self._topics = tuple(topics)
        self._popen = popen
        self._clock = clock
        self._sleep = sleep
        self._proc = None
        self.path = ""
        self.node_name = ""

    def start(self, path):
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        self.node_name = "bag_" + _node_suffix(path)
        argv = [*self._command, "-O", path, *self._topics, "__name:=" + self.node_name]
        try:
            self._proc = self._popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        except OSError as err:
            raise BagError(f"cannot start {' '.join(argv)}: {err}; check ~bag_cmd") from err
        self.path = path
        return path

    def running(self):
        return self._proc is not None and self._proc.poll() is None

    def stop(self, timeout_s=10.0):
        """Stops recording; returns the path of the closed bag, or "" when none was written."""
        if self._proc is None:
            return ""
        if self._proc.poll() is None:
            self._proc.send_signal(signal.SIGINT)
            try:
                self._proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self._proc.terminate()
                try:
                    self._proc.wait(timeout_s)
                except subprocess.TimeoutExpired:
                    self._proc.kill()
                    self._proc.wait()
        self._proc = None
        # `rosbag record` (the Python wrapper) exits on SIGINT before its recorder child has closed the bag: wait
        # for the rename of <path>.active to <path>. `rosrun rosbag record` (the default) is the recorder itself.
        deadline = self._clock() + timeout_s
        while os.path.isfile(self.path + ".active") and self._clock() < deadline:
            self._sleep(0.05)
        if os.path.isfile(self.path):
            return self.path
        return self.path + ".active" if os.path.isfile(self.path + ".active") else ""


def _node_suffix(path):
    return "".join(c if c.isalnum() else "_" for c in os.path.splitext(os.path.basename(path))[0])
