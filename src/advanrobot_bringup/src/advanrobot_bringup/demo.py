"""`make demo`: a whole simulated store inventory and location study, with its report.

What a newcomer sees: a private ROS master and the simulator come up on a world with zones; a scripted
operator drives the recognition of every zone (the task manager runs one RECOGNITION task per zone,
exactly as the web interface would); the robot is put back at the first zone and an INVENTORY task over
the selected zones runs autonomously (RFID-driven navigation control, configuration C of Table 5.3);
the inventory is assessed against the world's ground truth (inventory_assessment) and the items are
located from the task's bag (rfid_location, recursive Bayesian estimation trained on reference tags).
Progress is printed as it goes, a summary at the end, and an HTML report is written under out/demo/.

Everything runs against a private master on a free loopback port and is torn down at the end, also on
failure; a failing stage stops the demo with a message naming it and a non-zero exit.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

from advanrobot_bringup import navstack, navtrace

ROOT = Path(__file__).resolve().parents[4]
RECOGNITION, INVENTORY = 0, 1


class DemoError(RuntimeError):
    """A stage of the demo failed; the message says which and why."""


def say(text):
    print(f"[demo {time.strftime('%H:%M:%S')}] {text}", flush=True)


# ----------------------------------------------------------------------------------------------- setup
def parse_args(argv):
    p = argparse.ArgumentParser(prog="make demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--world", default="demo_store", help="simulated world with zones (default demo_store)")
    p.add_argument("--zones", default="", help="comma-separated zones to inventory (default: all)")
    p.add_argument("--rtf", type=float, default=10.0, help="real-time factor of the simulation")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default=str(ROOT / "out" / "demo"), help="output folder (report, database, bags)")
    p.add_argument("--hri", action="store_true", help="run the web interface during the inventory and keep the "
                                                      "stack up at the end until Ctrl-C (prints address, logins)")
    p.add_argument("--hri-port", type=int, default=8080, help="port of the web interface on 127.0.0.1")
    p.add_argument("--bench-json", default="",
                   help="also write the summary here (`make bench-demo`: out/bench/demo.json, for docs/benchmarks.md);"
                        " by default nothing outside --out is written, so a clone stays clean after `make demo`")
    p.add_argument("--timeout", type=float, default=540.0, help="wall-clock budget of the whole run [s]")
    p.add_argument("--nav", choices=navstack.NAV_CHOICES, default="standins",
                   help="navigation nodes: the simulator's stand-ins (default), or the real gmapping, amcl, "
                        "map_server and move_base where they are installed (`make demo NAV=real`)")
    args = p.parse_args(argv)
    if args.rtf <= 0:
        p.error("--rtf must be positive")
    return args


class Stack:
    """The processes of the demo (roslaunch files) against one private master; always torn down."""

    def __init__(self, out):
        from tests.harness.master import PrivateMaster

        self.out = out
        self.master = PrivateMaster(str(out / "ros"))
        self.procs = {}
        self.closed = False

    def start(self):
        import xmlrpc.client

        self.master.start()
        os.environ.update(self.master.env())
        os.environ.pop("ROS_IP", None)
        # before any node starts (this process's included): everything runs on the simulator's /clock
        xmlrpc.client.ServerProxy(self.master.uri).setParam("/demo", "/use_sim_time", True)

    def launch(self, name, *argv):
        proc = self.master.spawn(["roslaunch", *argv], name=name)
        self.procs[name] = proc
        return proc

    def check(self):
        for name, proc in self.procs.items():
            if not proc.running():
                raise DemoError(f"{name} exited (code {proc.returncode()}); its log:\n{proc.log_tail(25)}")

    def stop(self, name):
        proc = self.procs.pop(name, None)
        if proc:
            proc.stop()

    def close(self):
        from tests.harness.master import processes_using_master

        if self.closed:
            return []
        self.closed = True
        for name in list(self.procs)[::-1]:
            self.stop(name)
        self.master.stop()
        time.sleep(0.3)
        left = processes_using_master(self.master.uri)
        for pid in left:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, 9)
        return left


# ------------------------------------------------------------------------------------------- operator
class Operator:
    """The scripted person with the control pad: drives /teleop/cmd_vel (the twist_mux's teleop input) along
    routes, watching the robot in the shop. A person sees the world, not the robot's map: the pose is the simulator's
    ground truth (/sim/ground_truth, world frame), so the routes (planned on the World) hold whatever frame the
    mapping or localization puts its map in (gmapping's starts where the odometry started)."""

    def __init__(self, rospy, world):
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry

        self.rospy, self.world, self.Twist = rospy, world, Twist
        self._seen = None
        self._sub = rospy.Subscriber("/sim/ground_truth", Odometry, self._on_truth, queue_size=1)
        self.pub = rospy.Publisher("/teleop/cmd_vel", Twist, queue_size=1)

    def _on_truth(self, msg):
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        self._seen = (p.x, p.y, yaw)

    def pose(self):
        """The robot's pose in the world (x, y, yaw), or None before the simulator's first ground truth."""
        return self._seen

    def pose_when_ready(self, timeout_s=30.0):
        deadline = time.monotonic() + timeout_s
        while self._seen is None:
            if time.monotonic() > deadline:
                raise DemoError(f"no robot pose (/sim/ground_truth) within {timeout_s} s")
            time.sleep(0.05)
        return self._seen

    def drive(self, route, sim_clock, step_timeout_s=240.0, stall_s=20.0):
        from advanrobot_sim.operator import steer

        for step in route:
            started = sim_clock()
            progress = (started, None)  # (sim time, pose) of the last real movement
            while True:
                now = sim_clock()
                if now - started > step_timeout_s:
                    self.pub.publish(self.Twist())
                    raise DemoError(f"the scripted operator could not reach {step} within {step_timeout_s} s")
                if progress[1] is not None and now - progress[0] > stall_s:
                    self.pub.publish(self.Twist())
                    raise DemoError(f"the robot has not moved for {stall_s:.0f} s at {progress[1]} on the way to "
                                    f"{step} (a collision? see the simulator's log under out/demo/ros)")
                pose = self.pose()
                if pose is None:
                    time.sleep(0.02)
                    continue
                if progress[1] is None or math.dist(pose[:2], progress[1][:2]) > 0.01 or \
                        abs(pose[2] - progress[1][2]) > 0.02:
                    progress = (now, tuple(round(v, 2) for v in pose))
                linear, angular, done = steer(pose, step)
                cmd = self.Twist()
                cmd.linear.x, cmd.angular.z = linear, angular
                self.pub.publish(cmd)
                if done:
                    break
                time.sleep(0.01)
        for _ in range(3):
            self.pub.publish(self.Twist())
            time.sleep(0.02)


# ---------------------------------------------------------------------------------------------- stages
def _task_client(rospy, stack, timeout_s=180):
    """The task manager's action client, waited for on wall time (sim time runs rtf times faster)."""
    from advanrobot_msgs.msg import TaskAction

    return _action_client(rospy, stack, "task_manager", TaskAction, "the task manager", timeout_s)


def _action_client(rospy, stack, name, action_type, owner, timeout_s=180):
    """An action client whose server is up, waited for on wall time; a stage that died fails the demo at once."""
    import actionlib

    client = actionlib.SimpleActionClient(name, action_type)
    deadline = time.monotonic() + timeout_s
    while not client.wait_for_server(rospy.Duration(0.5)):
        stack.check()
        if time.monotonic() > deadline:
            raise DemoError(f"{owner}'s action server '{name}' did not come up within {timeout_s} s")
    return client


def _wait_mission_manager(rospy, stack, action_name):
    """The task manager hands tasks to the mission manager: wait until its action server is up too, so that a
    slow start on a loaded machine is waited for here rather than failing the first task."""
    from advanrobot_msgs.msg import MissionAction, RecognitionAction

    kind = {"recognition": RecognitionAction, "mission": MissionAction}[action_name]
    _action_client(rospy, stack, action_name, kind, "the mission manager")


def _sim_clock(rospy):
    return lambda: rospy.get_time()


def recognition(rospy, stack, world, site, zones, op, args, recorder=None):
    from advanrobot_msgs.msg import RecognitionActionFeedback, TaskGoal
    from advanrobot_sim.operator import zone_route

    stack.launch("recognition", "advanrobot_bringup", "recognition.launch", f"sim:={navstack.launch_sim_arg(args.nav)}",
                 f"site_dir:={site}", f"db_path:={args.out_dir / 'tasks.sqlite'}", f"bag_dir:={args.out_dir / 'bags'}")
    client = _task_client(rospy, stack)
    _wait_mission_manager(rospy, stack, "recognition")
    rospy.wait_for_service("/goal_profiler/recording", timeout=180)
    if recorder is not None:   # the robot still stands where the mapping started
        recorder.measure_origin(stack)
    clock = _sim_clock(rospy)
    for i, zone in enumerate(zones):
        say(f"recognition of {zone}: the operator drives it (task RECOGNITION)")
        stages = []
        sub = rospy.Subscriber("/recognition/feedback", RecognitionActionFeedback,
                               lambda m, seen=stages: seen.append(m.feedback.stage), queue_size=10)
        client.send_goal(TaskGoal(type=RECOGNITION, start_zone=zone, zones=[zone], requested_by="demo operator"))
        # the operator drives once the page says the zone is being mapped: the zone's start pose is recorded by then
        _wait_state(client, rospy, "the recognition mapping", lambda _c, seen=stages: "MAPPING" in seen, 60)
        sub.unregister()
        op.drive(zone_route(world, zone), clock)
        last = i == len(zones) - 1
        if last:  # no next zone's code to close the last zone: the operator finishes it
            time.sleep(1.0)
            client.cancel_goal()
        _wait_result(client, rospy, stack, 300, f"the end of the recognition of {zone}")
        result = client.get_result()
        if result is None or result.outcome != "SUCCEEDED":
            raise DemoError(f"the recognition of {zone} failed: {getattr(result, 'message', 'no result')}")
        say(f"  {result.message}")
        stack.check()
    # back to the first zone's start while the mapping still localises the robot
    from advanrobot_sim.operator import route_between

    say(f"the operator puts the robot back at the start of {zones[0]}")
    op.drive(route_between(world, op.pose_when_ready(), world.zone(zones[0]).start.as_list()), clock)
    stack.stop("recognition")


def _wait_result(client, rospy, stack, timeout_s, what):
    """Wait for an action's result on wall time, watching that the stack stays up."""
    deadline = time.monotonic() + timeout_s
    while not client.wait_for_result(rospy.Duration(0.5)):
        stack.check()
        if time.monotonic() > deadline:
            raise DemoError(f"timed out after {timeout_s} s waiting for {what}")


def _wait_state(client, rospy, what, predicate, timeout_s):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate(client):
            return
        time.sleep(0.05)
    raise DemoError(f"timed out waiting for {what}")


def inventory(rospy, stack, site, start_zone, zones, args, recorder=None):
    import actionlib

    from advanrobot_msgs.msg import TaskGoal

    if recorder is not None:
        recorder.recording = True
    # the demo's logins are written whichever navigation nodes run (hri_demo_users), as in every simulated run
    stack.launch("inventory", "advanrobot_bringup", "inventory.launch", f"sim:={navstack.launch_sim_arg(args.nav)}",
                 "hri_demo_users:=true", f"site_dir:={site}",
                 f"map_file:={site / 'zones' / start_zone / 'map.yaml'}", f"db_path:={args.out_dir / 'tasks.sqlite'}",
                 f"bag_dir:={args.out_dir / 'bags'}", f"store_dir:={args.out_dir / 'live_inventory'}",
                 f"hri:={'true' if args.hri else 'false'}", f"hri_port:={args.hri_port}")
    client = _task_client(rospy, stack)
    _wait_mission_manager(rospy, stack, "mission")
    if args.hri:
        say(f"web interface: {hri_address(args)} ({HRI_LOGINS}); the inventory below can be followed there")
    for service in ("/change_map", "/rfid_driven_nav/activate", "/rfid_driven_nav/reset"):
        rospy.wait_for_service(service, timeout=180)
    say(f"inventory of {', '.join(zones)} from {start_zone} (task INVENTORY, RFID-driven navigation C)")
    last = {"stage": "", "at": 0.0}

    def on_feedback(fb):
        # a line per stage change, and at most one every 5 s in between
        now = time.monotonic()
        if fb.message != last["stage"] or now - last["at"] > 5.0:
            last.update(stage=fb.message, at=now)
            say(f"  {fb.message}: {fb.items} items so far ({100 * fb.progress:.0f} % of the mission)")

    started = time.monotonic()
    client.send_goal(TaskGoal(type=INVENTORY, start_zone=start_zone, zones=list(zones), requested_by="demo"),
                     feedback_cb=on_feedback)
    while not client.wait_for_result(rospy.Duration(2.0)):
        stack.check()
        if time.monotonic() - started > args.timeout:
            client.cancel_goal()
            raise DemoError("the inventory mission did not finish within the demo's time budget")
    result = client.get_result()
    if recorder is not None:   # the mission's result reaches the task manager first, and this node just after
        recorder.wait_mission(5.0)
    if client.get_state() != actionlib.GoalStatus.SUCCEEDED or result.outcome != "SUCCEEDED":
        raise DemoError(f"the inventory task ended {getattr(result, 'outcome', '?')}: "
                        f"{getattr(result, 'message', '')}")
    say(f"  inventory done: {result.items} items in {result.duration:.0f} s (sim), {result.distance:.1f} m")
    if not args.hri:
        stack.stop("inventory")
        return result
    # HRI=1 keeps the interface (part of the inventory stage) up: the task manager closes the task's bag itself
    deadline = time.monotonic() + 60.0
    while result.bag_file and not Path(result.bag_file).is_file():
        stack.check()
        if time.monotonic() > deadline:
            raise DemoError(f"the task's bag {result.bag_file} was not closed within 60 s")
        time.sleep(0.2)
    return result


# ------------------------------------------------------------------------------------------ analysis
def ground_truth_files(world, out_dir, reference_share, seed, map_in_world=None):
    """Ground truth of the world: a zone CSV for the assessment, a location CSV with reference tags marked.

    The demo worlds have no reference tags of their own, so a seeded share of the items is marked as
    references (their positions known, as the thesis' 24 reference books) to train the detection model.
    The location CSV is in the frame of the robot's map (`map_in_world`: that frame's pose in the world, x, y [m],
    yaw [rad]), where the bag's antenna poses are: on a site the reference tags are surveyed in the map the robot
    localises in, and gmapping's map frame is the robot's start pose, not the world's origin. None: the world frame.
    """
    import numpy as np

    to_map = navtrace.inverse(map_in_world) if map_in_world is not None else (0.0, 0.0, 0.0)

    rng = np.random.default_rng(seed)
    refs = {i.epc for i in world.items if i.reference}
    if not refs:
        chosen = rng.random(len(world.items)) < reference_share
        refs = {i.epc for i, c in zip(world.items, chosen) if c}
    zone_csv = out_dir / "ground_truth_zones.csv"
    loc_csv = out_dir / "ground_truth_location.csv"
    with open(zone_csv, "w") as f:
        f.write("epc,zone,x,y,z\n")
        for i in world.items:
            f.write(f"{i.epc},{i.zone},{i.x:.4f},{i.y:.4f},{i.z:.4f}\n")
    with open(loc_csv, "w") as f:
        f.write("epc,x,y,z,block,reference\n")
        for i in world.items:
            x, y, _ = navtrace.compose(to_map, (i.x, i.y, 0.0))
            f.write(f"{i.epc},{x:.4f},{y:.4f},{i.z:.4f},{i.block},{int(i.epc in refs)}\n")
    return zone_csv, loc_csv, refs


def assess(db_path, task_id, zone_csv, zones):
    """Accuracy of the mission's inventory per inventoried zone against the world's items: the zone's own items
    (read while in the zone, of the zone's products in site.yaml) over its true items, by
    inventory_assessment.zone_result, the rule of the mission's result, the interface and inventory-assessment.
    The robot reads neighbouring zones too (§5.1.1): those items are the other zones' items seen from here."""
    from inventory_assessment.assessment import task_ground_truth_accuracy
    from inventory_assessment.issues import InputError

    try:
        found = task_ground_truth_accuracy(str(db_path), task_id, str(zone_csv))
    except InputError as err:
        raise DemoError(f"cannot assess task {task_id}: {err}") from None
    missing = [z for z in zones if z not in found]
    if missing:
        raise DemoError(f"task {task_id} recorded no result for zones {missing} in {db_path}")
    return {zone: found[zone] for zone in zones}


def _pct(a):
    """A zone's accuracy in percent, or what stands for it when the zone has no filter in site.yaml (zone_result:
    then its own items are unknown, and a 0 would read as a wrong stock)."""
    return "no filter" if a.accuracy is None else f"{100 * a.accuracy:.2f}"


def locate(bag, loc_csv, out_dir, max_tags=300):
    """Train the detection model on the reference tags of the bag and locate the others (rfid_location CLI)."""
    model = out_dir / "location" / "model.npz"
    model.parent.mkdir(parents=True, exist_ok=True)  # the CLI writes into existing folders only
    base = [sys.executable, "-m", "rfid_location.cli"]
    for argv in (["train", str(bag), "--ground-truth", str(loc_csv), "--model", str(model), "--quiet"],
                 ["locate", str(bag), "--ground-truth", str(loc_csv), "--model", str(model), "--out-dir",
                  str(out_dir / "location"), "--max-tags", str(max_tags), "--quiet"]):
        run = subprocess.run([*base, *argv], capture_output=True, text=True, timeout=600)
        if run.returncode != 0:
            raise DemoError(f"rfid-location {argv[0]} failed:\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}")
    with open(out_dir / "location" / "estimates.json") as f:
        return json.load(f)


def inventory_rows(db_path, task_id):
    with sqlite3.connect(db_path) as db:
        db.row_factory = sqlite3.Row
        return [dict(r) for r in db.execute("SELECT * FROM inventories WHERE task_id = ? ORDER BY first_seen",
                                            (task_id,))]


def write_report(out_dir, world, result, accuracy, location, rows, durations):
    """An HTML page with the summary table and two plots (items over time, per-zone accuracy)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t0 = rows[0]["first_seen"] if rows else 0.0
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.plot([r["first_seen"] - t0 for r in rows], range(1, len(rows) + 1))
    ax.set_xlabel("time since the first identification [s]")
    ax.set_ylabel("items identified")
    ax.set_title("Inventory progress (cf. Fig. 5.4)")
    fig.tight_layout()
    fig.savefig(out_dir / "items_over_time.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3.2))
    names = list(accuracy)
    ax.bar(names, [100 * (accuracy[z].accuracy or 0) for z in names])
    ax.axhline(99, ls=":", c="k")
    ax.set_ylim(min(90, min(100 * (accuracy[z].accuracy or 0) for z in names) - 1), 100.5)
    ax.set_ylabel("accuracy vs ground truth [%]")
    ax.set_title("Accuracy per inventoried zone")
    fig.tight_layout()
    fig.savefig(out_dir / "accuracy_per_zone.png", dpi=110)
    plt.close(fig)
    em = location.get("error_mean", {}) if location else {}
    zone_rows = "".join(
        f"<tr><td>{z}</td><td>{a.ground_truth}</td><td>{a.identified}</td><td>{100 * (a.accuracy or 0):.2f}</td>"
        f"<td>{len(a.missed)}</td><td>{a.out_of_scope}</td></tr>" for z, a in accuracy.items())
    loc = (f"<p>Location of {location.get('tags', 0)} items not used for training (posterior mean): mean 3D error "
           f"{em.get('mean_m', float('nan')):.2f} m, 95th percentile {em.get('p95_m', float('nan')):.2f} m.</p>"
           if em.get("n") else "<p>Location: no estimate.</p>")
    html = f"""<!doctype html><html><head><meta charset="utf-8"><title>advanrobot demo: {world.name}</title>
<style>body{{font-family:sans-serif;max-width:52em;margin:2em auto}}
td,th{{padding:.2em .8em;border-bottom:1px solid #ccc}}</style>
</head><body><h1>advanrobot demo: {world.name}</h1>
<h2 id="summary">Summary</h2>
<p>Per zone, by the rule of every tool (inventory_assessment.zone_result): the zone's own items read while in the
zone, against its true items; other zones' items read from the zone through the racks are counted apart.</p>
<table><tr><th>zone</th><th>items (ground truth)</th><th>found</th><th>accuracy [%]</th><th>missed</th>
<th>other zones' items read here</th></tr>
{zone_rows}</table>
<p>Inventory task {result.task_id}: {result.items} items in {result.duration:.0f} s of simulated time,
{result.distance:.1f} m travelled; effective speed {durations['v_eff']:.3f} m/s (eq. 5.18).
Recognition took {durations['recognition_wall_s']:.0f} s and the whole demo {durations['total_wall_s']:.0f} s
of wall time.</p>
{loc}
<img src="items_over_time.png" alt="items over time"> <img src="accuracy_per_zone.png" alt="accuracy per zone">
<p>Files: tasks.sqlite (history and inventories), bags/ (the inventory bag), location/ (estimates.csv),
summary.json.</p></body></html>"""
    (out_dir / "report.html").write_text(html)
    return out_dir / "report.html"


# ------------------------------------------------------------------------------------------------ main
def write_site_before_maps(site_src, dest):
    """The site.yaml a person writes before any map (deployment checklist): the world's site without its poses. The
    recognition records each zone's start and end in the frame of the map it saves (gmapping's, which starts where
    the odometry did, not the world's), so nothing in the demo assumes the map frame is the world frame."""
    import yaml

    data = yaml.safe_load(Path(site_src).read_text())
    for zone in data["zones"]:
        for key in ("start", "end", "marker"):
            zone.pop(key, None)
    Path(dest).write_text(yaml.safe_dump(data, sort_keys=False))


def run(args):
    from advanrobot_sim.world import WorldError, load_world

    try:
        world = load_world(args.world)
    except WorldError as e:
        raise DemoError(str(e)) from e
    site_src = ROOT / "src" / "advanrobot_sim" / "sites" / world.name / "site.yaml"
    if not world.zones or not site_src.is_file():
        raise DemoError(f"world '{world.name}' has no zones/site file ({site_src}); the demo needs a site")
    zones = [z.name for z in world.zones]
    selected = [z for z in args.zones.split(",") if z] or zones
    unknown = sorted(set(selected) - set(zones))
    if unknown:
        raise DemoError(f"unknown zones {unknown}; the zones of {world.name} are {zones}")
    if args.nav == "real":   # before anything starts: say plainly what is missing
        try:
            navstack.check_real_nodes(_has_package, _has_executable)
        except navstack.NavChoiceError as e:
            raise DemoError(str(e)) from None
    out = args.out_dir
    if out.exists():
        shutil.rmtree(out)
    (out / "site").mkdir(parents=True)
    write_site_before_maps(site_src, out / "site" / "site.yaml")
    t_start = time.monotonic()
    stack = Stack(out)
    recorder = None
    try:
        say(f"private ROS master and the simulator on {world.name} ({len(world.items)} tagged items, "
            f"{len(zones)} zones), {args.rtf:g}x real time, navigation: "
            f"{'the real nodes' if args.nav == 'real' else 'the simulator stand-ins'}")
        stack.start()
        import rospy

        from advanrobot_common.subscriptions import SubscriptionRepair

        rospy.init_node("demo", disable_signals=True)
        SubscriptionRepair.for_node(rospy).start()
        recorder = NavRecorder(rospy)
        stack.launch("robot", "advanrobot_bringup", "robot.launch", "sim:=true", f"world:={world.name}",
                     f"rtf:={args.rtf}", f"seed:={args.seed}", "laser_rate:=10", "camera_rate:=2")
        deadline = time.monotonic() + 180
        while rospy.get_time() == 0.0:
            stack.check()
            if time.monotonic() > deadline:
                raise DemoError("the simulator published no /clock within 180 s")
            time.sleep(0.1)
        op = Operator(rospy, world)
        t_rec = time.monotonic()
        recognition(rospy, stack, world, out / "site", zones, op, args, recorder)
        recognition_wall_s = time.monotonic() - t_rec
        start_zone = world.zone(zones[0])
        result = inventory(rospy, stack, out / "site", start_zone.name, selected, args, recorder)
        stack.check()
        nav = recorder.save(out, args.nav)
        if not args.hri:
            _close(stack)
        summary = assess_and_report(args, world, out, result, selected, t_start, recognition_wall_s, nav)
        if args.hri:
            keep_up(stack, args)
        return summary
    finally:
        if recorder is not None and not (out / "nav.json").exists():
            recorder.save(out, args.nav)   # a failed run's zones and localisation are what to look at
        _close(stack)


def _has_package(pkg):
    import rospkg

    try:
        rospkg.RosPack().get_path(pkg)
        return True
    except rospkg.ResourceNotFound:
        return False


def _has_executable(pkg, exe):
    import roslib.packages

    return bool(roslib.packages.find_node(pkg, exe))


class NavRecorder:
    """What the comparison of the stand-ins with the real nodes needs (bench/nav/compare_nav.py), recorded the
    same way whichever nodes run: the map frame's pose in the world when the recognition starts, each amcl pose of
    the inventory with the ground truth at its stamp (nav_trace.csv), and the mission's per-zone result
    (nav.json: outcomes, waypoints reached / passed / skipped)."""

    def __init__(self, rospy):
        import tf2_ros
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav_msgs.msg import Odometry

        from advanrobot_msgs.msg import MissionActionResult

        self.rospy, self.tf2_ros = rospy, tf2_ros
        self.truth = navtrace.TruthBuffer()
        self.rows = []
        self.recording = False
        self.origin = None
        self.mission = None
        self._lock = threading.Lock()
        self.buffer = self.listener = None   # tf only while the origin is measured (/tf is the busiest topic)
        self._subs = [rospy.Subscriber("/sim/ground_truth", Odometry, self._on_truth, queue_size=50),
                      rospy.Subscriber("/amcl_pose", PoseWithCovarianceStamped, self._on_amcl, queue_size=20),
                      rospy.Subscriber("/mission/result", MissionActionResult, self._on_result, queue_size=2)]

    @staticmethod
    def _pose(p):
        return (p.position.x, p.position.y, navtrace.yaw_of(p.orientation.z, p.orientation.w,
                                                             p.orientation.x, p.orientation.y))

    def _on_truth(self, msg):
        with self._lock:
            self.truth.add(msg.header.stamp.to_sec(), self._pose(msg.pose.pose))

    def _on_amcl(self, msg):
        t = msg.header.stamp.to_sec()
        with self._lock:
            if not self.recording:
                return
            truth = self.truth.nearest(t, 0.1)
            if truth is None:
                return
            est = self._pose(msg.pose.pose)
            self.rows.append({"t": t, "amcl_x": est[0], "amcl_y": est[1], "amcl_yaw": est[2],
                              "truth_x": truth[0], "truth_y": truth[1], "truth_yaw": truth[2]})

    def _on_result(self, msg):
        r = msg.result
        with self._lock:
            self.mission = {
                "status": msg.status.status, "message": r.message, "items": r.items, "duration_s": r.duration,
                "distance_m": r.distance,
                "zones": [{"zone": z.zone, "selected": z.selected, "status": z.status, "items": z.items,
                           "items_raw": z.items_raw, "waypoints_total": z.waypoints_total,
                           "waypoints_reached": z.waypoints_reached, "waypoints_passed": z.waypoints_passed,
                           "waypoints_skipped": z.waypoints_skipped, "duration_s": z.duration,
                           "distance_m": z.distance, "message": z.message} for z in r.zones]}

    def measure_origin(self, stack, timeout_s=60.0):
        """The map frame's pose in the world: ground truth and tf map->base_footprint at the same stamp."""
        self.buffer = self.tf2_ros.Buffer()
        self.listener = self.tf2_ros.TransformListener(self.buffer)
        try:
            return self._measure_origin(stack, timeout_s)
        finally:
            self.listener.unregister()
            self.buffer = self.listener = None

    def _measure_origin(self, stack, timeout_s):
        deadline = time.monotonic() + timeout_s
        last = "no tf map -> base_footprint yet"
        while time.monotonic() < deadline:
            stack.check()
            try:
                t = self.buffer.lookup_transform("map", "base_footprint", self.rospy.Time(0))
            except (self.tf2_ros.LookupException, self.tf2_ros.ConnectivityException,
                    self.tf2_ros.ExtrapolationException) as e:
                last = str(e)
                time.sleep(0.1)
                continue
            tr, q = t.transform.translation, t.transform.rotation
            with self._lock:
                truth = self.truth.nearest(t.header.stamp.to_sec(), 0.1)
            if truth is not None:
                self.origin = navtrace.map_in_world(truth, (tr.x, tr.y, navtrace.yaw_of(q.z, q.w, q.x, q.y)))
                say("  the map frame's origin in the world: ({:.2f}, {:.2f}, {:.2f} rad)".format(*self.origin))
                return self.origin
            last = "no ground truth at the stamp of tf map -> base_footprint"
            time.sleep(0.1)
        say(f"warning: the map frame's origin could not be measured ({last}): no localisation error reported")
        return None

    def wait_mission(self, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                if self.mission is not None:
                    return True
            time.sleep(0.05)
        return False

    def save(self, out, nav):
        """Write nav_trace.csv and nav.json under out; returns nav.json's content."""
        with self._lock:
            rows, mission, origin = list(self.rows), self.mission, self.origin
        navtrace.write_trace(out / "nav_trace.csv", rows)
        stats = navtrace.error_stats(rows, origin) if origin is not None else {"n": 0}
        stats = {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in stats.items()}  # JSON: null
        nav_json = {"nav": nav, "map_in_world": origin, "localization_error": stats, "mission": mission}
        (out / "nav.json").write_text(json.dumps(nav_json, indent=1))
        return nav_json


HRI_LOGINS = "login operator / operator-demo, or admin / admin-demo for Administration"


def hri_address(args):
    return f"http://127.0.0.1:{args.hri_port}/"


def keep_up(stack, args):
    """HRI=1: the simulated robot stays up with its web interface until the user stops the demo."""
    print(f"\nHRI=1: the simulated robot and its web interface stay up at {hri_address(args)}\n"
          f"  {HRI_LOGINS}\n  Reports shows this inventory; Ctrl-C ends the demo and stops every process.")
    try:
        while True:
            stack.check()
            time.sleep(1.0)
    except KeyboardInterrupt:
        print("\nstopping the demo")


def _close(stack):
    left = stack.close()
    if left:
        say(f"warning: {len(left)} processes outlived the stack and were killed")


def assess_and_report(args, world, out, result, selected, t_start, recognition_wall_s, nav=None):
    """Accuracy against the world's ground truth, location from the bag, the report and the summary."""
    say("assessing the inventory against the world's ground truth")
    map_in_world = (nav or {}).get("map_in_world")
    if map_in_world is None:
        say("warning: the map frame's pose in the world is unknown: the items' positions are compared in the world "
            "frame")
    zone_csv, loc_csv, refs = ground_truth_files(world, out, 0.1, args.seed, map_in_world)
    rows = inventory_rows(out / "tasks.sqlite", result.task_id)
    if not rows:
        raise DemoError(f"the task database holds no inventory for task {result.task_id}")
    accuracy = assess(out / "tasks.sqlite", result.task_id, zone_csv, selected)
    for z, a in accuracy.items():
        say(f"  {z}: {a.identified}/{a.ground_truth} items, accuracy {_pct(a)} %")
    say(f"locating the items from the bag {Path(result.bag_file).name} ({len(refs)} reference tags for training)")
    location = locate(Path(result.bag_file), loc_csv, out)
    acc_total = sum(a.identified for a in accuracy.values()) / max(1, sum(a.ground_truth for a in accuracy.values()))
    # eq. 5.14-5.18: effective speed = aisle length x eta(Acc) / duration, with eta(Acc) = 2^Acc - 1
    from inventory_assessment import measures

    aisles_m = result.distance  # the travelled distance stands in for L_aisles (the demo has no layout file)
    v_eff = aisles_m * measures.eta(acc_total) / max(result.duration, 1e-9)
    durations = {"recognition_wall_s": recognition_wall_s, "total_wall_s": time.monotonic() - t_start,
                 "v_eff": v_eff}
    report = write_report(out, world, result, accuracy, location, rows, durations)
    summary = {"world": world.name, "zones": selected, "task_id": result.task_id, "items": result.items,
               "duration_sim_s": result.duration, "distance_m": result.distance, "effective_speed_mps": v_eff,
               "accuracy": {z: a.accuracy for z, a in accuracy.items()}, "accuracy_total": acc_total,
               # per zone (zone_result): its own items found of its true items, other zones' items read there
               "zone_items": {z: {"ground_truth": a.ground_truth, "identified": a.identified,
                                  "other_zones": a.out_of_scope} for z, a in accuracy.items()},
               "location": {k: location.get(k) for k in ("tags", "error_mean", "error_map")},
               "wall_s": durations["total_wall_s"], "nav": args.nav,
               "localization_error": (nav or {}).get("localization_error")}
    (out / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
    if args.bench_json:   # for docs/benchmarks.md
        bench_json = Path(args.bench_json)
        bench_json.parent.mkdir(parents=True, exist_ok=True)
        bench_json.write_text(json.dumps(summary, indent=1, default=str))
    print()
    print(f"== advanrobot demo on {world.name}: summary")
    print(f"{'zone':<12}{'items':>8}{'found':>8}{'accuracy':>10}{'other zones':>13}")
    for z, a in accuracy.items():
        print(f"{z:<12}{a.ground_truth:>8}{a.identified:>8}{_pct(a):>9}%{a.out_of_scope:>13}")
    em = location.get("error_mean", {})
    print(f"duration {result.duration:.0f} s (sim), distance {result.distance:.1f} m, effective speed {v_eff:.3f} m/s")
    if em.get("n"):
        print(f"location of {location['tags']} items: mean error {em['mean_m']:.2f} m, p95 {em['p95_m']:.2f} m")
    le = (nav or {}).get("localization_error") or {}
    if le.get("n"):
        print(f"localisation ({args.nav}) vs ground truth over {le['n']} amcl poses: mean {le['mean_m']:.3f} m, "
              f"p95 {le['p95_m']:.3f} m, yaw p95 {le['yaw_p95_rad']:.3f} rad")
    print(f"wall time {durations['total_wall_s']:.0f} s; report: {report}")
    return summary


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    args.out_dir = Path(args.out).resolve()
    # a SIGTERM (timeout, CI, kill) unwinds through the finally blocks, so the stack is always torn down
    signal.signal(signal.SIGTERM, lambda _sig, _frame: sys.exit(143))
    try:
        run(args)
        return 0
    except DemoError as e:
        print(f"\nmake demo: FAILED: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
