"""Thesis §5.2.2 / §5.2.3 in the simulator: accuracy of the RFID-driven navigation control, pass by pass.

  tools/run python bench/nav/experiment_nav.py verify   [--runs 7] [--seed 0] [--rtf 10] [--passes 4]
  tools/run python bench/nav/experiment_nav.py optimise [--runs 7] [--seed 0] [--rtf 10] [--passes 4]
      [--configs LABEL,...] [--reuse FILE.json ...]

verify: configurations A, B, C of Table 5.3; optimise: threshold pairs (1,0) ... (32,16) with twisting
(Fig. 5.8) and `auto` (threshold_mode auto: the pair set per zone from what is measured; issue item 8).
`--configs` runs a subset, and variants of auto such as `auto:min=4:f=0.2` (keys: AUTO_KEYS).
`--reuse` takes runs of identical parameters, seed, passes and rtf from an earlier results JSON instead
of running them again (configuration C is the pair (1,0)). Every finished run is appended at once to
<out>/nav_<experiment>.runs.jsonl, and runs found there with the same parameters are not run again, so
an interrupted experiment resumes where it stopped and loses nothing.

Each run starts a private master with the simulator on `library_aisle` (nav:=amcl stand-ins),
the goal dispatcher and rfid_driven_nav; the robot goes along the aisle and back (`--passes` traversals);
after each pass the live store is read and the accuracy is |found ∩ aisle items| / |aisle items| against
the world's ground truth (zone 'aisle'), cumulative over the passes as in Table 5.4. Results: a table
(printed, and Markdown), JSON and a plot under --out (default out/bench/nav_experiments/).

Each run's ROS client is a child process of this script (`_run`), because rospy initialises once per
process and every run has its own master.
"""
import argparse
import json
import math
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time
import xmlrpc.client

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

WORLD = "library_aisle"
ZONE = "aisle"
VERIFY = {"A": {"enabled": False}, "B": {"twist_enabled": False, "th_twist": 1.0, "th_journey": 0.0},
          "C": {"twist_enabled": True, "th_twist": 1.0, "th_journey": 0.0}}
OPTIMISE_PAIRS = ((1, 0), (2, 1), (4, 2), (8, 4), (16, 8), (32, 16))
AUTO = {"twist_enabled": True, "threshold_mode": "auto"}  # auto_* parameters: the node's defaults
TARGET_ACC = 0.995  # issue item 8: at least 99.5 % after two passes


AUTO_KEYS = {"f": "auto_twist_fraction", "r": "auto_journey_ratio", "min": "auto_min_th_twist",
             "max": "auto_max_th_twist", "h": "auto_horizon_m", "tw": "th_twist", "tj": "th_journey"}


def auto_variant(label):
    """'auto:min=4:f=0.2' -> the auto configuration with those parameters (keys: AUTO_KEYS), for --configs."""
    params = dict(AUTO)
    for item in label.split(":")[1:]:
        key, _, value = item.partition("=")
        if key not in AUTO_KEYS:
            raise ValueError(f"unknown key {key!r} in {label!r}; known: {', '.join(AUTO_KEYS)}")
        params[AUTO_KEYS[key]] = float(value)
    return params


def configurations(experiment):
    """label -> rfid_driven_nav parameters of an experiment."""
    if experiment == "verify":
        return dict(VERIFY)
    configs = {f"({a},{b})": {"twist_enabled": True, "th_twist": float(a), "th_journey": float(b)}
               for a, b in OPTIMISE_PAIRS}
    configs["auto"] = dict(AUTO)
    return configs


def aisle_waypoints(world, forward, spacing_m=0.5, zone_name=ZONE):
    """Waypoints (x, y, yaw) along the aisle centre line from the zone start to its end (or back)."""
    zone = world.zone(zone_name)
    x0, y0, x1, y1 = zone.start.x, zone.start.y, zone.end.x, zone.end.y
    n = max(2, int(math.ceil(math.hypot(x1 - x0, y1 - y0) / spacing_m)) + 1)
    points = [(x0 + (x1 - x0) * k / (n - 1), y0 + (y1 - y0) * k / (n - 1)) for k in range(n)]
    if not forward:
        points.reverse()
    yaw = math.atan2(points[-1][1] - points[0][1], points[-1][0] - points[0][0])
    return [(x, y, yaw) for x, y in points[1:]]


