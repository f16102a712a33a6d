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


def _pairwise_sum(X, f):
    """Sparse S with S[i, j] = sum over bins k where both X[i, k] and X[j, k] > 0 of f(X[i, k], X[j, k])."""
    X = sparse.csr_matrix(X)
    values = np.unique(X.data)
    out = None
    for a in values:
        Ia = X.copy()
        Ia.data = (Ia.data == a).astype(np.float64)
        Ia.eliminate_zeros()
        if Ia.nnz == 0:
            continue
        Fa = X.copy()
        Fa.data = f(np.float64(a), Fa.data)
        term = Ia @ Fa.T
        out = term if out is None else out + term
    return out if out is not None else sparse.csr_matrix((X.shape[0], X.shape[0]))


def similarity_parts(X, coefficient):
    """(numerator sparse matrix, kind) for a coefficient on the count matrix X (rows: streams)."""
    X = sparse.csr_matrix(X, dtype=np.float64)
    B = X.copy()
    B.data = np.ones_like(B.data)
    if coefficient == "BC":
        S = X.sqrt()
        return S @ S.T  # eq. 6.10
    if coefficient in ("BMC", "WBMC"):
        return B @ B.T  # eq. 6.12 numerator
    if coefficient in ("SMC", "WSMC"):
        return _pairwise_sum(X, _ratio)  # eq. 6.11 numerator
    if coefficient in ("wSMC", "WwSMC"):
        return _pairwise_sum(X, _weighted_ratio)  # eq. 6.14 numerator
    raise ValueError(f"unknown coefficient '{coefficient}'; use one of {COEFFICIENTS}")


def similarity_matrix(X, coefficient):
    """Dense (n, n) similarity, for small sets and tests; `condensed_distances` scales to thousands."""
    n = X.shape[0]
    d = condensed_distances(X, coefficient, bc_norm=1.0 if coefficient == "BC" else None)
    from scipy.spatial.distance import squareform

    sim = 1.0 - squareform(d, checks=False)
    np.fill_diagonal(sim, [self_similarity(X, i, coefficient) for i in range(n)])
    return sim


def self_similarity(X, i, coefficient):
    r = np.asarray(sparse.csr_matrix(X)[i].todense()).ravel()
    return pair_similarity(r, r, coefficient)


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


def condensed_distances(X, coefficient, bc_norm=None):
    """Condensed distance vector (scipy order) for the rows of X: d = 1 - XMC (6.20), d_BC = 1 - BC/max BC (6.19).

    Pairs that share no bin have similarity 0, hence distance 1. `bc_norm` overrides the BC normaliser (the
    largest BC between two different streams, eq. 6.19).
    """
    X = sparse.csr_matrix(X, dtype=np.float64)
    n = X.shape[0]
    d = np.ones(n * (n - 1) // 2, dtype=np.float64)
    if n < 2:
        return d
    num = _upper(similarity_parts(X, coefficient))
    i = np.repeat(np.arange(n, dtype=np.int64), np.diff(num.indptr))
    j = num.indices.astype(np.int64)
    v = num.data
    idx = n * i - i * (i + 1) // 2 + (j - i - 1)
    if coefficient == "BC":
        norm = bc_norm if bc_norm is not None else (v.max() if len(v) else 1.0)
        d[idx] = 1.0 - v / norm
        return np.clip(d, 0.0, 1.0)
    occupied = np.diff(X.indptr).astype(np.float64)  # bins with reads per stream
    if coefficient in ("BMC", "WBMC"):
        inter = v
    else:
        B = X.copy()
        B.data = np.ones_like(B.data)
        inter_m = _upper(B @ B.T)  # same sparsity as num: both are non-zero exactly where two streams share a bin
        if not (np.array_equal(inter_m.indptr, num.indptr) and np.array_equal(inter_m.indices, num.indices)):
            raise AssertionError("internal error: sparsity of shared-bin counts differs from the numerator")
        inter = inter_m.data
    union = occupied[i] + occupied[j] - inter
    sim = v / union
    if coefficient.startswith("W"):
        sim = sim * inter / (1.0 + inter)  # eq. 6.15 to 6.18
    d[idx] = 1.0 - sim
    return d


def _upper(m):
    """Strictly upper triangle as CSR with sorted indices and no explicit zeros."""
    u = sparse.triu(m, k=1).tocsr()
    u.eliminate_zeros()
    u.sort_indices()
    return u
