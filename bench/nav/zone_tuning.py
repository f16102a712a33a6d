"""Per-zone threshold tuning across daily missions (issue 4 item 8), screened without ROS.

    tools/run python bench/nav/zone_tuning.py collect [--backend offline|ros] [--lazy] [--days 10] [--jobs 2]
    tools/run python bench/nav/zone_tuning.py replay [--backend offline|ros] [--settled-from 5] [--test-from D]
        [--tolerance 0.001] [--confidence-z 1.28] [--max-trials 3] [--history 12]

`collect` inventories every zone of `mixed_zones` (bench/nav/offline_nav.py: the RFID model stepped in-process,
rfid_driven_nav's own NavControl deciding, a scripted base) with every pair of the tuner's ladder, two passes,
once per day (day d = seed d), and keeps the EPCs each (zone, pair, day) read in
out/bench/nav_experiments/zone_tuning_runs.jsonl, compressed at the end into zone_tuning_runs.jsonl.gz
(resumable: finished rows are kept).

`replay` then runs mission_manager's ZoneTuner over those days, as the mission manager does after each
mission: the pair of day d+1 in a zone is chosen from what the earlier days read there, and that day's row
for the chosen pair is what the robot "did". Against it, every fixed pair on the same days. It prints the
table, writes out/bench/nav_experiments/zone_tuning.json and zone_tuning.png, and the verdict on item 8's aim
(>= 99.5 % after two passes in less time than the best fixed pair).

Precomputing every pair on every day is what makes the comparison fair: the tuner and the fixed pairs see
the same simulated days (same RFID noise, same lateral offsets), only the choice of pair differs.
"""
import argparse
import gzip
import json
import os
import pathlib
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import offline_nav  # the bench's own module, next to this file

from mission_manager.tuning import LADDER, MissionRecord, TunerSettings, ZoneTuner

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "out/bench/nav_experiments"
# per backend: rows appended while `collect` runs (not committed), and all rows compressed when it is done
RUNS = {"offline": OUT / "zone_tuning_runs.jsonl", "ros": OUT / "zone_tuning_ros_runs.jsonl"}
WORLD = "mixed_zones"
ZONES = ("books_dense", "apparel_mid", "boxes_sparse")


def _policy(rung, amplitude):
    a, b = LADDER[rung]
    return f"{a:g},{b:g}@{amplitude:g}"


def _one(job):
    zone, rung, day, amplitude = job
    run = offline_nav.one_run((WORLD, _policy(rung, amplitude), 2, day, zone, True))
    z = run["zones"][0]
    return {"zone": zone, "rung": rung, "day": day, "amplitude": amplitude, "time_s": z["passes"][-1]["time_s"],
            "items": z["truth"], "epcs": z["epcs"]}


class RosRuns:
    """(zone, rung, day) through ROS: experiment_nav's run (simulator with the navigation stand-ins, goal_dispatcher,
    rfid_driven_nav) on the mixed_zones world, written with its map into a work folder, one zone per run."""

    def __init__(self, work, rtf):
        import types

        import experiment_nav

        from advanrobot_sim import map_io, worldgen

        self._run = experiment_nav.run_with_retry
        world = offline_nav.mixed_zones_world()
        os.makedirs(work, exist_ok=True)
        self.world_path = worldgen.write_world(world, work)[0]
        self.map_file = map_io.save_map(map_io.map_from_world(world), os.path.join(work, "map"))
        self.zones = {z.name: z for z in world.zones}
        self.work = work
        self.args = types.SimpleNamespace(rtf=rtf, passes=2, pass_timeout_s=1800.0, run_timeout_s=1800.0)

    def __call__(self, job):
        zone, rung, day, amplitude = job
        a, b = LADDER[rung]
        params = {"twist_enabled": True, "th_twist": a, "th_journey": b, "twist_amplitude_rad": amplitude}
        start = self.zones[zone].start
        world = {"path": self.world_path, "map_file": self.map_file, "zone": zone,
                 "start_pose": [start.x, start.y, start.yaw]}
        run = self._run(f"{zone}-{rung}", params, day, self.args, self.work, world=world)
        return {"zone": zone, "rung": rung, "day": day, "amplitude": amplitude,
                "time_s": run["passes"][-1]["time_s"], "items": run["truth"], "epcs": run["epcs"]}


