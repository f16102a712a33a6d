"""`auto` settings of the Bayesian locator, chosen by cross-validation on the run's own reference tags (issue 19).

The references are split into folds (round robin in EPC order, so the split needs no seed); each fold's references
are located with a model trained on the other references only, for every candidate grid, K, Dmax, likelihood,
strongest N and estimate (MAP or posterior mean). The candidate with the lowest mean 3D error of the held-out
references wins (then the lower p95, then the simpler: coarser grid, larger K, smaller Dmax). Only the
references' positions enter, so the settings never depend on the other rows of a ground truth. No rospy.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from . import bayes

AUTO_RESOLUTIONS = (0.2, 0.3, 0.45)
AUTO_K = (1, 5, 10)
AUTO_DMAX = (0.6, 1.2, 1.8)
AUTO_STRONGEST = (0, 5, 10)
ESTIMATES = ("map", "mean")


@dataclass(frozen=True)
class BayesSpace:
    """What auto may choose; a setting the user gave is a one-value tuple."""

    resolutions: tuple = AUTO_RESOLUTIONS
    k_values: tuple = AUTO_K
    d_max_values: tuple = AUTO_DMAX
    likelihoods: tuple = bayes.LIKELIHOODS
    strongest: tuple = AUTO_STRONGEST
    estimates: tuple = ESTIMATES
    folds: int = 4


@dataclass(frozen=True)
class BayesSettings:
    resolution_m: float
    k_min: int
    d_max_m: float
    likelihood: str
    strongest: int
    estimate: str

    def as_dict(self):
        return dict(self.__dict__)

    def name(self):
        return (f"grid {self.resolution_m:g} m, K {self.k_min}, Dmax {self.d_max_m:g} m, {self.likelihood}, "
                f"strongest {self.strongest or 'all'}, {self.estimate}")


@dataclass
class BayesChoice:
    chosen: BayesSettings
    table: list = field(default_factory=list)  # (BayesSettings, mean_m, p95_m, n), best first
    why: str = ""

    def as_dict(self):
        return {"chosen": self.chosen.as_dict(), "why": self.why,
                "candidates": [dict(s.as_dict(), cv_mean_m=round(m, 4), cv_p95_m=round(p, 4), references=n)
                               for s, m, p, n in self.table]}


def folds_of(epcs, folds):
    """Round-robin folds of the sorted EPCs (at least 2 folds, at most one per reference)."""
    epcs = sorted(epcs)
    f = max(2, min(int(folds), len(epcs)))
    return [epcs[i::f] for i in range(f)]


def _score(errs, space, train_reads, test_reads, refs, targets, cells, cfg, lc):
    """Train on `refs` ({epc: (3,)}), locate `targets` ({epc: (3,)}) under every (K, Dmax, likelihood, strongest,
    estimate) of `space` at one grid; append each 3D error to errs[settings].

    The same posterior as bayes.locate_tag without phase or negative information (a product of the reads'
    likelihoods from a uniform prior), computed for all settings at once: the voxel of every (read, cell) is
    found once per model, each read's log-likelihood once per (K, Dmax, likelihood), and the strongest-N
    posteriors are partial sums of the reads in falling RSSI order."""
    if not np.isin(list(refs), train_reads.epc).any():
        return
    model = bayes.train(train_reads, refs, cfg, impute=False)
    ant_idx = {a: i for i, a in enumerate(model.antennas)}
    tags = []
    for e in sorted(targets):
        r = test_reads.subset(test_reads.epc == e)
        order = np.argsort(-r.rssi, kind="stable")
        r = r.subset(order[np.isin(r.antenna[order], list(ant_idx))])
        if len(r) == 0:
            continue
        rinv = Rotation.from_quat(r.quat).inv().as_matrix()
        rel = np.einsum("rij,rcj->rci", rinv, cells[None, :, :] - r.position[:, None, :])  # (R, C, 3)
        flat = model.grid.index(rel)
        ant = np.array([ant_idx[a] for a in r.antenna.tolist()])
        tags.append((np.asarray(targets[e]), r.rssi, ant, flat))
    if not tags:
        return
    floor = bayes.LocateConfig().floor
    lo, hi = model.rssi_range
    levels = _levels(model, max(space.d_max_values))
    for k, dm in itertools.product(space.k_values, space.d_max_values):
        informed, mean, sd = _imputed(levels, k, dm, model.grid.resolution, model.config.sigma_min_db)
        for true, rssi, ant, flat in tags:
            inside = flat >= 0
            f = np.where(inside, flat, 0)
            a = ant[:, None]
            inf = informed[a, f] & inside
            for lik in space.likelihoods:
                if lik == "uniform":
                    li = np.full(f.shape, 1.0 / max(hi - lo, 1.0))
                else:
                    s_ = sd[a, f]
                    li = np.exp(-0.5 * ((rssi[:, None] - mean[a, f]) / s_) ** 2) / (s_ * np.sqrt(2 * np.pi))
                ll = np.log(np.where(inf, np.maximum(li, floor), floor))
                cum = np.cumsum(ll, axis=0)
                for n in space.strongest:
                    lp = cum[(min(n, len(ll)) if n else len(ll)) - 1]
                    post = np.exp(lp - np.logaddexp.reduce(lp))
                    for which in space.estimates:
                        xyz = cells[int(np.argmax(post))] if which == "map" else post @ cells
                        errs.setdefault(BayesSettings(cfg.resolution_m, k, dm, lik, n, which), []).append(
                            float(np.linalg.norm(xyz - true)))


def _levels(model, d_max_m):
    """Algorithm 3's neighbourhood sums (count, sum, sum of squares; (L, A, V)) at every ring 0..Dmax, computed
    once per model so that each (K, Dmax) is a look-up (the same numbers as bayes.impute)."""
    res = model.grid.resolution
    shape = model.grid.shape
    n_levels = int(np.floor(d_max_m / res + 1e-9)) + 1
    n_levels = min(n_levels, max(shape) + 2)
    out = np.zeros((3, n_levels, len(model.antennas), int(np.prod(shape))))
    pad = n_levels - 1
    for a in range(len(model.antennas)):
        tables = np.stack([bayes._integral(v[a]) for v in (model.count, model.total, model.total_sq)])
        padded = np.pad(tables, [(0, 0)] + [(pad, pad)] * 3, mode="edge")
        for lv in range(n_levels):
            out[:, lv, a] = _box_sums3(padded, pad, shape, lv).reshape(3, -1)
    return out


def _box_sums3(padded, pad, shape, half):
    """bayes._box_sums of three stacked summed-volume tables at once, by slices instead of gathers.

    `padded`: the tables (3, nx+1, ny+1, nz+1) with `pad` >= `half` copies of their first and last planes added
    on each spatial axis. The clipped corner indices of bayes._box_sums, max(i - half, 0) and
    min(i + half + 1, n), are then the slices starting at pad - half and pad + half + 1: each term holds the same
    table entries, added in the same order, so the sums are the same, a few times faster.
    """
    lo = tuple(slice(pad - half, pad - half + n) for n in shape)
    hi = tuple(slice(pad + half + 1, pad + half + 1 + n) for n in shape)
    c = padded
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    return (c[:, x1, y1, z1] - c[:, x0, y1, z1] - c[:, x1, y0, z1] - c[:, x1, y1, z0]
            + c[:, x0, y0, z1] + c[:, x0, y1, z0] + c[:, x1, y0, z0] - c[:, x0, y0, z0])


def _imputed(levels, k_min, d_max_m, res, sigma_min_db):
    """(informed, mean, std) per (antenna, voxel) for one K and Dmax from `_levels`."""
    n_all, s_all, s2_all = levels
    last = min(int(np.floor(d_max_m / res + 1e-9)) + 1, n_all.shape[0])
    ok = n_all[:last] >= k_min
    informed = ok.any(axis=0)
    first = np.argmax(ok, axis=0)
    n = np.take_along_axis(n_all[:last], first[None], 0)[0]
    sm = np.take_along_axis(s_all[:last], first[None], 0)[0]
    s2 = np.take_along_axis(s2_all[:last], first[None], 0)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(informed, sm / n, 0.0)
        sd = np.sqrt(np.maximum(np.where(informed, s2 / n - mean ** 2, 0.0), 0.0))
    return informed, mean, np.maximum(sd, sigma_min_db)


def _config(base, res):
    return bayes.ModelConfig(resolution_m=res, k_min=base.k_min, d_max_m=base.d_max_m, sigma_min_db=base.sigma_min_db,
                             extent_m=base.extent_m, slot_s=base.slot_s, phase_max_dt_s=base.phase_max_dt_s).validate()


def _table(errs):
    n_max = max(len(v) for v in errs.values())
    table = [(s, float(np.mean(v)), float(np.percentile(v, 95)), len(v)) for s, v in errs.items() if len(v) == n_max]
    table.sort(key=lambda t: (round(t[1], 6), round(t[2], 6), -t[0].resolution_m, -t[0].k_min, t[0].d_max_m))
    return table


def choose(train_reads, test_reads, refs, cells_for, base_config, space=None, locate_config=None, progress=None):
    """Cross-validate every candidate of `space` on the references.

    `refs`: {epc: (3,)} known positions; `train_reads`: the reads that train the models (the training round, or the
    run itself); `test_reads`: the reads the held-out references are located from; `cells_for(resolution)`: the
    candidate cells at a grid resolution; `base_config`: a bayes.ModelConfig for the other model settings;
    `locate_config`: a bayes.LocateConfig whose phase settings are kept (negative information is not used here)."""
    space = space or BayesSpace()
    read = set(np.unique(test_reads.epc).tolist()) & set(np.unique(train_reads.epc).tolist())
    usable = [e for e in refs if e in read]
    if len(usable) < 2:
        raise ValueError(f"auto needs 2 or more reference tags read in the run, got {len(usable)}; mark reference "
                         "tags (reference=1) or give --likelihood, --strongest, --k-min and --d-max")
    lc = locate_config or bayes.LocateConfig()
    errs = {}
    for res in space.resolutions:
        cells = cells_for(res)
        if len(cells) == 0:
            continue
        for held in folds_of(usable, space.folds):
            _score(errs, space, train_reads, test_reads, {e: p for e, p in refs.items() if e not in held},
                   {e: refs[e] for e in held}, cells, _config(base_config, res), lc)
            if progress is not None:
                progress()
    if not errs:
        raise ValueError("auto: no reference could be located from the others (no candidate cells, or no read "
                         "of a training reference inside the model's grid)")
    table = _table(errs)
    best = table[0]
    why = (f"lowest mean 3D error of {best[3]} references each located by a model of the others "
           f"({len(folds_of(usable, space.folds))} folds): {best[1]:.3f} m (p95 {best[2]:.3f} m) among "
           f"{len(table)} candidates")
    return BayesChoice(best[0], table, why)


def oracle(train_reads, test_reads, refs, targets, cells_for, base_config, space=None, locate_config=None):
    """The same candidates scored with the ground truth of `targets` ({epc: (3,)}, tags that are not references),
    models trained on all references: the best combination a ground truth finds, to measure auto's gap. Never
    part of an estimate."""
    space = space or BayesSpace()
    lc = locate_config or bayes.LocateConfig()
    errs = {}
    for res in space.resolutions:
        cells = cells_for(res)
        if len(cells):
            _score(errs, space, train_reads, test_reads, refs, targets, cells, _config(base_config, res), lc)
    return _table(errs) if errs else []
