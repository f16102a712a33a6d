"""The `rfid-location` command: import-log, import-csv, cluster, sweep, train, locate, evaluate, plot.

Every subcommand writes CSV and JSON (through a temp file renamed at the end) into --out-dir and prints a short
summary. Exit status: 0 done; 2 bad input or options, with ONE line on stderr naming the file (and line and column
where there is one) and what to do. Options and input files are checked before any bag is read.
"""
from __future__ import annotations

import argparse
import importlib
import itertools
import json
import os
import sys
import time

import numpy as np
from tqdm import tqdm

from . import bayes, clustering, readpoints, references, shelves, tuning
from .bag import POSE_SOURCES, read_run
from .data import LocationError, load_ground_truth, require_moving_antenna, write_csv, write_json
from .similarity import COEFFICIENTS, condensed_distances
from .streams import bin_streams

TABLE_6_5_BIN_WIDTHS = (0.5, 1, 3, 5, 9, 12, 15, 18, 21)
#: the commands that learn from or locate against the antenna poses: a recording whose poses never change is refused
POSE_COMMANDS = ("train", "locate", "evaluate")


class _LazyModule:
    """A module imported on first use: `cluster` need not pay for matplotlib (half a second) that only the
    figures use. Holds only the name; the module itself is cached by Python's import system."""

    def __init__(self, name):
        self._name = name

    def __getattr__(self, attr):
        return getattr(importlib.import_module(self._name, __package__), attr)


plots = _LazyModule(".plots")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (exit 2), like every other bad input."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _floats(text, name="list"):
    try:
        out = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise LocationError(f"--{name} '{text}': expected numbers separated by commas, e.g. 0.6,1.2") from None
    if not out or not all(np.isfinite(out)) or min(out) <= 0:
        raise LocationError(f"--{name} '{text}': expected positive numbers separated by commas, e.g. 0.6,1.2")
    return out


def _ints(text, name="list"):
    try:
        out = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise LocationError(f"--{name} '{text}': expected whole numbers separated by commas, e.g. 1,5,10") from None
    if not out or min(out) < 1:
        raise LocationError(f"--{name} '{text}': expected whole numbers >= 1 separated by commas, e.g. 1,5,10")
    return out


def _words(text):
    return [v.strip() for v in text.split(",") if v.strip()]


def _bag_args(p):
    p.add_argument("bag", help="ROS 1 bag with /rfid/reads, /tf_static and /tf (or /amcl_pose)")
    p.add_argument("--pose-source", choices=POSE_SOURCES, default="tf",
                   help="robot pose from /tf (map->odom->base_footprint) or /amcl_pose (default: tf)")
    p.add_argument("--max-gap", type=float, default=1.0, help="longest gap between poses to interpolate [s]")
    p.add_argument("--out-dir", default="out/location", help="directory for results (default: out/location)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")


def _run(args, path=None):
    """The shared loading path of the bag commands: read the bag, print its notes (e.g. a constant phase column)
    and counts, and refuse for train/locate/evaluate a recording whose antenna poses never change."""
    path = path or args.bag
    run = read_run(path, pose_source=args.pose_source, max_gap_s=args.max_gap, progress=not args.quiet)
    for note in run.notes:
        print(f"note: {note}")
    s = run.summary()
    print(f"{path}: {s['reads']} reads of {s['tags']} tags on {len(s['antennas'])} antennas"
          + (f"; skipped {s['skipped_total']} reads without a pose: {s['skipped_reads']}" if s["skipped_total"]
             else ""))
    if args.command in POSE_COMMANDS:
        require_moving_antenna(run.reads, path, args.command)
    return run


def _known_epcs(run, gt, gt_path, at_least=1):
    """The bag's EPCs found in the ground truth; the others are counted and said, and none at all is refused."""
    epcs = np.unique(run.reads.epc)
    known = gt.lookup(epcs) >= 0
    if known.sum() < at_least:
        example = f" (e.g. {epcs[~known][0]} is not in it)" if (~known).any() else ""
        raise LocationError(f"{known.sum()} of the bag's {len(epcs)} tags are in the ground truth '{gt_path}' (needs "
                            f"{at_least}); check that the ground truth belongs to this bag{example}")
    if not known.all():
        print(f"{int((~known).sum())} of the bag's {len(epcs)} tags are not in the ground truth '{gt_path}': left out")
    return epcs[known]


def _check_file(path, option):
    if not path:
        return
    if os.path.isdir(path):
        raise LocationError(f"{option} '{path}' is a folder; give a file")
    if not os.path.isfile(path):
        raise LocationError(f"{option} '{path}' does not exist; check the path")


def _check_out_file(path, option):
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise LocationError(f"the folder of {option} '{path}' does not exist; create it or give another path")


_POSITIVE = ("max_gap", "bin_width", "resolution", "slot", "phase_max_dt", "candidate_radius")
_NOT_NEGATIVE = ("k", "max_blocks", "strongest", "max_tags", "phase_kappa", "candidate_resolution", "sku_prefix_digits",
                 "top", "d_max", "seed", "read_point_sigma_z", "read_point_sigma_xy")


def check_options(args):
    """Refuse bad option values and missing input files before any bag is read (LocationError)."""
    opts = vars(args)
    for name in _POSITIVE + _NOT_NEGATIVE:
        v = opts.get(name)
        if v is None:
            continue
        if not np.isfinite(v):
            raise LocationError(f"--{name.replace('_', '-')} {v}: expected a finite number")
        positive = name in _POSITIVE
        if (positive and v <= 0) or (not positive and v < 0):
            bound = "> 0" if positive else ">= 0"
            raise LocationError(f"--{name.replace('_', '-')} {v}: must be {bound}")
    if opts.get("read_point_offset") is not None and not np.isfinite(opts["read_point_offset"]):
        raise LocationError(f"--read-point-offset {opts['read_point_offset']}: expected a finite number")
    for name in ("k_min", "phase_subdivision"):
        if opts.get(name) is not None and opts[name] < 1:
            raise LocationError(f"--{name.replace('_', '-')} {opts[name]}: must be >= 1")
    if opts.get("top") == 0:
        raise LocationError("--top 0: must be >= 1")
    for name in ("bin_widths", "d_max_values"):
        if opts.get(name) is not None:
            _floats(opts[name], name.replace("_", "-"))
    if opts.get("k_values") is not None:
        _ints(opts["k_values"], "k-values")
    for name, known in (("coefficients", COEFFICIENTS), ("methods", clustering.METHODS),
                        ("likelihoods", bayes.LIKELIHOODS)):
        if opts.get(name) is not None:
            words = [w.strip() for w in opts[name].split(",") if w.strip()]
            bad = [w for w in words if w not in known and _clustering_alias(name, w) not in known]
            if not words or bad:
                raise LocationError(f"--{name} '{opts[name]}': {', '.join(bad) or 'empty'} not among "
                                    f"{', '.join(known)}")
    if opts.get("method") is not None:
        try:
            clustering.method_name(args.method)
        except (KeyError, ValueError):
            raise LocationError(f"--method '{args.method}' unknown; use one of {', '.join(clustering.METHODS)}") \
                from None
    if args.command == "import-log":
        _check_file(args.log, "LOG")
        for name in ("items", "transforms", "antenna_poses"):
            _check_file(opts[name], f"--{name.replace('_', '-')}")
        _check_out_file(args.bag, "--bag")
        if bool(args.items) != bool(args.ground_truth):
            raise LocationError("--items and --ground-truth go together: the items file is converted into the "
                                "ground truth")
        if args.ground_truth:
            _check_out_file(args.ground_truth, "--ground-truth")
        return
    if args.command == "import-csv":
        for name in ("reads", "poses", "transforms", "items"):
            _check_file(opts[name], f"--{name}")
        _check_out_file(args.bag, "--bag")
        _check_out_file(args.ground_truth, "--ground-truth")
        return
    if args.command == "plot" and args.kind == "model":
        _check_file(args.model, "--model")
    else:
        _check_file(opts.get("bag"), "BAG")
        _check_file(opts.get("ground_truth"), "--ground-truth")
    if args.command == "locate":
        _check_file(args.model, "--model")
    if opts.get("shelves"):
        _check_file(args.shelves, "--shelves")
    if args.command == "train":
        _check_out_file(args.model, "--model")
    if args.command == "evaluate":
        _check_file(args.train_bag, "--train-bag")
    if args.command == "plot" and args.kind == "errors":
        _check_file(args.estimates, "--estimates")


