"""Location by the run's own reference tags: direct assignment, two baselines, and the `auto` choice (issue 19).

On real recordings (tags in groups of about ten, one reference tag per group) cutting a global dendrogram did worse
than a naive rule, so three ways of giving each tag the group of a reference live here beside the dendrogram:

- `direct`: each tag goes to the reference whose binned stream is the most similar under a coefficient of
  `similarity` (or the Bhattacharyya coefficient of normalised histograms, "BCn"), and stays unassigned when the
  best similarity is not above `min_similarity`;
- baseline `nearest_reference`: the Bhattacharyya coefficient of the normalised read-time histograms (reads per
  bin of all antennas together, no RSSI), i.e. `direct` with BCn on one pooled stream;
- baseline `strongest_read`: the tag goes to the reference whose strongest read on the antenna of the tag's
  strongest read is the nearest in time.

`auto` scores every candidate (coefficient, bin width, linkage, k, direct or dendrogram, the baselines) by
leave-one-reference-out: each reference in turn is treated as an unknown tag and located with the others; its
score is the distance from its true position to the position given (the mean of the references it is grouped
with). With one reference per group the held-out reference's own group has no other reference, so the score is
a position, not a block: a candidate whose most similar other reference is the physically nearest one scores
well (on the simulated library with one reference per block this ranks the candidates as their share of tags in
the right block does). A candidate other than the naive rule is chosen only when it beats the best
`nearest_reference` with confidence (a paired bootstrap over the references), because few references make the
score noisy and a choice worse than the naive rule is the worst outcome on real recordings (issue 19). Only the
reference rows of the ground truth enter that choice, so shuffling the other rows changes nothing.
Nothing here imports rospy or reads files.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy import sparse
from scipy.cluster import hierarchy

from . import clustering, readpoints
from .similarity import COEFFICIENTS, condensed_distances
from .streams import bin_streams

DIRECT_COEFFICIENTS = (*COEFFICIENTS, "BCn")
AUTO_BIN_WIDTHS = (0.25, 0.5, 1.0, 3.0, 9.0, 27.0)
AUTO_DENDROGRAM_COEFFICIENTS = ("SMC", "BMC", "WBMC", "WwSMC")
AUTO_DENDROGRAM_BIN_WIDTHS = (0.5, 1.0, 3.0, 9.0)
AUTO_METHODS = ("average", "ward", "complete", "weighted")
AUTO_K_FACTORS = (1, 2, 4)
BASELINE_BIN_WIDTHS = (0.25, 0.5, 1.0)
AUTO_CONFIDENCE = 0.9       # bootstrap share a candidate must beat the naive rule in to be chosen over it
AUTO_BOOTSTRAP = 2000       # resamples of the references (fixed seed: the choice is deterministic)


@dataclass
class ReferenceSet:
    """The reference tags of a run: EPCs, known positions [m] and blocks (only reference rows of a ground truth)."""

    epc: np.ndarray
    position: np.ndarray  # (r, 3)
    block: np.ndarray     # strings

    @staticmethod
    def from_ground_truth(gt, read_epcs=None):
        """The reference rows of `gt` (those read in the run when `read_epcs` is given), sorted by EPC."""
        m = np.asarray(gt.reference, dtype=bool)
        if read_epcs is not None:
            m &= np.isin(gt.epc, np.asarray(read_epcs))
        order = np.argsort(gt.epc[m], kind="stable")
        return ReferenceSet(gt.epc[m][order], gt.position[m][order], gt.block[m][order])

    def __len__(self):
        return len(self.epc)

    def n_blocks(self):
        return len(set(self.block.tolist()))


@dataclass
class Assignment:
    """Each tag's reference group: index into the ReferenceSet (-1 unassigned), its block and position."""

    epcs: np.ndarray
    reference: np.ndarray  # (n,) int, -1 = unassigned
    score: np.ndarray      # (n,) similarity of the chosen reference (NaN when unassigned)

    def labels(self):
        """Cluster labels 1..m (one per reference used), unassigned tags each alone in a label of their own."""
        out = np.zeros(len(self.epcs), dtype=int)
        refs = sorted(set(self.reference[self.reference >= 0].tolist()))
        of = {r: i + 1 for i, r in enumerate(refs)}
        nxt = len(refs) + 1
        for i, r in enumerate(self.reference.tolist()):
            if r >= 0:
                out[i] = of[r]
            else:
                out[i] = nxt
                nxt += 1
        return out