# --- child: one run's ROS client --------------------------------------------------------------------------
def run_client(spec):
    import actionlib
    import rospy
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import String

    from advanrobot_msgs.msg import DispatchWaypointsAction, DispatchWaypointsGoal, NavControlState
    from advanrobot_sim.world import load_world
    from rfid_driven_nav.store import read_inventory

    zone_name = spec.get("zone", ZONE)
    world = load_world(spec.get("world", WORLD))
    truth = {item.epc for item in world.items if item.zone == zone_name}
    rospy.init_node("nav_experiment", disable_signals=True)
    store_path = rospy.wait_for_message("/rfid_driven_nav/store_path", String, timeout=120).data
    rospy.wait_for_message("/rfid_nav/state", NavControlState, timeout=120)
    client = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
    if not client.wait_for_server(rospy.Duration(120)):
        raise RuntimeError("goal_dispatcher action server did not come up")
    twist_time = {"s": 0.0, "last": None, "th": []}

    def on_state(msg):
        now = msg.header.stamp.to_sec()
        if twist_time["last"] is not None and twist_time["last"][1] == NavControlState.TWIST:
            twist_time["s"] += now - twist_time["last"][0]
        twist_time["last"] = (now, msg.state)
        twist_time["th"].append((msg.th_twist, msg.th_journey))

    rospy.Subscriber("/rfid_nav/state", NavControlState, on_state)
    start_s = rospy.get_time()
    passes = []
    for p in range(spec["passes"]):
        goal = DispatchWaypointsGoal(zone=zone_name)
        for x, y, yaw in aisle_waypoints(world, forward=(p % 2 == 0), zone_name=zone_name):
            pose = PoseStamped()
            pose.header.frame_id = "map"
            pose.pose.position.x, pose.pose.position.y = x, y
            pose.pose.orientation.z, pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            goal.waypoints.append(pose)
        twist_time["th"] = []
        client.send_goal(goal)
        if not client.wait_for_result(rospy.Duration(spec["pass_timeout_s"])):
            client.cancel_goal()
            raise RuntimeError(f"pass {p + 1} did not end within {spec['pass_timeout_s']} s of sim time")
        result = client.get_result()
        found = {row.epc for row in read_inventory(store_path)}
        passes.append({"pass": p + 1, "time_s": rospy.get_time() - start_s, "accuracy": len(found & truth) / len(truth),
                       "found_in_zone": len(found & truth), "found_outside_zone": len(found - truth),
                       "reached": result.reached, "passed": result.passed, "skipped": result.skipped,
                       "paused_s": result.paused_time, "twist_s": twist_time["s"],
                       "th_twist_min": min((t for t, _j in twist_time["th"]), default=None),
                       "th_twist_max": max((t for t, _j in twist_time["th"]), default=None),
                       "th_twist_median": statistics.median([t for t, _j in twist_time["th"]] or [math.nan])})
    out = {"truth": len(truth), "passes": passes, "store": store_path}
    if spec.get("keep_epcs"):   # the zone's EPCs found after the last pass (bench/nav/zone_tuning.py)
        out["epcs"] = sorted(found & truth)
    print("RESULT " + json.dumps(out), flush=True)


# --- parent: start a run's nodes, collect -----------------------------------------------------------------
def one_run(label, params, seed, args, work, world=None):
    """One run; `world` (optional): {"path": world file, "map_file", "zone", "start_pose": [x, y, yaw]} instead of
    library_aisle's aisle (the RESULT then also lists the zone's EPCs found)."""
    from tests.harness.master import PrivateMaster

    master = PrivateMaster(tempfile.mkdtemp(prefix=f"nav-exp-{label}-", dir=work)).start()
    procs = []
    try:
        xmlrpc.client.ServerProxy(master.uri).setParam("/nav_experiment", "/use_sim_time", True)
        where = [f"world:={WORLD}"] if world is None else [f"world:={world['path']}", f"map_file:={world['map_file']}",
                                                            f"start_pose:={json.dumps(world['start_pose'])}"]
        procs.append(master.spawn(["roslaunch", "advanrobot_sim", "sim.launch", *where, "nav:=amcl",
                                   f"rtf:={args.rtf}", f"seed:={seed}", "camera_rate:=0"], name="sim"))
        procs.append(master.spawn(["rosrun", "goal_dispatcher", "goal_dispatcher"], name="goal_dispatcher"))
        nav_args = [f"_{k}:={json.dumps(v) if isinstance(v, bool) else v}" for k, v in params.items()]
        procs.append(master.spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", "_start_active:=true", *nav_args,
                                   f"_store_dir:={master.work_dir}/store"], name="rfid_driven_nav"))
        spec = {"passes": args.passes, "pass_timeout_s": args.pass_timeout_s}
        if world is not None:
            spec.update(world=world["path"], zone=world["zone"], keep_epcs=True)
        child = subprocess.run([sys.executable, __file__, "_run", json.dumps(spec)], env=master.env(),
                               capture_output=True, text=True, timeout=args.run_timeout_s, check=False)
        lines = [line for line in child.stdout.splitlines() if line.startswith("RESULT ")]
        if not lines:
            tails = "\n".join(f"--- {p.name}\n{p.log_tail(15)}" for p in procs)
            raise RuntimeError(f"run {label} seed {seed} failed:\n{child.stderr[-3000:]}\n{tails}")
        return json.loads(lines[-1][len("RESULT "):])
    finally:
        for proc in reversed(procs):
            proc.stop()
        master.stop()