def _clustering_alias(option, word):
    """The canonical name of a linkage method (ward.D2 -> ward); other words as they are."""
    if option != "methods":
        return word
    try:
        return clustering.method_name(word)
    except (KeyError, ValueError):
        return word


# ------------------------------------------------------------------------------------------- import-log / -csv
def cmd_import_log(args):
    from . import log_import

    s = log_import.import_log(args.log, args.bag, items_path=args.items, gt_path=args.ground_truth,
                              options=log_import.LogOptions(
                                  preset=args.preset, fmt=args.format, columns=args.column,
                                  time_unit=args.time_unit, phase_unit=args.phase_unit,
                                  frequency_unit=args.frequency_unit, channel_khz=args.channel_frequencies,
                                  pose=args.pose, yaw_unit=args.yaw_unit, reader=args.reader,
                                  transforms=args.transforms, antenna_poses=args.antenna_poses))
    for note in s["notes"]:
        print(f"note: {note}")
    print(json.dumps(s))
    return 0


def cmd_import_csv(args):
    from . import csv_import

    s = csv_import.import_csv(args.reads, args.poses, args.transforms, args.items, args.bag, args.ground_truth,
                              time_unit=args.time_unit)
    print(json.dumps(s))
    return 0


# ------------------------------------------------------------------------------------------- cluster
def _select(streams_epcs, gt, max_blocks, seed, only_known=True):
    row = gt.lookup(streams_epcs)
    keep = row >= 0 if only_known else np.ones(len(row), dtype=bool)
    keep &= np.array([bool(b) for b in gt.block[np.maximum(row, 0)]]) | ~keep
    if max_blocks:
        blocks = sorted(set(gt.block[row[keep]].tolist()))
        rng = np.random.default_rng(seed)
        chosen = set(rng.choice(blocks, size=min(max_blocks, len(blocks)), replace=False).tolist())
        keep &= np.isin(gt.block[np.maximum(row, 0)], list(chosen))
    return keep


def cluster_once(run, gt, coefficient, bin_width_s, method, k=None, max_blocks=0, seed=0):
    """Cluster the tags of a run; returns a dict with epcs, labels, linkage, blocks and scores."""
    epcs = np.unique(run.reads.epc)
    keep = _select(epcs, gt, max_blocks, seed)
    epcs = epcs[keep]
    if len(epcs) < 2:
        raise LocationError(f"only {len(epcs)} tag(s) of the bag have a block in the ground truth; clustering needs "
                            "2 or more (fill the 'block' column)")
    st = bin_streams(run.reads, bin_width_s, epcs=epcs)
    blocks = gt.block[gt.lookup(epcs)]
    k = k or len(set(blocks.tolist()))
    d = condensed_distances(st.counts, coefficient)
    labels, Z = clustering.cluster(d, k, method)
    scores = clustering.evaluate_memberships(blocks, labels)
    return {"epcs": epcs, "labels": labels, "Z": Z, "blocks": blocks, "k": k, "scores": scores}


CLUSTER_MODES = ("auto", "dendrogram", "direct", "nearest_reference", "strongest_read")


def _cluster_candidate(args, refs, n_blocks):
    """The candidate the options name, or None for `auto` (which then chooses from the references)."""
    fixed = any(v is not None for v in (args.coefficient, args.bin_width, args.method)) or args.k or _points(args)
    mode = args.mode if args.mode != "auto" or not fixed else "dendrogram"  # the thesis' options: its dendrogram
    if mode == "auto":
        return None
    coef = args.coefficient or ("BCn" if mode == "nearest_reference" else "SMC")
    if mode == "dendrogram" and coef == "BCn":
        raise LocationError("--coefficient BCn is for --mode direct/nearest_reference; a dendrogram needs one of "
                            f"{', '.join(COEFFICIENTS)}")
    bw = args.bin_width if args.bin_width is not None else (0.5 if mode == "nearest_reference" else 9.0)
    k = args.k or (n_blocks if mode == "dendrogram" else 0)  # the thesis cuts at the ground truth's blocks
    if _points(args) and mode != "dendrogram":
        raise LocationError("--read-point-sigma-z/-xy weight a dendrogram's distances; give --mode dendrogram (or no "
                            f"--mode), not --mode {mode}")
    return references.Candidate(mode, coef, bw, clustering.method_name(args.method or "average"), k,
                                sigma_z=args.read_point_sigma_z, sigma_xy=args.read_point_sigma_xy,
                                offset_m=args.read_point_offset)


def _points(args):
    """Whether the read-point kernel is asked for (either sigma > 0)."""
    return bool(args.read_point_sigma_z or args.read_point_sigma_xy)


def _read_point_kernel(args, run, epcs, refs):
    """The read-point kernel of `sweep` (None when off) and the boresight distance it used [m]."""
    if not _points(args):
        return None, None
    offset = args.read_point_offset if args.read_point_offset is not None else \
        readpoints.boresight_offset(run.reads, refs.epc, refs.position)
    pts = readpoints.read_points(run.reads, epcs, offset)
    if not np.isfinite(pts).all(axis=1).any():
        raise LocationError(f"{args.bag}: no read has an antenna pose, so there are no read points; leave out "
                            "--read-point-sigma-z/-xy on a recording without poses")
    return readpoints.kernel(pts, args.read_point_sigma_z, args.read_point_sigma_xy), offset


def _assignment_summary(epcs, labels, blocks_given, pos, gt):
    """Scores of one result against the ground truth, on the tags that are not references (evaluation only)."""
    row = gt.lookup(epcs)
    nonref = ~gt.reference[row]
    true = gt.block[row]
    err = np.linalg.norm(pos - gt.position[row], axis=1)
    same = [bool(b) and b == t for b, t in zip(blocks_given[nonref], true[nonref])]
    adj = [bool(b) and references._adjacent(b, t) for b, t in zip(blocks_given[nonref], true[nonref])]
    n = int(nonref.sum())
    return {"non_reference_tags": n, "located": int(np.isfinite(err[nonref]).sum()),
            "same_block": round(float(np.mean(same)), 4) if n else None,
            "block_or_adjacent_3d": round(float(np.mean(adj)), 4) if n else None,
            "error": bayes.error_summary(err[nonref]),
            "scores": clustering.evaluate_memberships(true, labels)}