def _gz(backend):
    return RUNS[backend].with_suffix(".jsonl.gz")


def _read_all(backend):
    lines = []
    if _gz(backend).exists():
        lines += gzip.decompress(_gz(backend).read_bytes()).decode().splitlines()
    if RUNS[backend].exists():
        lines += RUNS[backend].read_text().splitlines()
    return [json.loads(line) for line in lines if line.strip()]


def _load_rows(backend, amplitude):
    return {(r["zone"], r["rung"], r["day"]): r for r in _read_all(backend) if r["amplitude"] == amplitude}


def _compress(backend):
    """Everything collected so far into the .jsonl.gz, one row per (amplitude, zone, rung, day); the .jsonl removed."""
    rows = {(r["amplitude"], r["zone"], r["rung"], r["day"]): r for r in _read_all(backend)}
    text = "".join(json.dumps(rows[k]) + "\n" for k in sorted(rows))
    tmp = _gz(backend).with_suffix(".tmp")
    tmp.write_bytes(gzip.compress(text.encode(), mtime=0))
    tmp.replace(_gz(backend))
    RUNS[backend].unlink(missing_ok=True)


def collect(args):
    """Every (zone, pair, day); with --lazy, per day only the baselines (1,0), (2,1) and the tuner's choice."""
    OUT.mkdir(parents=True, exist_ok=True)
    done = _load_rows(args.backend, args.amplitude)
    if args.backend == "ros":
        pool, work = ThreadPoolExecutor(max_workers=args.jobs), RosRuns(str(ROOT / "out/tmp/zone_tuning"), args.rtf)
    else:
        pool, work = ProcessPoolExecutor(max_workers=args.jobs), _one
    settings = TunerSettings()
    with pool, RUNS[args.backend].open("a") as out:
        for day in range(args.days):   # day by day (a replay can start on the first days), the books first
            if args.lazy:
                tuned, history = _run_tuner(done, range(day), settings, stop_at_missing=True)
                if len(tuned) < day:
                    raise SystemExit(f"day {len(tuned)} lacks a row the tuner needs; run collect without --lazy")
                chosen = {z: ZoneTuner(settings).choose(history[z])[0] for z in ZONES}
                wanted = [(z, r) for z in ZONES for r in sorted(set(LAZY_BASELINES) | {chosen[z]})]
            else:
                wanted = [(z, r) for z in ZONES for r in range(len(LADDER))]
            jobs = [(z, r, day, args.amplitude) for z, r in wanted if (z, r, day) not in done]
            print(f"day {day}: {len(jobs)} runs", flush=True)
            for k, row in enumerate(pool.map(work, jobs), 1):
                out.write(json.dumps(row) + "\n")
                out.flush()
                done[(row["zone"], row["rung"], row["day"])] = row
                print(f"[day {day} {k}/{len(jobs)}] {row['zone']} {LADDER[row['rung']]}: "
                      f"{100 * len(row['epcs']) / row['items']:.2f} % in {row['time_s']:.0f} s", flush=True)
    _compress(args.backend)
    print(f"wrote {_gz(args.backend)}")
    return 0


LAZY_BASELINES = (0, 1)   # (1,0) and (2,1): the fixed pairs that reach 99.5 % on mixed_zones (offline)


