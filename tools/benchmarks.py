"""Write docs/benchmarks.md from the JSON results under out/bench/ (run by `make bench` after the benches).

Each section names the command that made its numbers, when, and the machine's load then: the machines
here are shared and noisy, so a number without its conditions means little.
"""
import datetime
import json
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "out", "bench")


def _measured_at(path, data):
    """When a result was measured [UTC text]: its own `when` (ISO, UTC) if it has one; else, for a result
    committed unchanged, the time of the commit that last wrote it; else the file's modification time.

    Not the modification time first: a clone or checkout sets every file's to the moment of the checkout.
    """
    when = data.get("when") if isinstance(data, dict) else None
    if isinstance(when, str):
        try:
            return datetime.datetime.fromisoformat(when).strftime("%Y-%m-%d %H:%M UTC")
        except ValueError:
            pass
    git = ["git", "-C", ROOT]
    try:
        changed = subprocess.run([*git, "status", "--porcelain", "--", path], capture_output=True, text=True,
                                 timeout=30, check=True).stdout.strip()
        stamp = subprocess.run([*git, "log", "-1", "--format=%ct", "--", path], capture_output=True, text=True,
                               timeout=30, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        changed, stamp = "?", ""
    seconds = int(stamp) if stamp and not changed else os.path.getmtime(path)
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(seconds))


def _load(name):
    path = os.path.join(OUT, name)
    if not os.path.isfile(path):
        return None, None
    with open(path) as f:
        data = json.load(f)
    return data, _measured_at(path, data)


def _table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def sim_section():
    d, when = _load("sim.json")
    if d is None:
        return None
    rows = [[r.get("world"), r.get("items"), r.get("rtf"), r.get("rtf_per_cpu"), r.get("reads_per_sim_s"),
             r.get("cpu_share")] for r in d.get("core") or []]
    ros = d.get("ros") or {}
    text = [f"`make bench-sim` ({when}, load average {d.get('load_average', '?')})", ""]
    if rows:
        text.append(_table(["world", "items", "real-time factor (wall)", "per CPU second", "reads per sim second",
                            "CPU share"], rows))
    for run in [ros] if isinstance(ros, dict) else ros or []:   # one run (older JSON) or one per factor
        text.append(f"\nROS run on {run.get('world')}: target {run.get('rtf_target')}x, reached "
                    f"{run.get('rtf_measured')}x at {run.get('cpu_share')} of a core.")
    return "Simulator", "\n".join(text)


def nav_section():
    d, when = _load("nav.json")
    if d is None:
        return None
    core, ros, mem = d.get("core", {}), d.get("ros", {}), d.get("memory", {})
    rows = [["core, in-process [reads/s]", f"{core.get('core_reads_per_s', 0):,.0f}", ">= 50,000"],
            ["node through ROS [reads/s]", f"{ros.get('node_reads_per_s', 0):,.0f}", ">= 10,000"],
            ["decision latency p50 [ms]", f"{ros.get('latency_p50_ms', 0):.2f}", ""],
            ["decision latency p99 [ms]", f"{ros.get('latency_p99_ms', 0):.2f}", "< 5"],
            ["memory, 100,000 EPCs [MB]", f"{mem.get('control_plus_epc_strings_mb', 0):.1f}", "< 100"]]
    load = (d.get("machine") or {}).get("load_average_1_5_15min_at_start", "?")
    return "RFID-driven navigation control", f"`make bench-nav` ({when}, load average {load})\n\n" + _table(
        ["measure", "value", "aim"], rows)


def location_section():
    d, when = _load("location.json")
    if d is None:
        return None
    rows = []
    for r in d.get("results") or []:
        if r.get("task") == "cluster":
            sc = r["scores"]["3d"]
            result = (f"{r['tags']} tags, {r['coefficient']}/{r['method']}/{r['bin_width_s']} s: relaxed-3D F1 "
                      f"{sc['f1']:.3f}, purity {sc['purity']:.3f} (thesis 0.93, 0.95)")
        else:
            em, ep = r.get("error_mean", {}), r.get("error_map", {})
            result = (f"{r.get('tags')} tags: posterior mean {em.get('mean_m', 0):.2f} m mean error, p95 "
                      f"{em.get('p95_m', 0):.2f} m; MAP {ep.get('mean_m', 0):.2f} / {ep.get('p95_m', 0):.2f} m "
                      "(thesis 0.68, 1.32)")
        rows.append([r.get("task"), r.get("wall_s"), r.get("cpu_s"), r.get("peak_rss_mb"), result])
    return "Item location (library_full)", f"`make bench-location` ({when})\n\n" + _table(
        ["task", "wall [s]", "CPU [s]", "peak memory [MB]", "result"], rows)


def qr_section():
    d, when = _load("mission_manager_qr.json")
    if d is None:
        return None
    return "QR zone detection", (f"`make bench-qr` ({when}): {len(d.get('rows', []))} image conditions, angles "
                                 f"{d.get('angles_deg')}; details in out/bench/mission_manager_qr.json.")


def assessment_section():
    d, when = _load("assessment.json")
    if d is None:
        return None
    rows = []
    for zone, z in (d.get("zones") or {}).items():
        for r in z.get("rounds", []):
            acc = (r.get("accuracy") or {}).get("verified")
            rows.append([zone, r.get("device"), r.get("size"), f"{100 * acc:.1f} %" if acc is not None else "",
                         r.get("duration_s"), f"{r.get('effective_speed_m_s', 0):.3f}"])
    return "Inventory assessment (store_zones)", (f"`make bench-assessment` ({when}, robot reads from the RFID model "
                                                  f"'{d.get('model')}')\n\n" + _table(
        ["zone", "device", "items", "verified accuracy", "duration [s]", "v_eff [m/s]"], rows))


