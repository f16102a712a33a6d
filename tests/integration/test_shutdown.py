"""Every ROS node the product ships stops cleanly on SIGINT: exit status 0, within 2 s, no traceback.

roslaunch stops a node on Ctrl-C by sending SIGINT to the node's process; a node still running 15 s later gets
SIGTERM, then SIGKILL ("required SIGKILL. May still be running."). So each node of `NODES` is started with what it
needs to come up, waited for until the master lists what it serves, sent SIGINT (the process itself, as roslaunch
does), and must exit 0 within `EXIT_BOUND_S` printing no "Traceback" and no "Error" after the signal. Nodes on sim
time are also stopped after their /clock stopped, which is what they meet when roslaunch stops the simulator first.

A node that does not exit in time is sent SIGABRT with PYTHONFAULTHANDLER set, so the failure shows every thread's
stack (where the node hung) in the log tail of the assertion message.

Executables of src/*/nodes/ that are not ROS nodes (command-line tools that never call rospy.init_node) are listed
in `NOT_NODES` with the reason; `test_every_executable_is_covered` fails for an executable in neither table.
"""
import contextlib
import dataclasses
import os
import pathlib
import re
import signal
import sys
import time

import pytest

from tests.harness.master import free_port
from tests.harness.plugin import wait_for

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXIT_BOUND_S = 2.0     # the requirement: exit within 2 s of SIGINT
UP_TIMEOUT_S = 90.0    # generous: rospy and numpy start slowly on a loaded CI box
DIAGNOSIS_S = 3.0      # after the bound, wait this much longer before taking the thread dump
BAD_LINE = re.compile(r"Traceback|Error|ERROR")


@dataclasses.dataclass(frozen=True)
class Node:
    """One entry of the table.

    exe: "<package>/<executable>" under src/<package>/nodes/.
    ready: names the master must list (a service, or a topic published or subscribed) once the node is up.
    args: command-line arguments; "{tmp}", "{port}", "{llrp_port}", "{site}", "{src}" are filled in.
    needs: what runs first: "use_sim_time" (the parameter only), "clock" (the parameter and the harness's /clock),
        "sim" (the parameter and advanrobot_sim.mock: /clock, tf odom→base, /odom, /scan, /sim/ground_truth),
        "map" (map_server stand-in on a small map), "llrp" (an emulated LLRP reader), "site" (a site folder).
    ready_log: a line the node prints once it is up, for a node the master cannot show as ready.
    subscribe: topics the test subscribes to (and waits for a message on) before the signal, so that the node's
        publishers really write to connections when the signal comes (rospy skips a publish with none).
    """

    exe: str
    ready: tuple = ()
    args: tuple = ()
    needs: tuple = ()
    ready_log: str = ""
    subscribe: tuple = ()

    @property
    def id(self):
        return self.exe.replace("/", ":")

    @property
    def on_sim_time(self):
        return "clock" in self.needs or "sim" in self.needs


LLRP_ARGS = ("_host:=127.0.0.1", "_port:={llrp_port}", "_reconnect_initial_s:=0.1", "_reconnect_max_s:=0.5",
             "_connect_timeout_s:=60.0")