def _result_line(name, s):
    e = s["error"]
    # `3d` exists only where the blocks' adjacency is known (rack:side:row:column); free-form blocks give `strict`
    membership = "3d" if "3d" in s["scores"] else "strict"
    sc = s["scores"][membership]
    return (f"{name:34s} F1 {membership} {sc['f1']:.3f} purity {sc['purity']:.3f} | non-reference "
            f"tags in their block {s['same_block'] or 0:.3f}, block or one away {s['block_or_adjacent_3d'] or 0:.3f}, "
            f"located {s['located']}/{s['non_reference_tags']}, error mean {e.get('mean_m', float('nan')):.2f} m")


def _clustered_epcs(args, run, gt):
    """The tags `cluster` and `sweep` group: read in the run, with a block in the ground truth (`--max-blocks`)."""
    _known_epcs(run, gt, args.ground_truth, 2)
    epcs = np.unique(run.reads.epc)
    epcs = epcs[_select(epcs, gt, args.max_blocks, args.seed)]
    if len(epcs) < 2:
        raise LocationError(f"only {len(epcs)} tag(s) of the bag have a block in the ground truth; clustering needs "
                            "2 or more (fill the 'block' column)")
    return epcs


def cmd_cluster(args):
    gt = load_ground_truth(args.ground_truth)
    run = _run(args)
    epcs = _clustered_epcs(args, run, gt)
    refs = references.ReferenceSet.from_ground_truth(gt, epcs)
    cand = _cluster_candidate(args, refs, len(set(gt.block[gt.lookup(epcs)].tolist())))
    if len(refs) < (2 if cand is None else 1):
        raise LocationError(f"{len(refs)} reference tag(s) of '{args.ground_truth}' were read in the bag; "
                            f"{'auto needs 2' if cand is None else 'locating needs 1'} or more (set reference=1 on "
                            "tags of known block and position) or give --mode dendrogram with --coefficient, "
                            "--bin-width and --method")
    if cand is not None and (cand.sigma_z or cand.sigma_xy) and \
            not np.all(np.isfinite(run.reads.position), axis=1).any():
        raise LocationError(f"{args.bag}: no read has an antenna pose, so there are no read points; leave out "
                            "--read-point-sigma-z/-xy on a recording without poses")
    t = time.time()
    choice = None
    if cand is None:
        choice = references.choose(run.reads, epcs, refs, references.AutoSpace(dendrogram=not args.no_dendrograms))
        cand = choice.chosen
    labels, pos, blk = references.apply(cand, run.reads, epcs, refs)
    elapsed = time.time() - t
    result = _assignment_summary(epcs, labels, blk, pos, gt)
    baselines = {}
    for b in (references.Candidate("nearest_reference", "BCn", 0.5), references.Candidate("strongest_read")):
        bl, bp, bb = references.apply(b, run.reads, epcs, refs)
        baselines[b.name()] = _assignment_summary(epcs, bl, bb, bp, gt)
    pseudo = {r[0]: r for r in clustering.pseudo_location(labels, epcs, args.sku_prefix_digits)}
    row = gt.lookup(epcs)
    blocks = gt.block[row]
    err = np.linalg.norm(pos - gt.position[row], axis=1)
    rows = []
    for i, e in enumerate(epcs.tolist()):
        p = pseudo[e]
        rows.append([e, int(labels[i]), blocks[i], blk[i], *(f"{v:.3f}" for v in pos[i]), f"{err[i]:.3f}", p[2], p[3],
                     int(p[5]), int(gt.reference[row[i]])])
    os.makedirs(args.out_dir, exist_ok=True)
    write_csv(os.path.join(args.out_dir, "clusters.csv"),
              ["epc", "cluster", "true_block", "located_block", "x", "y", "z", "error_m", "sku", "cluster_sku",
               "flagged_misplaced", "reference"], rows)
    if choice is not None:
        write_csv(os.path.join(args.out_dir, "auto_choice.csv"),
                  ["rank", "candidate", "mode", "coefficient", "bin_width_s", "method", "k", "loro_mean_m",
                   "located", "adjacent_or_same", "references"],
                  [[i + 1, c.name(), c.mode, c.coefficient, c.bin_width_s, c.method, c.k, round(s.mean_m, 4),
                    s.located, s.adjacent, s.references] for i, (c, s) in enumerate(choice.table)])
    summary = {"bag": args.bag, "mode": cand.mode, "candidate": cand.as_dict(), "coefficient": cand.coefficient,
               "bin_width_s": cand.bin_width_s, "method": cand.method, "k": int(labels.max()) if len(labels) else 0,
               "tags": len(epcs), "references": len(refs), "scores": result["scores"], "result": result,
               "baselines": baselines, "auto": choice.as_dict() if choice is not None else None,
               "seconds": round(elapsed, 3),
               "flagged_misplaced": int(sum(r[-2] for r in rows)), "skipped_reads": run.skipped}
    write_json(summary, os.path.join(args.out_dir, "cluster.json"))
    if args.dendrogram:
        _cluster_dendrogram(args, run, epcs, blocks, cand, choice)
    if choice is not None:
        print(f"auto chose {cand.name()}: {choice.why}")
        for i, (c, s) in enumerate(choice.table[:5]):
            print(f"  {i + 1}. {c.name():40s} LORO {s.mean_m:.3f} m, {s.adjacent}/{s.references} in their block "
                  f"or one away")
    print(_result_line(cand.name(), result))
    for name, s in baselines.items():
        print(_result_line(f"baseline {name}", s))
    for m, s in result["scores"].items():
        print(f"membership {m:6s}: F1 {s['f1']:.3f}  P {s['precision']:.3f}  R {s['recall']:.3f}  "
              f"purity {s['purity']:.3f}")
    print(f"results in {args.out_dir}/clusters.csv, cluster.json" + (", auto_choice.csv" if choice else ""))
    return 0


def _cluster_dendrogram(args, run, epcs, blocks, cand, choice):
    """dendrogram.png of the chosen candidate, or of the best dendrogram auto scored when it chose another way."""
    dend = cand if cand.mode == "dendrogram" else next(
        (c for c, _ in (choice.table if choice else []) if c.mode == "dendrogram"), None)
    if dend is None:
        print("no dendrogram: the result is a direct assignment and no dendrogram was scored")
        return
    refs = references.ReferenceSet.from_ground_truth(load_ground_truth(args.ground_truth), epcs)
    _, Z = clustering.cluster(references.dendrogram_distances(dend, run.reads, epcs, refs), dend.k, dend.method)
    plots.dendrogram(Z, epcs, blocks, dend.k, os.path.join(args.out_dir, "dendrogram.png"), dend.name())


