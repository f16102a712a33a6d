"""The `inventory-assessment` command: assess, report, compare, decode, accuracy, zones, export.

Offline: no rospy, no ROS master. Exit codes: 0 done; 1 in --strict mode when an input row or file was left
out; 2 bad input or options, or nothing to assess, with ONE line on stderr naming the file (line and column
where there is one) and what to do. Options and input files are checked before any bag or database is read.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from inventory_assessment import inputs as rd
from inventory_assessment.assessment import (
    BASELINES,
    assess,
    decode_summary,
    task_ground_truth_accuracy,
    task_zone_results_from_file,
)
from inventory_assessment.epc import decode_epc, normalise_epc
from inventory_assessment.issues import InputError, IssueLog
from inventory_assessment.report import assessment_from_dict, merit_table_text, write_report


def _zone_path(text):
    """'ZONE=PATH' or 'PATH' -> (zone, path)."""
    if "=" in text and not os.path.exists(text):
        zone, path = text.split("=", 1)
        if zone and os.sep not in zone:
            return zone, path
    return "", text


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit 2), like every other bad input."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _RefusedError(Exception):
    """Bad options or input: the one line to print (exit 2)."""


def _build_parser():
    p = _Parser(prog="inventory-assessment", description=__doc__.split("\n")[0] +
                                " Thesis §5.1: baselines, accuracies and figures of merit of RFID inventories.")
    sub = p.add_subparsers(dest="command", required=True)

    a = sub.add_parser("assess", help="compute baselines, accuracies and figures of merit; write the report",
                       description="Read robot and handheld rounds and the reference data sets, compute eqs 5.1 to "
                       "5.19 per zone and write report.html, CSV exports, alleged_misses.csv and assessment.json.")
    a.add_argument("--robot-db", metavar="PATH", help="task database (SQLite): one robot round per task and zone")
    a.add_argument("--task", type=int, action="append", metavar="ID", help="only these task ids (repeatable)")
    a.add_argument("--robot-bag", action="append", default=[], metavar="[ZONE=]BAG",
                   help="a bag with /rfid/reads (advanrobot_msgs/TagReadArray): one robot round (repeatable)")
    a.add_argument("--robot-csv", action="append", default=[], metavar="[ZONE=]CSV",
                   help="a robot round as a CSV of EPCs (repeatable)")
    a.add_argument("--handheld", action="append", default=[], metavar="[ZONE=]CSV",
                   help="a handheld round: CSV of EPCs, timestamps optional, zone column optional (repeatable)")
    a.add_argument("--rounds", metavar="CSV", help="durations/distances of rounds: device, round, zone, duration_s, "
                   "distance_m, start_s")
    a.add_argument("--zones", metavar="CSV", help="product types of each zone (Z): zone, sku")
    a.add_argument("--perpetual", metavar="CSV", help="perpetual inventory (P): sku, quantity")
    a.add_argument("--verification", metavar="CSV", help="manual verification of the alleged misses: sku or epc, "
                   "found, readable (the alleged_misses.csv of a previous run, filled in)")
    a.add_argument("--layout", metavar="CSV", help="zone, area_m2, aisle_length_m (one row per aisle, summed)")
    a.add_argument("--ground-truth", metavar="CSV", help="true items (simulation): epc, zone, x, y, z")
    a.add_argument("--baseline", choices=("auto", *BASELINES), default="auto",
                   help="baseline for speeds, densities and curves (auto: verified, else filtered, else raw)")
    a.add_argument("--table-mode", choices=("best", "mean"), default="best",
                   help="Table 5.6 from each device's best round (as the thesis) or the mean of its rounds")
    a.add_argument("--title", default="Inventory assessment")
    a.add_argument("--out", required=True, metavar="DIR", help="output directory")
    a.add_argument("--strict", action="store_true", help="exit 1 if any input row or file was left out")
    a.add_argument("--no-plots", action="store_true", help="no PNG plots (faster on large batches)")

    r = sub.add_parser("report", help="re-render the report of an assessment.json",
                       description="Write report.html and the CSV exports again from an assessment.json.")
    r.add_argument("assessment", help="assessment.json written by `assess`")
    r.add_argument("--out", required=True, metavar="DIR")
    r.add_argument("--title", default="Inventory assessment")
    r.add_argument("--table-mode", choices=("best", "mean"), default="best")
    r.add_argument("--no-plots", action="store_true", help="no PNG plots")

    c = sub.add_parser("compare", help="print the robot-vs-handheld table (Table 5.6 layout)",
                       description="Print, per zone, the figures of merit of robot and handheld laid out like "
                       "Table 5.6, from an assessment.json.")
    c.add_argument("assessment", help="assessment.json written by `assess`")
    c.add_argument("--zone", action="append", help="only these zones")
    c.add_argument("--table-mode", choices=("best", "mean"), default="best")

    d = sub.add_parser("decode", help="decode EPCs to scheme and SKU (GS1 TDS, through epcpy)",
                       description="Decode hex EPCs (arguments, or one per line on stdin) to scheme, SKU and pure "
                       "identity URI; a code that is not a GS1 EPC is counted under its own code and said so.")
    d.add_argument("epc", nargs="*", help="hex EPCs; none: read stdin")
    d.add_argument("--json", action="store_true", help="one JSON object per line")

    g = sub.add_parser("accuracy", help="accuracy of a task of the task database against a ground truth",
                       description="Accuracy of the robot inventory of a task (per zone) against the true items "
                       "(simulation: the world's items), as the task manager attaches it.")
    _task_of_a_database(g)
    g.add_argument("--ground-truth", required=True, metavar="CSV")

    z = sub.add_parser("zones", help="what each zone of a task found: the numbers every tool shows",
                       description="Per zone of a task of the task database: the items read there, the zone's own "
                       "items (by the site's product filter or expected list), the items of other zones seen from "
                       "there, and the accuracy against the expected list or --ground-truth "
                       "(inventory_assessment.zone_result).")
    _task_of_a_database(z)
    z.add_argument("--ground-truth", metavar="CSV", help="true items (epc, zone): each zone's reference instead of "
                   "the site's expected list")
    z.add_argument("--json", action="store_true", help="one JSON object per zone, one per line")

    x = sub.add_parser("export", help="a task's store reports: items, missing, wrong zone (CSV) and report.html",
                       description="Write, for a task of the task database, items.csv (every item found), "
                       "missing.csv (against each zone's expected list, else its previous inventory), "
                       "wrong_zone.csv (items read only outside their zone) and report.html with its plots "
                       "(inventory_assessment.store_report). UTF-8 CSV with a header row, ISO 8601 UTC dates.")
    _task_of_a_database(x)
    x.add_argument("--out", required=True, metavar="DIR", help="output directory")
    return p


def _task_of_a_database(parser):
    """The options naming one task of the task manager's database (accuracy, zones, export)."""
    parser.add_argument("--robot-db", required=True, metavar="PATH")
    parser.add_argument("--task", type=int, required=True, metavar="ID")


