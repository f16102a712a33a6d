#!/usr/bin/env python3
"""Bench of rfid_location's `auto` (issue 19) on the simulated library_full rounds: auto against the best
combination found with the ground truth and against the baselines, per round and seed.

For each data folder (a round recorded by make_library_full_bags.py: cruise or stop-and-twist, one seed each):

- grouping: auto's choice (references.choose, leave-one-reference-out) and, for the same candidates, the scores
  on the books that are not references (3D-relaxed F1, share in their own block's group, share in their block or
  one away, mean 3D error of the position given, an unlocated book counting the references' median distance as
  auto does); the best of them by F1, by share and by error is "the best with the ground truth". Twice: with the
  world's 24 reference books (one per ten blocks), and with one reference per block (a book of each block drawn
  with a fixed seed), the layout of the real recordings of issue 19 (groups of about ten tags, one reference
  each), where the share of books in their own block is the number that counts (direct candidates only: the
  dendrograms' cuts at 240 to 960 clusters of 7,000 books take minutes more per round);
- Bayes: auto's settings (tuning.choose, 4 folds of references) and the best of the same candidates on `--tags`
  random books with the ground truth (tuning.oracle); the thesis' fixed settings beside them. Candidate cells:
  the rack boxes of the world file (never the books' positions).

Results: out/bench/location_auto.json and a markdown table out/bench/location_auto.md; nothing here is a test.

    tools/run python bench/location/bench_auto.py [--quick] --data out/bench/location/data [--data DIR ...]
    tools/run python bench/location/bench_auto.py --markdown-from out/bench/location_auto.json  # the table again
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
from rfid_location.data import GroundTruth, load_ground_truth  # noqa: E402
from rfid_location.similarity import condensed_distances  # noqa: E402
from rfid_location.streams import bin_streams  # noqa: E402

WORLD = os.path.join(TOP, "src", "advanrobot_sim", "worlds", "library_full.yaml")
# the dendrogram candidates of the bench (the full default space takes minutes per round on the shared machine)
BENCH_SPACE = references.AutoSpace(dendrogram_coefficients=("SMC", "BMC"), dendrogram_bin_widths=(1.0, 9.0),
                                   methods=("average", "ward"))
QUICK_SPACE = references.AutoSpace(dendrogram=False)
TABLE_KEPT = 20  # candidates of the LORO ranking kept in the JSON (the baselines and the best ones always)
THESIS = tuning.BayesSettings(0.3, 5, 1.2, "uniform", 10, "map")  # the bench's fixed defaults before issue 19


def _apply(cand, run, epcs, refs, cache):
    """references.apply, with each dendrogram's linkage computed once for all its cuts k, and each direct
    similarity and the strongest-read fallback once for all the candidates that use them (same results)."""
    if cand.mode == "direct":
        sim = 0.0
        for bw in (cand.bin_width_s, *cand.extra_bin_widths):
            key = ("sim", bw, cand.coefficient)
            if key not in cache:
                for k in [k for k in cache if k[0] == "sim"][:-8]:  # keep a few (the candidates come in order)
                    del cache[k]
                h = cache.setdefault(("hist", bw), (references.histograms(run.reads, epcs, bw, True),
                                                    references.histograms(run.reads, refs.epc, bw, True)))
                cache[key] = references.cross_similarity(h[0], h[1], cand.coefficient)
            sim = sim + cache[key]
        j, val = references.assign(sim)
        if cand.fallback:
            if "strongest" not in cache:
                cache["strongest"] = references.strongest_read(run.reads, epcs, refs).reference
            j = np.where(j >= 0, j, cache["strongest"])
        own = references._own_reference(epcs, refs)
        a = references.Assignment(epcs, np.where(own >= 0, own, j), val)
        pos, blk = references.locations(a, refs)
        return a.labels(), pos, blk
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
    same = np.mean(blk[nonref] == true)
    f1 = clustering.evaluate_memberships(true, labels[nonref], ("3d",))["3d"]
    return {"f1_3d": round(f1["f1"], 4), "purity_3d": round(f1["purity"], 4), "same_block": round(same, 4),
            "block_or_adjacent": round(adj, 4),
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
    order = sorted(range(len(choice.table)), key=lambda i: (choice.table[i][0].mode, choice.table[i][0].coefficient))
    g = {i: _group_scores(choice.table[i][0], run, epcs, refs, gt, miss, cache) for i in order}
    scored = [(c, s, g[i]) for i, (c, s) in enumerate(choice.table)]
    auto_c, auto_s, auto = next(x for x in scored if x[0] == choice.chosen)
    best_f1 = max(scored, key=lambda x: x[2]["f1_3d"])
    best_same = max(scored, key=lambda x: x[2]["same_block"])
    best_err = min(scored, key=lambda x: x[2]["error_mean_m"])
    base = {c.name(): g for c, _, g in scored if c.mode in ("nearest_reference", "strongest_read")}
    nr = references.Candidate("nearest_reference", "BCn", 0.5).name()
    return {"tags": len(epcs), "references": len(refs), "candidates": len(scored), "choice_cpu_s": round(cpu, 1),
            "auto": dict(auto, candidate=auto_c.name(), loro_mean_m=round(auto_s.mean_m, 4),
                         confidence_over_naive=choice.as_dict()["confidence_over_naive"],
                         loro_winner=scored[0][0].name()),
            "best_f1_with_ground_truth": dict(best_f1[2], candidate=best_f1[0].name()),
            "best_same_block_with_ground_truth": dict(best_same[2], candidate=best_same[0].name()),
            "best_error_with_ground_truth": dict(best_err[2], candidate=best_err[0].name()),
            "gap_f1": round(auto["f1_3d"] - best_f1[2]["f1_3d"], 4),
            "gap_same_block": round(auto["same_block"] - best_same[2]["same_block"], 4),
            "gap_error_m": round(auto["error_mean_m"] - best_err[2]["error_mean_m"], 4),
            "baseline_nearest_reference": base.get(nr), "baseline_strongest_read": base.get("strongest_read"),
            "candidates_kept": TABLE_KEPT,
            "table": [dict(c.as_dict(), loro_mean_m=round(s.mean_m, 4), **g) for i, (c, s, g) in enumerate(scored)
                      if i < TABLE_KEPT or c.mode in ("nearest_reference", "strongest_read")
                      or c in (choice.chosen, best_f1[0], best_same[0], best_err[0])]}


def one_reference_per_block(gt, epcs, seed=0):
    """The ground truth with one reference per block: a book of each block read in the run, drawn with `seed`
    (the layout of issue 19's real recordings); the world's own reference books become ordinary books."""
    row = gt.lookup(epcs)
    row = row[row >= 0]
    rng = np.random.default_rng(seed)
    ref = np.zeros(len(gt.epc), dtype=bool)
    blocks = gt.block[row]
    for b in sorted(set(blocks.tolist())):
        ref[row[rng.choice(np.flatnonzero(blocks == b))]] = True
    return GroundTruth(gt.epc, gt.position, gt.block, ref)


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
    ap.add_argument("--data", action="append", default=[], help="folder of one round (repeatable)")
    ap.add_argument("--markdown-from", metavar="JSON", help="only write the markdown table of a finished run")
    ap.add_argument("--out", default=os.path.join(TOP, "out", "bench", "location_auto.json"))
    ap.add_argument("--tags", type=int, default=300, help="books located for the Bayes comparison")
    ap.add_argument("--quick", action="store_true",
                    help="no dendrogram candidates and the 0.30 m grid only (for a loaded machine)")
    args = ap.parse_args(argv)
    if args.markdown_from:
        with open(args.markdown_from) as f:
            rounds = json.load(f)["rounds"]
        md = os.path.splitext(args.markdown_from)[0] + ".md"
        with open(md + ".part", "w") as f:
            f.write(markdown(rounds))
        os.replace(md + ".part", md)
        print(f"wrote {md}")
        return 0
    if not args.data:
        ap.error("--data is needed (or --markdown-from)")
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
        r = {"data": os.path.relpath(os.path.abspath(d), TOP), "drive": "twist" if "twist" in d else "cruise",
             "train_round": "training" if os.path.isfile(train_bag) else "inventory (its own references)",
             "reads": len(run.reads), "quick": args.quick,
             "grouping": bench_grouping(run, gt, QUICK_SPACE if args.quick else BENCH_SPACE),
             "grouping_per_block": bench_grouping(run, one_reference_per_block(gt, np.unique(run.reads.epc)),
                                                  QUICK_SPACE),
             "bayes": bench_bayes(run, train_run, gt, args.tags, 0,
                                  tuning.BayesSpace(resolutions=(0.3,)) if args.quick else None)}
        r["wall_s"] = round(time.time() - t, 1)
        rounds.append(r)
        g, b, pb = r["grouping"], r["bayes"], r["grouping_per_block"]
        print(f"{r['data']}: grouping auto {g['auto']['candidate']} F1 {g['auto']['f1_3d']:.3f} err "
              f"{g['auto']['error_mean_m']:.2f} m (best F1 {g['best_f1_with_ground_truth']['f1_3d']:.3f}, best err "
              f"{g['best_error_with_ground_truth']['error_mean_m']:.2f} m); one reference per block: auto "
              f"{pb['auto']['candidate']} in their block {pb['auto']['same_block']:.3f} (best "
              f"{pb['best_same_block_with_ground_truth']['same_block']:.3f}, nearest-ref "
              f"{pb['baseline_nearest_reference']['same_block']:.3f}); bayes auto {b['auto']['mean_m']:.3f} / "
              f"{b['auto']['p95_m']:.3f} m, best {b['best_with_ground_truth']['mean_m']:.3f} / "
              f"{b['best_with_ground_truth']['p95_m']:.3f} m", flush=True)
        _write(args.out, rounds)  # after each round, so that a run stopped early keeps the rounds it finished
    print(f"wrote {args.out}, {os.path.splitext(args.out)[0]}.md")
    return 0


def _write(out, rounds):
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out + ".part", "w") as f:
        json.dump({"bench": "rfid_location auto", "machine_cpus": os.cpu_count(), "rounds": rounds}, f, indent=1)
    os.replace(out + ".part", out)
    md = os.path.splitext(out)[0] + ".md"
    with open(md + ".part", "w") as f:
        f.write(markdown(rounds))
    os.replace(md + ".part", md)


def _spread(values):
    v = np.array([x for x in values if x is not None], dtype=float)
    if len(v) == 0:
        return "-"
    return f"{v.mean():.3f} ± {v.std():.3f}" if len(v) > 1 else f"{v[0]:.3f}"


def _grouping_rows(rounds, key, title):
    out = [f"| round | {title}: auto's choice | confidence over naive | F1 3D | best F1 (gt) | gap | in own block | "
           "best (gt) | gap | error m | best error (gt) | gap | nearest-ref F1 / own block / error | "
           "strongest-read F1 / own block / error |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rounds:
        g = r.get(key)
        if g is None:
            continue
        a, nr, sr = g["auto"], g["baseline_nearest_reference"], g["baseline_strongest_read"]
        conf = a.get("confidence_over_naive")
        out.append(f"| {r['data']} | {a['candidate']} | {'-' if conf is None else f'{conf:.2f}'} | "
                   f"{a['f1_3d']:.3f} | {g['best_f1_with_ground_truth']['f1_3d']:.3f} | {g['gap_f1']:+.3f} | "
                   f"{a['same_block']:.3f} | {g['best_same_block_with_ground_truth']['same_block']:.3f} | "
                   f"{g['gap_same_block']:+.3f} | {a['error_mean_m']:.2f} | "
                   f"{g['best_error_with_ground_truth']['error_mean_m']:.2f} | {g['gap_error_m']:+.2f} | "
                   f"{nr['f1_3d']:.3f} / {nr['same_block']:.3f} / {nr['error_mean_m']:.2f} | "
                   f"{sr['f1_3d']:.3f} / {sr['same_block']:.3f} / {sr['error_mean_m']:.2f} |")
    return out


def markdown(rounds):
    """Per-round rows (grouping with the world's references, with one reference per block, Bayes), then
    mean ± std over the seeds of each drive."""
    out = ["Grouping with the world's 24 reference books (one per ten blocks):", ""]
    out += _grouping_rows(rounds, "grouping", "grouping")
    out += ["", "Grouping with one reference book per block (240; issue 19's layout), direct candidates:", ""]
    out += _grouping_rows(rounds, "grouping_per_block", "per block")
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
    out += ["", "Spread over seeds (mean ± std over the rounds of a drive):", "",
            "| drive | seeds | layout | F1 auto | gap F1 | own block auto | gap own block | nearest-ref own block | "
            "strongest-read own block | error auto m | gap error m | nearest-ref error m | strongest-read error m |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for drive in sorted({r["drive"] for r in rounds}):
        rs = [r for r in rounds if r["drive"] == drive]
        for key, layout in (("grouping", "24 references"), ("grouping_per_block", "one per block")):
            gs = [r[key] for r in rs if r.get(key)]
            if not gs:
                continue
            out.append(f"| {drive} | {len(gs)} | {layout} | {_spread([g['auto']['f1_3d'] for g in gs])} | "
                       f"{_spread([g['gap_f1'] for g in gs])} | {_spread([g['auto']['same_block'] for g in gs])} | "
                       f"{_spread([g['gap_same_block'] for g in gs])} | "
                       f"{_spread([g['baseline_nearest_reference']['same_block'] for g in gs])} | "
                       f"{_spread([g['baseline_strongest_read']['same_block'] for g in gs])} | "
                       f"{_spread([g['auto']['error_mean_m'] for g in gs])} | "
                       f"{_spread([g['gap_error_m'] for g in gs])} | "
                       f"{_spread([g['baseline_nearest_reference']['error_mean_m'] for g in gs])} | "
                       f"{_spread([g['baseline_strongest_read']['error_mean_m'] for g in gs])} |")
    out += ["", "| drive | seeds | Bayes auto mean m | Bayes auto p95 m | gap mean m | gap p95 m |",
            "|---|---|---|---|---|---|"]
    for drive in sorted({r["drive"] for r in rounds}):
        rs = [r for r in rounds if r["drive"] == drive]
        out.append(f"| {drive} | {len(rs)} | {_spread([r['bayes']['auto']['mean_m'] for r in rs])} | "
                   f"{_spread([r['bayes']['auto']['p95_m'] for r in rs])} | "
                   f"{_spread([r['bayes']['gap_mean_m'] for r in rs])} | "
                   f"{_spread([r['bayes']['gap_p95_m'] for r in rs])} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
