"""`rosrun mission_manager tuning_report SITE_DIR [ZONE ...]`: why a tuned zone runs the pair it runs.

The mission manager says in each zone's summary which pair ran and why; this tool shows the evidence behind it
from the zone's tuning records, without a master: per pair, the missions run and judged, the share of the confirmed
tags missed, its excess over the reference missions with its confidence bound, and the verdict. The settings are
the tuner's (`~tuning_*` parameters of the mission manager); give the same values here if the site uses others.
"""
import argparse
import sys

from mission_manager.site import Site, SiteError
from mission_manager.tuning import TunerSettings, TuningError, TuningHistory, ZoneTuner, judge


def zone_report(zone, settings):
    """The report of one zone as text lines; raises TuningError for an unreadable history."""
    records = TuningHistory(zone.directory).load(settings.ladder, settings.history)
    tuner = ZoneTuner(settings)
    lines = [f"zone {zone.name}: " + ("tuned" if zone.tune_thresholds else
                                      "not tuned (site.yaml: tune_thresholds is not true)")
             + f", {len(records)} of the last {settings.history} missions recorded"]
    if records:
        lines.append(f"  last mission {records[-1].when or '(no time)'} ran {tuner.name(records[-1].rung)}")
    rung, reason = tuner.choose(records)
    lines.append(f"  next mission: {tuner.name(rung)}: {reason}")
    evidence = tuner.evidence(judge(records, settings.min_confirmed))
    z = settings.confidence_z
    lines += ["", f"  | pair | missions run | judged | missed [%] | excess ± {z:g} s.e. [%] | verdict |",
              "  |---|---|---|---|---|---|"]
    for k in range(len(settings.ladder)):
        run = sum(1 for r in records if r.rung == k)
        ev = evidence.get(k)
        if ev is None:
            cells = "0 | – | – | " + ("not run" if not run else "not judged yet")
        elif k == 0:
            cells = f"{ev.missions} | {100 * ev.share:.2f} | (the references) | good"
        else:
            cells = (f"{ev.missions} | {100 * ev.share:.2f} | {100 * ev.excess:+.2f} ± "
                     f"{100 * z * ev.stderr:.2f} | {ev.verdict}")
        lines.append(f"  | {tuner.name(k)} | {run} | {cells} |")
    return lines


def main(argv=None):
    defaults = TunerSettings()
    ap = argparse.ArgumentParser(prog="tuning_report", description=__doc__.splitlines()[0])
    ap.add_argument("site_dir", help="the site folder (the one holding site.yaml)")
    ap.add_argument("zones", nargs="*", help="zones to report (default: every zone with tune_thresholds: true)")
    ap.add_argument("--tolerance", type=float, default=defaults.miss_tolerance,
                    help="~tuning_miss_tolerance (fraction)")
    ap.add_argument("--history", type=int, default=defaults.history, help="~tuning_history (missions)")
    ap.add_argument("--confidence-z", type=float, default=defaults.confidence_z, help="~tuning_confidence_z")
    ap.add_argument("--max-trials", type=int, default=defaults.max_trials, help="~tuning_max_trials")
    args = ap.parse_args(argv)
    try:
        settings = TunerSettings(miss_tolerance=args.tolerance, history=args.history,
                                 confidence_z=args.confidence_z, max_trials=args.max_trials)
        site = Site.load(args.site_dir)
        zones = [site.zone(name) for name in args.zones] or [z for z in site.zones if z.tune_thresholds]
    except (SiteError, TuningError, KeyError) as err:
        print(f"tuning_report: {err.args[0] if isinstance(err, KeyError) else err}", file=sys.stderr)
        return 2
    if not zones:
        print(f"tuning_report: no zone of {args.site_dir} has tune_thresholds: true; name the zones to report",
              file=sys.stderr)
        return 2
    status = 0
    for k, zone in enumerate(zones):
        try:
            lines = zone_report(zone, settings)
        except TuningError as err:
            lines, status = [f"zone {zone.name}: {err}"], 1
        print(("\n" if k else "") + "\n".join(lines))
    return status