def _run_tuner(rows, days, settings, stop_at_missing=False):
    """(per day {zone: (rung, found, time_s, reason)}, {zone: its records}): the tuner choosing each day from the
    days before; with `stop_at_missing` it ends at the first day whose chosen row was not run."""
    tuner = ZoneTuner(settings)
    tuned, history = [], {zone: [] for zone in ZONES}
    for day in days:
        today = {}
        for zone in ZONES:
            rung, reason = tuner.choose(history[zone])
            row = rows.get((zone, rung, day))
            if row is None:
                if stop_at_missing:
                    return tuned, history
                raise SystemExit(f"no row for {zone} {LADDER[rung]} day {day}; run collect for it")
            today[zone] = (rung, len(row["epcs"]), row["time_s"], reason)
            record = MissionRecord(rung=rung, epcs=frozenset(row["epcs"]))
            history[zone] = [*history[zone], record][-settings.history:]
        tuned.append(today)
    return tuned, history


def replay(args):
    rows = _load_rows(args.backend, args.amplitude)
    settings = TunerSettings(miss_tolerance=args.tolerance, history=args.history, confidence_z=args.confidence_z,
                             max_trials=args.max_trials)
    # the days 0, 1, ... for which the tuner's choice was run, in every zone
    last = max((d for _z, _r, d in rows), default=-1)
    if args.until is not None:
        last = min(last, args.until - 1)
    tuned, _history = _run_tuner(rows, range(1 + last), settings, stop_at_missing=True)
    days = list(range(len(tuned)))
    if len(days) < 3:
        raise SystemExit(f"only {len(days)} days with the tuner's choices in {_gz(args.backend)}; run `collect` first")
    items = {zone: rows[(zone, tuned[0][zone][0], 0)]["items"] for zone in ZONES}
    total_items = sum(items.values())

    def site(day_cells):
        return (100 * sum(c[1] for c in day_cells.values()) / total_items, sum(c[2] for c in day_cells.values()))

    fixed = {}   # the pairs run in every zone on every day (all of them, or the lazy baselines)
    for rung in range(len(LADDER)):
        if all((z, rung, d) in rows for z in ZONES for d in days):
            fixed[LADDER[rung]] = [site({z: (rung, len(rows[(z, rung, d)]["epcs"]), rows[(z, rung, d)]["time_s"], "")
                                         for z in ZONES}) for d in days]
    tuned_site = [site(t) for t in tuned]
    settled = args.settled_from
    print(f"mixed_zones, twist ±{args.amplitude:g} rad, 2 passes per zone, days {days[0]}–{days[-1]}; "
          f"tuner tolerance {args.tolerance:.2%}, ±{args.confidence_z:g} standard errors, at most {args.max_trials} "
          f"undecided trials, history {args.history} missions\n")
    print("| day | " + " | ".join(f"{z} pair" for z in ZONES) + " | site [%] | time [s] |")
    print("|---|" + "---|" * (len(ZONES) + 2))
    for day, t, (acc, dur) in zip(days, tuned, tuned_site):
        cells = " | ".join(f"({LADDER[t[z][0]][0]:g},{LADDER[t[z][0]][1]:g})" for z in ZONES)
        print(f"| {day} | {cells} | {acc:.2f} | {dur:.0f} |")
    windows = {"settled": [k for k, d in enumerate(days) if d >= settled], "all": list(range(len(days)))}
    notes = {"settled": " (the tuner settled; days before: learning)", "all": " (learning included)"}
    if args.test_from is not None:
        windows["test"] = [k for k, d in enumerate(days) if d >= args.test_from]
        notes["test"] = " (run after the tuner's settings were fixed: the independent test)"
    for window, sel in windows.items():
        if not sel:
            raise SystemExit(f"the {window} window starts after the last day {days[-1]} with the tuner's choice")
    comparisons = {}
    for window, sel in windows.items():
        title = f"days {days[sel[0]]}–{days[-1]}{notes[window]}"
        comparisons[window] = _compare(title, sel, days, rows, items, tuned, tuned_site, fixed)
    result = {"args": vars(args), "days": days, "ladder": LADDER, "comparisons": comparisons,
              "aim_met": comparisons["test" if "test" in comparisons else "settled"]["aim_met"],
              "tuned": [{"day": d, "zones": {z: {"pair": LADDER[t[z][0]], "found": t[z][1], "items": items[z],
                                                  "time_s": t[z][2], "reason": t[z][3]} for z in ZONES}}
                        for d, t in zip(days, tuned)]}
    stem = OUT / f"zone_tuning{'_ros' if args.backend == 'ros' else ''}{args.suffix}"
    stem.with_suffix(".json").write_text(json.dumps(result, indent=1) + "\n")
    _plot(stem.with_suffix(".png"), days, tuned, tuned_site, fixed, args)
    print(f"wrote {stem}.json and {stem}.png")
    return 0