def run_with_retry(label, params, seed, args, work, world=None):
    """one_run, once more after a failure (e.g. devel/ rebuilt under the run)."""
    try:
        return one_run(label, params, seed, args, work, world=world)
    except (RuntimeError, subprocess.TimeoutExpired) as exc:
        print(f"{label} seed {seed}: failed, retrying once: {str(exc)[:300]}", flush=True)
        return one_run(label, params, seed, args, work, world=world)


def summarise(runs, passes):
    rows = []
    for p in range(passes):
        acc = [r["passes"][p]["accuracy"] * 100 for r in runs]
        dur = [r["passes"][p]["time_s"] for r in runs]
        rows.append({"pass": p + 1, "mean_acc": statistics.mean(acc), "max_acc": max(acc), "min_acc": min(acc),
                     "mean_time_s": statistics.mean(dur)})
    return rows


def table(results, title):
    header = "| configuration | pass | mean(Acc) [%] | max(Acc) [%] | min(Acc) [%] | mean time [s] |"
    lines = [f"### {title}", "", header, "|---|---|---|---|---|---|"]
    for label, rows in results.items():
        for row in rows:
            lines.append(f"| {label} | {row['pass']} | {row['mean_acc']:.1f} | {row['max_acc']:.1f} | "
                         f"{row['min_acc']:.1f} | {row['mean_time_s']:.0f} |")
    return "\n".join(lines)


def plot(results, path, kind):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, rows in results.items():
        xs = [r["pass"] for r in rows] if kind == "verify" else [r["mean_time_s"] for r in rows]
        means = [r["mean_acc"] for r in rows]
        err = [[m - r["min_acc"] for m, r in zip(means, rows)],
               [r["max_acc"] - m for m, r in zip(means, rows)]]
        ax.errorbar(xs, means, yerr=err, marker="o", capsize=3, label=label)
    ax.axhline(99.0, linestyle=":", color="k", linewidth=1)
    if kind != "verify":
        ax.axhline(100 * TARGET_ACC, linestyle="--", color="grey", linewidth=1)  # issue item 8's aim
    if kind == "verify":
        ax.set_xticks(range(1, max(len(rows) for rows in results.values()) + 1))
    ax.set_xlabel("pass" if kind == "verify" else "inventory duration [s, sim time]")
    ax.set_ylabel("accuracy [%]")
    ax.set_title("RFID-driven navigation: " + ("verification (Table 5.4)" if kind == "verify"
                                                 else "optimisation (Fig. 5.8)"))
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def run_key(params, seed, args):
    """What makes two runs interchangeable: parameters, seed, passes, real-time factor."""
    return json.dumps({"params": params, "seed": seed, "passes": args.passes, "rtf": args.rtf}, sort_keys=True)


def known_runs(args, journal):
    """run_key -> run, from the journal of this experiment and from --reuse files."""
    known = {}
    if journal.exists():
        for line in journal.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                known[row["key"]] = row["run"]
    for path in args.reuse:
        data = json.loads(pathlib.Path(path).read_text())
        old_args = data["args"]
        for label, runs in data["runs"].items():
            params = data.get("configs", {}).get(label) or VERIFY.get(label)
            if params is None:
                continue
            for k, run in enumerate(runs):
                seed = run.get("seed", old_args["seed"] + k)
                key = json.dumps({"params": params, "seed": seed, "passes": old_args["passes"],
                                  "rtf": old_args["rtf"]}, sort_keys=True)
                known.setdefault(key, run)
    return known


