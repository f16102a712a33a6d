"""Binned identification streams (eqs 6.5 to 6.8).

Each EPC's reads are split per antenna (6.5), binned in time windows of width T (6.6) and the per-antenna
sub-streams are concatenated in a fixed antenna order (6.7, 6.8). The result is a sparse matrix: one row per
EPC, one column per (antenna, time bin), the value the number of reads in that bin.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse


@dataclass
class Streams:
    epcs: np.ndarray            # row labels
    antennas: list              # antenna order of the concatenation (eq. 6.7)
    bin_width_s: float
    t0_s: float
    n_bins: int                 # bins per antenna sub-stream
    counts: sparse.csr_matrix   # (n_epcs, len(antennas) * n_bins), reads per bin (eq. 6.8)

    def row(self, epc):
        return np.asarray(self.counts[int(np.flatnonzero(self.epcs == epc)[0])].todense()).ravel()


def bin_streams(reads, bin_width_s, antennas=None, epcs=None):
    """Streams of `reads` (a data.Reads) with bins of `bin_width_s` [s]; `epcs` restricts and orders the rows."""
    if bin_width_s <= 0:
        raise ValueError(f"bin width must be positive, got {bin_width_s} s")
    antennas = list(antennas) if antennas is not None else reads.antennas()
    if epcs is None:
        epcs = np.unique(reads.epc)
    epcs = np.asarray(epcs)
    row_of = {e: i for i, e in enumerate(epcs.tolist())}
    ant_of = {a: i for i, a in enumerate(antennas)}
    rows = np.array([row_of.get(e, -1) for e in reads.epc.tolist()], dtype=np.int64)
    ants = np.array([ant_of.get(a, -1) for a in reads.antenna.tolist()], dtype=np.int64)
    keep = (rows >= 0) & (ants >= 0)
    t0 = float(reads.stamp.min()) if len(reads) else 0.0
    bins = np.floor((reads.stamp - t0) / bin_width_s).astype(np.int64)
    n_bins = int(bins.max()) + 1 if len(bins) else 1
    cols = ants * n_bins + bins
    m = sparse.coo_matrix((np.ones(int(keep.sum()), dtype=np.float64), (rows[keep], cols[keep])),
                          shape=(len(epcs), len(antennas) * n_bins)).tocsr()
    m.sum_duplicates()
    return Streams(epcs, antennas, float(bin_width_s), t0, n_bins, m)