def _compare(title, sel, days, rows, items, tuned, tuned_site, fixed):
    """The table of one window of days (indices `sel`) and the verdict on item 8's aim over it."""
    print(f"\nmeans over {title}\n")
    print("| policy | site after 2 passes [%] (min) | time [s] | " + " | ".join(ZONES) + " |")
    print("|---|---|---|" + "---|" * len(ZONES))
    summary = {}

    def line(name, per_day, per_zone):
        acc = [a for a, _ in per_day]
        dur = [d for _, d in per_day]
        summary[name] = {"accuracy_pct": statistics.mean(acc), "min_accuracy_pct": min(acc),
                         "time_s": statistics.mean(dur), "zones": per_zone}
        zone_cells = " | ".join(f"{per_zone[z][0]:.2f} / {per_zone[z][1]:.0f}" for z in ZONES)
        print(f"| {name} | {statistics.mean(acc):.2f} ({min(acc):.2f}) | {statistics.mean(dur):.0f} | {zone_cells} |")

    for rung, pair in enumerate(LADDER):
        if pair not in fixed:
            continue
        per_zone = {z: (statistics.mean(100 * len(rows[(z, rung, days[k])]["epcs"]) / items[z] for k in sel),
                        statistics.mean(rows[(z, rung, days[k])]["time_s"] for k in sel)) for z in ZONES}
        line(f"({pair[0]:g},{pair[1]:g})", [fixed[pair][k] for k in sel], per_zone)
    per_zone = {z: (statistics.mean(100 * tuned[k][z][1] / items[z] for k in sel),
                    statistics.mean(tuned[k][z][2] for k in sel)) for z in ZONES}
    line("tuned per zone", [tuned_site[k] for k in sel], per_zone)
    fixed_names = [n for n in summary if n.startswith("(")]
    reaching = [n for n in fixed_names if summary[n]["accuracy_pct"] >= 99.5]
    if reaching:
        best, why = min(reaching, key=lambda n: summary[n]["time_s"]), "the fastest fixed pair reaching 99.5 %"
    else:
        best = max(fixed_names, key=lambda n: summary[n]["accuracy_pct"])
        why = "no fixed pair reaches 99.5 %: the most accurate one"
    t = summary["tuned per zone"]
    met = t["accuracy_pct"] >= 99.5 and t["time_s"] < summary[best]["time_s"]
    verdict = (f"Over {title}: tuned {t['accuracy_pct']:.2f} % in {t['time_s']:.0f} s; best fixed pair {best} ({why}) "
               f"{summary[best]['accuracy_pct']:.2f} % in {summary[best]['time_s']:.0f} s. "
               f"Aim (>= 99.5 % in less time than the best fixed pair): {'met' if met else 'NOT met'}.")
    print("\n" + verdict)
    return {"days": [days[k] for k in sel], "summary": summary, "best_fixed": best, "verdict": verdict,
            "aim_met": met}


