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

- with `--reach`: per rack face and along-aisle distance |dx| between antenna and tag (own aisle), how often the
  simulator's RFID model powers the face's tags from the run's own path (forward power over the mean tag
  sensitivity, from every antenna at one pose a second) against where the bag's reads of those tags are: in
  session S2 a tag that stays powered never replies again, so reads sit where power comes and goes;
- with `--resimulate OUT.bag`: the run's reads simulated again by advanrobot_sim's RFID model along the bag's own
  robot path (map -> base_footprint from /tf, 0.05 s steps, placed in the world by the two ground truths), with
  RfidConfig overrides (`--set session=S1`, `--set material_detuning_db.apparel=19`); OUT.bag has the demo bag's
  topics, so `rfid-location train/locate` run on it as on the demo's, and the face analysis above runs on it.
  The re-simulated reads follow the same path as the recorded ones (stops and twists included) but not the drive's
  reaction to them, and take the amcl estimate as the true pose (a few cm off).

Why a script and not a test: it reads the demo's recordings, which are not in the repository; nothing here is
used by the library.
"""
from __future__ import annotations

import argparse
import copy
import csv
import math
import sys

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from rfid_location import bayes
from rfid_location.bag import BagWriter, read_run
from rfid_location.transforms import quat_from_yaw, yaw_of

STEP_S = 0.05                                # the simulator's step (advanrobot_sim config/sim.yaml)
DX_BINS_M = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0)   # along-aisle distance bins of --reach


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


def map_in_world(truth, world_csv):
    """(x, y, yaw) of the map frame in the world: the rigid fit of the items' map positions (gt.csv) to their
    world positions (the demo's world-frame ground_truth_location.csv); the demo wrote one from the other."""
    world = load_truth(world_csv)
    common = [e for e in truth if e in world]
    if len(common) < 2:
        raise SystemExit(f"{world_csv}: fewer than 2 of the ground truth's items; not the same world")
    a = np.array([truth[e][0][:2] for e in common])
    b = np.array([world[e][0][:2] for e in common])
    ca, cb = a - a.mean(0), b - b.mean(0)
    yaw = math.atan2(float(np.sum(ca[:, 0] * cb[:, 1] - ca[:, 1] * cb[:, 0])), float(np.sum(ca * cb)))
    c, s = math.cos(yaw), math.sin(yaw)
    t = b.mean(0) - a.mean(0) @ np.array([[c, s], [-s, c]])
    resid = np.abs(a @ np.array([[c, s], [-s, c]]) + t - b).max()
    if resid > 0.01:
        raise SystemExit(f"{world_csv}: the items do not map onto gt.csv by one rigid transform (off by up to "
                         f"{resid:.3f} m)")
    return float(t[0]), float(t[1]), yaw


def robot_path(run, step_s):
    """The bag's robot path: stamps and map -> base_footprint poses (x, y, yaw) every step over the reads' span."""
    stamps = np.arange(math.floor(run.reads.stamp.min() / step_s) * step_s, run.reads.stamp.max() + step_s, step_s)
    p, q, ok = run.tf.lookup(run.root_frame, "base_footprint", stamps + step_s / 2)
    return stamps[ok], np.column_stack([p[ok, 0], p[ok, 1], yaw_of(q[ok])])


def to_world(pose, frame):
    """A map-frame planar pose (x, y, yaw) in the world, with `frame` the map's pose in the world."""
    c, s = math.cos(frame[2]), math.sin(frame[2])
    return frame[0] + c * pose[0] - s * pose[1], frame[1] + s * pose[0] + c * pose[1], pose[2] + frame[2]


def rfid_overrides(pairs):
    """RfidConfig.from_dict's mapping from KEY=VALUE pairs (YAML values; KEY.SUB sets one entry of a table)."""
    from advanrobot_sim.rfid_model import RfidConfig

    out = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"--set {pair!r}: expected KEY=VALUE, e.g. session=S1")
        value = yaml.safe_load(text)
        if "." in key:
            table, entry = key.split(".", 1)
            default = getattr(RfidConfig(), table, None)
            if not isinstance(default, dict):
                raise SystemExit(f"--set {pair!r}: {table} is not a table of RfidConfig")
            out.setdefault(table, copy.deepcopy(default))[entry] = value
        else:
            out[key] = value
    return out


def rfid_model(world_name, overrides, seed):
    """advanrobot_sim's world, RFID model and antenna mounts (robot.yaml), as the simulator node builds them."""
    from advanrobot_sim.rfid_model import RfidConfig, RfidSimulator
    from advanrobot_sim.rfid_scenarios import robot_antennas
    from advanrobot_sim.world import load_world

    world = load_world(world_name)
    ports, mounts = robot_antennas()
    try:
        cfg = RfidConfig.from_dict(overrides)
    except ValueError as e:
        raise SystemExit(f"--set: {e}") from None
    return world, RfidSimulator(world, ports, cfg, seed), mounts