def _read_inputs(args, log):
    rounds, given = [], {}
    if args.robot_db:
        rounds += rd.read_task_db(args.robot_db, log, args.task)
        given["robot"] = f"task database {args.robot_db}"
    for spec in args.robot_bag:
        zone, path = _zone_path(spec)
        rounds += rd.read_bag(path, log, zone)
        given["robot"] = ", ".join(filter(None, [given.get("robot"), path]))
    for spec in args.robot_csv:
        zone, path = _zone_path(spec)
        rounds += rd.read_epc_csv(path, rd.ROBOT, log, zone)
        given["robot"] = ", ".join(filter(None, [given.get("robot"), path]))
    for spec in args.handheld:
        zone, path = _zone_path(spec)
        try:
            rounds += rd.read_epc_csv(path, rd.HANDHELD, log, zone)
            given["handheld"] = ", ".join(filter(None, [given.get("handheld"), path]))
        except InputError as exc:  # one bad handheld file does not stop the others; the report says so
            log.issues.append(exc.issue)
    if args.rounds:
        rd.apply_rounds_metadata(rounds, rd.read_rounds_csv(args.rounds, log))
    zones = rd.read_zones_csv(args.zones, log) if args.zones else None
    if zones is not None:
        given["zones"] = args.zones
    known = set().union(*zones.values()) if zones else None
    perpetual = rd.read_perpetual_csv(args.perpetual, log, known).quantities if args.perpetual else None
    if perpetual is not None:
        given["perpetual"] = args.perpetual
    verification = None
    if args.verification:
        sku_zones = {}
        for z, skus in (zones or {}).items():
            for s in skus:
                sku_zones.setdefault(s, set()).add(z)
        verification = rd.read_verification_csv(args.verification, log, sku_zones)
        given["verification"] = args.verification
    layout = rd.read_layout_csv(args.layout, log) if args.layout else None
    if layout is not None:
        given["layout"] = args.layout
    gt = rd.read_ground_truth(args.ground_truth, log) if args.ground_truth else None
    if gt is not None:
        given["ground_truth"] = args.ground_truth
    return rounds, zones, perpetual, verification, layout, gt, given


def _check_file(path, option):
    if os.path.isdir(path):
        raise _RefusedError(f"{option} {path}: is a folder; give a file")
    if not os.path.isfile(path):
        raise _RefusedError(f"{option} {path}: no such file; check the path")


