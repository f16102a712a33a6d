"""A private ROS master on a free loopback port, and processes that always get torn down.

Why: tests must never talk to a master the developer has running, must not collide with each
other, and must leave no rosmaster or node behind (CI runs on the same machine right after).
"""
import contextlib
import os
import signal
import socket
import subprocess
import tempfile
import time
import uuid
import xmlrpc.client

import psutil


def free_port():
    """A TCP port on 127.0.0.1 that is free at the time of the call."""
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class HarnessError(RuntimeError):
    """A master or node of the harness could not be started or stopped."""


class ManagedProcess:
    """A child process in its own process group, stopped with SIGINT, then SIGTERM, then SIGKILL."""

    def __init__(self, argv, env, log_path, name=None):
        self.argv = list(argv)
        self.name = name or os.path.basename(self.argv[0])
        self.log_path = log_path
        self._env = dict(env)
        self._proc = None
        self._log = None

    def start(self):
        self._log = open(self.log_path, "ab")  # noqa: SIM115 - closed in stop()
        self._proc = subprocess.Popen(self.argv, env=self._env, stdout=self._log, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL, start_new_session=True)
        return self

    @property
    def pid(self):
        return self._proc.pid if self._proc else None

    def running(self):
        return self._proc is not None and self._proc.poll() is None

    def returncode(self):
        return None if self._proc is None else self._proc.poll()

    def log_lines(self):
        """Every line the process wrote so far ([] when its log cannot be read)."""
        try:
            with open(self.log_path, errors="replace") as f:
                return f.readlines()
        except OSError:
            return []

    def log_tail(self, lines=30):
        return "".join(self.log_lines()[-lines:])

    def _descendants(self):
        try:
            return psutil.Process(self._proc.pid).children(recursive=True)
        except psutil.NoSuchProcess:
            return []

    def stop(self, grace_s=10.0):
        """Stop the whole process tree; returns the exit code.

        roslaunch puts each node in a process group of its own and, on SIGINT, waits for its nodes to
        exit: killing roslaunch early would orphan them. So the tree is noted first and anything of it
        still alive after the leader is gone is killed.
        """
        if self._proc is None:
            return None
        tree = self._descendants()
        for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if self._proc.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self._proc.pid, sig)
            try:
                self._proc.wait(wait_s)
            except subprocess.TimeoutExpired:
                continue
        # Children that outlived the leader (same group) get killed too.
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self._proc.pid, signal.SIGKILL)
        for child in tree:
            with contextlib.suppress(psutil.NoSuchProcess):
                child.kill()
        psutil.wait_procs(tree, timeout=3.0)
        if self._log:
            self._log.close()
            self._log = None
        return self._proc.poll()


class PrivateMaster:
    """A rosmaster on 127.0.0.1:<free port> with its own ROS_LOG_DIR and ROS_HOME."""

    def __init__(self, work_dir=None):
        self.work_dir = work_dir or tempfile.mkdtemp(prefix="advanrobot-ros-")
        self.port = None
        self._proc = None

    @property
    def uri(self):
        return f"http://localhost:{self.port}/"

    def env(self, base=None):
        """Environment for processes that must use this master (and stay on loopback)."""
        env = dict(os.environ if base is None else base)
        env.pop("ROS_IP", None)
        env.update({
            "ROS_MASTER_URI": self.uri,
            "ROS_HOSTNAME": "localhost",
            "ROS_LOG_DIR": os.path.join(self.work_dir, "log"),
            "ROS_HOME": os.path.join(self.work_dir, "home"),
            "PYTHONUNBUFFERED": "1",
        })
        return env

    def start(self, timeout_s=20.0):
        os.makedirs(os.path.join(self.work_dir, "log"), exist_ok=True)
        os.makedirs(os.path.join(self.work_dir, "home"), exist_ok=True)
        last_error = None
        for _attempt in range(3):
            self.port = free_port()
            self._proc = ManagedProcess(["rosmaster", "--core", "-p", str(self.port), "-w", "3"],
                                        self.env(), os.path.join(self.work_dir, "rosmaster.log"),
                                        name="rosmaster").start()
            deadline = time.monotonic() + timeout_s
            while time.monotonic() < deadline:
                if not self._proc.running():
                    last_error = f"rosmaster exited: {self._proc.log_tail()}"
                    break
                if self.alive():
                    # as roscore does: one run id for every roslaunch against this master (a second
                    # roslaunch otherwise declares its own and refuses to start)
                    xmlrpc.client.ServerProxy(self.uri).setParam("/harness", "/run_id", str(uuid.uuid1()))
                    return self
                time.sleep(0.1)
            else:
                last_error = f"rosmaster did not answer on {self.uri} within {timeout_s} s"
            self._proc.stop()
        raise HarnessError(last_error)

    def alive(self):
        try:
            code, _msg, _pid = xmlrpc.client.ServerProxy(self.uri).getPid("/harness")
            return code == 1
        except OSError:
            return False

    def stop(self):
        if self._proc is not None:
            self._proc.stop()
            self._proc = None

    def spawn(self, argv, name=None, env_extra=None):
        """Start a node (or roslaunch) against this master; the caller stops it."""
        env = self.env()
        env.update(env_extra or {})
        label = name or os.path.basename(argv[0])
        log = os.path.join(self.work_dir, f"{label}-{free_port()}.log")
        return ManagedProcess(argv, env, log, name=label).start()


def processes_using_master(uri):
    """PIDs of live processes whose environment names the given ROS_MASTER_URI (children included)."""
    found = []
    needle = f"ROS_MASTER_URI={uri}".encode()
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                environ = f.read()
            with open(f"/proc/{entry}/stat", "rb") as f:
                state = f.read().rsplit(b")", 1)[1].split()[0]
        except OSError:
            continue
        if state != b"Z" and needle in environ.split(b"\0"):
            found.append(int(entry))
    return found