# ------------------------------------------------------------------------------------------- sweep
def cmd_sweep(args):
    gt = load_ground_truth(args.ground_truth)
    run = _run(args)
    epcs = _clustered_epcs(args, run, gt)
    blocks = gt.block[gt.lookup(epcs)]
    k = args.k or len(set(blocks.tolist()))
    combos = list(itertools.product(_floats(args.bin_widths), _words(args.coefficients)))
    methods = _words(args.methods)
    refs = references.ReferenceSet.from_ground_truth(gt, epcs)
    miss = references.miss_distance(refs)
    kern, offset = _read_point_kernel(args, run, epcs, refs)
    suffix = f"_points_z{args.read_point_sigma_z:g}_xy{args.read_point_sigma_xy:g}" if kern is not None else ""
    rows, label_columns, names = [], [], []
    bar = tqdm(total=len(combos) * len(methods), desc="sweep", disable=args.quiet)
    for bw, coef in combos:
        st = bin_streams(run.reads, bw, epcs=epcs)
        d = readpoints.combine(condensed_distances(st.counts, coef), kern)
        for m in methods:
            labels, _ = clustering.cluster(d, k, m)
            loro = references.loro_labels(labels, epcs, refs, miss)  # the reference-based accuracy
            names.append(f"{coef}_{bw:g}s_{clustering.method_name(m)}{suffix}")
            label_columns.append(labels)
            for mem, s in clustering.evaluate_memberships(blocks, labels).items():
                rows.append([coef, bw, clustering.method_name(m), mem, round(s["precision"], 4),
                             round(s["recall"], 4), round(s["f1"], 4), round(s["purity"], 4),
                             round(loro.mean_m, 4), loro.adjacent, loro.located, loro.references, names[-1]])
            bar.update()
    bar.close()
    header = ["coefficient", "bin_width_s", "method", "membership", "precision", "recall", "f1", "purity",
              "loro_mean_m", "loro_adjacent_or_same", "loro_located", "references", "labels_column"]
    os.makedirs(args.out_dir, exist_ok=True)
    write_csv(os.path.join(args.out_dir, "sweep.csv"), header, rows)
    is_ref = gt.reference[gt.lookup(epcs)]
    write_csv(os.path.join(args.out_dir, "sweep_labels.csv"), ["epc", "true_block", "reference", *names],
              [[e, b, int(r), *(int(c[i]) for c in label_columns)]
               for i, (e, b, r) in enumerate(zip(epcs.tolist(), blocks.tolist(), is_ref.tolist()))])
    best = {}
    for mem in clustering.MEMBERSHIPS:
        r = sorted([x for x in rows if x[3] == mem], key=lambda x: (-x[6], -x[7]))[: args.top]
        best[mem] = [dict(zip(header, x)) for x in r]
        print(f"best for membership {mem}:")
        for x in r:
            print(f"  {x[0]:6s} bin {x[1]:5g} s  {x[2]:8s}  F1 {x[6]:.3f}  purity {x[7]:.3f}")
    by_refs = sorted([x for x in rows if x[3] == "3d"], key=lambda x: (x[8], -x[9]))[: args.top]
    if refs.epc.size:
        print(f"best by the {len(refs)} references alone (leave-one-reference-out distance; no other ground truth):")
        for x in by_refs:
            print(f"  {x[0]:6s} bin {x[1]:5g} s  {x[2]:8s}  LORO {x[8]:.3f} m  (3D F1 {x[6]:.3f})")
    write_json({"bag": args.bag, "k": k, "tags": len(epcs), "references": len(refs),
                "read_points": None if kern is None else {"sigma_z_m": args.read_point_sigma_z,
                                                           "sigma_xy_m": args.read_point_sigma_xy,
                                                           "offset_m": round(offset, 4)},
                "best": best,
                "best_by_references": [dict(zip(header, x)) for x in by_refs]},
               os.path.join(args.out_dir, "sweep.json"))
    return 0


# ------------------------------------------------------------------------------------------- train / locate
def _model_config(args):
    return bayes.ModelConfig(resolution_m=args.resolution, k_min=args.k_min, d_max_m=args.d_max,
                             slot_s=args.slot, phase_max_dt_s=args.phase_max_dt).validate()


def _phase_fit_text(model):
    f = model.phase_fit
    if f is None:
        return "phase: not learned (model from an older version)"
    return (f"phase of the references: {f.pairs} read pairs, mean resultant {f.resultant:.3f}, kappa {f.kappa:.2f}, "
            f"sign {f.sign:+.0f}" + ("" if f.kappa > 0 else " (too few pairs: --phase needs --phase-kappa)"))


def _locate_config(args, likelihood=None, negative=None, use_phase=None, strongest=None):
    return bayes.LocateConfig(likelihood=likelihood or args.likelihood or "uniform",
                              strongest=(args.strongest or 0) if strongest is None else strongest,
                              negative=args.negative if negative is None else negative,
                              phase=args.phase if use_phase is None else use_phase, phase_kappa=args.phase_kappa,
                              phase_subdivision=args.phase_subdivision).validate()


def cmd_train(args):
    gt = load_ground_truth(args.ground_truth)
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r and np.isfinite(p).all()}
    if not refs:
        raise LocationError(f"no reference tags with a position in '{args.ground_truth}': set reference=1 and "
                            "x, y, z on the training items")
    run = _run(args)
    if not np.isin(list(refs), run.reads.epc).any():
        raise LocationError(f"none of the {len(refs)} reference tags of '{args.ground_truth}' was read in the bag; "
                            "check that the ground truth belongs to this bag")
    model = bayes.train(run.reads, refs, _model_config(args), tf=run.tf, progress=not args.quiet)
    if model.count.sum() == 0:
        raise LocationError(f"none of the {int(np.isin(run.reads.epc, list(refs)).sum())} reads of reference tags "
                            "falls inside the detection model's grid around its antenna: the item positions of "
                            f"'{args.ground_truth}' and the antenna poses of the bag do not match (frames, units?); "
                            "no model written")
    os.makedirs(os.path.dirname(os.path.abspath(args.model)), exist_ok=True)
    tmp = args.model + ".part.npz"
    model.save(tmp)
    os.replace(tmp, args.model)
    s = {"model": args.model, "references": len(refs), "antennas": model.antennas,
         "reference_reads": int(model.count.sum()), "grid_shape": list(model.grid.shape),
         "informed_share": float(model.informed.mean()),
         "phase_fit": model.phase_fit.as_dict() if model.phase_fit else None}
    print(json.dumps(s))
    return 0


def _test_epcs(run, gt, exclude_references, max_tags, seed):
    epcs = np.unique(run.reads.epc)
    row = gt.lookup(epcs)
    if exclude_references:
        epcs = epcs[~((row >= 0) & gt.reference[np.maximum(row, 0)])]
    if max_tags and len(epcs) > max_tags:
        epcs = np.sort(np.random.default_rng(seed).choice(epcs, size=max_tags, replace=False))
    return epcs


def _load_model(path):
    import zipfile

    try:
        return bayes.DetectionModel.load(path)
    except (OSError, KeyError, ValueError, IndexError, TypeError, EOFError, zipfile.BadZipFile) as e:
        raise LocationError(f"--model '{path}' is not a model written by `rfid-location train` ({type(e).__name__}: "
                            f"{e}); train one") from e


