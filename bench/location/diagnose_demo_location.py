#!/usr/bin/env python3
"""Diagnosis of make demo's item location on demo_store (issue 19 item 6): where the error comes from.

For one demo run (its inventory bag, the location ground truth in the map frame, and optionally the estimates.csv
that `rfid-location locate` wrote), prints:

- the error of the estimates split into horizontal and vertical, by item height, by rack face (the first two
  fields of the block id, e.g. S01:front) and by the tag's number of reads;
- per rack face, how the antenna positions of a tag's reads from its own aisle (antenna within `--aisle-m` of
  the tag across the racks, which run along x in demo_store) follow the tag's x: slope ~1 and a small residual
  where the reads are where the ground truth says, slope ~0 where they are not;
- with `--refit`: the Bayes of auto's usual choice (uniform, K 1, Dmax 0.6 m, all reads, posterior mean) trained
  on all references, on the references of `--faces` only, or with the read-density likelihood (the uniform one
  weighted by the references' read count per voxel), on the tags of the estimates file, by face group.

Why a script and not a test: it reads the demo's recordings, which are not in the repository; nothing here is
used by the library.
"""
from __future__ import annotations

import argparse
import csv
import sys

import numpy as np

from rfid_location import bayes
from rfid_location.bag import read_run


def load_truth(path):
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out[row["epc"]] = (np.array([float(row[k]) for k in "xyz"]), row["block"],
                               row.get("reference", "0") == "1")
    return out


def face(block):
    return ":".join(block.split(":")[:2])


def summary(err):
    return f"n {len(err):4d} mean {err.mean():.3f} p95 {np.percentile(err, 95):.3f}" if len(err) else "n 0"


def breakdown(estimates, truth):
    rows = []
    with open(estimates, newline="") as f:
        for e in csv.DictReader(f):
            t, block, _ = truth[e["epc"]]
            d = np.array([float(e[k]) for k in ("mean_x", "mean_y", "mean_z")]) - t
            rows.append((float(np.linalg.norm(d)), d, t[2], face(block), int(e["reads"])))
    err = np.array([r[0] for r in rows])
    d = np.array([r[1] for r in rows])
    z = np.array([r[2] for r in rows])
    fc = np.array([r[3] for r in rows])
    nr = np.array([r[4] for r in rows])
    worst = err >= np.percentile(err, 90)
    print(f"  all: {summary(err)}; mean |dx| {np.abs(d[:, 0]).mean():.2f} |dy| {np.abs(d[:, 1]).mean():.2f} "
          f"|dz| {np.abs(d[:, 2]).mean():.2f} m; worst 10 %: |dx| {np.abs(d[worst, 0]).mean():.2f} "
          f"|dy| {np.abs(d[worst, 1]).mean():.2f} |dz| {np.abs(d[worst, 2]).mean():.2f} m")
    for lo, hi in ((0.0, 0.5), (0.5, 1.0), (1.0, 1.5), (1.5, 9.0)):
        m = (z >= lo) & (z < hi)
        print(f"  item z {lo:.1f}-{hi:.1f} m: {summary(err[m])}, dz bias {d[m, 2].mean() if m.any() else 0:+.2f}")
    for f in sorted(set(fc.tolist())):
        print(f"  face {f}: {summary(err[fc == f])}")
    for lo, hi in ((1, 6), (6, 11), (11, 21), (21, 10 ** 6)):
        m = (nr >= lo) & (nr < hi)
        print(f"  reads used {lo}-{hi - 1}: {summary(err[m])}")


def own_aisle(reads, truth, aisle_m):
    groups = {}
    for epc, (t, block, _) in truth.items():
        m = (reads.epc == epc) & (np.abs(reads.position[:, 1] - t[1]) < aisle_m)
        if m.any():
            groups.setdefault(face(block), []).append((t[0], reads.position[m, 0].mean()))
    for f in sorted(groups):
        a = np.array(groups[f])
        slope, icpt = np.polyfit(a[:, 0], a[:, 1], 1)
        resid = a[:, 1] - (slope * a[:, 0] + icpt)
        print(f"  face {f}: mean x of own-aisle reads = {slope:+.2f} * tag x {icpt:+.2f} m, residual sd "
              f"{resid.std():.2f} m ({len(a)} tags)")


