#!/usr/bin/env python3
"""Ablation of the clustering of library_full's stop-and-twist S1 round against the thesis (issue 19 item 6: F1
0.93 and purity 0.95, 3D relaxed).

For each data folder (a stop-and-twist round of make_library_full_bags.py, one seed each) every variant clusters
all books with a block (average linkage, cut at the number of blocks unless said) and is scored 3D relaxed and
strict. The variants: the baseline (SMC, 18 s bins, the best fixed combination of the sweep on seed 1) and each
addition alone and together:

- read points (module readpoints): the read-time similarity times a Gaussian of the books' read points' height
  difference (sigma z) and / or horizontal distance (sigma xy); the boresight distance from the references;
- RSSI weighting: each read counts (RSSI + 80 dB) / 5 dB, rounded, at least 1, instead of 1;
- antennas pooled: one read-time stream per book instead of one per antenna (the per-antenna streams of eq. 6.7
  are the baseline's; this is their removal);
- k from the references: the cut among 0.67 to 1.33 times the blocks with the lowest leave-one-reference-out
  distance (references.loro_labels; only the reference rows of the ground truth); a tie goes to the cut nearest
  the number of blocks, which is the ground truth's (on these rounds LORO is flat, so the tie decides);
- bin width 12 s with the read points.

A second pass does not exist in these rounds (one inventory round per seed), so it is not a row.
Results: out/bench/location_s1_clustering.json and a markdown table beside it; nothing here is a test.

    tools/run python bench/location/bench_s1_clustering.py --data DIR [--data DIR ...]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np
from scipy import sparse
from scipy.cluster import hierarchy

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(TOP, "src", "rfid_location", "src"))

from rfid_location import clustering, readpoints, references  # noqa: E402
from rfid_location.bag import read_run  # noqa: E402
from rfid_location.data import load_ground_truth  # noqa: E402
from rfid_location.similarity import condensed_distances  # noqa: E402
from rfid_location.streams import bin_streams  # noqa: E402

SIGMA_Z = 0.2    # m, chosen on seed 1 with the ground truth (0.1-0.3 tried), as the thesis picks its best
SIGMA_XY = 1.0   # m
K_FACTORS = (0.67, 0.83, 1.0, 1.17, 1.33)


def _rssi_streams(reads, epcs, bin_width_s):
    """Per-antenna streams where a read counts round((RSSI + 80) / 5), at least 1 (integer counts keep the
    coefficients' sparse sums cheap)."""
    st = bin_streams(reads, bin_width_s, epcs=epcs)
    row_of = {e: i for i, e in enumerate(np.asarray(epcs).tolist())}
    ant_of = {a: i for i, a in enumerate(st.antennas)}
    rows = np.array([row_of.get(e, -1) for e in reads.epc.tolist()])
    ants = np.array([ant_of[a] for a in reads.antenna.tolist()])
    keep = rows >= 0
    bins = np.floor((reads.stamp - st.t0_s) / bin_width_s).astype(np.int64)
    w = np.maximum(1.0, np.round((reads.rssi + 80.0) / 5.0))
    m = sparse.coo_matrix((w[keep], (rows[keep], (ants * st.n_bins + bins)[keep])),
                          shape=st.counts.shape).tocsr()
    m.sum_duplicates()
    return m


def _scores(blocks, labels):
    s = clustering.evaluate_memberships(blocks, labels)
    return {m: {k: round(s[m][k], 4) for k in ("precision", "recall", "f1", "purity")} for m in ("3d", "strict")}


def bench_round(folder, out):
    t0 = time.time()
    gt = load_ground_truth(os.path.join(folder, "library_full_ground_truth.csv"))
    run = read_run(os.path.join(folder, "library_full_inventory.bag"), progress=False)
    epcs = np.unique(run.reads.epc)
    row = gt.lookup(epcs)
    epcs = epcs[row >= 0]
    blocks = gt.block[gt.lookup(epcs)]
    k = len(set(blocks.tolist()))
    refs = references.ReferenceSet.from_ground_truth(gt, epcs)
    offset = readpoints.boresight_offset(run.reads, refs.epc, refs.position)
    pts = readpoints.read_points(run.reads, epcs, offset)
    res = {"folder": folder, "books": len(epcs), "blocks": k, "references": len(refs),
           "boresight_offset_m": round(offset, 4), "variants": {}}

    def one(name, d, kk=k, method="average"):
        labels, _ = clustering.cluster(d, kk, method)
        res["variants"][name] = dict(_scores(blocks, labels), k=int(labels.max()))
        s = res["variants"][name]
        print(f"{os.path.basename(folder)} {name:45s} 3D F1 {s['3d']['f1']:.3f} purity {s['3d']['purity']:.3f} | "
              f"strict {s['strict']['f1']:.3f} / {s['strict']['purity']:.3f}", flush=True)

    base = condensed_distances(bin_streams(run.reads, 18.0, epcs=epcs).counts, "SMC")
    one("baseline SMC 18 s", base)
    kz = readpoints.kernel(pts, SIGMA_Z, 0.0)
    one(f"+ read points z ({SIGMA_Z:g} m)", readpoints.combine(base, kz))
    del kz
    kxy = readpoints.kernel(pts, 0.0, SIGMA_XY)
    one(f"+ read points xy ({SIGMA_XY:g} m)", readpoints.combine(base, kxy))
    del kxy
    both = readpoints.kernel(pts, SIGMA_Z, SIGMA_XY)
    combo = readpoints.combine(base, both)
    one("+ read points z and xy", combo)
    for sz in (0.15, 0.25, 0.3):
        one(f"+ read points z ({sz:g} m) and xy", readpoints.combine(base, readpoints.kernel(pts, sz, SIGMA_XY)))
    one("+ RSSI weighting", condensed_distances(_rssi_streams(run.reads, epcs, 18.0), "SMC"))
    one("+ RSSI weighting + read points z and xy",
        readpoints.combine(condensed_distances(_rssi_streams(run.reads, epcs, 18.0), "SMC"), both))
    one("antennas pooled (no per-antenna streams)",
        condensed_distances(references.histograms(run.reads, epcs, 18.0, per_antenna=False), "SMC"))
    d12 = condensed_distances(bin_streams(run.reads, 12.0, epcs=epcs).counts, "SMC")
    one("bins 12 s", d12)
    one("bins 12 s + read points z and xy", readpoints.combine(d12, both))
    del d12
    # the cut from the references only (LORO), on the combination
    miss = references.miss_distance(refs)
    Z = hierarchy.linkage(combo, method="average")
    loro = []
    for f in K_FACTORS:
        kk = int(round(f * k))
        labels = hierarchy.fcluster(Z, t=kk, criterion="maxclust")
        loro.append((references.loro_labels(labels, epcs, refs, miss).mean_m, kk, labels))
    m, kk, labels = min(loro, key=lambda x: (round(x[0], 6), abs(x[1] - k)))
    res["variants"]["+ read points z and xy, k by LORO"] = dict(_scores(blocks, labels), k=int(kk),
                                                                loro_by_k={str(x[1]): round(x[0], 4) for x in loro})
    s = res["variants"]["+ read points z and xy, k by LORO"]
    print(f"{os.path.basename(folder)} k by LORO: {kk} (LORO {m:.3f} m) 3D F1 {s['3d']['f1']:.3f} purity "
          f"{s['3d']['purity']:.3f}", flush=True)
    res["seconds"] = round(time.time() - t0, 1)
    return res


def markdown(results):
    names = list(results[0]["variants"])
    head = "| variant | " + " | ".join(f"seed {os.path.basename(r['folder'])}: 3D F1 / purity · strict F1 / purity"
                                        for r in results) + " | mean 3D F1 |"
    lines = [head, "|---" * (len(results) + 2) + "|"]
    for n in names:
        cells = []
        for r in results:
            v = r["variants"][n]
            cells.append(f"{v['3d']['f1']:.3f} / {v['3d']['purity']:.3f} · {v['strict']['f1']:.3f} / "
                         f"{v['strict']['purity']:.3f}")
        mean = np.mean([r["variants"][n]["3d"]["f1"] for r in results])
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {mean:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", action="append", required=True, help="a stop-and-twist round's folder (repeat)")
    ap.add_argument("--out", default=os.path.join(TOP, "out", "bench", "location_s1_clustering.json"))
    args = ap.parse_args(argv)
    results = [bench_round(f, args.out) for f in args.data]
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"sigma_z_m": SIGMA_Z, "sigma_xy_m": SIGMA_XY, "rounds": results}, f, indent=1)
    with open(os.path.splitext(args.out)[0] + ".md", "w") as f:
        f.write(markdown(results))
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