def _cells_for(args, gt):
    """Candidate cells at a resolution: the rack boxes of --shelves, else the cells near the reference tags; never
    the cells of the items' true positions."""
    racks = shelves.load_racks(args.shelves) if args.shelves else None
    ref_pos = gt.position[gt.reference]

    def cells(resolution):
        if racks is not None:
            return shelves.rack_cells(racks, resolution)
        return shelves.reference_cells(ref_pos, resolution, args.candidate_radius)
    return cells


def _bayes_space(args, resolutions):
    """The auto space: every setting the options left open, a given one as a single value."""
    one = lambda v, default: default if v is None else (v,)  # noqa: E731
    return tuning.BayesSpace(resolutions=resolutions, k_values=one(args.k_min, tuning.AUTO_K),
                             d_max_values=one(args.d_max, tuning.AUTO_DMAX),
                             likelihoods=one(args.likelihood, bayes.LIKELIHOODS),
                             strongest=one(args.strongest, tuning.AUTO_STRONGEST),
                             estimates=tuning.ESTIMATES if args.estimate == "auto" else (args.estimate,))


def _auto_settings(args, train_reads, test_reads, gt, cells_for, base_cfg, resolutions):
    """(BayesSettings, BayesChoice or None): what the options give, the rest chosen from the references."""
    space = _bayes_space(args, resolutions)
    sizes = [len(space.resolutions), len(space.k_values), len(space.d_max_values), len(space.likelihoods),
             len(space.strongest), len(space.estimates)]
    if max(sizes) == 1:
        return tuning.BayesSettings(space.resolutions[0], space.k_values[0], space.d_max_values[0],
                                    space.likelihoods[0], space.strongest[0], space.estimates[0]), None
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r}
    try:
        choice = tuning.choose(train_reads, test_reads, refs, cells_for, base_cfg, space,
                               _locate_config(args, "uniform", False, strongest=0))
    except ValueError as e:
        raise LocationError(f"{e}") from None
    print(f"auto chose {choice.chosen.name()}: {choice.why}")
    for i, (st, m, p95, _n) in enumerate(choice.table[:5]):
        print(f"  {i + 1}. {st.name():70s} references' error mean {m:.3f} m, p95 {p95:.3f} m")
    return choice.chosen, choice


def _write_choice(out_dir, choice, name="auto_bayes"):
    if choice is None:
        return
    os.makedirs(out_dir, exist_ok=True)
    write_csv(os.path.join(out_dir, f"{name}.csv"),
              ["rank", "resolution_m", "k_min", "d_max_m", "likelihood", "strongest", "estimate", "cv_mean_m",
               "cv_p95_m", "references"],
              [[i + 1, st.resolution_m, st.k_min, st.d_max_m, st.likelihood, st.strongest, st.estimate,
                round(m, 4), round(p95, 4), n] for i, (st, m, p95, n) in enumerate(choice.table)])


def cmd_locate(args):
    gt = load_ground_truth(args.ground_truth)
    model = _load_model(args.model)
    run = _run(args)
    _known_epcs(run, gt, args.ground_truth, 0)
    cells_for = _cells_for(args, gt)
    res = args.candidate_resolution or model.grid.resolution
    settings, choice = _auto_settings(args, run.reads, run.reads, gt, cells_for, model.config, (res,))
    model.impute(settings.k_min, settings.d_max_m)
    cands = cells_for(res)
    if len(cands) == 0:
        raise LocationError("no candidate cells: --shelves holds no rack, or the ground truth no reference tag "
                            "(give --shelves WORLD.yaml or mark references)")
    epcs = _test_epcs(run, gt, not args.include_references, args.max_tags, args.seed)
    cfg = _locate_config(args, settings.likelihood, strongest=settings.strongest)
    if args.phase:
        print(_phase_fit_text(model))
    t = time.time()
    est = bayes.locate(model, run.reads, cands, epcs, cfg, tf=run.tf, progress=not args.quiet)
    elapsed = time.time() - t
    _write_choice(args.out_dir, choice)
    _write_estimates(args.out_dir, est, gt, {"bag": args.bag, "model": args.model, "likelihood": settings.likelihood,
                                             "strongest": settings.strongest, "negative": args.negative,
                                             "phase": args.phase, "phase_kappa": args.phase_kappa,
                                             "phase_fit": model.phase_fit.as_dict() if model.phase_fit else None,
                                             "k_min": settings.k_min, "d_max_m": settings.d_max_m,
                                             "estimate": settings.estimate,
                                             "candidates": len(cands),
                                             "candidate_source": "shelves" if args.shelves else "references",
                                             "auto": choice.as_dict() if choice else None,
                                             "seconds": round(elapsed, 3)})
    return 0


def _write_estimates(out_dir, est, gt, meta, name="estimates"):
    os.makedirs(out_dir, exist_ok=True)
    err_map = bayes.errors(est, gt, "map")
    err_mean = bayes.errors(est, gt, "mean")
    write_csv(os.path.join(out_dir, f"{name}.csv"),
              ["epc", "map_x", "map_y", "map_z", "mean_x", "mean_y", "mean_z", "spread_m", "map_prob", "reads",
               "phase_pairs", "error_map_m", "error_mean_m"],
              [[e.epc, *np.round(e.map_xyz, 3), *np.round(e.mean_xyz, 3), round(e.spread_m, 3),
                round(e.map_prob, 4), e.n_reads, e.phase_pairs, round(a, 3), round(b, 3)]
               for e, a, b in zip(est, err_map, err_mean)])
    summary = dict(meta, tags=len(est), error_map=bayes.error_summary(err_map),
                   error_mean=bayes.error_summary(err_mean))
    write_json(summary, os.path.join(out_dir, f"{name}.json"))
    em, en = summary["error_map"], summary["error_mean"]
    nan = float("nan")
    if em.get("n") or en.get("n"):
        print(f"{len(est)} tags: MAP error mean {em.get('mean_m', nan):.3f} m, p95 {em.get('p95_m', nan):.3f} m; "
              f"posterior mean error mean {en.get('mean_m', nan):.3f} m, p95 {en.get('p95_m', nan):.3f} m")
    else:
        print(f"{len(est)} tags located; none has a position in the ground truth to compute an error against")
    print(f"results in {out_dir}/{name}.csv, {name}.json")
    return summary