# One line per node. A new node: Node("<package>/<executable>", ready=("<a service or topic it registers>",),
# args=(...), needs=(...)).
NODES = (
    Node("advanrobot_hri/hri_server", args=("_bind_address:=127.0.0.1", "_port:={port}", "_create_demo_users:=true",
                                            "_db_path:={tmp}/tasks.sqlite", "_settings_file:={tmp}/settings.yaml"),
         ready_log="hri_server: http://"),
    Node("advanrobot_sim/amcl", ready=("/global_localization", "/amcl_pose"), needs=("sim",)),
    Node("advanrobot_sim/map_saver", ready=("/map",), args=("-f", "{tmp}/saved", "--timeout", "60"),
         needs=("use_sim_time",)),  # waits for a /map that never comes: interrupted in its wait
    Node("advanrobot_sim/map_server", ready=("/static_map", "/map"), args=("{src}/advanrobot_sim/maps/demo_store/"
                                                                          "map.yaml",), needs=("clock",)),
    Node("advanrobot_sim/map_truth", ready=("/sim/ground_truth_map", "/initialpose"), args=("_world:=demo_store",),
         needs=("sim",)),
    Node("advanrobot_sim/move_base", ready=("/move_base/make_plan", "/move_base/result"), needs=("sim", "map")),
    Node("advanrobot_sim/simulator", ready=("/sim/inject_fault", "/clock"),
         args=("_world:=demo_store", "_rtf:=20", "_camera_rate:=0", "_laser_rate:=40"), needs=("use_sim_time",),
         subscribe=("/clock", "/odom", "/sim/ground_truth", "/scan", "/tf", "/rfid/reads")),
    Node("advanrobot_sim/slam_gmapping", ready=("/dynamic_map", "/map"), needs=("sim",)),
    Node("advanrobot_sim/twist_mux", ready=("/cmd_vel_out",), needs=("clock",),  # args: .format()ted, {{ is {
         args=("_topics:=[{{name: teleop, topic: /teleop/cmd_vel, timeout: 0.5, priority: 100}}]",
               "_locks:=[{{name: e_stop, topic: /emergency_stop, timeout: 0.0, priority: 255}}]")),
    Node("goal_dispatcher/fake_move_base", ready=("/move_base/result",), needs=("clock",)),
    Node("goal_dispatcher/goal_dispatcher", ready=("/goal_dispatcher/result",), needs=("clock",)),
    Node("goal_profiler/goal_profiler", ready=("/goal_profiler/recording",), needs=("clock",)),
    Node("mission_manager/mission_manager", ready=("/detect_zone", "/mission/result"), args=("_site_dir:={site}",),
         needs=("clock", "site")),
    Node("rfid_driven_nav/rfid_driven_nav", ready=("/rfid_driven_nav/activate",), args=("_store_dir:={tmp}/store",),
         needs=("clock",), ready_log="th_twist="),
    Node("rfid_reader/llrp_reader", ready=("/rfid/reads",), args=("__name:=reader_1", "__ns:=rfid", *LLRP_ARGS),
         needs=("llrp",), ready_log="inventorying"),
    Node("rfid_reader/readers_launcher", ready=("/rfid/reads",), args=("{tmp}/readers.yaml", "rfid"),
         needs=("llrp",), ready_log="inventorying"),  # a roslaunch parent: its reader node's output is on screen
    Node("task_manager/task_manager", ready=("/task_manager/result",),
         args=("_db_path:={tmp}/tasks.sqlite", "_bag_dir:={tmp}/bags", "_sim:=true"), needs=("clock",)),
)

NOT_NODES = {
    "advanrobot_hri/set_password": "command-line tool setting a password in the users file (first start); no rospy",
    "advanrobot_sim/world_to_map": "command-line tool writing map files (advanrobot_sim.map_io.main); no rospy",
    "mission_manager/tuning_report": "command-line report over a site's tuning records, without a master; no rospy",
    "rfid_location/rfid_location": "command-line tool (rfid_location.cli) over bags and CSV files; no rospy",
}


def test_every_executable_is_covered():
    found = {f"{p.parent.parent.name}/{p.name}" for p in ROOT.glob("src/*/nodes/*") if p.is_file()}
    listed = {n.exe for n in NODES}
    assert not listed & set(NOT_NODES), "an executable is both a node and not a node"
    assert found == listed | set(NOT_NODES), (f"not in the table: {sorted(found - listed - set(NOT_NODES))}; "
                                              f"listed but missing: {sorted((listed | set(NOT_NODES)) - found)}")


def _registered(names, pids=None):
    """True once the master lists every name as a topic published or subscribed, or a service, and (with `pids`)
    of a node whose process is one of `pids`: a node of an earlier test that died registered still counts not."""
    import xmlrpc.client

    import rosgraph

    master = rosgraph.Master("/shutdown_test")
    providers = {}
    for kind in master.getSystemState():
        for name, nodes in kind:
            providers.setdefault(name, set()).update(nodes)
    for name in names:
        if name not in providers:
            return False
        if pids is None:
            continue
        found = False
        for node in providers[name]:
            try:
                code, _msg, pid = xmlrpc.client.ServerProxy(master.lookupNode(node)).getPid("/shutdown_test")
            except (OSError, rosgraph.MasterError, xmlrpc.client.Error):
                continue
            found = found or (code == 1 and pid in pids)
        if not found:
            return False
    return True


