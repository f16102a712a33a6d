"""Recursive Bayesian estimation of item locations (§6.3).

A detection model per antenna on a 3D grid of positions relative to the antenna (resolution 0.30 m in the thesis)
holds the count, mean and standard deviation of RSSI of the reference tags' reads (eq. 6.27). Sparse voxels are
filled by imputation (Algorithm 3, K and Dmax). The location of an item is then the posterior over candidate
positions (the occupied cells of the shelves) after one Bayes update per read (eqs 6.24 to 6.26), with a
Gaussian or a uniform RSSI likelihood.

Beyond the thesis, `negative=True` also uses the robot poses where the item was in reach of an antenna and that
antenna read other tags but not this one: each such time slot multiplies the posterior by 1 - p_detect, with
p_detect learned per voxel from the reference tags in the same way as the RSSI statistics; `phase=True` adds the
differential phase of consecutive reads (module `phase`), evaluated on a sub-grid of the plausible cells.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from . import phase as phase_mod

LIKELIHOODS = ("uniform", "gaussian")


@dataclass(frozen=True)
class ModelConfig:
    resolution_m: float = 0.30       # voxel edge of the relative grid [m]
    k_min: int = 5                   # K of Algorithm 3: minimum samples for a voxel
    d_max_m: float = 1.20            # Dmax of Algorithm 3: maximum expansion distance [m]
    sigma_min_db: float = 1.0        # floor of the RSSI standard deviation [dB]
    extent_m: tuple = (-2.0, 6.0, -4.0, 4.0, -3.0, 3.0)  # relative grid box x0 x1 y0 y1 z0 z1 [m]
    slot_s: float = 1.0              # time slot of the negative information [s]
    phase_max_dt_s: float = 8.0      # phase pairs: longest time between two reads of one antenna and channel [s]

    def validate(self):
        if self.resolution_m <= 0:
            raise ValueError(f"resolution_m must be > 0 m, got {self.resolution_m}")
        if self.k_min < 1:
            raise ValueError(f"k_min (K) must be >= 1, got {self.k_min}")
        if self.d_max_m < 0:
            raise ValueError(f"d_max_m (Dmax) must be >= 0 m, got {self.d_max_m}")
        if self.phase_max_dt_s <= 0:
            raise ValueError(f"phase_max_dt_s must be > 0 s, got {self.phase_max_dt_s}")
        return self


def relative_positions(points, ant_pos, ant_quat):
    """Positions of `points` (n, 3) or (3,) in the frames of antennas at poses (n, 3), (n, 4): delta of eq. 6.25."""
    return Rotation.from_quat(ant_quat).inv().apply(np.asarray(points) - ant_pos)


@dataclass
class Grid:
    lo: np.ndarray            # (3,) corner of the grid [m]
    resolution: float
    shape: tuple

    def index(self, rel):
        """Flat voxel index of relative positions (..., 3), -1 outside the grid."""
        ijk = np.floor((rel - self.lo) / self.resolution).astype(np.int64)
        inside = np.all((ijk >= 0) & (ijk < np.array(self.shape)), axis=-1)
        flat = np.ravel_multi_index(tuple(np.clip(ijk, 0, np.array(self.shape) - 1)[..., d] for d in range(3)),
                                    self.shape)
        return np.where(inside, flat, -1)

    def centres(self, axis):
        return self.lo[axis] + (np.arange(self.shape[axis]) + 0.5) * self.resolution


def _integral(vol):
    """Summed-volume table of `vol` with a leading zero plane on each axis."""
    return np.pad(vol, [(1, 0)] * 3).cumsum(0).cumsum(1).cumsum(2)


def _box_sums(c, shape, half):
    """Sum over the cube of half-width `half` voxels centred on every voxel, from the summed-volume table `c`."""
    lo = [np.clip(np.arange(s) - half, 0, s) for s in shape]
    hi = [np.clip(np.arange(s) + half + 1, 0, s) for s in shape]
    x0, y0, z0 = np.ix_(*lo)
    x1, y1, z1 = np.ix_(*hi)
    return (c[x1, y1, z1] - c[x0, y1, z1] - c[x1, y0, z1] - c[x1, y1, z0]
            + c[x0, y0, z1] + c[x0, y1, z0] + c[x1, y0, z0] - c[x0, y0, z0])


def impute(count, total, total_sq, k_min, d_max_m, resolution_m):
    """Algorithm 3 on one antenna's grid: mean, std [dB] and informed mask per voxel.

    A voxel with K or more samples keeps its own statistics (line 4); otherwise the neighbourhood grows one
    ring of voxels at a time (the leaf's siblings, then the next level up, lines 6-7) until it holds K samples,
    or the ring's distance from the leaf exceeds Dmax (line 5), and then the voxel stays empty (line 9). The
    neighbourhood is a cube centred on the voxel rather than an aligned octree node, so that it does not depend
    on where the voxel sits inside its parent; its distance is the ring radius in metres.
    """
    shape = count.shape
    mean = np.full(shape, np.nan)
    var = np.full(shape, np.nan)
    done = np.zeros(shape, dtype=bool)
    cn, cs, cs2 = _integral(count), _integral(total), _integral(total_sq)
    level = 0
    while level * resolution_m <= d_max_m + 1e-9:
        n = _box_sums(cn, shape, level)
        take = ~done & (n >= k_min)
        if take.any():
            s = _box_sums(cs, shape, level)[take]
            s2 = _box_sums(cs2, shape, level)[take]
            mean[take] = s / n[take]
            var[take] = np.maximum(s2 / n[take] - mean[take] ** 2, 0.0)
            done |= take
        if done.all() or level > max(shape):
            break
        level += 1
    return mean, np.sqrt(var), done


@dataclass
class DetectionModel:
    """Per-antenna relative grids of RSSI statistics (eq. 6.27), imputed, plus detection probabilities."""

    config: ModelConfig
    grid: Grid
    antennas: list
    count: np.ndarray         # (A, nx, ny, nz) reads per voxel
    total: np.ndarray         # sum of RSSI [dBm]
    total_sq: np.ndarray      # sum of RSSI^2
    visits: np.ndarray        # time slots with the antenna active and a reference tag in the voxel
    hits: np.ndarray          # of those, slots where the antenna read the tag
    rssi_range: tuple         # global min, max RSSI [dBm] (uniform likelihood)
    mean: np.ndarray = field(default=None)
    std: np.ndarray = field(default=None)
    informed: np.ndarray = field(default=None)
    p_detect: np.ndarray = field(default=None)
    imputed_with: tuple = (None, None)  # (K, Dmax [m]) of the last imputation
    phase_fit: phase_mod.PhaseFit = None  # von Mises fit of the references' phase residuals (None: not learned)

    def impute(self, k_min=None, d_max_m=None, detection=True):
        """Fill mean/std/informed (Algorithm 3) and p_detect for given K and Dmax (defaults: the config's);
        `detection=False` leaves p_detect as it is (what only the negative information uses; auto skips it)."""
        k = self.config.k_min if k_min is None else k_min
        d = self.config.d_max_m if d_max_m is None else d_max_m
        self.imputed_with = (k, d)
        out = [impute(self.count[a], self.total[a], self.total_sq[a], k, d, self.grid.resolution)
               for a in range(len(self.antennas))]
        self.mean = np.stack([o[0] for o in out])
        self.std = np.stack([o[1] for o in out])
        self.informed = np.stack([o[2] for o in out])
        if not detection:
            return self
        pd = []
        for a in range(len(self.antennas)):
            # the same expansion for p_detect: hits / visits over the smallest neighbourhood with K visits
            v_mean, _, v_ok = impute(self.visits[a], self.hits[a], self.hits[a], k, d, self.grid.resolution)
            pd.append(np.where(v_ok, v_mean, 0.0))
        self.p_detect = np.stack(pd)
        return self

    def save(self, path):
        np.savez_compressed(path, antennas=np.array(self.antennas), lo=self.grid.lo, res=self.grid.resolution,
                            shape=np.array(self.grid.shape), count=self.count, total=self.total,
                            total_sq=self.total_sq, visits=self.visits, hits=self.hits,
                            rssi_range=np.array(self.rssi_range), config=np.array(
                                [self.config.resolution_m, self.config.k_min, self.config.d_max_m,
                                 self.config.sigma_min_db, self.config.slot_s, *self.config.extent_m,
                                 self.config.phase_max_dt_s]),
                            **({} if self.phase_fit is None else {"phase_fit": self.phase_fit.as_array()}))

    @staticmethod
    def load(path):
        z = np.load(path)
        c = z["config"]
        cfg = ModelConfig(resolution_m=float(c[0]), k_min=int(c[1]), d_max_m=float(c[2]), sigma_min_db=float(c[3]),
                          slot_s=float(c[4]), extent_m=tuple(float(v) for v in c[5:11]),
                          **({"phase_max_dt_s": float(c[11])} if len(c) > 11 else {}))  # older models: default
        grid = Grid(z["lo"], float(z["res"]), tuple(int(v) for v in z["shape"]))
        pf = None
        if "phase_fit" in z:
            pf = phase_mod.PhaseFit.from_array(z["phase_fit"])
        return DetectionModel(cfg, grid, [str(a) for a in z["antennas"]], z["count"], z["total"], z["total_sq"],
                              z["visits"], z["hits"], tuple(float(v) for v in z["rssi_range"]), phase_fit=pf)


def active_slots(reads, slot_s):
    """{antenna: sorted slot indices in which the antenna read anything}, and the slot origin [s]."""
    t0 = float(reads.stamp.min())
    slots = np.floor((reads.stamp - t0) / slot_s).astype(np.int64)
    return {a: np.unique(slots[reads.antenna == a]) for a in reads.antennas()}, t0


def train(reads, positions_by_epc, config=None, tf=None, root_frame="map", progress=False, impute=True):
    """Learn the detection model from the reads of reference tags with known positions (dict epc -> (3,)).

    With `tf` (the run's tf tree) the time slots where an antenna was active and a reference tag was not read
    are counted too (visits/hits), for the negative information. The phase residuals of the references' read
    pairs give the concentration and sign convention of the phase term (`phase.fit`).
    """
    cfg = (config or ModelConfig()).validate()
    ext = np.array(cfg.extent_m, dtype=float).reshape(3, 2)
    res = cfg.resolution_m
    shape = tuple(int(np.ceil((e[1] - e[0]) / res)) for e in ext)
    grid = Grid(ext[:, 0].copy(), res, shape)
    antennas = reads.antennas()
    A = len(antennas)
    count = np.zeros((A, *shape))
    total = np.zeros((A, *shape))
    total_sq = np.zeros((A, *shape))
    visits = np.zeros((A, *shape))
    hits = np.zeros((A, *shape))
    ref = np.array([e in positions_by_epc for e in reads.epc.tolist()])
    r = reads.subset(ref)
    if len(r) == 0:
        raise ValueError("no reads of reference tags: mark reference tags in the ground truth (column reference)")
    tag_pos = np.array([positions_by_epc[e] for e in r.epc.tolist()])
    rel = relative_positions(tag_pos, r.position, r.quat)
    flat = grid.index(rel)
    for a, name in enumerate(antennas):
        m = (r.antenna == name) & (flat >= 0)
        np.add.at(count[a].reshape(-1), flat[m], 1.0)
        np.add.at(total[a].reshape(-1), flat[m], r.rssi[m])
        np.add.at(total_sq[a].reshape(-1), flat[m], r.rssi[m] ** 2)
    if tf is not None:
        slots, t0 = active_slots(reads, cfg.slot_s)
        rslot = np.floor((r.stamp - t0) / cfg.slot_s).astype(np.int64)
        refs = list(positions_by_epc.items())
        for a, name in enumerate(tqdm(antennas, desc="detection probability", disable=not progress, leave=False)):
            s = slots.get(name, np.zeros(0, dtype=np.int64))
            p, q, ok = tf.lookup(root_frame, name, t0 + (s + 0.5) * cfg.slot_s)
            s, p, q = s[ok], p[ok], q[ok]
            if len(s) == 0:  # no slot centre of this antenna has a pose (a run shorter than a slot)
                continue
            for epc, pos in refs:
                f = grid.index(relative_positions(np.asarray(pos), p, q))
                read_slots = np.unique(rslot[(r.epc == epc) & (r.antenna == name)])
                hit = np.isin(s, read_slots)
                m = f >= 0
                np.add.at(visits[a].reshape(-1), f[m], 1.0)
                np.add.at(hits[a].reshape(-1), f[m & hit], 1.0)
    by_tag = [(e, r.subset(r.epc == e)) for e in sorted(set(r.epc.tolist()))]
    pf = phase_mod.fit(by_tag, positions_by_epc, cfg.phase_max_dt_s)
    model = DetectionModel(cfg, grid, antennas, count, total, total_sq, visits, hits,
                           (float(r.rssi.min()), float(r.rssi.max())), phase_fit=pf)
    return model.impute() if impute else model  # impute=False: the caller imputes (auto's cross-validation)


def candidate_cells(points, resolution_m):
    """Centres of the cells of a 3D grid of `resolution_m` that hold at least one of `points` (the occupied cells
    of the shelves, as a 3D occupancy map would give them)."""
    ijk = np.unique(np.floor(np.asarray(points) / resolution_m).astype(np.int64), axis=0)
    return (ijk + 0.5) * resolution_m


@dataclass(frozen=True)
class LocateConfig:
    likelihood: str = "uniform"      # uniform or gaussian RSSI likelihood
    strongest: int = 0               # use only the N strongest reads per tag (0: all)
    floor: float = 1e-4              # likelihood of a read where the model holds nothing (avoids a zero posterior)
    negative: bool = False           # also use the slots where the tag was in reach and not read
    negative_floor: float = 0.05     # smallest factor 1 - p_detect of one missed slot
    window_s: float = 20.0           # negative information: slots within this time of the tag's reads [s]
    phase: bool = False              # also use the differential phase of consecutive reads (module phase)
    phase_kappa: float = 0.0         # von Mises concentration of the phase term (0: the model's learned one)
    phase_subdivision: int = 3       # sub-grid points per cell edge for the phase term (3: 0.10 m in 0.30 m)

    def validate(self):
        if self.likelihood not in LIKELIHOODS:
            raise ValueError(f"likelihood must be one of {LIKELIHOODS}, got '{self.likelihood}'")
        if self.strongest < 0:
            raise ValueError(f"strongest must be >= 0, got {self.strongest}")
        if not 0 < self.floor < 1:
            raise ValueError(f"floor must be in (0, 1), got {self.floor}")
        if self.phase_kappa < 0:
            raise ValueError(f"phase_kappa must be >= 0 (0: learned from the references), got {self.phase_kappa}")
        if self.phase_subdivision < 1:
            raise ValueError(f"phase_subdivision must be >= 1, got {self.phase_subdivision}")
        return self


@dataclass
class Estimate:
    epc: str
    map_xyz: np.ndarray       # maximum a posteriori candidate [m]
    mean_xyz: np.ndarray      # posterior mean [m]
    spread_m: float           # sqrt of the trace of the posterior covariance [m]
    map_prob: float
    n_reads: int
    phase_pairs: int = 0      # read pairs that the phase term used


def read_likelihood(model, ant_index, rssi, rel, cfg):
    """p(rssi | delta, antenna) (eq. 6.26) for one read at relative positions `rel` (C, 3) of the candidates."""
    flat = model.grid.index(rel)
    inside = flat >= 0
    f = np.where(inside, flat, 0)
    informed = model.informed[ant_index].reshape(-1)[f] & inside
    if cfg.likelihood == "uniform":
        lo, hi = model.rssi_range
        lik = np.full(len(rel), 1.0 / max(hi - lo, 1.0))
    else:
        mu = model.mean[ant_index].reshape(-1)[f]
        sd = np.maximum(np.nan_to_num(model.std[ant_index].reshape(-1)[f]), model.config.sigma_min_db)
        lik = np.exp(-0.5 * ((rssi - np.nan_to_num(mu)) / sd) ** 2) / (sd * np.sqrt(2 * np.pi))
    return np.where(informed, np.maximum(lik, cfg.floor), cfg.floor)


def _phase_refine(model, reads, candidates, log_post, cfg):
    """Sub-grid points of the plausible cells and their log posterior with the phase term, or None.

    The RSSI model is per 0.30 m voxel, so a sub-point inherits its cell's log posterior; the phase term then
    tells the sub-points apart (and, summed over a cell, the cells).
    """
    fit = model.phase_fit
    if not cfg.phase_kappa and (fit is None or fit.kappa <= 0):
        return None
    pairs = phase_mod.consecutive_pairs(reads, model.config.phase_max_dt_s)
    if len(pairs) == 0:
        return None
    if cfg.phase_kappa:
        kappa = np.full(len(pairs), cfg.phase_kappa)
    else:  # the concentration learned for pairs with this much antenna travel
        kappa = fit.kappa_for(np.linalg.norm(reads.position[pairs.second] - reads.position[pairs.first], axis=1))
    if not np.any(kappa > 0):
        return None
    keep = np.flatnonzero(log_post > log_post.max() - 12.0)
    s = cfg.phase_subdivision
    h = model.grid.resolution / s
    off = (np.arange(s) - (s - 1) / 2) * h
    sub = np.stack(np.meshgrid(off, off, off, indexing="ij"), axis=-1).reshape(-1, 3)
    points = (candidates[keep][:, None, :] + sub[None, :, :]).reshape(-1, 3)
    lp = np.repeat(log_post[keep], len(sub))
    lp = lp + phase_mod.log_likelihood(points, reads, pairs, kappa, fit.sign if fit is not None else 1.0,
                                       spacing_m=h if s > 1 else model.grid.resolution)
    return points, lp - np.logaddexp.reduce(lp), int(np.count_nonzero(kappa > 0))


def locate_tag(model, reads, candidates, cfg, negative_slots=None):
    """Posterior over `candidates` for one tag's reads (recursive update, eq. 6.24, from a uniform prior).

    `negative_slots`: optional {antenna index: (positions (S, 3), quats (S, 4))} of the slots where that antenna
    was active near the tag's reads and did not read it. With `cfg.phase` the estimate is taken over the
    sub-grid points of the plausible cells (`_phase_refine`), from all the tag's reads (not only the strongest).
    """
    order = np.argsort(-reads.rssi, kind="stable")
    if cfg.strongest:
        order = order[: cfg.strongest]
    ant_idx = {a: i for i, a in enumerate(model.antennas)}
    log_post = np.full(len(candidates), -np.log(len(candidates)))
    used = 0
    for k in order:
        a = ant_idx.get(reads.antenna[k])
        if a is None:
            continue
        rel = relative_positions(candidates, reads.position[k], reads.quat[k])
        log_post += np.log(read_likelihood(model, a, reads.rssi[k], rel, cfg))
        log_post -= np.logaddexp.reduce(log_post)  # eta of eq. 6.24
        used += 1
    if negative_slots:
        keep = np.flatnonzero(log_post > log_post.max() - 12.0)  # candidates still plausible
        sub = candidates[keep]
        for a, (pos, quat) in negative_slots.items():
            rinv = Rotation.from_quat(quat).inv().as_matrix()                       # (S, 3, 3)
            rel = np.einsum("sij,scj->sci", rinv, sub[None, :, :] - pos[:, None, :])  # (S, C, 3)
            f = model.grid.index(rel)
            pd = np.where(f >= 0, model.p_detect[a].reshape(-1)[np.where(f >= 0, f, 0)], 0.0)
            log_post[keep] += np.log(np.maximum(1.0 - pd, cfg.negative_floor)).sum(axis=0)
        log_post -= np.logaddexp.reduce(log_post)
    points, n_pairs = candidates, 0
    refined = _phase_refine(model, reads, candidates, log_post, cfg) if cfg.phase else None
    if refined is not None:
        points, log_post, n_pairs = refined
    post = np.exp(log_post)
    i = int(np.argmax(post))
    mean = post @ points
    cov = (points - mean).T @ ((points - mean) * post[:, None])
    return Estimate(str(reads.epc[0]), points[i], mean, float(np.sqrt(max(np.trace(cov), 0.0))),
                    float(post[i]), used, n_pairs)


def locate(model, reads, candidates, epcs=None, config=None, tf=None, root_frame="map", progress=True):
    """Estimates for every EPC in `epcs` (default: all in `reads`); `tf` is needed for the negative information."""
    cfg = (config or LocateConfig()).validate()
    if epcs is None:
        epcs = np.unique(reads.epc)
    order = np.argsort(reads.epc, kind="stable")
    sorted_epc = reads.epc[order]
    neg_poses = None
    if cfg.negative:
        if tf is None:
            raise ValueError("negative information needs the run's tf tree (pass tf=run.tf)")
        slots, t0 = active_slots(reads, model.config.slot_s)
        neg_poses = {}
        for a, name in enumerate(model.antennas):
            s = slots.get(name, np.zeros(0, dtype=np.int64))
            p, q, ok = tf.lookup(root_frame, name, t0 + (s + 0.5) * model.config.slot_s)
            neg_poses[a] = (s[ok], p[ok], q[ok])
    out = []
    for epc in tqdm(epcs, desc="locating", unit="tag", disable=not progress, leave=False):
        lo, hi = np.searchsorted(sorted_epc, epc, "left"), np.searchsorted(sorted_epc, epc, "right")
        if hi == lo:
            continue
        r = reads.subset(order[lo:hi])
        neg = None
        if neg_poses is not None:
            neg = {}
            rs = np.floor((r.stamp - t0) / model.config.slot_s).astype(np.int64)
            t_lo, t_hi = rs.min() - cfg.window_s / model.config.slot_s, rs.max() + cfg.window_s / model.config.slot_s
            for a, (s, p, q) in neg_poses.items():
                read_here = np.unique(rs[r.antenna == model.antennas[a]])
                m = (s >= t_lo) & (s <= t_hi) & ~np.isin(s, read_here)
                if m.any():
                    neg[a] = (p[m], q[m])
        out.append(locate_tag(model, r, candidates, cfg, neg))
    return out


def errors(estimates, gt, which="map"):
    """3D Euclidean errors [m] of estimates against the ground truth (NaN for unknown EPCs)."""
    row = gt.lookup([e.epc for e in estimates])
    est = np.array([e.map_xyz if which == "map" else e.mean_xyz for e in estimates]).reshape(-1, 3)
    err = np.linalg.norm(est - gt.position[np.maximum(row, 0)], axis=1)
    err[row < 0] = np.nan
    return err


def error_summary(err):
    err = np.asarray(err)
    err = err[np.isfinite(err)]
    if len(err) == 0:
        return {"n": 0}
    return {"n": int(len(err)), "mean_m": float(err.mean()), "median_m": float(np.median(err)),
            "p95_m": float(np.percentile(err, 95)), "max_m": float(err.max())}