def comparison(results, configs):
    """Issue item 8: the auto mode against the best fixed pair (fastest reaching the target after 2 passes,
    else the most accurate after 2 passes)."""
    if "auto" not in results or len(next(iter(results.values()))) < 2:
        return ""
    fixed = {label: rows[1] for label, rows in results.items() if configs[label].get("threshold_mode") != "auto"}
    if not fixed:
        return ""
    reaching = {label: row for label, row in fixed.items() if row["mean_acc"] >= 100 * TARGET_ACC}
    if reaching:
        best = min(reaching, key=lambda label: reaching[label]["mean_time_s"])
        why = f"fastest fixed pair with mean accuracy >= {100 * TARGET_ACC:.1f} % after two passes"
    else:
        best = max(fixed, key=lambda label: (fixed[label]["mean_acc"], -fixed[label]["mean_time_s"]))
        why = f"no fixed pair reached {100 * TARGET_ACC:.1f} % after two passes: the most accurate one"
    auto, ref = results["auto"][1], fixed[best]
    met = auto["mean_acc"] >= 100 * TARGET_ACC and auto["mean_time_s"] < ref["mean_time_s"]
    return (f"\nAfter two passes: auto {auto['mean_acc']:.2f} % in {auto['mean_time_s']:.0f} s; best fixed pair "
            f"{best} ({why}) {ref['mean_acc']:.2f} % in {ref['mean_time_s']:.0f} s. Aim (>= "
            f"{100 * TARGET_ACC:.1f} % in less time than the best fixed pair): {'met' if met else 'NOT met'}.")


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "_run":
        run_client(json.loads(sys.argv[2]))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", choices=("verify", "optimise"))
    parser.add_argument("--runs", type=int, default=7, help="runs per configuration (thesis: 7)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first run; run k uses seed + k")
    parser.add_argument("--rtf", type=float, default=10.0, help="simulator real-time factor")
    parser.add_argument("--passes", type=int, default=4, help="aisle traversals per run (thesis: 4)")
    parser.add_argument("--pass-timeout-s", type=float, default=1800.0, help="longest pass [s, sim time]")
    parser.add_argument("--run-timeout-s", type=float, default=3600.0, help="longest run [s, wall time]")
    parser.add_argument("--configs", default="",
                        help="labels to run, in this order, comma-separated, e.g. 'auto,(16,8)' (default: all)")
    parser.add_argument("--reuse", action="append", default=[],
                        help="results JSON of an earlier experiment whose runs of identical parameters are reused")
    parser.add_argument("--out", default=str(ROOT / "out" / "bench" / "nav_experiments"))
    args = parser.parse_args()
    if args.runs < 1 or args.passes < 1 or args.rtf <= 0:
        parser.error("--runs and --passes must be >= 1 and --rtf > 0")
    configs = configurations(args.experiment)
    if args.configs:
        wanted = re.findall(r"\([^)]*\)|[^,\s]+", args.configs)  # labels such as (16,8) contain commas
        for label in wanted:
            if label.startswith("auto:") and args.experiment == "optimise":
                try:
                    configs[label] = auto_variant(label)
                except ValueError as exc:
                    parser.error(f"--configs: {exc}")
        unknown = [label for label in wanted if label not in configs]
        if unknown:
            parser.error(f"--configs: unknown {unknown}; known: {', '.join(configs)}")
        configs = {label: configs[label] for label in wanted}
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"nav_{args.experiment}"
    journal = out / f"{stem}.runs.jsonl"
    known = known_runs(args, journal)
    raw, results = {}, {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="nav-exp-") as work:
        for label, params in configs.items():
            raw[label] = []
            for k in range(args.runs):
                seed = args.seed + k
                key = run_key(params, seed, args)
                run = known.get(key)
                if run is not None:
                    print(f"{label} seed {seed}: reused from an earlier run", flush=True)
                else:
                    run = run_with_retry(label, params, seed, args, work)
                    run["seed"] = seed
                    with journal.open("a") as f:  # at once: an interrupted experiment loses no finished run
                        f.write(json.dumps({"key": key, "label": label, "run": run}) + "\n")
                raw[label].append(run)
                last = run["passes"][-1]
                print(f"{label} seed {seed}: accuracy after {args.passes} passes {last['accuracy']:.2%}, "
                      f"{last['time_s']:.0f} s sim time", flush=True)
            results[label] = summarise(raw[label], args.passes)
    seeds = f"{args.seed}..{args.seed + args.runs - 1}"
    text = table(results, f"{args.experiment}: {WORLD}, {args.runs} runs, seeds {seeds}, {args.passes} passes")
    text += comparison(results, configs)
    print(text)
    subset = set(configs) != set(configurations(args.experiment))
    suffix = "_" + "_".join("".join(c for c in label if c.isalnum()) for label in configs) if subset else ""
    (out / f"{stem}{suffix}.md").write_text(text + "\n")
    (out / f"{stem}{suffix}.json").write_text(json.dumps({
        "args": vars(args), "configs": configs, "summary": results, "runs": raw,
        "wall_s": time.monotonic() - t0}, indent=2) + "\n")
    plot(results, out / f"{stem}{suffix}.png", args.experiment)
    print(f"wrote {out / (stem + suffix)}.md|json|png")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main())