# ------------------------------------------------------------------------------------------- evaluate
def cmd_evaluate(args):
    """The Bayesian parameter grid (Figs 6.17, 6.18): K x Dmax x likelihood on one test set."""
    gt = load_ground_truth(args.ground_truth)
    run = _run(args)
    train_run = _run(args, args.train_bag) if args.train_bag else run
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r and np.isfinite(p).all()}
    if not refs:
        raise LocationError(f"no reference tags with a position in '{args.ground_truth}': set reference=1 and x, y, z "
                            "on the training items")
    base = bayes.train(train_run.reads, refs, _model_config(args), tf=train_run.tf, progress=not args.quiet)
    cells_for = _cells_for(args, gt)
    cands = cells_for(base.grid.resolution)
    if len(cands) == 0:
        raise LocationError("no candidate cells: --shelves holds no rack (give --shelves WORLD.yaml or a CSV)")
    epcs = _test_epcs(run, gt, True, args.max_tags, args.seed)
    results, panels = [], {}
    print(_phase_fit_text(base))
    variants = [(lik, k, dm, False, False) for lik in _words(args.likelihoods) for k in _ints(args.k_values)
                for dm in _floats(args.d_max_values, "d-max-values")]
    if args.negative:  # each configuration also with negative information
        variants += [(lik, k, dm, True, False) for lik, k, dm, _, _ in variants]
    if args.phase:     # ... and with the phase term
        variants += [(lik, k, dm, neg, True) for lik, k, dm, neg, _ in variants]
    for lik, k, dm, neg, ph in tqdm(variants, desc="evaluate", disable=args.quiet):
        base.impute(k, dm)
        t = time.time()
        est = bayes.locate(base, run.reads, cands, epcs, _locate_config(args, lik, neg, ph), tf=run.tf,
                           progress=False)
        err = bayes.errors(est, gt, "map")
        s = bayes.error_summary(err)
        sm = bayes.error_summary(bayes.errors(est, gt, "mean"))
        results.append({"likelihood": lik, "k_min": k, "d_max_m": dm, "negative": neg, "phase": ph,
                        "strongest": args.strongest or 0, "seconds": round(time.time() - t, 3), "error_map": s,
                        "error_mean": sm, "phase_pairs_mean": float(np.mean([e.phase_pairs for e in est]))
                        if est else 0.0})
        tag = (" +neg" if neg else "") + (" +phase" if ph else "")
        panels.setdefault((lik, neg, ph), []).append((f"{lik}{tag} K={k} Dmax={dm * 100:.0f} cm", err))
        print(f"{lik:8s} K={k:2d} Dmax={dm:.2f} m neg={int(neg)} phase={int(ph)}: MAP mean "
              f"{s.get('mean_m', float('nan')):.3f} m "
              f"p95 {s.get('p95_m', float('nan')):.3f} m | posterior mean {sm.get('mean_m', float('nan')):.3f} m")
    auto = _evaluate_auto(args, train_run, run, gt, refs, cells_for, epcs) if not args.no_auto else None
    os.makedirs(args.out_dir, exist_ok=True)
    write_json({"bag": args.bag, "train_bag": args.train_bag or args.bag, "tags": len(epcs),
                "candidates": len(cands), "candidate_source": "shelves" if args.shelves else "references",
                "phase_fit": base.phase_fit.as_dict() if base.phase_fit else None, "results": results,
                "auto": auto},
               os.path.join(args.out_dir, "evaluate.json"))
    write_csv(os.path.join(args.out_dir, "evaluate.csv"),
              ["likelihood", "k_min", "d_max_m", "negative", "phase", "strongest", "mean_m", "median_m", "p95_m",
               "posterior_mean_mean_m", "posterior_mean_p95_m"],
              [[r["likelihood"], r["k_min"], r["d_max_m"], int(r["negative"]), int(r["phase"]), r["strongest"],
                r["error_map"].get("mean_m"), r["error_map"].get("median_m"), r["error_map"].get("p95_m"),
                r["error_mean"].get("mean_m"), r["error_mean"].get("p95_m")] for r in results])
    for (lik, neg, ph), pan in panels.items():
        plots.error_histograms(pan, os.path.join(args.out_dir,
                                                 f"errors_{lik}{'_neg' if neg else ''}{'_phase' if ph else ''}.png"))
    print(f"results in {args.out_dir}/evaluate.csv, evaluate.json, errors_*.png"
          + (", estimates_auto.csv, auto_bayes.csv" if auto else ""))
    return 0


def _evaluate_auto(args, train_run, run, gt, refs, cells_for, epcs):
    """auto's choice from the references (K, Dmax, likelihood from the grid's lists; grid, strongest and estimate
    from tuning's), its estimates of the test tags, and the gap to the best of the same candidates found with the
    test tags' ground truth."""
    space = tuning.BayesSpace(resolutions=tuple(sorted(set(tuning.AUTO_RESOLUTIONS) | {args.resolution})),
                              k_values=tuple(_ints(args.k_values)),
                              d_max_values=tuple(_floats(args.d_max_values, "d-max-values")),
                              likelihoods=tuple(_words(args.likelihoods)),
                              strongest=tuning.AUTO_STRONGEST if args.strongest is None else (args.strongest,),
                              estimates=tuning.ESTIMATES if args.estimate == "auto" else (args.estimate,))
    lc = _locate_config(args, "uniform", False, strongest=0)
    try:
        choice = tuning.choose(train_run.reads, run.reads, refs, cells_for, _model_config(args), space, lc)
    except ValueError as e:
        raise LocationError(f"{e}") from None
    st = choice.chosen
    print(f"auto chose {st.name()}: {choice.why}")
    cfg = bayes.ModelConfig(resolution_m=st.resolution_m, k_min=st.k_min, d_max_m=st.d_max_m, slot_s=args.slot,
                            phase_max_dt_s=args.phase_max_dt).validate()
    model = bayes.train(train_run.reads, refs, cfg, tf=train_run.tf, progress=False)
    est = bayes.locate(model, run.reads, cells_for(st.resolution_m), epcs,
                       _locate_config(args, st.likelihood, strongest=st.strongest), tf=run.tf, progress=False)
    err = bayes.error_summary(bayes.errors(est, gt, st.estimate))
    row = gt.lookup(epcs)
    targets = {e: gt.position[r] for e, r in zip(epcs.tolist(), row.tolist()) if r >= 0}
    best = tuning.oracle(train_run.reads, run.reads, refs, targets, cells_for, _model_config(args), space, lc)
    _write_choice(args.out_dir, choice)
    _write_estimates(args.out_dir, est, gt, {"bag": args.bag, "settings": st.as_dict()}, name="estimates_auto")
    out = {"choice": choice.as_dict(), "error": err}
    if best:
        b = best[0]
        out["best_with_ground_truth"] = dict(b[0].as_dict(), mean_m=round(b[1], 4), p95_m=round(b[2], 4), n=b[3])
        out["gap_mean_m"] = round(err.get("mean_m", float("nan")) - b[1], 4)
        out["gap_p95_m"] = round(err.get("p95_m", float("nan")) - b[2], 4)
        print(f"auto: {st.estimate} error mean {err.get('mean_m', float('nan')):.3f} m, p95 "
              f"{err.get('p95_m', float('nan')):.3f} m; best with the ground truth ({b[0].name()}): {b[1]:.3f} / "
              f"{b[2]:.3f} m (negative information and phase off in both)")
    return out