# --------------------------------------------------------------------------- similarity to references
def histograms(reads, epcs, bin_width_s, per_antenna=False):
    """Sparse reads-per-bin rows of `epcs`, time only (all antennas pooled) unless `per_antenna`."""
    if per_antenna:
        return bin_streams(reads, bin_width_s, epcs=epcs).counts
    if bin_width_s <= 0:
        raise ValueError(f"bin width must be positive, got {bin_width_s} s")
    epcs = np.asarray(epcs)
    row_of = {e: i for i, e in enumerate(epcs.tolist())}
    rows = np.array([row_of.get(e, -1) for e in reads.epc.tolist()], dtype=np.int64)
    keep = rows >= 0
    t0 = float(reads.stamp.min()) if len(reads) else 0.0
    bins = np.floor((reads.stamp - t0) / bin_width_s).astype(np.int64)
    n_bins = int(bins.max()) + 1 if len(bins) else 1
    m = sparse.coo_matrix((np.ones(int(keep.sum())), (rows[keep], bins[keep])), shape=(len(epcs), n_bins)).tocsr()
    m.sum_duplicates()
    return m


def cross_similarity(A, B, coefficient):
    """(n, r) similarity of the rows of sparse A (tags) with the rows of B (references), eqs 6.10-6.18 with the
    sums over the bins where one of the two streams has reads; "BCn" is the Bhattacharyya coefficient of the rows
    normalised to sum 1 (0..1), "BC" the raw one divided by its largest value (as eq. 6.19 normalises it)."""
    if coefficient not in DIRECT_COEFFICIENTS:
        raise ValueError(f"unknown coefficient '{coefficient}'; use one of {DIRECT_COEFFICIENTS}")
    A = sparse.csr_matrix(A, dtype=np.float64)
    Bd = np.asarray(sparse.csr_matrix(B, dtype=np.float64).todense())
    n, r = A.shape[0], Bd.shape[0]
    out = np.zeros((n, r))
    if n == 0 or r == 0:
        return out
    if coefficient in ("BC", "BCn"):
        if coefficient == "BCn":
            a_sum = np.asarray(A.sum(axis=1)).ravel()
            A = sparse.diags(1.0 / np.where(a_sum > 0, a_sum, 1.0)) @ A
            b_sum = Bd.sum(axis=1, keepdims=True)
            Bd = Bd / np.where(b_sum > 0, b_sum, 1.0)
        out = np.asarray(A.sqrt() @ np.sqrt(Bd).T)
        if coefficient == "BC":
            top = out.max()
            out = out / top if top > 0 else out
        return out
    row = np.repeat(np.arange(n), np.diff(A.indptr))
    occ_a = np.diff(A.indptr).astype(np.float64)
    for j in range(r):
        b = Bd[j]
        bv = b[A.indices]
        both = bv > 0
        inter = np.bincount(row[both], minlength=n).astype(np.float64)
        union = occ_a + float((b > 0).sum()) - inter
        if coefficient in ("BMC", "WBMC"):
            num = inter
        else:
            av = A.data[both]
            lo, hi = np.minimum(av, bv[both]), np.maximum(av, bv[both])
            term = lo / hi
            if coefficient in ("wSMC", "WwSMC"):
                term = term * lo / (1.0 + lo)
            num = np.bincount(row[both], weights=term, minlength=n)
        with np.errstate(invalid="ignore", divide="ignore"):
            sim = np.where(union > 0, num / union, 0.0)
        if coefficient.startswith("W"):
            sim = sim * inter / (1.0 + inter)
        out[:, j] = sim
    return out