def _plot(path, days, tuned, tuned_site, fixed, args):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_acc, ax_time, ax_pair) = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True,
                                                   gridspec_kw={"height_ratios": (3, 3, 2)})
    for pair, per_day in fixed.items():
        ax_acc.plot(days, [a for a, _ in per_day], color="0.6", lw=0.8)
        ax_time.plot(days, [d for _, d in per_day], color="0.6", lw=0.8)
        for ax, value in ((ax_acc, per_day[-1][0]), (ax_time, per_day[-1][1])):
            ax.annotate(f"({pair[0]:g},{pair[1]:g})", (days[-1], value), fontsize=7, color="0.4",
                        xytext=(3, 0), textcoords="offset points", va="center")
    ax_acc.plot(days, [a for a, _ in tuned_site], "o-", color="C3", label="tuned per zone")
    ax_time.plot(days, [d for _, d in tuned_site], "o-", color="C3")
    ax_acc.axhline(99.5, ls="--", color="k", lw=0.8, label="aim 99.5 %")
    if args.test_from is not None:
        for ax in (ax_acc, ax_time):
            ax.axvline(args.test_from - 0.5, color="C0", lw=0.8, ls=":")
        ax_acc.text(args.test_from - 0.4, 0.97, "independent test →", fontsize=7, color="C0", va="top",
                    transform=ax_acc.get_xaxis_transform())
    ax_acc.set_ylabel("site accuracy after 2 passes [%]")
    ax_time.set_ylabel("time for 2 passes, all zones [s]")
    for k, zone in enumerate(ZONES):   # the pair each zone ran (offset a little so the zones do not hide each other)
        ax_pair.step(days, [t[zone][0] + 0.08 * (k - 1) for t in tuned], where="mid", label=zone, color=f"C{k}")
    ax_pair.set_yticks(range(len(LADDER)), [f"({a:g},{b:g})" for a, b in LADDER], fontsize=7)
    ax_pair.set_ylabel("pair run")
    ax_pair.legend(loc="upper left", fontsize=7, ncol=3)
    ax_pair.set_xlabel("day (one mission per day)")
    ax_acc.legend(loc="lower right", fontsize=8)
    ax_acc.set_title("mixed_zones: per-zone tuning across missions (grey: fixed pairs), "
                     f"twist ±{args.amplitude:g} rad", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("collect", help="inventory every (zone, pair, day) offline")
    c.add_argument("--days", type=int, default=10)
    c.add_argument("--jobs", type=int, default=2)
    c.add_argument("--amplitude", type=float, default=0.7, help="twist amplitude [rad] (default 0.7)")
    c.add_argument("--rtf", type=float, default=10.0, help="simulator real-time factor (--backend ros)")
    r = sub.add_parser("replay", help="run the tuner over the collected days")
    r.add_argument("--amplitude", type=float, default=0.7)
    c.add_argument("--lazy", action="store_true",
                   help="per day only (1,0), (2,1) and the pair the tuner (default settings) chooses")
    r.add_argument("--tolerance", type=float, default=TunerSettings.miss_tolerance,
                   help="share of the confirmed tags a mission may miss")
    r.add_argument("--history", type=int, default=TunerSettings.history, help="missions kept per zone")
    r.add_argument("--confidence-z", type=float, default=TunerSettings.confidence_z,
                   help="confidence bounds of a pair's excess miss share, in standard errors")
    r.add_argument("--max-trials", type=int, default=TunerSettings.max_trials,
                   help="judged missions a pair may stay undecided")
    r.add_argument("--settled-from", type=int, default=5, help="first day of the comparison")
    r.add_argument("--test-from", type=int, default=None,
                   help="first day collected after the tuner's settings were fixed (a third comparison)")
    r.add_argument("--until", type=int, default=None, help="replay the days before this one only")
    r.add_argument("--suffix", default="", help="suffix of the output files")
    for sp in (c, r):
        sp.add_argument("--backend", choices=tuple(RUNS), default="offline",
                        help="offline: the RFID model stepped in-process (default); ros: the full simulated stack")
    args = ap.parse_args()
    return collect(args) if args.command == "collect" else replay(args)


if __name__ == "__main__":
    sys.exit(main())