def density_likelihood(model):
    """Per antenna: the uniform likelihood times the references' read count around each voxel over its mean."""
    width = max(model.rssi_range[1] - model.rssi_range[0], 1.0)
    out = []
    for a in range(len(model.antennas)):
        c = bayes._box_sums(bayes._integral(model.count[a]), model.count[a].shape, 1)
        out.append(c / max(c[model.informed[a]].mean(), 1e-12) / width)
    return np.stack(out)


def refit(reads, truth, estimates, faces, density):
    refs = {e: t for e, (t, b, r) in truth.items() if r and (not faces or face(b) in faces)}
    model = bayes.train(reads, refs, bayes.ModelConfig(k_min=1, d_max_m=0.6))
    pts = np.array(list(refs.values()))
    res = model.grid.resolution
    lo, hi = pts.min(0) - 1.0, pts.max(0) + 1.0
    g = np.stack(np.meshgrid(*[np.arange(lo[d], hi[d], res) + res / 2 for d in range(3)], indexing="ij"),
                 -1).reshape(-1, 3)
    near = np.min(np.hypot(g[:, None, 0] - pts[None, :, 0], g[:, None, 1] - pts[None, :, 1]), axis=1) <= 1.0
    cells = g[near & (g[:, 2] >= 0) & (g[:, 2] <= pts[:, 2].max() + res / 2)]  # cells within 1 m of a reference
    cfg = bayes.LocateConfig(likelihood="uniform", strongest=0)
    plain = bayes.read_likelihood
    if density:
        dens = density_likelihood(model)

        def lik(m, a, rssi, rel, c):
            f = m.grid.index(rel)
            ok = (f >= 0) & m.informed[a].reshape(-1)[np.where(f >= 0, f, 0)]
            return np.where(ok, np.maximum(dens[a].reshape(-1)[np.where(f >= 0, f, 0)], c.floor), c.floor)
        bayes.read_likelihood = lik
    try:
        with open(estimates, newline="") as f:
            epcs = [e["epc"] for e in csv.DictReader(f)]
        err = np.array([np.linalg.norm(bayes.locate_tag(model, reads.subset(reads.epc == e), cells, cfg).mean_xyz
                                       - truth[e][0]) for e in epcs])
    finally:
        bayes.read_likelihood = plain
    sel = np.array([face(truth[e][1]) in faces for e in epcs]) if faces else np.zeros(len(epcs), dtype=bool)
    print(f"  refit ({len(refs)} references{', faces ' + ','.join(sorted(faces)) if faces else ''}"
          f"{', read-density likelihood' if density else ''}; {len(cells)} cells): all {summary(err)}"
          + (f"; on those faces {summary(err[sel])}; elsewhere {summary(err[~sel])}" if faces else ""))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("bag")
    p.add_argument("--ground-truth", required=True, help="the demo's gt.csv (map frame)")
    p.add_argument("--estimates", help="estimates.csv of `rfid-location locate` (the tags scored)")
    p.add_argument("--aisle-m", type=float, default=0.8, help="own aisle: antenna within this distance in y [m]")
    p.add_argument("--refit", action="store_true")
    p.add_argument("--faces", default="", help="with --refit: train on the references of these faces only")
    p.add_argument("--density", action="store_true", help="with --refit: the read-density likelihood")
    args = p.parse_args(argv)
    if args.aisle_m <= 0:
        p.error("--aisle-m must be > 0 m")
    if args.refit and not args.estimates:
        p.error("--refit needs --estimates (the tags to locate)")
    truth = load_truth(args.ground_truth)
    reads = read_run(args.bag, progress=False).reads
    print(args.bag)
    if args.estimates:
        breakdown(args.estimates, truth)
    own_aisle(reads, truth, args.aisle_m)
    if args.refit:
        refit(reads, truth, args.estimates, {f for f in args.faces.split(",") if f}, args.density)
    return 0


if __name__ == "__main__":
    sys.exit(main())