def assign(similarity, min_similarity=0.0, exclude=None):
    """Each row's best column (-1 when its best similarity is not above `min_similarity`) and that similarity.

    `exclude` (n,) int: a column each row may not take (leave-one-reference-out), -1 for none."""
    s = np.array(similarity, dtype=float, copy=True)
    if exclude is not None:
        rows = np.flatnonzero(np.asarray(exclude) >= 0)
        s[rows, np.asarray(exclude)[rows]] = -np.inf
    if s.shape[1] == 0:
        return np.full(s.shape[0], -1), np.full(s.shape[0], np.nan)
    best = np.argmax(s, axis=1)
    val = s[np.arange(len(best)), best]
    ok = val > min_similarity
    return np.where(ok, best, -1), np.where(ok, val, np.nan)


def direct(reads, epcs, refs, coefficient, bin_width_s, min_similarity=0.0, per_antenna=True, extra_bin_widths=(),
           fallback=False):
    """`direct` assignment of `epcs` to the references `refs` (ReferenceSet) by one coefficient and bin width.

    `extra_bin_widths`: the similarity is the sum of the coefficient at `bin_width_s` and at these widths (a tag
    near its reference shares both the short and the long bins; one that only shares long bins is farther).
    `fallback`: a tag that shares no bin with any reference gets the `strongest_read` rule's reference instead of
    staying unassigned (on a fast drive many tags have one or two reads)."""
    all_epcs = np.asarray(epcs)
    sim = 0.0
    for bw in (bin_width_s, *extra_bin_widths):
        sim = sim + cross_similarity(histograms(reads, all_epcs, bw, per_antenna),
                                     histograms(reads, refs.epc, bw, per_antenna), coefficient)
    own = _own_reference(all_epcs, refs)
    ref, val = assign(sim, min_similarity, exclude=None)
    if fallback:
        ref = np.where(ref >= 0, ref, strongest_read(reads, all_epcs, refs).reference)
    ref = np.where(own >= 0, own, ref)  # a reference is its own group
    return Assignment(all_epcs, ref, np.where(own >= 0, 1.0, val))


def nearest_reference(reads, epcs, refs, bin_width_s=0.5):
    """Baseline (a): the reference whose normalised read-time histogram (all antennas pooled, no RSSI) has the
    highest Bhattacharyya coefficient with the tag's."""
    return direct(reads, epcs, refs, "BCn", bin_width_s, 0.0, per_antenna=False)


def _strongest(reads, epcs):
    """Per EPC: (antenna, stamp) of its strongest read; and per (EPC, antenna) the stamp of its strongest read."""
    order = np.lexsort((-reads.rssi, reads.antenna, reads.epc))
    per_ant = {}
    for k in order.tolist():
        key = (reads.epc[k], reads.antenna[k])
        if key not in per_ant:
            per_ant[key] = (float(reads.stamp[k]), float(reads.rssi[k]))
    best = {}
    for (e, a), (t, rssi) in per_ant.items():
        if e not in best or rssi > best[e][2]:
            best[e] = (a, t, rssi)
    return {e: best[e][:2] for e in epcs if e in best}, per_ant


def strongest_read(reads, epcs, refs):
    """Baseline (b): the reference whose strongest read on the antenna of the tag's strongest read is the nearest
    in time to it (no RSSI model, no pose); a tag whose antenna read no reference stays unassigned."""
    epcs = np.asarray(epcs)
    best, per_ant = _strongest(reads, set(epcs.tolist()) | set(refs.epc.tolist()))
    own = _own_reference(epcs, refs)
    ref = np.full(len(epcs), -1)
    score = np.full(len(epcs), np.nan)
    for i, e in enumerate(epcs.tolist()):
        if own[i] >= 0:
            ref[i], score[i] = own[i], 0.0
            continue
        ref[i], score[i] = _nearest_in_time(best.get(e), per_ant, refs, -1)
    return Assignment(epcs, ref, score)


