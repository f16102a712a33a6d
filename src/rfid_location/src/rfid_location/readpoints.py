"""Where a tag was read from, as evidence for clustering (issue 19 item 6; beyond the thesis).

The thesis clusters on the co-occurrence of read times only. A read also carries the pose of the antenna that
made it, and a tag in front of an antenna is about a boresight distance D ahead of it, so each read gives a
"read point" (antenna position + D along the antenna's x axis, the boresight of REP 103 frames); a tag's read
point is the mean of its reads'. On the simulated library that point is within 5 cm (x) and 6 cm (z) of the tag
(median), far sharper than a 0.90 m block, yet clustering the points alone does worse than the read times: the
books of a shelf are continuous, with no gap at a block's edge. What the points add is where the read times are
ambiguous: books of two shelf rows in the same stops. So the read-time similarity s (1 - distance, eqs
6.19/6.20) is multiplied by a Gaussian kernel of the points' distance, vertical and horizontal apart (items sit
on shelves: rows are a height apart, blocks a length):

    s' = s * exp(-dz^2 / 2 sigma_z^2) * exp(-dxy^2 / 2 sigma_xy^2)      (a sigma of 0: that factor is 1)

D comes from the reference tags only (the median distance of their positions along the boresight of the
antennas that read them); a tag without a pose on any read has no point and keeps its read-time similarity.
Nothing here imports rospy or reads files.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.distance import pdist
from scipy.spatial.transform import Rotation

DEFAULT_OFFSET_M = 0.0   # boresight distance without reference tags that have a pose: the antenna itself


def boresights(reads):
    """(n, 3) unit x axis of each read's antenna in the map (NaN where the read has no pose)."""
    out = np.full((len(reads), 3), np.nan)
    ok = np.all(np.isfinite(reads.quat), axis=1) & np.all(np.isfinite(reads.position), axis=1)
    if ok.any():
        out[ok] = Rotation.from_quat(reads.quat[ok]).apply(np.array([1.0, 0.0, 0.0]))
    return out


def boresight_offset(reads, ref_epcs, ref_positions):
    """D [m]: the median distance along the boresight from the antenna to the reference tag, over the reference
    tags' reads that have a pose; DEFAULT_OFFSET_M when there is none (only reference rows enter it)."""
    of = {e: j for j, e in enumerate(np.asarray(ref_epcs).tolist())}
    j = np.array([of.get(e, -1) for e in reads.epc.tolist()], dtype=np.int64)
    b = boresights(reads)
    ok = (j >= 0) & np.all(np.isfinite(b), axis=1)
    if not ok.any():
        return DEFAULT_OFFSET_M
    rel = np.asarray(ref_positions, dtype=float)[j[ok]] - reads.position[ok]
    return float(np.median(np.sum(rel * b[ok], axis=1)))


def read_points(reads, epcs, offset_m):
    """(n, 3) mean read point of each of `epcs` (NaN for a tag with no read that has a pose)."""
    epcs = np.asarray(epcs)
    row_of = {e: i for i, e in enumerate(epcs.tolist())}
    rows = np.array([row_of.get(e, -1) for e in reads.epc.tolist()], dtype=np.int64)
    b = boresights(reads)
    ok = (rows >= 0) & np.all(np.isfinite(b), axis=1)
    pts = reads.position[ok] + float(offset_m) * b[ok]
    n = len(epcs)
    count = np.bincount(rows[ok], minlength=n).astype(float)
    out = np.full((n, 3), np.nan)
    has = count > 0
    for c in range(3):
        out[has, c] = np.bincount(rows[ok], weights=pts[:, c], minlength=n)[has] / count[has]
    return out


def kernel(points, sigma_z_m=0.0, sigma_xy_m=0.0):
    """Condensed (scipy order) Gaussian kernel of the points' vertical and horizontal distances, 1 for a pair
    where either point is unknown; None when both sigmas are 0 (nothing to apply)."""
    if sigma_z_m < 0 or sigma_xy_m < 0:
        raise ValueError(f"read-point sigmas must be >= 0, got z {sigma_z_m} m, xy {sigma_xy_m} m")
    if not sigma_z_m and not sigma_xy_m:
        return None
    points = np.asarray(points, dtype=float)
    known = np.all(np.isfinite(points), axis=1)
    p = np.where(known[:, None], points, 0.0)
    k = np.zeros(len(p) * (len(p) - 1) // 2)
    if sigma_z_m:
        d = pdist(p[:, 2:3], "sqeuclidean")
        k -= d / (2.0 * sigma_z_m ** 2)
        del d
    if sigma_xy_m:
        d = pdist(p[:, :2], "sqeuclidean")
        k -= d / (2.0 * sigma_xy_m ** 2)
        del d
    np.exp(k, out=k)
    n = len(p)
    for i in np.flatnonzero(~known).tolist():  # pairs with a tag that has no point: the kernel says nothing
        start = n * i - i * (i + 1) // 2
        k[start: start + n - i - 1] = 1.0     # (i, j > i)
        j = np.arange(i)
        k[n * j - j * (j + 1) // 2 + (i - j - 1)] = 1.0  # (j < i, i)
    return k


def combine(distances, kern):
    """Distances (condensed, 0..1) whose similarity 1 - d is multiplied by the kernel: 1 - (1 - d) * k."""
    if kern is None:
        return distances
    out = 1.0 - distances
    out *= kern
    return np.subtract(1.0, out, out=out)
