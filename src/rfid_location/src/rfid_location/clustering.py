"""Agglomerative clustering of identification streams and its evaluation (§6.2.2 to §6.2.4).

Linkage comes from scipy.cluster.hierarchy; the pairwise confusion matrix from scikit-learn. R's method names
(hclust) map onto scipy's: ward.D2 -> ward (Lance-Williams on unsquared distances, identical to ward.D2),
mcquitty -> weighted; single, complete, average, centroid and median keep their names.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
from scipy.cluster import hierarchy
from sklearn.metrics.cluster import pair_confusion_matrix

from .data import is_shelf_block
from .sku import sku_of

METHODS = ("single", "complete", "average", "weighted", "centroid", "median", "ward")
METHOD_ALIASES = {"ward.D2": "ward", "mcquitty": "weighted", "upgma": "average", "wpgma": "weighted",
                  "upgmc": "centroid", "wpgmc": "median"}
MEMBERSHIPS = ("strict", "along", "3d")


def method_name(method):
    m = METHOD_ALIASES.get(method, method)
    if m not in METHODS:
        raise ValueError(f"unknown clustering method '{method}'; use one of {METHODS} (or R's ward.D2, mcquitty)")
    return m


def cluster(condensed, k, method="ward"):
    """(labels 1..k, linkage matrix) of agglomerative clustering cut at k clusters."""
    n = int(round((1 + np.sqrt(1 + 8 * len(condensed))) / 2)) if len(condensed) else 1
    if n < 2:
        return np.ones(n, dtype=int), np.zeros((0, 4))
    Z = hierarchy.linkage(condensed, method=method_name(method))
    labels = hierarchy.fcluster(Z, t=min(k, n), criterion="maxclust")
    return labels, Z


# --------------------------------------------------------------------------- blocks
def parse_block(b):
    rack, side, row, col = b.rsplit(":", 3)
    return rack, side, int(row), int(col)


def blocks_adjacent(a, b, membership="along"):
    """Relaxed membership (§6.2.3): `along`: one block away along the shelf (left, right, up, down);
    `3d`: also the mirrored block on the other side of the same rack. `strict`: only the same block."""
    if a == b:
        return True
    if membership == "strict" or not a or not b:
        return False
    ra, sa, rowa, cola = parse_block(a)
    rb, sb, rowb, colb = parse_block(b)
    if ra != rb:
        return False
    if sa == sb:
        return abs(rowa - rowb) + abs(cola - colb) == 1
    return membership == "3d" and rowa == rowb and cola == colb


def relaxed_classes(true_blocks, labels, membership="strict"):
    """True classes after relaxation: a sample whose block is adjacent to its cluster's majority block counts as
    that block (so it is a true positive with the cluster's other members)."""
    true_blocks = np.asarray(true_blocks)
    if membership == "strict":
        return true_blocks.copy()
    out = true_blocks.copy()
    for c in np.unique(labels):
        m = labels == c
        major = Counter(true_blocks[m].tolist()).most_common(1)[0][0]
        for i in np.flatnonzero(m):
            if blocks_adjacent(true_blocks[i], major, membership):
                out[i] = major
    return out


@dataclass
class Scores:
    tp: int
    fp: int
    fn: int
    tn: int
    precision: float
    recall: float
    f1: float
    purity: float           # mean over clusters of the majority share (the thesis' definition, §6.2.3)
    purity_weighted: float  # share of samples in their cluster's majority class (the usual definition)

    def as_dict(self):
        return dict(self.__dict__)


def evaluate(true_classes, labels):
    """Pairwise TP/FP/FN/TN (eqs 6.21 to 6.23 on pairs of samples) and purity of a clustering."""
    true_classes = np.asarray(true_classes)
    labels = np.asarray(labels)
    (tn, fp), (fn, tp) = pair_confusion_matrix(true_classes, labels) // 2  # sklearn counts ordered pairs
    p = tp / (tp + fp) if tp + fp else 0.0
    r = tp / (tp + fn) if tp + fn else 0.0
    f1 = 2 * p * r / (p + r) if p + r else 0.0
    shares, majority_total = [], 0
    for c in np.unique(labels):
        m = labels == c
        top = Counter(true_classes[m].tolist()).most_common(1)[0][1]
        shares.append(top / m.sum())
        majority_total += top
    return Scores(int(tp), int(fp), int(fn), int(tn), float(p), float(r), float(f1), float(np.mean(shares)),
                  float(majority_total / len(labels)))


def evaluate_memberships(true_blocks, labels, memberships=MEMBERSHIPS):
    """Scores per membership; `along` and `3d` only when every block is rack:side:row:column, since free-form
    block ids (e.g. the groups of a handheld recording) have no known neighbours."""
    if not all(is_shelf_block(b) for b in np.asarray(true_blocks).tolist()):
        memberships = [m for m in memberships if m == "strict"]
    return {m: evaluate(relaxed_classes(true_blocks, labels, m), labels).as_dict() for m in memberships}


# --------------------------------------------------------------------------- location and pseudo-location
def locate_from_references(labels, epcs, gt):
    """§6.2.4: each cluster's members get the mean position and majority block of the reference tags in it.

    Returns rows (epc, cluster, x, y, z, block, n_references); x, y, z are NaN for clusters without references.
    """
    row = gt.lookup(epcs)
    out = []
    for c in np.unique(labels):
        m = np.flatnonzero(labels == c)
        refs = [i for i in m if row[i] >= 0 and gt.reference[row[i]]]
        if refs:
            pos = gt.position[row[refs]].mean(axis=0)
            block = Counter(gt.block[row[refs]].tolist()).most_common(1)[0][0]
        else:
            pos, block = np.full(3, np.nan), ""
        out.extend((epcs[i], int(c), *pos.tolist(), block, len(refs)) for i in m)
    return out


def pseudo_location(labels, epcs, prefix_digits=16):
    """§6.2.4: flag items whose product type (SKU from the EPC) differs from their cluster's majority type.

    Returns rows (epc, cluster, sku, cluster_majority_sku, majority_share, flagged).
    """
    skus = np.array([sku_of(e, prefix_digits) for e in epcs])
    out = []
    for c in np.unique(labels):
        m = np.flatnonzero(labels == c)
        major, count = Counter(skus[m].tolist()).most_common(1)[0]
        share = count / len(m)
        out.extend((epcs[i], int(c), skus[i], major, round(share, 4), bool(skus[i] != major)) for i in m)
    return out
