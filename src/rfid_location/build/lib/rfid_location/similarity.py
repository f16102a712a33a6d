"""Similarity coefficients between binned identification streams (eqs 6.10 to 6.18) and distances (6.19, 6.20).

The sums run over the bins where at least one of the two streams has reads: with that reading (and only with
it) the self-similarities the thesis quotes hold: BMC = SMC = 1 for every stream, wSMC = 0.5 for a stream of
single reads, WwSMC = 0.40 for four such bins (§6.2.1 discussion of Fig. 6.2).

Everything is computed with sparse products, pair by pair only where two streams share a bin, so 7,000 streams
need one condensed distance vector (n(n-1)/2 doubles) and little else.
"""
from __future__ import annotations

import numpy as np
from scipy import sparse

COEFFICIENTS = ("BC", "SMC", "BMC", "wSMC", "WBMC", "WSMC", "WwSMC")


def _ratio(a, b):
    return np.minimum(a, b) / np.maximum(a, b)


def _weighted_ratio(a, b):
    m = np.minimum(a, b)
    return m / (1.0 + m) * _ratio(a, b)  # eqs 6.13, 6.14


def pair_similarity(r, s, coefficient):
    """One coefficient for two dense streams, straight from the equations (the reference for the tests)."""
    r = np.asarray(r, dtype=float)
    s = np.asarray(s, dtype=float)
    union = (r > 0) | (s > 0)
    both = (r > 0) & (s > 0)
    if coefficient == "BC":
        return float(np.sum(np.sqrt(r * s)))  # eq. 6.10
    if not union.any():
        return 0.0
    q = union.sum()
    rb, sb = r[both], s[both]
    smc = float(np.sum(np.minimum(rb, sb) / np.maximum(rb, sb)) / q)  # eq. 6.11
    bmc = float(both.sum() / q)  # eq. 6.12
    w = np.minimum(rb, sb) / (1 + np.minimum(rb, sb))  # eq. 6.13
    wsmc = float(np.sum(w * np.minimum(rb, sb) / np.maximum(rb, sb)) / q)  # eq. 6.14
    W = both.sum() / (1 + both.sum())  # eq. 6.15
    return {"SMC": smc, "BMC": bmc, "wSMC": wsmc, "WSMC": W * smc, "WBMC": W * bmc, "WwSMC": W * wsmc}[coefficient]


def condensed_distances(X, coefficient, bc_norm=None, dense=False):
    """Condensed distance vector (scipy order) for the rows of X: d = 1 - XMC (6.20), d_BC = 1 - BC/max BC (6.19).

    Pairs that share no bin have similarity 0, hence distance 1. `bc_norm` overrides the BC normaliser (the
    largest BC between two different streams, eq. 6.19). `dense=True` uses dense products instead (the same
    numbers; faster only for a few hundred streams with wide bins).
    """
    if coefficient not in COEFFICIENTS:
        raise ValueError(f"unknown coefficient '{coefficient}'; use one of {COEFFICIENTS}")
    X = sparse.csr_matrix(X, dtype=np.float64)
    n = X.shape[0]
    d = np.ones(n * (n - 1) // 2, dtype=np.float64)
    if n < 2:
        return d
    if dense:
        return _dense_distances(X, coefficient, bc_norm, d)
    B = X.copy()
    B.data = np.ones_like(B.data)
    if coefficient == "BC":
        S = X.sqrt()
        num = _accumulate(n, [S @ S.T])  # eq. 6.10
        shared = num > 0
        norm = bc_norm if bc_norm is not None else (num.max() or 1.0)
        d[shared] = 1.0 - num[shared] / norm
        return np.clip(d, 0.0, 1.0)
    inter = _accumulate(n, [B @ B.T])  # bins where both streams have reads (eq. 6.12 numerator)
    if coefficient in ("BMC", "WBMC"):
        num = inter
    else:
        f = _ratio if coefficient in ("SMC", "WSMC") else _weighted_ratio  # eq. 6.11 / 6.14 summands
        num = _accumulate(n, _value_terms(X, f))
    shared = inter > 0
    occupied = np.diff(X.indptr).astype(np.float64)  # bins with reads per stream
    i, j = _pair_rows(n, np.flatnonzero(shared))
    union = occupied[i] + occupied[j] - inter[shared]
    sim = num[shared] / union
    if coefficient.startswith("W"):
        sim *= inter[shared] / (1.0 + inter[shared])  # eq. 6.15 to 6.18
    d[shared] = 1.0 - sim
    return d


def _value_terms(X, f):
    """Sparse products I_a @ F_a^T, one per distinct count a, whose sum is sum_k f(X[i, k], X[j, k])."""
    for a in np.unique(X.data):
        Ia = X.copy()
        Ia.data = (Ia.data == a).astype(np.float64)
        Ia.eliminate_zeros()
        Fa = X.copy()
        Fa.data = f(np.float64(a), Fa.data)
        yield Ia @ Fa.T


def _accumulate(n, products):
    """Sum the strict upper triangles of sparse (n, n) products into one condensed vector."""
    out = np.zeros(n * (n - 1) // 2)
    for m in products:
        c = m.tocoo()
        keep = c.row < c.col
        i, j = c.row[keep].astype(np.int64), c.col[keep].astype(np.int64)
        out += np.bincount(n * i - i * (i + 1) // 2 + (j - i - 1), weights=c.data[keep], minlength=len(out))
    return out


def _pair_rows(n, idx):
    """(i, j) of condensed indices `idx` (inverse of n*i - i*(i+1)/2 + j - i - 1)."""
    starts = np.cumsum(np.r_[0, np.arange(n - 1, 0, -1)])  # condensed index of (i, i+1)
    i = np.searchsorted(starts, idx, side="right") - 1
    j = idx - starts[i] + i + 1
    return i, j


def _dense_distances(X, coefficient, bc_norm, d):
    """The same distances with dense float64 products (n x n), filled into the condensed vector `d`."""
    n = X.shape[0]
    Xd = X.toarray()
    Bd = (Xd > 0).astype(np.float64)
    if coefficient == "BC":
        S = np.sqrt(Xd)
        num = S @ S.T
    elif coefficient in ("BMC", "WBMC"):
        num = Bd @ Bd.T
    else:
        f = _ratio if coefficient in ("SMC", "WSMC") else _weighted_ratio
        num = np.zeros((n, n))
        with np.errstate(invalid="ignore", divide="ignore"):
            for a in np.unique(X.data):
                Ia = (Xd == a).astype(np.float64)
                Fa = np.nan_to_num(f(np.float64(a), Xd))  # zero where the other stream has no read
                num += Ia @ Fa.T
    np.fill_diagonal(num, 0.0)
    if coefficient == "BC":
        norm = bc_norm if bc_norm is not None else (num.max() or 1.0)
        sim = num / norm
    else:
        inter = num if coefficient in ("BMC", "WBMC") else Bd @ Bd.T
        occ = Bd.sum(axis=1)
        union = occ[:, None] + occ[None, :] - inter
        with np.errstate(invalid="ignore", divide="ignore"):
            sim = np.where(union > 0, num / union, 0.0)
        if coefficient.startswith("W"):
            sim *= inter / (1.0 + inter)
    off = 0
    for i in range(n - 1):
        d[off: off + n - i - 1] = 1.0 - sim[i, i + 1:]
        off += n - i - 1
    return np.clip(d, 0.0, 1.0) if coefficient == "BC" else d