def _pids(proc):
    """The process and its descendants (readers_launcher's nodes are its children)."""
    import psutil

    try:
        return {proc.pid} | {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
    except psutil.NoSuchProcess:
        return {proc.pid}


class Needs:
    """Starts what the node under test depends on; `stop_clock()` freezes its sim time (the clock source stops)."""

    def __init__(self, rospy, spawn, tmp_path):
        self.rospy, self.spawn, self.tmp = rospy, spawn, tmp_path
        self.values = {"tmp": str(tmp_path), "port": str(free_port()), "src": str(ROOT / "src")}
        self._clock = None
        self._sim = None
        self._emulator = None
        self._subscribers = []

    def start(self, needs):
        if needs:
            self.rospy.set_param("/use_sim_time", True)
        if "clock" in needs:
            from tests.harness.clock import ClockHelper

            self._clock = ClockHelper(rtf=10.0).start()
        if "sim" in needs:
            self._sim = self.spawn([sys.executable, "-m", "advanrobot_sim.mock", "_world:=rack_room", "_rtf:=5",
                                    "__name:=sim"], name="mock_sim")
            wait_for(lambda: _registered(["/sim/ground_truth", "/clock"]), UP_TIMEOUT_S,
                     what=lambda: f"the fake simulator\n{self._sim.log_tail()}")
        if "map" in needs:
            from advanrobot_sim.map_io import map_from_world, save_map
            from advanrobot_sim.mock import rack_room_world

            path = save_map(map_from_world(rack_room_world()), str(self.tmp / "rack_room"))
            server = self.spawn([sys.executable, str(ROOT / "src/advanrobot_sim/nodes/map_server"), path],
                                name="map_server")
            wait_for(lambda: _registered(["/static_map"]), UP_TIMEOUT_S, what=lambda: server.log_tail())
        if "llrp" in needs:
            import yaml

            from rfid_reader.mock import LlrpEmulator

            self._emulator = LlrpEmulator(["3034F4A2C000000000000001"], antenna_count=4)
            self.values["llrp_port"] = str(self._emulator.start())
            (self.tmp / "readers.yaml").write_text(yaml.safe_dump({
                "defaults": {"host": "127.0.0.1", "reconnect_initial_s": 0.1, "connect_timeout_s": 60.0},
                "readers": [{"name": "reader_1", "port": int(self.values["llrp_port"]), "ports": [1, 2, 3, 4]}]}))
        if "site" in needs:
            from mission_manager.mock import write_site

            site = self.tmp / "site"
            site.mkdir()
            self.values["site"] = str(write_site(site))
        return self

    def stop_clock(self):
        """Stop the /clock source and wait until it is gone: sim time stands still for the node from then on."""
        if self._clock is not None:
            self._clock.stop()
        if self._sim is not None:
            self._sim.stop()
            wait_for(lambda: not _registered(["/clock"]) or not self._sim.running(), 10, what="the fake simulator gone")

    def listen(self, topics):
        """Subscribe to `topics` (any type); returns {topic: messages received so far} (a live dict)."""
        counts = dict.fromkeys(topics, 0)

        def count(topic):
            def on_message(_msg):
                counts[topic] += 1
            return on_message

        self._subscribers.extend(self.rospy.Subscriber(t, self.rospy.AnyMsg, count(t), queue_size=10) for t in topics)
        return counts

    def close(self):
        for sub in self._subscribers:
            sub.unregister()
        if self._clock is not None:
            self._clock.stop()
        if self._emulator is not None:
            self._emulator.stop()


@pytest.fixture
def needs(ros_client, spawn, tmp_path):
    made = Needs(ros_client, spawn, tmp_path)
    yield made
    made.close()


def _start(node, needs, spawn):
    needs.start(node.needs)
    pkg, exe = node.exe.split("/")
    argv = [sys.executable, str(ROOT / "src" / pkg / "nodes" / exe), *(a.format(**needs.values) for a in node.args)]
    received = needs.listen(node.subscribe)
    proc = spawn(argv, name=exe, env_extra={"PYTHONFAULTHANDLER": "1"})
    wait_for(lambda: not proc.running() or (_registered(node.ready, _pids(proc)) and all(received.values()) and
                                            (not node.ready_log or node.ready_log in "".join(proc.log_lines()))),
             UP_TIMEOUT_S, period_s=0.1, what=lambda: f"{node.exe} up (messages received: {received})\n"
                                                      f"{proc.log_tail()}")
    assert proc.running(), f"{node.exe} exited before it was up:\n{proc.log_tail()}"
    return proc


def _interrupt(node, proc):
    """SIGINT to the node's process; returns (exit code or None, seconds to exit, output after the signal)."""
    before = len(proc.log_lines())
    children = _pids(proc) - {proc.pid}
    sent = time.monotonic()
    os.kill(proc.pid, signal.SIGINT)
    deadline = sent + EXIT_BOUND_S + DIAGNOSIS_S
    while proc.running() and time.monotonic() < deadline:
        time.sleep(0.005)
    took = time.monotonic() - sent
    code = proc.returncode()
    if code is None:  # hung: the faulthandler prints every thread's stack into the log (children's first)
        for pid in [*sorted(children), proc.pid]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGABRT)
        wait_for(lambda: not proc.running(), 10, what=f"{node.exe} to abort")
    return code, took, proc.log_lines()[before:]


