#!/usr/bin/env python3
"""Benchmark of rfid_location on the simulated library_full bags (see make_library_full_bags.py).

Two tasks, each in its own child process so that its peak memory (ru_maxrss) and CPU time are its own:
clustering of every book with one coefficient, bin width and method (aim: < 60 s, < 4 GB), and Bayesian
location of 1,000 books not used for training (aim: < 30 s). Then, on the same bags and books, the Bayesian
location with each combination of the two additions beyond the thesis (negative information, differential
phase) on and off, to say whether each helps; with --ablation also without the shelves (candidate cells near
the references instead of the rack boxes) and with two passes (the training round's reads added). Wall time
depends on the machine's load, so the CPU time and the load average are recorded too. Results go to
out/bench/location.json; nothing here is a test.

    tools/run python bench/location/bench_location.py [--data out/bench/location/data] [--train-round training]
        [--ablation]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(TOP, "src", "rfid_location", "src"))
WORLD = os.path.join(TOP, "src", "advanrobot_sim", "worlds", "library_full.yaml")


def task_cluster(data, coefficient, bin_width_s, method):
    import numpy as np

    from rfid_location import clustering
    from rfid_location.bag import read_run
    from rfid_location.data import load_ground_truth
    from rfid_location.similarity import condensed_distances
    from rfid_location.streams import bin_streams

    t = {"start": time.perf_counter()}
    run = read_run(os.path.join(data, "library_full_inventory.bag"), progress=False)
    gt = load_ground_truth(os.path.join(data, "library_full_ground_truth.csv"))
    t["read"] = time.perf_counter()
    epcs = np.unique(run.reads.epc)
    epcs = epcs[gt.lookup(epcs) >= 0]
    blocks = gt.block[gt.lookup(epcs)]
    st = bin_streams(run.reads, bin_width_s, epcs=epcs)
    d = condensed_distances(st.counts, coefficient)
    t["distances"] = time.perf_counter()
    labels, _ = clustering.cluster(d, len(set(blocks.tolist())), method)
    t["linkage"] = time.perf_counter()
    scores = clustering.evaluate_memberships(blocks, labels)
    return {"task": "cluster", "coefficient": coefficient, "bin_width_s": bin_width_s, "method": method,
            "tags": len(epcs), "reads": len(run.reads), "clusters": int(labels.max()),
            "seconds": {"read_bag": t["read"] - t["start"], "distances": t["distances"] - t["read"],
                        "linkage": t["linkage"] - t["distances"],
                        "clustering_total": t["linkage"] - t["read"]},
            "scores": {m: {k: round(v, 4) if isinstance(v, float) else v for k, v in s.items()}
                       for m, s in scores.items()}}


def task_bayes(data, tags, likelihood, k_min, d_max_m, strongest, negative, phase=False,
               train_round="training", shelves_cells=True, passes=1):
    """`shelves_cells`: candidate cells from the rack boxes (else the cells within 1 m of a reference book, as
    `locate` without --shelves); `passes` 2: the books are located from the reads of the inventory round and of
    the training round (the route driven the other way; its stamps shifted to follow the first pass)."""
    import numpy as np

    from rfid_location import bayes
    from rfid_location.bag import read_run
    from rfid_location.data import load_ground_truth

    t0 = time.perf_counter()
    gt = load_ground_truth(os.path.join(data, "library_full_ground_truth.csv"))
    run = read_run(os.path.join(data, "library_full_inventory.bag"), progress=False)
    train_run = run if train_round == "inventory" else read_run(os.path.join(data, "library_full_training.bag"),
                                                                 progress=False)
    t1 = time.perf_counter()
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r}
    model = bayes.train(train_run.reads, refs, bayes.ModelConfig(k_min=k_min, d_max_m=d_max_m), tf=train_run.tf)
    t2 = time.perf_counter()
    from rfid_location import shelves

    # the cells of the world's rack boxes, never the cells that hold a book of the ground truth (issue 19)
    cands = shelves.rack_cells(shelves.load_racks(WORLD), model.grid.resolution) if shelves_cells else \
        shelves.reference_cells(np.array(list(refs.values())), model.grid.resolution, 1.0)
    reads = run.reads
    if passes == 2:
        if negative or train_round != "training":
            raise SystemExit("two passes need the training round and no negative information (one tf tree)")
        second = train_run.reads
        shift = float(reads.stamp.max() - second.stamp.min()) + 60.0
        reads = type(reads)(*(np.concatenate([getattr(reads, f), getattr(second, f) + shift if f == "stamp"
                                              else getattr(second, f)]) for f in reads.__dataclass_fields__))
    epcs = np.unique(run.reads.epc)
    row = gt.lookup(epcs)
    epcs = epcs[(row >= 0) & ~gt.reference[np.maximum(row, 0)]]
    epcs = np.sort(np.random.default_rng(0).choice(epcs, size=min(tags, len(epcs)), replace=False))
    est = bayes.locate(model, reads, cands, epcs, bayes.LocateConfig(likelihood=likelihood, strongest=strongest,
                                                                         negative=negative, phase=phase),
                       tf=run.tf, progress=False)
    t3 = time.perf_counter()
    return {"task": "bayes", "likelihood": likelihood, "k_min": k_min, "d_max_m": d_max_m, "strongest": strongest,
            "negative": negative, "phase": phase, "train_round": train_round, "shelves_cells": shelves_cells,
            "passes": passes,
            "phase_fit": model.phase_fit.as_dict() if model.phase_fit else None,
            "reads_per_tag": float(np.mean([e.n_reads for e in est])) if not strongest else None,
            "phase_pairs_per_tag": float(np.mean([e.phase_pairs for e in est])),
            "references": len(refs), "reference_reads": int(model.count.sum()), "tags": len(est),
            "candidates": len(cands),
            "seconds": {"read_bags": t1 - t0, "train": t2 - t1, "locate": t3 - t2},
            "error_map": bayes.error_summary(bayes.errors(est, gt, "map")),
            "error_mean": bayes.error_summary(bayes.errors(est, gt, "mean"))}


def child(argv):
    kind, data, params = argv[0], argv[1], json.loads(argv[2])
    out = task_cluster(data, **params) if kind == "cluster" else task_bayes(data, **params)
    print("RESULT " + json.dumps(out), flush=True)


def run_child(kind, data, params):
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    p = subprocess.Popen([sys.executable, __file__, "--child", kind, data, json.dumps(params)],
                         stdout=subprocess.PIPE, text=True)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    # (os.waitstatus_to_exitcode needs Python 3.9)
    p.returncode = os.WEXITSTATUS(status) if os.WIFEXITED(status) else -os.WTERMSIG(status)
    if p.returncode:
        raise SystemExit(f"bench task {kind} failed (exit {p.returncode})")
    res = json.loads(next(line for line in out.splitlines() if line.startswith("RESULT "))[7:])
    res.update(wall_s=round(time.perf_counter() - t, 2), cpu_s=round(ru.ru_utime + ru.ru_stime, 2),
               peak_rss_mb=round(ru.ru_maxrss / 1024, 1), load_average_1min_start=load0)
    res["seconds"] = {k: round(v, 2) for k, v in res["seconds"].items()}
    return res


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--child":
        return child(argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", default=os.path.join(TOP, "out", "bench", "location", "data"))
    ap.add_argument("--out", default=os.path.join(TOP, "out", "bench", "location.json"))
    ap.add_argument("--coefficient", default="SMC")
    ap.add_argument("--bin-width", type=float, default=9.0)
    ap.add_argument("--method", default="average")
    ap.add_argument("--tags", type=int, default=1000)
    ap.add_argument("--likelihood", default="uniform")
    ap.add_argument("--k-min", type=int, default=5)
    ap.add_argument("--d-max", type=float, default=1.2)
    ap.add_argument("--strongest", type=int, default=10)
    ap.add_argument("--negative", action="store_true")
    ap.add_argument("--phase", action="store_true")
    ap.add_argument("--train-round", choices=("training", "inventory"), default="training",
                    help="round whose reference books train the model (inventory: the test round's own references)")
    ap.add_argument("--no-variants", action="store_true", help="skip the negative/phase on/off comparison")
    ap.add_argument("--ablation", action="store_true",
                    help="also: candidate cells near the references instead of the rack boxes; two passes")
    args = ap.parse_args(argv)
    need = ["library_full_inventory.bag", "library_full_ground_truth.csv"]
    need += ["library_full_training.bag"] if args.train_round == "training" else []
    for f in need:
        if not os.path.isfile(os.path.join(args.data, f)):
            raise SystemExit(f"missing {os.path.join(args.data, f)}: run "
                             f"`tools/run python bench/location/make_library_full_bags.py` first")
    bayes_params = {"tags": args.tags, "likelihood": args.likelihood, "k_min": args.k_min, "d_max_m": args.d_max,
                    "strongest": args.strongest, "train_round": args.train_round}
    results = [run_child("cluster", args.data, {"coefficient": args.coefficient, "bin_width_s": args.bin_width,
                                                "method": args.method}),
               run_child("bayes", args.data, dict(bayes_params, negative=args.negative, phase=args.phase))]
    c, b = results
    variants = []
    if not args.no_variants:
        for negative, phase in ((False, False), (True, False), (False, True), (True, True)):
            if (negative, phase) == (args.negative, args.phase):
                variants.append(b)
            else:
                variants.append(run_child("bayes", args.data, dict(bayes_params, negative=negative, phase=phase)))
    ablation = []
    if args.ablation:
        ablation = [run_child("bayes", args.data, dict(bayes_params, negative=False, phase=args.phase,
                                                       shelves_cells=False)),
                    run_child("bayes", args.data, dict(bayes_params, negative=False, phase=args.phase, passes=2))]
    print(f"{'task':10s} {'wall s':>8s} {'cpu s':>8s} {'peak MB':>8s}  result")
    s3 = c["scores"]["3d"]
    print(f"{'cluster':10s} {c['wall_s']:8.1f} {c['cpu_s']:8.1f} {c['peak_rss_mb']:8.0f}  {c['tags']} tags, "
          f"{c['coefficient']} {c['bin_width_s']:g} s {c['method']}: 3D-relaxed F1 {s3['f1']:.3f} purity "
          f"{s3['purity']:.3f} (clustering {c['seconds']['clustering_total']:.1f} s after reading)")
    em = b["error_map"]
    print(f"{'bayes':10s} {b['wall_s']:8.1f} {b['cpu_s']:8.1f} {b['peak_rss_mb']:8.0f}  {b['tags']} tags: 3D error "
          f"mean {em['mean_m']:.3f} m, p95 {em['p95_m']:.3f} m (locate {b['seconds']['locate']:.1f} s)")
    if variants:
        print(f"\nBayes variants on the same {b['tags']} books ({args.likelihood}, K={args.k_min}, "
              f"Dmax={args.d_max} m, strongest {args.strongest}; phase fit {b['phase_fit']}):")
        print(f"{'negative':>8s} {'phase':>5s} {'MAP mean':>9s} {'MAP p95':>8s} {'post. mean':>10s} {'p95':>6s} "
              f"{'cpu s':>6s} {'pairs/tag':>9s}")
        for v in variants:
            em, en = v["error_map"], v["error_mean"]
            print(f"{int(v['negative']):8d} {int(v['phase']):5d} {em['mean_m']:9.3f} {em['p95_m']:8.3f} "
                  f"{en['mean_m']:10.3f} {en['p95_m']:6.3f} {v['cpu_s']:6.1f} {v['phase_pairs_per_tag']:9.1f}")
    for v in ablation:
        em, en = v["error_map"], v["error_mean"]
        what = "cells near the references" if not v["shelves_cells"] else f"{v['passes']} passes"
        print(f"{what:26s} ({v['candidates']} cells): MAP {em['mean_m']:.3f} / {em['p95_m']:.3f} m, posterior mean "
              f"{en['mean_m']:.3f} / {en['p95_m']:.3f} m")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".part"
    with open(tmp, "w") as f:
        json.dump({"bench": "rfid_location", "machine_cpus": os.cpu_count(), "max_rss_self_mb":
                   round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1), "data": args.data,
                   "results": results, "bayes_variants": variants, "bayes_ablation": ablation}, f, indent=2)
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