def resimulate(run, world_name, frame, overrides, seed, out_bag):
    """The run's reads simulated again along its own path (see the module docstring); returns the read count."""
    from advanrobot_sim.rfid_scenarios import antenna_poses

    _world, sim, mounts = rfid_model(world_name, overrides, seed)
    stamps, path = robot_path(run, STEP_S)
    n = 0
    with BagWriter(out_bag) as w:
        w.write_static(stamps[0], [("base_footprint", f, m[:3, 3], Rotation.from_matrix(m[:3, :3]).as_quat())
                                   for f, m in sorted(mounts.items())])
        for t, pose in zip(stamps, path):
            reads = sim.step(float(t), STEP_S, antenna_poses(mounts, *to_world(pose, frame)))
            w.write_tf(t + STEP_S / 2, [(run.root_frame, "base_footprint", (pose[0], pose[1], 0.0),
                                         quat_from_yaw(pose[2])[0])])
            if reads:
                w.write_reads(t + STEP_S, [(r.stamp_s, r.epc, r.reader, r.port, r.frame, r.rssi_dbm, r.phase_rad,
                                            r.frequency_khz) for r in reads])
                n += len(reads)
    return n


def aisle_profile(sim, mounts, frame, path, tags, cols, fi, names, aisle_m):
    """Per face: the forward-power margin of its tags from the antenna facing them at the height nearest theirs,
    the base on the aisle's centre line (the median y of the path's poses in the face's aisle) with its yaw along
    the aisle, `off` metres before the tag: how far along the aisle a tag of each face can be powered."""
    from advanrobot_sim.rfid_scenarios import antenna_poses

    sens = sim.config.tag_sensitivity_dbm
    print(f"  aisle centre line, antenna facing the tag: median margin over {sens:g} dBm [dB] / share powered, "
          f"by distance along the aisle [m]")
    for i, f in enumerate(names):
        sel = np.flatnonzero(fi == i)
        near = np.abs(path[:, 1] - np.median(tags[sel, 1])) < aisle_m
        if not near.any():
            continue
        y = float(np.median(path[near, 1]))
        side = 1.0 if np.median(tags[sel, 1]) > y else -1.0  # the tags to the robot's left (+y) at yaw 0
        cells = []
        for off in (0.0, 1.0, 2.0, 3.0, 4.0):
            m = []
            for j in sel:
                facing = [k for k, a in mounts.items() if a[1, 0] * side > 0.5]
                ant = min(facing, key=lambda k, z=tags[j, 2]: abs(mounts[k][2, 3] - z))
                pose = antenna_poses(mounts, *to_world((tags[j, 0] - off, y, 0.0), frame))[ant]
                m.append(sim.forward_power_dbm(pose)[cols[j]] - sens)
            m = np.array(m)
            cells.append(f"{off:g}: {np.median(np.where(np.isfinite(m), m, -99.0)):+.1f} {np.mean(m >= 0):.2f}")
        print(f"  face {f}: " + " | ".join(cells))