def _nearest_in_time(best, per_ant, refs, skip):
    if best is None:
        return -1, np.nan
    a, t = best
    dt = [(abs(per_ant[(re, a)][0] - t), j) for j, re in enumerate(refs.epc.tolist())
          if j != skip and (re, a) in per_ant]
    if not dt:
        return -1, np.nan
    d, j = min(dt)
    return j, -d


def _own_reference(epcs, refs):
    of = {e: j for j, e in enumerate(refs.epc.tolist())}
    return np.array([of.get(e, -1) for e in np.asarray(epcs).tolist()], dtype=int)


def locations(assignment, refs):
    """(n, 3) position (NaN when unassigned) and (n,) block ('' when unassigned) of each tag's reference."""
    r = assignment.reference
    pos = np.where((r >= 0)[:, None], refs.position[np.maximum(r, 0)], np.nan) if len(refs) else \
        np.full((len(r), 3), np.nan)
    blk = np.where(r >= 0, refs.block[np.maximum(r, 0)] if len(refs) else "", "")
    return pos, blk


def cluster_locations(labels, epcs, refs):
    """§6.2.4 with a ReferenceSet: each cluster's members get the mean position and majority block of its
    references (NaN / '' for clusters without one)."""
    own = _own_reference(epcs, refs)
    pos = np.full((len(labels), 3), np.nan)
    blk = np.full(len(labels), "", dtype=object)
    for c in np.unique(labels):
        m = np.flatnonzero(labels == c)
        js = own[m][own[m] >= 0]
        if len(js):
            pos[m] = refs.position[js].mean(axis=0)
            blk[m] = Counter(refs.block[js].tolist()).most_common(1)[0][0]
    return pos, blk.astype(str)


# --------------------------------------------------------------------------- leave-one-reference-out
@dataclass
class LoroScore:
    """How well a candidate locates each reference from the others."""

    mean_m: float         # mean distance to the position given (unlocated references count `miss_m`)
    located: int          # references that got a position
    adjacent: int         # ... whose block is theirs or one away (3D membership)
    references: int
    miss_m: float
    distances: np.ndarray = field(default=None, repr=False)  # (r,) per reference, unlocated ones `miss_m`

    def as_dict(self):
        return {"loro_mean_m": round(self.mean_m, 4), "located": self.located, "adjacent_or_same": self.adjacent,
                "references": self.references, "miss_m": round(self.miss_m, 4)}


def miss_distance(refs):
    """What an unlocated reference costs: the median distance between two references (a blind guess)."""
    if len(refs) < 2:
        return 0.0
    d = np.linalg.norm(refs.position[:, None, :] - refs.position[None, :, :], axis=-1)
    return float(np.median(d[np.triu_indices(len(refs), 1)]))


def _score(pred_pos, pred_blk, refs, miss):
    d = np.linalg.norm(pred_pos - refs.position, axis=1)
    ok = np.isfinite(d)
    adj = sum(bool(b) and _adjacent(b, t) for b, t in zip(pred_blk.tolist(), refs.block.tolist()))
    dist = np.where(ok, d, miss)
    return LoroScore(float(dist.mean()) if len(d) else float("inf"), int(ok.sum()), int(adj), len(refs), miss, dist)


def _adjacent(a, b):
    try:
        return clustering.blocks_adjacent(a, b, "3d")
    except ValueError:  # free-form block ids: only equality is known
        return a == b


def loro_similarity(sim_refs, refs, miss, min_similarity=0.0, fallback=None):
    """LORO of direct assignment given the (r, r) similarity of the references to each other; `fallback` (r,):
    the reference each one gets when it shares no bin with another (the strongest-read rule's), -1 for none."""
    r = len(refs)
    j, _ = assign(sim_refs, min_similarity, exclude=np.arange(r))
    if fallback is not None:
        j = np.where(j >= 0, j, fallback)
    pos = np.where((j >= 0)[:, None], refs.position[np.maximum(j, 0)], np.nan)
    blk = np.where(j >= 0, refs.block[np.maximum(j, 0)], "")
    return _score(pos, blk, refs, miss)


