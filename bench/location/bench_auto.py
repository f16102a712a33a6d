#!/usr/bin/env python3
"""Bench of rfid_location's `auto` (issue 19) on the simulated library_full rounds: auto against the best
combination found with the ground truth and against the baselines, per round and seed.

For each data folder (a round recorded by make_library_full_bags.py: cruise or stop-and-twist, one seed each):

- grouping: auto's choice (references.choose, leave-one-reference-out) and, for the same candidates, the scores
  on the books that are not references (3D-relaxed F1, share in their block or one away, mean 3D error of the
  position given, an unlocated book counting the references' median distance as auto does); the best of them by
  F1 and by error is "the best with the ground truth";
- Bayes: auto's settings (tuning.choose, 4 folds of references) and the best of the same candidates on `--tags`
  random books with the ground truth (tuning.oracle); the thesis' fixed settings beside them. Candidate cells:
  the rack boxes of the world file (never the books' positions).

Results: out/bench/location_auto.json and a markdown table out/bench/location_auto.md; nothing here is a test.

    tools/run python bench/location/bench_auto.py --data out/bench/location/data [--data DIR ...]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np
from scipy.cluster import hierarchy

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(TOP, "src", "rfid_location", "src"))

from rfid_location import bayes, clustering, references, shelves, tuning  # noqa: E402
from rfid_location.bag import read_run  # noqa: E402
from rfid_location.data import load_ground_truth  # noqa: E402
from rfid_location.similarity import condensed_distances  # noqa: E402
from rfid_location.streams import bin_streams  # noqa: E402

WORLD = os.path.join(TOP, "src", "advanrobot_sim", "worlds", "library_full.yaml")
# the dendrogram candidates of the bench (the full default space takes minutes per round on the shared machine)
BENCH_SPACE = references.AutoSpace(dendrogram_coefficients=("SMC", "BMC"), dendrogram_bin_widths=(1.0, 9.0),
                                   methods=("average", "ward"))
QUICK_SPACE = references.AutoSpace(dendrogram=False)
THESIS = tuning.BayesSettings(0.3, 5, 1.2, "uniform", 10, "map")  # the bench's fixed defaults before issue 19


def _apply(cand, run, epcs, refs, cache):
    """references.apply, with each dendrogram's linkage computed once for all its cuts k."""
    if cand.mode != "dendrogram":
        return references.apply(cand, run.reads, epcs, refs)
    key = (cand.coefficient, cand.bin_width_s, cand.method)
    if key not in cache:
        d = condensed_distances(bin_streams(run.reads, cand.bin_width_s, epcs=epcs).counts, cand.coefficient)
        cache[key] = clustering.cluster(d, cand.k, cand.method)[1]
    labels = hierarchy.fcluster(cache[key], t=cand.k, criterion="maxclust")
    pos, blk = references.cluster_locations(labels, epcs, refs)
    return labels, pos, blk


def _group_scores(cand, run, epcs, refs, gt, miss, cache):
    labels, pos, blk = _apply(cand, run, epcs, refs, cache)
    row = gt.lookup(epcs)
    nonref = ~gt.reference[row]
    true = gt.block[row][nonref]
    err = np.linalg.norm(pos[nonref] - gt.position[row][nonref], axis=1)
    adj = np.mean([bool(b) and references._adjacent(b, t) for b, t in zip(blk[nonref], true)])
    f1 = clustering.evaluate_memberships(true, labels[nonref], ("3d",))["3d"]
    return {"f1_3d": round(f1["f1"], 4), "purity_3d": round(f1["purity"], 4), "block_or_adjacent": round(adj, 4),
            "located": round(float(np.isfinite(err).mean()), 4),
            "error_mean_m": round(float(np.where(np.isfinite(err), err, miss).mean()), 4),
            "error_located_mean_m": round(float(np.nanmean(err)), 4) if np.isfinite(err).any() else None}