def _check(node, proc, code, took, after):
    bad = [line.rstrip() for line in after if BAD_LINE.search(line)]
    message = (f"{node.exe}: exit status {code} {took:.3f} s after SIGINT (bound {EXIT_BOUND_S} s); "
               f"{len(bad)} bad line(s) after the signal: {bad[:5]}\noutput after the signal:\n{''.join(after[-40:])}")
    assert code == 0 and took <= EXIT_BOUND_S and not bad, message
    print(f"{node.exe}: exit 0 in {took:.3f} s")  # the measured time, on record with -s or -rA


@pytest.mark.parametrize("node", NODES, ids=lambda n: n.id)
def test_node_exits_cleanly_on_sigint(node, needs, spawn):
    proc = _start(node, needs, spawn)
    code, took, after = _interrupt(node, proc)
    _check(node, proc, code, took, after)


@pytest.mark.parametrize("node", [n for n in NODES if n.on_sim_time], ids=lambda n: n.id)
def test_node_exits_cleanly_on_sigint_with_its_clock_stopped(node, needs, spawn):
    proc = _start(node, needs, spawn)
    needs.stop_clock()
    assert proc.running(), f"{node.exe} exited when its /clock stopped:\n{proc.log_tail()}"
    code, took, after = _interrupt(node, proc)
    _check(node, proc, code, took, after)


# ---------------------------------------------------------------------------------------------- roslaunch
LAUNCH_BOUND_S = 10.0  # roslaunch sends SIGTERM to a node still running 15 s after its SIGINT: below that, none was
ESCALATION = re.compile(r"escalating to SIGTERM|required SIGKILL|Traceback")
LAUNCHES = (
    # (package, launch file, arguments, names the master lists once everything is up)
    ("advanrobot_sim", "sim.launch", ("nav:=amcl", "world:=demo_store", "rtf:=10", "camera_rate:=0", "laser_rate:=10",
                                      "output:=screen"),
     ("/sim/inject_fault", "/global_localization", "/static_map", "/move_base/result")),
    ("advanrobot_bringup", "managers.launch", ("sim:=true", "site_dir:={site}", "db_path:={tmp}/tasks.sqlite",
                                               "bag_dir:={tmp}/bags"),
     ("/detect_zone", "/mission/result", "/task_manager/result")),
)


@pytest.mark.parametrize("launch", LAUNCHES, ids=lambda launch: f"{launch[0]}:{launch[1]}")
def test_roslaunch_stops_on_sigint_without_escalation(launch, needs, spawn):
    pkg, name, args, ready = launch
    needs.start(("site",))
    proc = spawn(["roslaunch", pkg, name, *(a.format(**needs.values) for a in args)], name=name)
    wait_for(lambda: not proc.running() or _registered(ready, _pids(proc)), UP_TIMEOUT_S, period_s=0.2,
             what=lambda: f"{name} up\n{proc.log_tail(60)}")
    assert proc.running(), f"{name} exited before it was up:\n{proc.log_tail(60)}"
    before = len(proc.log_lines())
    sent = time.monotonic()
    os.kill(proc.pid, signal.SIGINT)
    wait_for(lambda: not proc.running(), LAUNCH_BOUND_S + 20.0, period_s=0.01, what=f"roslaunch {name} to exit")
    took = time.monotonic() - sent
    after = proc.log_lines()[before:]
    bad = [line.rstrip() for line in after if ESCALATION.search(line)]
    assert proc.returncode() == 0 and took <= LAUNCH_BOUND_S and not bad, (
        f"roslaunch {pkg} {name}: exit status {proc.returncode()} {took:.3f} s after SIGINT (bound {LAUNCH_BOUND_S} s);"
        f" {bad[:5]}\noutput after the signal:\n{''.join(after[-60:])}")
    print(f"roslaunch {pkg} {name}: exit 0 in {took:.3f} s")


# The previous simulator (rospy's handler) hung in 3 of 20 stops of a stress run with these subscriptions, and in
# none of 6 rounds of this test once: a few more stops at varying points of the step, not a proof.
SIMULATOR_ROUNDS = 4


@pytest.mark.parametrize("round_", range(SIMULATOR_ROUNDS))
def test_simulator_stops_on_sigint_while_publishing(round_, needs, spawn):
    """The simulator's main thread publishes to connections when the signal comes, at a varying point of its step
    (rospy's own handler, running the shutdown on that thread, deadlocked on a connection's lock: SIGKILL)."""
    node = next(n for n in NODES if n.exe == "advanrobot_sim/simulator")
    proc = _start(node, needs, spawn)
    code, took, after = _interrupt(node, proc)
    _check(node, proc, code, took, after)