# ------------------------------------------------------------------------------------------- plot
def cmd_plot(args):
    os.makedirs(args.out_dir, exist_ok=True)
    if args.kind == "model":
        if not args.model:
            raise LocationError("plot model needs --model MODEL.npz (from `rfid-location train`)")
        model = _load_model(args.model)
        if args.antenna and args.antenna not in model.antennas:
            raise LocationError(f"--antenna '{args.antenna}' is not in the model; it has {', '.join(model.antennas)}")
        for k, dm in itertools.product(_ints(args.k_values), _floats(args.d_max_values, "d-max-values")):
            model.impute(k, dm)
            ant = args.antenna or model.antennas[0]
            print(plots.model_slices(model, ant, args.z, os.path.join(args.out_dir,
                                                                      f"model_{ant}_K{k}_D{dm * 100:.0f}.png")))
        return 0
    if not args.bag or not args.ground_truth:
        raise LocationError(f"plot {args.kind} needs BAG and --ground-truth")
    gt = load_ground_truth(args.ground_truth)
    if args.kind == "errors":
        if not args.estimates:
            raise LocationError("plot errors needs --estimates estimates.csv (from `rfid-location locate`)")
        from .data import number, read_csv_rows

        rows = read_csv_rows(args.estimates, ["error_map_m"], "estimates CSV")
        err = np.array([number(args.estimates, n, r, "error_map_m", finite=False) for n, r in rows])
        print(plots.error_histograms([("MAP 3D error", err)], os.path.join(args.out_dir, "errors.png")))
        return 0
    run = read_run(args.bag, pose_source=args.pose_source, progress=not args.quiet)
    _known_epcs(run, gt, args.ground_truth, 2)
    epcs = np.unique(run.reads.epc)
    epcs = epcs[_select(epcs, gt, args.max_blocks, args.seed)]
    blocks = gt.block[gt.lookup(epcs)]
    if args.kind == "streams":
        ants = _words(args.antennas) if args.antennas else run.reads.antennas()[:2]
        print(plots.streams(run.reads, epcs, blocks, ants, os.path.join(args.out_dir, "streams.png"),
                            args.bin_width))
    else:  # dendrogram
        res = cluster_once(run, gt, args.coefficient, args.bin_width, args.method, None, args.max_blocks, args.seed)
        print(plots.dendrogram(res["Z"], res["epcs"], res["blocks"], res["k"],
                               os.path.join(args.out_dir, "dendrogram.png"),
                               f"{args.coefficient}, {args.bin_width} s, {args.method}"))
    return 0


# ------------------------------------------------------------------------------------------- parser
def _model_args(p, defaults=True):
    p.add_argument("--resolution", type=float, default=0.30, help="voxel edge of the detection model [m]")
    p.add_argument("--k-min", type=int, default=5, help="K of Algorithm 3: minimum samples per voxel")
    p.add_argument("--d-max", type=float, default=1.20, help="Dmax of Algorithm 3: maximum expansion [m]")
    p.add_argument("--slot", type=float, default=1.0, help="time slot of the negative information [s]")
    p.add_argument("--phase-max-dt", type=float, default=8.0,
                   help="phase pairs: longest time between two reads of one antenna on one channel [s]")


def _import_log_args(p):
    from .log_import import FORMATS, FREQUENCY_UNITS, PHASE_UNITS, POSE_MODES, PRESETS, TIME_UNITS, YAW_UNITS

    p.add_argument("log", help="the reader's log: CSV with a header row, or JSON lines (one tag report per line)")
    p.add_argument("--bag", required=True, help="output bag")
    p.add_argument("--items", default="", help="items CSV (id, x, y, z[, block, reference]; x, y, z may be empty)")
    p.add_argument("--ground-truth", default="", help="output ground-truth CSV (with --items)")
    p.add_argument("--preset", choices=sorted(PRESETS), default="generic",
                   help="column names and units: generic (timestamp, epc, antenna, rssi, ...), llrp (sllurp tag "
                        "reports: EPC-96, AntennaID, PeakRSSI, LastSeenTimestampUTC, ...), thesis (Table 6.2)")
    p.add_argument("--format", choices=FORMATS, default="auto", help="csv, jsonl or auto (from the first character)")
    p.add_argument("--column", default="", help="map columns: ROLE=NAME[,ROLE=NAME...], e.g. epc=EPC,rssi=PeakRSSI")
    p.add_argument("--time-unit", choices=TIME_UNITS, default="",
                   help="unit of the timestamp column (default: the preset's; auto: from the values, refusing "
                        "ambiguous or mixed ones)")
    p.add_argument("--phase-unit", choices=PHASE_UNITS, default="", help="default: the preset's")
    p.add_argument("--frequency-unit", choices=FREQUENCY_UNITS, default="auto",
                   help="auto: Hz, kHz or MHz from the size of the values")
    p.add_argument("--channel-frequencies", default="",
                   help="kHz of LLRP channel index 1, 2, ...: turns a ChannelIndex column into frequencies")
    p.add_argument("--pose", choices=POSE_MODES, default="auto",
                   help="auto: from the columns (x, y, yaw: 2D; x, y, z, qx..qw: 3D; none); none: ignore them")
    p.add_argument("--yaw-unit", choices=YAW_UNITS, default="rad")
    p.add_argument("--reader", default="", help="reader name for the antenna frames when the log has no reader column")
    p.add_argument("--transforms", default="",
                   help="fixed transforms CSV (parent, child, x, y, z, qx..qw): the log's pose is then the robot's "
                        "(parent), and each antenna frame a child")
    p.add_argument("--antenna-poses", default="",
                   help="CSV antenna, x, y[, z], yaw or qx..qw: a fixed pose per antenna (fixed readers)")


