"""Differential phase of consecutive reads (beyond the thesis, §6.3 uses RSSI only).

A reader reports the backscatter phase phi = 4*pi*d/lambda + theta_tag + theta_reader(port, channel) + noise
(mod 2 pi): the offsets of the tag and of the reader's port on a channel are unknown, but they cancel in the
difference of two reads of one tag by the same antenna on the same channel. That difference, wrapped to
(-pi, pi], is compared with the change predicted from a candidate position x,

    delta_phi_pred(x) = sign * 4*pi*(|x - p_j| - |x - p_i|) / lambda,

with a von Mises likelihood exp(kappa * cos(delta_phi - delta_phi_pred)). The concentration kappa is learned from
the reference tags (maximum-likelihood von Mises fit of the residuals at their known positions), per class of
baseline (how far the antenna moved between the two reads), and so is the sign convention (readers differ in whether
phase grows or falls with distance). Multipath adds a phase that is not 4*pi*d/lambda and that changes as the
antenna moves, the more the farther it moves; the learned kappas say how much of the phase is geometry.

The candidates are 0.30 m cells while the phase wraps every lambda/2 = 0.17 m of path change, so the term is
evaluated on a sub-grid of each plausible cell, and each pair's concentration is lowered by the phase error that
the sub-grid spacing alone causes (1/kappa_eff = 1/kappa + sigma_grid^2, sigma_grid from the gradient of the
path difference), so a long baseline that the sub-grid cannot resolve does not turn into confident noise.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import i0e

SPEED_OF_LIGHT_M_S = 299792458.0


def wrap(angle_rad):
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle_rad) + np.pi) % (2 * np.pi) - np.pi


def wavelength_m(frequency_khz):
    return SPEED_OF_LIGHT_M_S / (np.asarray(frequency_khz, dtype=float) * 1e3)


@dataclass(frozen=True)
class PhasePairs:
    """Index pairs (first, second) into one tag's reads: same antenna, same channel, close in time."""

    first: np.ndarray   # (P,) indices
    second: np.ndarray  # (P,) indices

    def __len__(self):
        return len(self.first)