def demo_section():
    d, when = _load("demo.json")
    if d is None:
        return None
    em = (d.get("location") or {}).get("error_mean") or {}
    detail = d.get("zone_items") or {}
    rows = []
    for z, a in (d.get("accuracy") or {}).items():
        n = detail.get(z) or {}
        acc = "no filter" if a is None else f"{100 * a:.2f}"
        if n:
            rows.append([z, n["identified"] + n["other_zones"], f"{n['identified']} of {n['ground_truth']}",
                         n["other_zones"], acc])
        else:   # an older summary: the accuracy only
            rows.append([z, "", "", "", acc])
    loc = d.get("localization_error") or {}
    text = (f"`make bench-demo` on {d.get('world')} ({when}, navigation {d.get('nav', 'standins')}): "
            f"{d.get('items')} items in {d.get('duration_sim_s', 0):.0f} s of simulated time, "
            f"{d.get('distance_m', 0):.1f} m, effective speed {d.get('effective_speed_mps', 0):.3f} m/s, whole demo "
            f"{d.get('wall_s', 0):.0f} s of wall time; location of {d.get('location', {}).get('tags')} items "
            f"(posterior mean): mean error {em.get('mean_m', 0):.2f} m, p95 {em.get('p95_m', 0):.2f} m")
    if loc.get("n"):
        text += (f"; amcl against the truth over {loc['n']} poses: mean {loc['mean_m']:.3f} m, p95 "
                 f"{loc['p95_m']:.3f} m")
    text += (". Per zone by `inventory_assessment.zone_result` (the rule of the mission's result, the interface and "
             "`inventory-assessment zones`): a zone's own items, read while the robot was in it and of its products "
             "in site.yaml, against its true items; the other zones' items read from the zone through the racks "
             "are counted apart.\n\n")
    return "make demo", text + _table(["zone", "read there", "own items found", "other zones' items",
                                       "accuracy vs ground truth [%]"], rows)


def sim_rfid_section():
    d, when = _load("sim_rfid.json")
    if d is None or "summary" not in d:
        return None

    def spread(sc, key):   # "mean (min-max)" of a time over the runs; older results have the mean only
        v = sc.get(key)
        if isinstance(v, dict):
            return f"{v['mean']:.0f} ({v['min']:.0f}-{v['max']:.0f})"
        return f"{sc['mean_sim_time_s']:.0f}" if key == "sim_time_s" and "mean_sim_time_s" in sc else "-"

    rows = []
    for sc in d["summary"]:
        thesis = sc.get("thesis_mean_pct_per_pass") or []
        for p, mean in enumerate(sc["mean_pct_per_pass"]):
            first = p == 0
            rows.append([sc["scenario"] if first else "", p + 1, mean, sc["max_pct_per_pass"][p],
                         sc["min_pct_per_pass"][p], thesis[p] if p < len(thesis) else "-",
                         spread(sc, "sim_time_s") if first else "", spread(sc, "stopped_s") if first else "",
                         sc["mean_reads_per_tag"] if first else "", sc["mean_cpu_ms_per_step"] if first else ""])
    load = d.get("load_average")
    return "Simulated readers against Table 5.4 (library_aisle, no ROS)", (
        f"`{d.get('command', 'tools/run python bench/sim_rfid.py')}` ({when}; {d.get('runs')} runs per configuration, "
        f"seeds {d.get('seed')}..{d.get('seed', 1) + d.get('runs', 1) - 1}"
        + (f", load average {load}" if load else "") + "). Accuracy after each pass: mean, max and min over the runs;"
        " times of the whole inventory (both passes) in simulated seconds: mean (min-max)."
        "\n\n" + _table(["conf", "pass", "mean(Acc) [%]", "max", "min", "thesis mean", "sim time [s]",
                          "stopped [s]", "reads/tag", "CPU ms/step"], rows))


def hri_section():
    d, when = _load("hri.json")
    if d is None:
        return None
    fast = d.get("fast_min_rate_fraction", {})
    rss = d.get("rss_mb", {})
    slow = [c for c in d.get("clients_table", []) if c.get("slow")]
    memory = f"{rss.get('first')} at start, {rss.get('max')} at most, {rss.get('last')} at the end"
    rows = [["server memory [MB]", memory],
            ["fast clients, worst share of the published rate",
             ", ".join(f"{k} {100 * v:.1f} %" for k, v in fast.items())]]
    if slow:
        rows.append(["slow client", f"received {slow[0].get('received')}, dropped by the server "
                                    f"{slow[0].get('server_dropped')}, stayed connected"])
    return "Web interface under load", (
        f"`make bench-hri` ({when}): {d.get('clients')} websocket clients (one slow) subscribed to the summary, the "
        f"pose and a {d.get('map_size')}x{d.get('map_size')} map for {d.get('sim_s', 0):.0f} s of sim time at "
        f"{d.get('rtf')}x\n\n" + _table(["measure", "value"], rows))


def main():
    makers = (demo_section, sim_rfid_section, sim_section, nav_section, location_section, qr_section,
              assessment_section, hri_section)
    sections = [s for s in (make() for make in makers) if s]
    written = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    head = [f"# Benchmarks\n\nWritten by `tools/run python tools/benchmarks.py` (the end of `make bench`; {written}) "
            "from "
            f"out/bench/*.json on {platform.node()} ({os.cpu_count()} cores, {platform.platform()}). Each section "
            "names the command that made its numbers and when. Timings are never asserted in tests.\n"]
    body = [f"## {title}\n\n{text}\n" for title, text in sections]
    path = os.path.join(ROOT, "docs", "benchmarks.md")
    with open(path, "w") as f:
        f.write("\n".join(head + body))
    print(f"wrote {path} ({len(sections)} sections)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