def loro_labels(labels, epcs, refs, miss):
    """LORO of a clustering (which does not depend on the references): each reference gets the mean position of
    the other references in its cluster."""
    own = _own_reference(epcs, refs)
    at = {j: i for i, j in enumerate(own.tolist()) if j >= 0}
    pos = np.full((len(refs), 3), np.nan)
    blk = np.full(len(refs), "", dtype=object)
    for j in range(len(refs)):
        if j not in at:
            continue
        mates = own[(labels == labels[at[j]]) & (own >= 0) & (own != j)]
        if len(mates):
            pos[j] = refs.position[mates].mean(axis=0)
            blk[j] = Counter(refs.block[mates].tolist()).most_common(1)[0][0]
    return _score(pos, blk.astype(str), refs, miss)


def strongest_loro_references(reads, refs):
    """(r,) the reference each reference gets from the strongest-read rule among the others (-1: none)."""
    best, per_ant = _strongest(reads, set(refs.epc.tolist()))
    js = [_nearest_in_time(best.get(e), per_ant, refs, j)[0] for j, e in enumerate(refs.epc.tolist())]
    return np.array(js, dtype=int)


def loro_strongest(reads, refs, miss):
    js = strongest_loro_references(reads, refs)
    pos = np.where((js >= 0)[:, None], refs.position[np.maximum(js, 0)], np.nan)
    blk = np.where(js >= 0, refs.block[np.maximum(js, 0)], "")
    return _score(pos, blk, refs, miss)


# --------------------------------------------------------------------------- auto
@dataclass(frozen=True)
class Candidate:
    mode: str                # direct, dendrogram, nearest_reference, strongest_read
    coefficient: str = ""
    bin_width_s: float = 0.0
    method: str = ""
    k: int = 0
    extra_bin_widths: tuple = ()  # direct: the similarity summed over these widths too
    fallback: bool = False        # direct: a tag sharing no bin with a reference takes the strongest-read rule's
    sigma_z: float = 0.0          # dendrogram: read-point kernel, vertical [m] (0: off; module readpoints)
    sigma_xy: float = 0.0         # dendrogram: read-point kernel, horizontal [m] (0: off)
    offset_m: float = None        # read points' boresight distance [m]; None: learned from the references

    def name(self):
        if self.mode == "strongest_read":
            return "strongest_read"
        if self.mode == "nearest_reference":
            return f"nearest_reference BCn {self.bin_width_s:g} s"
        if self.mode == "direct":
            widths = "+".join(f"{w:g}" for w in (self.bin_width_s, *self.extra_bin_widths))
            return f"direct {self.coefficient} {widths} s" + (" (fallback strongest_read)" if self.fallback else "")
        return f"dendrogram {self.coefficient} {self.bin_width_s:g} s {self.method} k={self.k}" + self._points()

    def _points(self):
        if not self.sigma_z and not self.sigma_xy:
            return ""
        return f" x read points (sigma z {self.sigma_z:g} m, xy {self.sigma_xy:g} m)"

    def as_dict(self):
        return {"mode": self.mode, "coefficient": self.coefficient, "bin_width_s": self.bin_width_s,
                "method": self.method, "k": self.k, "extra_bin_widths": list(self.extra_bin_widths),
                "fallback": self.fallback, "sigma_z": self.sigma_z, "sigma_xy": self.sigma_xy,
                "offset_m": self.offset_m, "name": self.name()}


@dataclass
class AutoChoice:
    chosen: Candidate
    table: list = field(default_factory=list)  # (Candidate, LoroScore), lowest LORO distance first
    why: str = ""
    naive: Candidate = None                    # the best nearest_reference candidate (the naive rule)
    confidence: float = float("nan")           # bootstrap share in which the LORO winner beats the naive rule

    def as_dict(self):
        return {"chosen": self.chosen.as_dict(), "why": self.why,
                "naive": self.naive.as_dict() if self.naive else None,
                "confidence_over_naive": None if not np.isfinite(self.confidence) else round(self.confidence, 4),
                "candidates": [dict(c.as_dict(), **s.as_dict()) for c, s in self.table]}