def build_parser():
    ap = _Parser(prog="rfid-location", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("import-log", help="convert one reader log (CSV or JSON lines; LLRP/sllurp, Table 6.2 or "
                                          "mapped columns) into a bag (+ ground truth)")
    _import_log_args(p)
    p.set_defaults(func=cmd_import_log)

    p = sub.add_parser("import-csv", help="convert the thesis dataset layout (Table 6.2) into a bag + ground truth")
    p.add_argument("--reads", required=True, help="identifications CSV (timestamp [us], epc, antenna, rssi, "
                                                  "phase [deg], frequency)")
    p.add_argument("--poses", required=True, help="robot poses CSV (timestamp [us], x, y, z, qx, qy, qz, qw)")
    p.add_argument("--transforms", required=True, help="fixed transforms CSV (parent, child, x, y, z, qx..qw)")
    p.add_argument("--items", required=True, help="item locations CSV (id, x, y, z[, block, reference])")
    p.add_argument("--bag", required=True, help="output bag")
    p.add_argument("--ground-truth", required=True, help="output ground-truth CSV")
    p.add_argument("--time-unit", choices=("us", "ms", "s", "auto"), default="us",
                   help="unit of the timestamp columns (default us, as the thesis dataset; stamps that look like "
                        "another unit are refused; auto: from their size)")
    p.set_defaults(func=cmd_import_csv)

    def cluster_args(p):
        p.add_argument("--ground-truth", required=True, help="CSV epc,x,y,z,block,reference")
        p.add_argument("--k", type=int, default=0, help="clusters to cut at (default: the number of blocks)")
        p.add_argument("--max-blocks", type=int, default=0, help="cluster only N random blocks (0: all)")
        p.add_argument("--seed", type=int, default=0, help="seed of the random block choice")
        p.add_argument("--read-point-sigma-z", type=float, default=0.0,
                       help="dendrograms: multiply the read-time similarity by a Gaussian of the tags' read points' "
                            "height difference, this sigma [m] (0: off; module readpoints)")
        p.add_argument("--read-point-sigma-xy", type=float, default=0.0,
                       help="the same for the horizontal distance of the read points [m] (0: off)")
        p.add_argument("--read-point-offset", type=float, default=None,
                       help="read point = antenna position + this distance along its x axis [m] (default: "
                            "learned from the reference tags)")

    p = sub.add_parser("cluster", help="cluster identification streams (§6.2), evaluate and locate from references")
    _bag_args(p)
    cluster_args(p)
    p.add_argument("--mode", choices=CLUSTER_MODES, default="auto",
                   help="auto (default: chosen from the run's reference tags), dendrogram (the thesis), direct "
                        "(each tag to its most similar reference), nearest_reference or strongest_read (baselines)")
    p.add_argument("--coefficient", choices=references.DIRECT_COEFFICIENTS, default=None,
                   help="similarity (BCn: Bhattacharyya of normalised histograms, direct modes only); giving it, "
                        "--bin-width or --method without --mode means --mode dendrogram (default SMC)")
    p.add_argument("--bin-width", type=float, default=None, help="time bin width T [s] (eq. 6.6; default 9)")
    p.add_argument("--method", default=None, help="linkage: single, complete, average (default), weighted "
                                                  "(mcquitty), centroid, median, ward (ward.D2)")
    p.add_argument("--no-dendrograms", action="store_true",
                   help="auto: do not score global dendrograms (the slow candidates on thousands of tags)")
    p.add_argument("--sku-prefix-digits", type=int, default=16, help="SKU of non-SGTIN EPCs: first N hex digits")
    p.add_argument("--dendrogram", action="store_true", help="also write dendrogram.png")
    p.set_defaults(func=cmd_cluster)

    p = sub.add_parser("sweep", help="clustering over coefficients x bin widths x methods (Table 6.5)")
    _bag_args(p)
    cluster_args(p)
    p.add_argument("--coefficients", default=",".join(COEFFICIENTS))
    p.add_argument("--bin-widths", default=",".join(f"{b:g}" for b in TABLE_6_5_BIN_WIDTHS), help="[s]")
    p.add_argument("--methods", default=",".join(clustering.METHODS))
    p.add_argument("--top", type=int, default=5, help="best combinations to print per membership")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("train", help="learn the detection model from reference tags (§6.3.1)")
    _bag_args(p)
    _model_args(p)
    p.add_argument("--ground-truth", required=True, help="CSV with reference=1 on the training tags")
    p.add_argument("--model", required=True, help="output model (.npz)")
    p.set_defaults(func=cmd_train)

    def locate_args(p):
        p.add_argument("--ground-truth", required=True, help="CSV epc,x,y,z,...: candidate cells and errors")
        p.add_argument("--likelihood", choices=bayes.LIKELIHOODS, default=None,
                       help="RSSI likelihood (default: auto, chosen from the reference tags)")
        p.add_argument("--strongest", type=int, default=None,
                       help="use only the N strongest reads per tag (0: all; default: auto)")
        p.add_argument("--estimate", choices=("auto", "map", "mean"), default="auto",
                       help="estimate whose error auto minimises: MAP or posterior mean (default: auto)")
        p.add_argument("--shelves", default="",
                       help="world YAML (racks: pose, size) or CSV x,y,yaw,length,depth,height: the candidate "
                            "cells are the cells overlapping a rack (default: the cells near reference tags)")
        p.add_argument("--candidate-radius", type=float, default=1.0,
                       help="without --shelves: candidate cells within this horizontal distance of a reference [m]")
        p.add_argument("--negative", action="store_true", help="also use slots where the tag was not read")
        p.add_argument("--phase", action="store_true",
                       help="also use the differential phase of consecutive reads (same antenna and channel)")
        p.add_argument("--phase-kappa", type=float, default=0.0,
                       help="von Mises concentration of the phase term (default 0: learned from the references)")
        p.add_argument("--phase-subdivision", type=int, default=3,
                       help="phase term: sub-grid points per candidate cell edge (3: 0.10 m in 0.30 m cells)")
        p.add_argument("--max-tags", type=int, default=1000, help="locate N random tags (0: all)")
        p.add_argument("--seed", type=int, default=0)

    p = sub.add_parser("locate", help="recursive Bayesian location (§6.3) with a trained model")
    _bag_args(p)
    locate_args(p)
    p.add_argument("--model", required=True, help="model from `rfid-location train`")
    p.add_argument("--k-min", type=int, default=None, help="re-impute with this K")
    p.add_argument("--d-max", type=float, default=None, help="re-impute with this Dmax [m]")
    p.add_argument("--candidate-resolution", type=float, default=0.0, help="candidate cell edge [m] (default: model's)")
    p.add_argument("--include-references", action="store_true", help="also locate the reference tags")
    p.set_defaults(func=cmd_locate)

    p = sub.add_parser("evaluate", help="Bayesian parameter grid K x Dmax x likelihood (Figs 6.17, 6.18)")
    _bag_args(p)
    _model_args(p)
    locate_args(p)
    p.add_argument("--train-bag", default="", help="bag of the training round (default: the test bag)")
    p.add_argument("--k-values", default="1,5,10")
    p.add_argument("--d-max-values", default="0.6,1.2,1.8", help="[m]")
    p.add_argument("--likelihoods", default="uniform,gaussian")
    p.add_argument("--no-auto", action="store_true", help="only the grid: no auto choice and no estimates_auto")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("plot", help="figures: streams, dendrogram, model slices, error histogram (PNG)")
    p.add_argument("kind", choices=("streams", "dendrogram", "model", "errors"))
    p.add_argument("bag", nargs="?", default="", help="bag (streams, dendrogram, errors)")
    p.add_argument("--pose-source", choices=POSE_SOURCES, default="tf")
    p.add_argument("--ground-truth", default="")
    p.add_argument("--out-dir", default="out/location")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--max-blocks", type=int, default=5, help="blocks to show (streams, dendrogram)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--antennas", default="", help="antenna frames for streams (default: the first two)")
    p.add_argument("--bin-width", type=float, default=1.0, help="[s]")
    p.add_argument("--coefficient", choices=COEFFICIENTS, default="WwSMC")
    p.add_argument("--method", default="ward")
    p.add_argument("--model", default="", help="model .npz (model)")
    p.add_argument("--antenna", default="", help="antenna of the model slice")
    p.add_argument("--z", type=float, default=-0.11, help="relative height of the model slice [m]")
    p.add_argument("--k-values", default="1,5,10")
    p.add_argument("--d-max-values", default="0.6,1.2,1.8")
    p.add_argument("--estimates", default="", help="estimates.csv (errors)")
    p.set_defaults(func=cmd_plot)
    return ap


def _one_line(text):
    return " ".join(str(text).split())


def main(argv=None):
    """Run one subcommand; bad input is one line on stderr and exit status 2 (see the module docstring)."""
    args = build_parser().parse_args(argv)
    try:
        check_options(args)
        return args.func(args)
    except LocationError as e:
        print(f"rfid-location {args.command}: {_one_line(e)}", file=sys.stderr)
        return 2
    except ValueError as e:  # a value the checks above let through (e.g. a model option out of range)
        print(f"rfid-location {args.command}: bad value: {_one_line(e)}", file=sys.stderr)
        return 2
    except OSError as e:  # e.g. the output folder cannot be written
        print(f"rfid-location {args.command}: {_one_line(e)}; check the paths and permissions", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