def reach(run, truth, world_name, frame, aisle_m, every_s=1.0):
    """Per face and |dx| bin (own aisle): the share of (pose, antenna facing the tag, tag) samples the model powers,
    their median margin over the mean tag sensitivity, and the share of the bag's own-aisle reads of the face in
    that bin."""
    from advanrobot_sim.rfid_scenarios import antenna_poses

    world, sim, mounts = rfid_model(world_name, {}, 0)
    order = {it.epc: i for i, it in enumerate(world.items)}
    epcs = [e for e in truth if e in order]
    cols = np.array([order[e] for e in epcs])
    tags = np.array([truth[e][0] for e in epcs])
    names = sorted({face(truth[e][1]) for e in epcs})
    fi = np.array([names.index(face(truth[e][1])) for e in epcs])
    stamps, path = robot_path(run, STEP_S)
    keep = np.unique(np.floor((stamps - stamps[0]) / every_s), return_index=True)[1]
    nb = len(DX_BINS_M)
    total = np.zeros((len(names), nb))
    powered = np.zeros((len(names), nb))
    margins = []  # (face index, bin, margin) of the powered samples, per pose and antenna
    sens = sim.config.tag_sensitivity_dbm
    for pose in path[keep]:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        for frame_name, m in antenna_poses(mounts, *to_world(pose, frame)).items():
            pm, pb = mounts[frame_name][:3, 3], mounts[frame_name][:3, 0]
            ax, ay = pose[0] + c * pm[0] - s * pm[1], pose[1] + s * pm[0] + c * pm[1]  # antenna in the map
            bx, by = c * pb[0] - s * pb[1], s * pb[0] + c * pb[1]                    # its boresight
            own = (np.abs(ay - tags[:, 1]) < aisle_m) & (bx * (tags[:, 0] - ax) + by * (tags[:, 1] - ay) > 0)
            margin = sim.forward_power_dbm(m)[cols][own] - sens
            b = np.digitize(np.abs(ax - tags[own, 0]), DX_BINS_M) - 1
            np.add.at(total, (fi[own], b), 1)
            on = margin >= 0
            np.add.at(powered, (fi[own][on], b[on]), 1)
            margins.append(np.column_stack([fi[own][on], b[on], margin[on]]))
    margins = np.concatenate(margins) if margins else np.zeros((0, 3))
    aisle_profile(sim, mounts, frame, path, tags, cols, fi, names, aisle_m)
    reads = run.reads
    known = np.isin(reads.epc, epcs)
    rt = np.array([truth[e][0] for e in reads.epc[known]]).reshape(-1, 3)
    rf = np.array([face(truth[e][1]) for e in reads.epc[known]])
    rown = np.abs(reads.position[known, 1] - rt[:, 1]) < aisle_m
    rb = np.digitize(np.abs(reads.position[known, 0] - rt[:, 0]), DX_BINS_M) - 1
    labels = [f"{DX_BINS_M[k]:g}-{DX_BINS_M[k + 1]:g}" for k in range(nb - 1)] + [f">{DX_BINS_M[-1]:g}"]
    print(f"  own aisle, by |dx| [m] ({', '.join(labels)}): share of the facing antennas' samples that power the tag"
          f" / their median margin over {sens:g} dBm [dB] / share of the face's own-aisle reads")
    for i, f in enumerate(names):
        n_reads = max(int(np.sum(rown & (rf == f))), 1)
        cells = []
        for k in range(nb):
            mg = margins[(margins[:, 0] == i) & (margins[:, 1] == k), 2]
            share = np.sum(rown & (rf == f) & (rb == k)) / n_reads
            med = np.median(mg) if len(mg) else float("nan")
            cells.append(f"{powered[i, k] / max(total[i, k], 1):.2f} {med:+3.0f} {share:.2f}")
        print(f"  face {f}: " + " | ".join(cells))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("bag")
    p.add_argument("--ground-truth", required=True, help="the demo's gt.csv (map frame)")
    p.add_argument("--estimates", help="estimates.csv of `rfid-location locate` (the tags scored)")
    p.add_argument("--aisle-m", type=float, default=0.8, help="own aisle: antenna within this distance in y [m]")
    p.add_argument("--refit", action="store_true")
    p.add_argument("--faces", default="", help="with --refit: train on the references of these faces only")
    p.add_argument("--density", action="store_true", help="with --refit: the read-density likelihood")
    p.add_argument("--world-truth", help="the demo's ground_truth_location.csv (world frame): places the bag's map "
                   "in the simulated world, for --reach and --resimulate")
    p.add_argument("--world", default="demo_store", help="the simulated world of the run (default demo_store)")
    p.add_argument("--reach", action="store_true", help="where the RFID model powers each face's tags from the path")
    p.add_argument("--resimulate", metavar="OUT_BAG", help="simulate the reads again along the bag's path into "
                   "OUT_BAG and analyse that bag (--estimates must then come from locating OUT_BAG)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="with --resimulate: an RfidConfig override (repeatable)")
    p.add_argument("--seed", type=int, default=1, help="with --resimulate: the RFID model's seed")
    args = p.parse_args(argv)
    if args.aisle_m <= 0:
        p.error("--aisle-m must be > 0 m")
    if args.refit and not args.estimates:
        p.error("--refit needs --estimates (the tags to locate)")
    if (args.reach or args.resimulate) and not args.world_truth:
        p.error("--reach and --resimulate need --world-truth (the world-frame ground truth)")
    if args.set and not args.resimulate:
        p.error("--set applies to --resimulate only")
    overrides = rfid_overrides(args.set)
    if args.resimulate:
        from advanrobot_sim.rfid_model import RfidConfig

        try:  # a bad override is refused before the bag is read
            RfidConfig.from_dict(overrides).validate()
        except ValueError as e:
            p.error(f"--set: {e}")
    truth = load_truth(args.ground_truth)
    run = read_run(args.bag, progress=False)
    frame = map_in_world(truth, args.world_truth) if args.world_truth else None
    if args.resimulate:
        n = resimulate(run, args.world, frame, overrides, args.seed, args.resimulate)
        print(f"{args.bag}: {len(run.reads)} reads; re-simulated ({', '.join(args.set) or 'defaults'}, seed "
              f"{args.seed}): {n} reads -> {args.resimulate}")
        run = read_run(args.resimulate, progress=False)
    reads = run.reads
    print(args.resimulate or args.bag)
    if args.estimates:
        breakdown(args.estimates, truth)
    own_aisle(reads, truth, args.aisle_m)
    if args.reach:
        reach(run, truth, args.world, frame, args.aisle_m)
    if args.refit:
        refit(reads, truth, args.estimates, {f for f in args.faces.split(",") if f}, args.density)
    return 0


if __name__ == "__main__":
    sys.exit(main())