def _check_assess_options(args):
    """Every input file exists and the output folder can be made, before anything is read."""
    specs = [("--robot-bag", s) for s in args.robot_bag] + [("--robot-csv", s) for s in args.robot_csv] + \
        [("--handheld", s) for s in args.handheld]
    if not specs and not args.robot_db:
        raise _RefusedError("no robot or handheld rounds to assess; give --robot-db, --robot-bag, --robot-csv or "
                            "--handheld")
    if args.robot_db:
        _check_file(args.robot_db, "--robot-db")
    if args.task and not args.robot_db:
        raise _RefusedError("--task selects tasks of --robot-db; give --robot-db too")
    for option, spec in specs:
        _check_file(_zone_path(spec)[1], option)
    for option in ("rounds", "zones", "perpetual", "verification", "layout", "ground_truth"):
        path = getattr(args, option)
        if path:
            _check_file(path, "--" + option.replace("_", "-"))
    if args.robot_bag and not args.robot_db and not args.robot_csv and not args.handheld and not args.zones \
            and len(args.robot_bag) > 1 and not all(_zone_path(s)[0] for s in args.robot_bag):
        raise _RefusedError("several --robot-bag without a zone: give each as ZONE=BAG (a bag has no zone column), or "
                            "--zones")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise _RefusedError(f"--out {args.out}: is a file; give a folder")


def _cmd_assess(args):
    _check_assess_options(args)
    log = IssueLog()
    try:
        rounds, zones, perpetual, verification, layout, gt, given = _read_inputs(args, log)
    except InputError as exc:
        raise _RefusedError(str(exc)) from exc
    if not rounds:
        first = f"; first: {log.issues[0]}" if log.issues else ""
        raise _RefusedError(f"no robot or handheld rounds to assess: {len(log)} input(s) left out{first}")
    a = assess(rounds, zones, perpetual, verification, layout, gt, args.baseline, log, given)
    if not a.zones:
        left = [i for i in a.issues if i.column == "zone"] or list(a.issues)
        first = f" ({left[0]})" if left else ""
        raise _RefusedError(f"nothing assessed: every round was left out{first}; give each round a zone (ZONE=PATH, a "
                            "zone column, or --zones)")
    paths = write_report(a, args.out, args.title, args.table_mode, plots=not args.no_plots)
    for z in sorted(a.zones):
        print(merit_table_text(a.zones[z], args.table_mode))
        print()
    for i in a.issues:
        print(f"note: {i}", file=sys.stderr)
    print(f"report: {paths['html']}  ({len(a.issues)} input issues, listed in the report)")
    return 1 if args.strict and a.issues else 0


def _load(path):
    _check_file(path, "assessment")
    try:
        with open(path, encoding="utf-8") as f:
            return assessment_from_dict(json.load(f))
    except json.JSONDecodeError as exc:
        raise _RefusedError(f"{path}:{exc.lineno}: column {exc.colno}: not JSON ({exc.msg}); give an assessment.json "
                            "written by `assess`") from exc
    except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError) as exc:
        raise _RefusedError(f"{path}: not an assessment.json written by `assess` ({type(exc).__name__}: {exc}); "
                            "run `assess` again") from exc


def _cmd_report(args):
    a = _load(args.assessment)
    print(f"report: {write_report(a, args.out, args.title, args.table_mode, plots=not args.no_plots)['html']}")
    return 0


def _cmd_compare(args):
    a = _load(args.assessment)
    if args.zone and not set(args.zone) & set(a.zones):
        raise _RefusedError(f"--zone {', '.join(args.zone)}: not in {args.assessment}; it has "
                            f"{', '.join(sorted(a.zones))}")
    for z in sorted(a.zones):
        if not args.zone or z in args.zone:
            print(merit_table_text(a.zones[z], args.table_mode))
            print()
    return 0