def consecutive_pairs(reads, max_dt_s, min_baseline_m=0.0):
    """Consecutive reads of one tag by one antenna on one channel at most `max_dt_s` apart [s].

    `reads` holds one tag's reads (any order). Each read is paired with the next read of the same antenna and
    frequency only, so P pairs carry P independent phase differences (no read is used twice as the later one).
    Pairs whose antenna moved less than `min_baseline_m` [m] carry no geometry and are dropped.
    """
    if len(reads) < 2:
        return PhasePairs(np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
    order = np.lexsort((reads.stamp, reads.frequency, reads.antenna))
    ant, freq, t = reads.antenna[order], reads.frequency[order], reads.stamp[order]
    same = (ant[1:] == ant[:-1]) & (freq[1:] == freq[:-1]) & (t[1:] - t[:-1] <= max_dt_s) & (t[1:] > t[:-1])
    has_phase = np.isfinite(reads.phase[order])  # NaN: no phase (data.signal_notes), no pair
    same &= has_phase[1:] & has_phase[:-1]
    first, second = order[:-1][same], order[1:][same]
    if min_baseline_m > 0 and len(first):
        moved = np.linalg.norm(reads.position[second] - reads.position[first], axis=1)
        keep = moved >= min_baseline_m
        first, second = first[keep], second[keep]
    return PhasePairs(first, second)


def measured_change(reads, pairs):
    """Wrapped measured phase change of each pair [rad]."""
    return wrap(reads.phase[pairs.second] - reads.phase[pairs.first])


def predicted_change(points, pos_first, pos_second, frequency_khz, sign=1.0):
    """Predicted phase change [rad] (P, C) of pairs (antenna positions (P, 3)) for points (C, 3), unwrapped."""
    d1 = np.linalg.norm(points[None, :, :] - pos_first[:, None, :], axis=2)
    d2 = np.linalg.norm(points[None, :, :] - pos_second[:, None, :], axis=2)
    return sign * 4 * np.pi * (d2 - d1) / wavelength_m(frequency_khz)[:, None]


def grid_phase_sd(points, pos_first, pos_second, frequency_khz, spacing_m):
    """Std [rad] (P, C) of the predicted change over a cube of edge `spacing_m` around each point.

    The gradient of |x - p2| - |x - p1| is u2 - u1 (unit vectors from the antennas); a uniform offset in a cube of
    edge h has variance h^2/12 per axis, so the std is (4 pi / lambda) |u2 - u1| h / sqrt(12).
    """
    u1 = points[None, :, :] - pos_first[:, None, :]
    u2 = points[None, :, :] - pos_second[:, None, :]
    u1 /= np.maximum(np.linalg.norm(u1, axis=2, keepdims=True), 1e-6)
    u2 /= np.maximum(np.linalg.norm(u2, axis=2, keepdims=True), 1e-6)
    grad = np.linalg.norm(u2 - u1, axis=2)
    return 4 * np.pi / wavelength_m(frequency_khz)[:, None] * grad * spacing_m / np.sqrt(12.0)


def log_likelihood(points, reads, pairs, kappa, sign=1.0, spacing_m=0.0):
    """Sum over pairs of kappa_eff * cos(measured - predicted) (P pairs, C points) -> (C,).

    The von Mises normaliser depends on kappa_eff, which varies with the point through the grid term, so it is
    kept: log vM = kappa cos(.) - log(2 pi I0(kappa)) (scipy's i0e keeps it finite for large kappa).
    """
    kappa = np.asarray(kappa, dtype=float)
    if len(pairs) == 0 or not np.any(kappa > 0):
        return np.zeros(len(points))
    kappa = np.broadcast_to(kappa, (len(pairs),))[:, None]  # per pair
    use = kappa[:, 0] > 0
    if not use.all():
        pairs, kappa = PhasePairs(pairs.first[use], pairs.second[use]), kappa[use]
    p1, p2 = reads.position[pairs.first], reads.position[pairs.second]
    freq = reads.frequency[pairs.first]
    resid = measured_change(reads, pairs)[:, None] - predicted_change(points, p1, p2, freq, sign)
    if spacing_m > 0:
        sd = grid_phase_sd(points, p1, p2, freq, spacing_m)
        k_eff = 1.0 / (1.0 / kappa + sd ** 2)
    else:
        k_eff = np.broadcast_to(kappa, resid.shape)
    log_norm = np.log(2 * np.pi * i0e(k_eff)) + k_eff  # log(2 pi I0(k)) = log(2 pi i0e(k)) + k
    return (k_eff * np.cos(resid) - log_norm).sum(axis=0)


@dataclass(frozen=True)
class PhaseFit:
    """What the reference tags say about the phase: concentration, sign convention, how many pairs."""

    kappa: float        # von Mises concentration of all residuals at the true positions
    sign: float         # +1: phase grows with distance, -1: it falls
    loc_rad: float      # mean residual [rad] (near 0 when the model fits)
    resultant: float    # mean resultant length of the residuals (0: no geometry in the phase, 1: all of it)
    pairs: int
    baseline_edges_m: tuple = ()     # classes of antenna travel between the two reads [m], ascending, from 0
    kappa_by_baseline: tuple = ()    # kappa per class (0: too few pairs to learn it: not used)

    def kappa_for(self, baseline_m):
        """Concentration of pairs whose antenna moved `baseline_m` [m]: the class's, or the overall one."""
        b = np.asarray(baseline_m, dtype=float)
        if not self.kappa_by_baseline:
            return np.full(b.shape, self.kappa)
        i = np.clip(np.searchsorted(np.asarray(self.baseline_edges_m), b, side="right") - 1, 0,
                    len(self.kappa_by_baseline) - 1)
        return np.asarray(self.kappa_by_baseline)[i]

    def as_array(self):
        n = len(self.kappa_by_baseline)
        return np.array([self.kappa, self.sign, self.loc_rad, self.resultant, self.pairs, n,
                         *self.baseline_edges_m, *self.kappa_by_baseline], dtype=float)

    @staticmethod
    def from_array(a):
        a = [float(v) for v in a]
        n = int(a[5]) if len(a) > 5 else 0
        return PhaseFit(a[0], a[1], a[2], a[3], int(a[4]), tuple(a[6:6 + n]), tuple(a[6 + n:6 + 2 * n]))

    def as_dict(self):
        return {"kappa": self.kappa, "sign": self.sign, "loc_rad": self.loc_rad, "resultant": self.resultant,
                "pairs": self.pairs, "baseline_edges_m": list(self.baseline_edges_m),
                "kappa_by_baseline": list(self.kappa_by_baseline)}


BASELINE_EDGES_M = (0.0, 0.03, 0.06, 0.12, 0.25, 0.5)  # classes of antenna travel for kappa [m]


def residuals(reads_by_tag, position_by_epc, max_dt_s, sign=1.0, min_baseline_m=0.0, with_baselines=False):
    """Residuals [rad] of all pairs of the given tags at their true positions (and the pairs' baselines [m])."""
    out, base = [], []
    for epc, r in reads_by_tag:
        pairs = consecutive_pairs(r, max_dt_s, min_baseline_m)
        if len(pairs) == 0:
            continue
        x = np.asarray(position_by_epc[epc], dtype=float)[None, :]
        pred = predicted_change(x, r.position[pairs.first], r.position[pairs.second], r.frequency[pairs.first],
                                sign)[:, 0]
        out.append(wrap(measured_change(r, pairs) - pred))
        base.append(np.linalg.norm(r.position[pairs.second] - r.position[pairs.first], axis=1))
    res = np.concatenate(out) if out else np.zeros(0)
    if with_baselines:
        return res, (np.concatenate(base) if base else np.zeros(0))
    return res


def _vonmises_kappa(res, kappa_max, min_pairs=10):
    """Maximum-likelihood von Mises (kappa clipped to [0, kappa_max], loc) of the residuals `res` (rad).

    The MLE in closed form: loc is the circular mean, kappa the root of I1(kappa)/I0(kappa) = R, the mean
    resultant length, bracketed by R/(1-R^2) <= kappa <= 2 R/(1-R^2) (Amos 1973). These are the equations that
    scipy >= 1.11's stats.vonmises.fit solves (the same results to 1e-13). scipy 1.10, the newest for Python 3.8
    (ROS Noetic), fits numerically instead (moments integrated over the quantile function, then a simplex search):
    about a second a call, a lower likelihood than the closed form (near kappa 0 a kappa of 0.09 came out as
    1e-9), and training on a Noetic robot ten times slower.
    """
    if len(res) < min_pairs:
        return 0.0, 0.0
    from scipy.optimize import brentq
    from scipy.special import i1e

    res = np.asarray(res, dtype=float)
    loc = float(wrap(np.arctan2(np.mean(np.sin(res)), np.mean(np.cos(res)))))
    r_len = float(np.mean(np.cos(res - loc)))
    if r_len <= 0.0:
        return 0.0, loc
    if r_len >= 1.0:
        return float(kappa_max), loc
    lower = r_len / (1.0 - r_len) / (1.0 + r_len)
    upper = 2.0 * lower

    def excess(kappa):
        return i1e(kappa) / i0e(kappa) - r_len

    # i1e/i0e loses precision where R is close to 0 or 1: a bound it already violates is the better estimate
    if excess(lower) >= 0.0:
        kappa = lower
    elif excess(upper) <= 0.0:
        kappa = upper
    else:
        kappa = brentq(excess, lower, upper)
    return float(min(kappa, kappa_max)), loc


def fit(reads_by_tag, position_by_epc, max_dt_s, min_baseline_m=0.0, kappa_max=50.0,
        baseline_edges_m=BASELINE_EDGES_M):
    """Learn kappa (overall and per baseline class) and the sign convention from reference tags.

    Maximum-likelihood von Mises fits (_vonmises_kappa). `reads_by_tag`: iterable of (epc, Reads of that tag).
    A class with fewer than 10 pairs gets kappa 0 (its pairs are not used); fewer than 10 pairs in all gives no
    phase term.
    """
    reads_by_tag = list(reads_by_tag)
    best = None
    for sign in (1.0, -1.0):
        res, base = residuals(reads_by_tag, position_by_epc, max_dt_s, sign, min_baseline_m, with_baselines=True)
        r_len = float(np.abs(np.mean(np.exp(1j * res)))) if len(res) else 0.0
        if best is None or r_len > best[1]:
            best = (sign, r_len, res, base)
    sign, r_len, res, base = best
    kappa, loc = _vonmises_kappa(res, kappa_max)
    edges = tuple(float(e) for e in baseline_edges_m)
    cls = np.searchsorted(np.asarray(edges), base, side="right") - 1
    by_class = tuple(_vonmises_kappa(res[cls == i], kappa_max)[0] for i in range(len(edges)))
    return PhaseFit(kappa, sign, loc, r_len, int(len(res)), edges, by_class)