def bench_grouping(run, gt, space=BENCH_SPACE):
    epcs = np.unique(run.reads.epc)
    epcs = epcs[gt.lookup(epcs) >= 0]
    refs = references.ReferenceSet.from_ground_truth(gt, epcs)
    miss = references.miss_distance(refs)
    t = time.process_time()
    choice = references.choose(run.reads, epcs, refs, space)
    cpu = time.process_time() - t
    cache = {}
    scored = [(c, s, _group_scores(c, run, epcs, refs, gt, miss, cache)) for c, s in choice.table]
    auto = scored[0][2]
    best_f1 = max(scored, key=lambda x: x[2]["f1_3d"])
    best_err = min(scored, key=lambda x: x[2]["error_mean_m"])
    base = {c.name(): g for c, _, g in scored if c.mode in ("nearest_reference", "strongest_read")}
    nr = references.Candidate("nearest_reference", "BCn", 0.5).name()
    return {"tags": len(epcs), "references": len(refs), "candidates": len(scored), "choice_cpu_s": round(cpu, 1),
            "auto": dict(auto, candidate=choice.chosen.name(), loro_mean_m=round(scored[0][1].mean_m, 4)),
            "best_f1_with_ground_truth": dict(best_f1[2], candidate=best_f1[0].name()),
            "best_error_with_ground_truth": dict(best_err[2], candidate=best_err[0].name()),
            "gap_f1": round(auto["f1_3d"] - best_f1[2]["f1_3d"], 4),
            "gap_error_m": round(auto["error_mean_m"] - best_err[2]["error_mean_m"], 4),
            "baseline_nearest_reference": base.get(nr), "baseline_strongest_read": base.get("strongest_read"),
            "table": [dict(c.as_dict(), loro_mean_m=round(s.mean_m, 4), **g) for c, s, g in scored]}