def _cmd_decode(args):
    if args.epc:
        epcs = args.epc
    else:
        try:
            epcs = [line.strip() for line in sys.stdin if line.strip()]
        except UnicodeDecodeError as exc:
            raise _RefusedError(f"stdin: byte 0x{exc.object[exc.start]:02x} is not UTF-8 text; give one hex EPC a "
                                "line") from exc
    bad = []
    for n, text in enumerate(epcs, start=1):
        if normalise_epc(text) is None:
            bad.append((n, text))
            print(f"{text}\t-\t-\t-\tnot hexadecimal" if not args.json else
                  json.dumps({"epc": text, "kind": None, "note": "not hexadecimal"}))
            continue
        d = decode_epc(text)
        if args.json:
            print(json.dumps({"epc": d.epc, "kind": d.kind, "scheme": d.scheme, "sku": d.sku, "uri": d.uri,
                              "note": d.note}))
        else:
            print(f"{d.epc}\t{d.scheme or '-'}\t{d.sku}\t{d.uri or '-'}\t{d.note}")
    if bad:
        raise _RefusedError(f"{len(bad)} of {len(epcs)} inputs are not hexadecimal EPCs (the first, number "
                            f"{bad[0][0]}: '{bad[0][1][:40]}'); give hex digits only")
    if len(epcs) > 1 and not args.json:
        summary = ", ".join(f"{n} {kind}{'/' + scheme if scheme else ''}"
                            for (kind, scheme), n in decode_summary([e for e in epcs if normalise_epc(e)]).items())
        print(f"# {summary}", file=sys.stderr)
    return 0


def _cmd_accuracy(args):
    _check_file(args.robot_db, "--robot-db")
    _check_file(args.ground_truth, "--ground-truth")
    try:
        res = task_ground_truth_accuracy(args.robot_db, args.task, args.ground_truth)
    except InputError as exc:
        raise _RefusedError(str(exc)) from exc
    if not res:
        raise _RefusedError(f"task {args.task} has no inventory rows in {args.robot_db}; list the tasks with "
                            "`sqlite3 DB 'select distinct task_id from inventories'`")
    for zone, g in sorted(res.items()):
        acc = "–" if g.accuracy is None else f"{100 * g.accuracy:.2f} %"
        print(f"task {args.task} zone {zone or '(all)'}: accuracy {acc} ({g.identified}/{g.ground_truth}), "
              f"missed {len(g.missed)}, out of scope {g.out_of_scope}")
    return 0


def _cmd_zones(args):
    log = IssueLog()
    try:
        gt = rd.read_ground_truth(args.ground_truth, log) if args.ground_truth else None
        results = task_zone_results_from_file(args.robot_db, args.task, gt)
    except InputError as exc:
        raise _RefusedError(str(exc)) from None
    if not results:
        raise _RefusedError(f"task {args.task} recorded no zones in {args.robot_db} (not an inventory mission, or "
                            "recorded before per-zone results)")
    for r in results:
        counts = r.counts()
        if args.json:
            print(json.dumps({**counts, "note": r.note}))
            continue
        line = f"task {args.task} zone {r.zone}: read {counts['items_raw']}"
        if r.own is None:
            line += f"; {r.note}"
        else:
            line += f", own {counts['items_own']} ({r.filter}), other zones' {counts['items_other']}"
            if r.reference is not None:
                line += (f", found {counts['found']} of {counts['expected']} expected "
                         f"({counts['accuracy_pct']:.2f} %), missing {counts['missing']}")
        print(line)
    return 0


def _cmd_export(args):
    import sqlite3

    from inventory_assessment import store_report

    if not os.path.isfile(args.robot_db):
        raise _RefusedError(f"{args.robot_db}: no such task database; check the path")
    con = sqlite3.connect(f"file:{args.robot_db}?mode=ro", uri=True)
    try:
        report = store_report.load(con, args.task)
    except sqlite3.Error as exc:
        raise _RefusedError(f"{args.robot_db}: cannot read the task database ({exc})") from None
    finally:
        con.close()
    if report is None:
        raise _RefusedError(f"no task {args.task} in {args.robot_db}")
    os.makedirs(args.out, exist_ok=True)
    for name in store_report.EXPORTS:
        with open(os.path.join(args.out, f"{name}.csv"), "w", encoding="utf-8", newline="") as f:
            f.write(report.csv(name))
    with open(os.path.join(args.out, "report.html"), "w", encoding="utf-8") as f:
        f.write(report.html({name: f"{name}.csv" for name in store_report.EXPORTS}))
    print(f"report: {os.path.join(args.out, 'report.html')} ({len(report.items())} items, {len(report.missing())} "
          f"missing, {len(report.wrong_zone())} in the wrong zone)")
    return 0


def main(argv=None):
    """Run one subcommand; bad input is one line on stderr and exit status 2 (see the module docstring)."""
    args = _build_parser().parse_args(argv)
    try:
        return {"assess": _cmd_assess, "report": _cmd_report, "compare": _cmd_compare, "decode": _cmd_decode,
                "accuracy": _cmd_accuracy, "zones": _cmd_zones, "export": _cmd_export}[args.command](args)
    except (_RefusedError, InputError) as exc:
        print(f"inventory-assessment {args.command}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. the output folder cannot be written
        print(f"inventory-assessment {args.command}: {' '.join(str(exc).split())}; check the paths and permissions",
              file=sys.stderr)
        return 2