@dataclass(frozen=True)
class AutoSpace:
    """The candidates auto tries (defaults above); `dendrogram=False` skips the global dendrograms (the costly
    part on thousands of tags). Direct candidates: each coefficient at each bin width, alone and summed with the
    widths 3 and 9 times larger when the list has them, each with and without the strongest-read fallback."""

    bin_widths: tuple = AUTO_BIN_WIDTHS
    direct_coefficients: tuple = DIRECT_COEFFICIENTS
    dendrogram: bool = True
    dendrogram_coefficients: tuple = AUTO_DENDROGRAM_COEFFICIENTS
    dendrogram_bin_widths: tuple = AUTO_DENDROGRAM_BIN_WIDTHS
    methods: tuple = AUTO_METHODS
    k_factors: tuple = AUTO_K_FACTORS
    baseline_bin_widths: tuple = BASELINE_BIN_WIDTHS
    confidence: float = AUTO_CONFIDENCE

    def scale_sets(self):
        """(bin width, extra widths) of the direct candidates."""
        out = [(w, ()) for w in self.bin_widths]
        have = set(self.bin_widths)
        out += [(w, (3 * w, 9 * w)) for w in self.bin_widths if 3 * w in have and 9 * w in have]
        return out


def confidence_over(better, worse, n=AUTO_BOOTSTRAP, seed=0):
    """Share of bootstrap resamples of the references in which `better`'s mean LORO distance is below `worse`'s
    (paired: the same references for both); 0.5 for equal scores."""
    diff = np.asarray(worse.distances, dtype=float) - np.asarray(better.distances, dtype=float)
    if len(diff) == 0 or not np.any(diff):
        return 0.5
    idx = np.random.default_rng(seed).integers(0, len(diff), size=(n, len(diff)))
    means = diff[idx].mean(axis=1)
    return float(np.mean(means > 0) + 0.5 * np.mean(means == 0))


def choose(reads, epcs, refs, space=None, progress=None):
    """Score every candidate by leave-one-reference-out on `refs` and return the AutoChoice (see `pick`)."""
    space = space or AutoSpace()
    if len(refs) < 2:
        raise ValueError(f"auto needs 2 or more reference tags read in the run, got {len(refs)}; mark reference "
                         "tags (reference=1) or give the settings")
    miss = miss_distance(refs)
    table = []
    for bw in space.baseline_bin_widths:
        H = histograms(reads, refs.epc, bw, per_antenna=False)
        table.append((Candidate("nearest_reference", "BCn", bw), loro_similarity(cross_similarity(H, H, "BCn"),
                                                                               refs, miss)))
    strongest = strongest_loro_references(reads, refs)
    table.append((Candidate("strongest_read"), loro_strongest(reads, refs, miss)))
    sims = {}
    for bw in space.bin_widths:
        X = histograms(reads, refs.epc, bw, per_antenna=True)
        for coef in space.direct_coefficients:
            sims[(bw, coef)] = cross_similarity(X, X, coef)
    for bw, extra in space.scale_sets():
        for coef in space.direct_coefficients:
            sim = sum(sims[(w, coef)] for w in (bw, *extra))
            for fb in (False, True):
                table.append((Candidate("direct", coef, bw, extra_bin_widths=extra, fallback=fb),
                              loro_similarity(sim, refs, miss, fallback=strongest if fb else None)))
    if space.dendrogram:
        all_epcs = np.asarray(epcs)
        ks = sorted({min(len(all_epcs), max(2, f * refs.n_blocks())) for f in space.k_factors})
        for bw in space.dendrogram_bin_widths:
            X = bin_streams(reads, bw, epcs=all_epcs).counts
            for coef in space.dendrogram_coefficients:
                d = condensed_distances(X, coef)
                for m in space.methods:
                    Z = None
                    for k in ks:
                        if Z is None:
                            labels, Z = clustering.cluster(d, k, m)
                        else:
                            labels = hierarchy.fcluster(Z, t=k, criterion="maxclust")
                        table.append((Candidate("dendrogram", coef, bw, clustering.method_name(m), k),
                                      loro_labels(labels, all_epcs, refs, miss)))
                    if progress is not None:
                        progress()
    return pick(table, miss, space.confidence)