def bench_bayes(run, train_run, gt, tags, seed, space=None):
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r}
    racks = shelves.load_racks(WORLD)
    cells_for = lambda res: shelves.rack_cells(racks, res)  # noqa: E731
    base = bayes.ModelConfig()
    space = space or tuning.BayesSpace()
    t = time.process_time()
    choice = tuning.choose(train_run.reads, run.reads, refs, cells_for, base, space)
    cpu = time.process_time() - t
    epcs = np.unique(run.reads.epc)
    row = gt.lookup(epcs)
    epcs = epcs[(row >= 0) & ~gt.reference[np.maximum(row, 0)]]
    epcs = np.sort(np.random.default_rng(seed).choice(epcs, size=min(tags, len(epcs)), replace=False))
    targets = {e: gt.position[r] for e, r in zip(epcs.tolist(), gt.lookup(epcs).tolist())}
    table = tuning.oracle(train_run.reads, run.reads, refs, targets, cells_for, base, space)
    by = {s: (m, p, n) for s, m, p, n in table}
    st = choice.chosen
    auto = by[st]
    best = table[0]
    thesis = by.get(THESIS)
    return {"tags": len(epcs), "references": len(refs), "candidates": len(table), "choice_cpu_s": round(cpu, 1),
            "candidate_cells_0.3": int(len(cells_for(0.3))),
            "auto": dict(st.as_dict(), mean_m=round(auto[0], 4), p95_m=round(auto[1], 4),
                         cv_mean_m=round(choice.table[0][1], 4)),
            "best_with_ground_truth": dict(best[0].as_dict(), mean_m=round(best[1], 4), p95_m=round(best[2], 4)),
            "gap_mean_m": round(auto[0] - best[1], 4), "gap_p95_m": round(auto[1] - best[2], 4),
            "thesis_settings": dict(THESIS.as_dict(), mean_m=round(thesis[0], 4), p95_m=round(thesis[1], 4))
            if thesis else None}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", action="append", required=True, help="folder of one round (repeatable)")
    ap.add_argument("--out", default=os.path.join(TOP, "out", "bench", "location_auto.json"))
    ap.add_argument("--tags", type=int, default=300, help="books located for the Bayes comparison")
    ap.add_argument("--quick", action="store_true",
                    help="no dendrogram candidates and the 0.30 m grid only (for a loaded machine)")
    args = ap.parse_args(argv)
    rounds = []
    for d in args.data:
        inv = os.path.join(d, "library_full_inventory.bag")
        if not os.path.isfile(inv):
            print(f"skip {d}: no library_full_inventory.bag")
            continue
        train_bag = os.path.join(d, "library_full_training.bag")
        gt = load_ground_truth(os.path.join(d, "library_full_ground_truth.csv"))
        run = read_run(inv, progress=False)
        train_run = read_run(train_bag, progress=False) if os.path.isfile(train_bag) else run
        t = time.time()
        r = {"data": os.path.relpath(d, TOP), "drive": "twist" if "twist" in d else "cruise",
             "train_round": "training" if os.path.isfile(train_bag) else "inventory (its own references)",
             "reads": len(run.reads), "quick": args.quick,
             "grouping": bench_grouping(run, gt, QUICK_SPACE if args.quick else BENCH_SPACE),
             "bayes": bench_bayes(run, train_run, gt, args.tags, 0,
                                  tuning.BayesSpace(resolutions=(0.3,)) if args.quick else None)}
        r["wall_s"] = round(time.time() - t, 1)
        rounds.append(r)
        g, b = r["grouping"], r["bayes"]
        print(f"{r['data']}: grouping auto {g['auto']['candidate']} F1 {g['auto']['f1_3d']:.3f} err "
              f"{g['auto']['error_mean_m']:.2f} m (best F1 {g['best_f1_with_ground_truth']['f1_3d']:.3f}, best err "
              f"{g['best_error_with_ground_truth']['error_mean_m']:.2f} m); bayes auto {b['auto']['mean_m']:.3f} / "
              f"{b['auto']['p95_m']:.3f} m, best {b['best_with_ground_truth']['mean_m']:.3f} / "
              f"{b['best_with_ground_truth']['p95_m']:.3f} m", flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".part"
    with open(tmp, "w") as f:
        json.dump({"bench": "rfid_location auto", "machine_cpus": os.cpu_count(), "rounds": rounds}, f, indent=1)
    os.replace(tmp, args.out)
    md = os.path.splitext(args.out)[0] + ".md"
    with open(md + ".part", "w") as f:
        f.write(markdown(rounds))
    os.replace(md + ".part", md)
    print(f"wrote {args.out}, {md}")
    return 0


def _spread(values):
    v = np.array([x for x in values if x is not None], dtype=float)
    if len(v) == 0:
        return "-"
    return f"{v.mean():.3f} ± {v.std():.3f}" if len(v) > 1 else f"{v[0]:.3f}"


def markdown(rounds):
    """Per-round rows, then mean ± std over the seeds of each drive."""
    out = ["| round | grouping: auto's choice | F1 3D | best F1 (gt) | gap | error m | best error (gt) | gap | "
           "nearest-ref F1 / error | strongest-read F1 / error |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rounds:
        g = r["grouping"]
        nr, sr = g["baseline_nearest_reference"], g["baseline_strongest_read"]
        out.append(f"| {r['data']} | {g['auto']['candidate']} | {g['auto']['f1_3d']:.3f} | "
                   f"{g['best_f1_with_ground_truth']['f1_3d']:.3f} | {g['gap_f1']:+.3f} | "
                   f"{g['auto']['error_mean_m']:.2f} | {g['best_error_with_ground_truth']['error_mean_m']:.2f} | "
                   f"{g['gap_error_m']:+.2f} | {nr['f1_3d']:.3f} / {nr['error_mean_m']:.2f} | "
                   f"{sr['f1_3d']:.3f} / {sr['error_mean_m']:.2f} |")
    out += ["", "| round | Bayes: auto's choice | mean m | p95 m | best with gt | mean m | p95 m | gap mean | "
            "thesis settings mean / p95 |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rounds:
        b = r["bayes"]
        a, best, th = b["auto"], b["best_with_ground_truth"], b["thesis_settings"]
        name = tuning.BayesSettings(**{k: a[k] for k in tuning.BayesSettings.__dataclass_fields__}).name()
        bname = tuning.BayesSettings(**{k: best[k] for k in tuning.BayesSettings.__dataclass_fields__}).name()
        out.append(f"| {r['data']} | {name} | {a['mean_m']:.3f} | {a['p95_m']:.3f} | {bname} | {best['mean_m']:.3f} | "
                   f"{best['p95_m']:.3f} | {b['gap_mean_m']:+.3f} | "
                   + (f"{th['mean_m']:.3f} / {th['p95_m']:.3f} |" if th else "- |"))
    out += ["", "Spread over seeds (mean ± std):", "", "| drive | seeds | grouping F1 auto | gap F1 | grouping error "
            "auto m | gap error m | Bayes auto mean m | Bayes auto p95 m | gap mean m |",
            "|---|---|---|---|---|---|---|---|---|"]
    for drive in sorted({r["drive"] for r in rounds}):
        rs = [r for r in rounds if r["drive"] == drive]
        out.append(f"| {drive} | {len(rs)} | {_spread([r['grouping']['auto']['f1_3d'] for r in rs])} | "
                   f"{_spread([r['grouping']['gap_f1'] for r in rs])} | "
                   f"{_spread([r['grouping']['auto']['error_mean_m'] for r in rs])} | "
                   f"{_spread([r['grouping']['gap_error_m'] for r in rs])} | "
                   f"{_spread([r['bayes']['auto']['mean_m'] for r in rs])} | "
                   f"{_spread([r['bayes']['auto']['p95_m'] for r in rs])} | "
                   f"{_spread([r['bayes']['gap_mean_m'] for r in rs])} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