def pick(table, miss, confidence=AUTO_CONFIDENCE):
    """The AutoChoice of a scored table [(Candidate, LoroScore)] with at least one nearest_reference candidate:
    ranked by the mean distance, then by the references put in their block or one away, then the simplest
    (baselines, direct, dendrogram); the first is chosen when it is a naive rule or beats the best naive rule in
    at least `confidence` of the bootstrap resamples of the references, otherwise that naive rule."""
    rank = {"nearest_reference": 0, "strongest_read": 0, "direct": 1, "dendrogram": 2}
    table = sorted(table, key=lambda cs: (round(cs[1].mean_m, 6), -cs[1].adjacent, rank[cs[0].mode],
                                          cs[0].bin_width_s, len(cs[0].extra_bin_widths), cs[0].fallback))
    best, s = table[0]
    naive, ns = next((c, sc) for c, sc in table if c.mode == "nearest_reference")
    conf = confidence_over(s, ns) if best.mode != "nearest_reference" else float("nan")
    lead = (f"lowest leave-one-reference-out distance over {s.references} references: {best.name()} "
            f"({s.mean_m:.3f} m; {s.adjacent} of {s.references} put in their block or one away; {s.located} located) "
            f"among {len(table)} candidates; an unlocated reference counts {miss:.2f} m")
    if best.mode == "nearest_reference":
        why = lead
    elif conf >= confidence:
        why = (f"{lead}; it beats the naive rule {naive.name()} ({ns.mean_m:.3f} m) in {conf:.0%} of "
               f"{AUTO_BOOTSTRAP} bootstrap resamples of the references (>= {confidence:.0%})")
    else:
        why = (f"{lead}; it beats the naive rule {naive.name()} ({ns.mean_m:.3f} m) in only {conf:.0%} of "
               f"{AUTO_BOOTSTRAP} bootstrap resamples of the references (< {confidence:.0%}), so the naive "
               "rule is kept")
        best = naive
    return AutoChoice(best, table, why, naive, conf)


def dendrogram_distances(candidate, reads, epcs, refs):
    """Condensed distances of a dendrogram candidate: its coefficient on the binned streams, times the read-point
    kernel when the candidate has one (the boresight distance from `refs` unless the candidate gives it)."""
    d = condensed_distances(bin_streams(reads, candidate.bin_width_s, epcs=epcs).counts, candidate.coefficient)
    if not candidate.sigma_z and not candidate.sigma_xy:
        return d
    offset = candidate.offset_m if candidate.offset_m is not None else \
        readpoints.boresight_offset(reads, refs.epc, refs.position)
    pts = readpoints.read_points(reads, epcs, offset)
    return readpoints.combine(d, readpoints.kernel(pts, candidate.sigma_z, candidate.sigma_xy))


def apply(candidate, reads, epcs, refs):
    """Labels (1..m), positions (n, 3) and blocks of `epcs` under a candidate."""
    epcs = np.asarray(epcs)
    if candidate.mode == "dendrogram":
        labels, _ = clustering.cluster(dendrogram_distances(candidate, reads, epcs, refs), candidate.k,
                                       candidate.method)
        pos, blk = cluster_locations(labels, epcs, refs)
        return labels, pos, blk
    if candidate.mode == "strongest_read":
        a = strongest_read(reads, epcs, refs)
    elif candidate.mode == "nearest_reference":
        a = nearest_reference(reads, epcs, refs, candidate.bin_width_s)
    else:
        a = direct(reads, epcs, refs, candidate.coefficient, candidate.bin_width_s,
                   extra_bin_widths=candidate.extra_bin_widths, fallback=candidate.fallback)
    pos, blk = locations(a, refs)
    return a.labels(), pos, blk
