"""Direct assignment to references, the two baselines, leave-one-reference-out and `auto` (issue 19)."""
import csv
import json
import os

import numpy as np
import pytest
from scipy import sparse

from rfid_location import references as refmod
from rfid_location.cli import main
from rfid_location.data import GroundTruth, LocationError, Reads, load_ground_truth, save_ground_truth
from rfid_location.similarity import COEFFICIENTS, pair_similarity


def _reads(rows):
    """Reads from (stamp, epc, antenna, rssi) tuples; poses do not matter here."""
    n = len(rows)
    return Reads(np.array([r[0] for r in rows], dtype=float), np.array([r[1] for r in rows]),
                 np.array([r[2] for r in rows]), np.array([r[3] for r in rows], dtype=float), np.zeros(n),
                 np.zeros(n, dtype=np.int64), np.zeros((n, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))


def test_cross_similarity_is_the_pairwise_coefficient():
    rng = np.random.default_rng(4)
    A = rng.integers(0, 4, size=(6, 12)) * (rng.random((6, 12)) < 0.5)
    B = rng.integers(0, 4, size=(3, 12)) * (rng.random((3, 12)) < 0.6)
    for coef in COEFFICIENTS:
        if coef == "BC":
            continue  # normalised by its largest value: checked below
        got = refmod.cross_similarity(sparse.csr_matrix(A), B, coef)
        want = np.array([[pair_similarity(a, b, coef) for b in B] for a in A])
        assert np.allclose(got, want), coef
    p = A / np.maximum(A.sum(axis=1, keepdims=True), 1)
    q = B / np.maximum(B.sum(axis=1, keepdims=True), 1)
    assert np.allclose(refmod.cross_similarity(sparse.csr_matrix(A), B, "BCn"), np.sqrt(p) @ np.sqrt(q).T)
    bc = np.sqrt(A) @ np.sqrt(B).T
    assert np.allclose(refmod.cross_similarity(sparse.csr_matrix(A), B, "BC"), bc / bc.max())


def test_assign_leaves_weak_matches_unassigned_and_excludes_a_column():
    sim = np.array([[0.1, 0.8], [0.05, 0.02], [0.9, 0.3]])
    ref, val = refmod.assign(sim, min_similarity=0.06)
    assert ref.tolist() == [1, -1, 0] and np.isnan(val[1])
    ref, _ = refmod.assign(sim, exclude=np.array([1, -1, 0]))
    assert ref.tolist() == [0, 0, 1]


def _two_groups():
    """Two references A, B read in two time windows; tags t1 (with A) and t2 (with B); t3 is read at both windows
    but its strongest read is with B."""
    rows = []
    for t in (0.1, 0.4, 0.7):
        rows += [(t, "A", "ant1", -50), (t + 0.05, "T1", "ant1", -55)]
    for t in (5.1, 5.4, 5.7):
        rows += [(t, "B", "ant1", -50), (t + 0.05, "T2", "ant1", -55)]
    rows += [(0.2, "T3", "ant1", -70), (5.5, "T3", "ant1", -52), (5.6, "T3", "ant1", -60)]
    refs = refmod.ReferenceSet(np.array(["A", "B"]), np.array([[0.0, 0, 0], [3.0, 0, 0]]), np.array(["r:front:1:1",
                                                                                               "r:front:1:4"]))
    return _reads(rows), refs


def test_baselines_and_direct_give_each_tag_its_group():
    reads, refs = _two_groups()
    epcs = np.array(["A", "B", "T1", "T2", "T3"])
    for a in (refmod.nearest_reference(reads, epcs, refs, 0.5), refmod.direct(reads, epcs, refs, "SMC", 0.5),
              refmod.strongest_read(reads, epcs, refs)):
        assert a.reference.tolist() == [0, 1, 0, 1, 1]
        pos, blk = refmod.locations(a, refs)
        assert pos[2].tolist() == [0.0, 0, 0] and blk[3] == "r:front:1:4"
        assert a.labels().tolist() == [1, 2, 1, 2, 2]


def test_a_tag_read_with_no_reference_stays_unassigned():
    reads, refs = _two_groups()
    reads = _reads([*zip(reads.stamp, reads.epc, reads.antenna, reads.rssi),
                    (9.0, "T4", "ant1", -50), (9.0, "T5", "ant2", -50)])
    a = refmod.direct(reads, np.array(["T4"]), refs, "SMC", 0.5)
    assert a.reference.tolist() == [-1]
    assert refmod.strongest_read(reads, np.array(["T5"]), refs).reference.tolist() == [-1]  # no reference on ant2



def test_direct_fallback_gives_a_tag_without_shared_bins_the_strongest_read_reference():
    reads, refs = _two_groups()
    reads = _reads([*zip(reads.stamp, reads.epc, reads.antenna, reads.rssi), (9.0, "T4", "ant1", -50)])
    epcs = np.array(["T4"])
    assert refmod.direct(reads, epcs, refs, "SMC", 0.5).reference.tolist() == [-1]
    got = refmod.direct(reads, epcs, refs, "SMC", 0.5, fallback=True).reference.tolist()
    assert got == refmod.strongest_read(reads, epcs, refs).reference.tolist() == [1]  # B's read is nearest in time


def test_direct_over_several_bin_widths_sums_the_similarities():
    reads, refs = _two_groups()
    epcs = np.array(["T1", "T2", "T3"])
    one = [refmod.cross_similarity(refmod.histograms(reads, epcs, w, True), refmod.histograms(reads, refs.epc, w, True),
                                   "BCn") for w in (0.5, 1.5, 4.5)]
    a = refmod.direct(reads, epcs, refs, "BCn", 0.5, extra_bin_widths=(1.5, 4.5))
    assert a.reference.tolist() == np.argmax(sum(one), axis=1).tolist()
    assert np.allclose(a.score, sum(one).max(axis=1))


def test_auto_keeps_the_naive_rule_unless_the_winner_beats_it_with_confidence():
    better = refmod.LoroScore(1.0, 4, 0, 4, 2.0, np.array([0.5, 0.5, 1.5, 1.5]))
    naive = refmod.LoroScore(1.1, 4, 0, 4, 2.0, np.array([0.5, 0.9, 1.5, 1.5]))
    assert refmod.confidence_over(better, naive) > 0.6
    assert refmod.confidence_over(better, better) == 0.5
    noisy = refmod.LoroScore(1.0, 4, 0, 4, 2.0, np.array([0.1, 0.1, 0.1, 3.7]))
    flat = refmod.LoroScore(1.1, 4, 0, 4, 2.0, np.array([1.1, 1.1, 1.1, 1.1]))
    assert 0.5 < refmod.confidence_over(noisy, flat) < 0.9  # one reference carries the whole difference
    # a direct winner that is not clearly better than the best nearest_reference gives way to it
    nr = refmod.Candidate("nearest_reference", "BCn", 0.5)
    d = refmod.Candidate("direct", "SMC", 3.0, fallback=True)
    choice = refmod.pick([(nr, flat), (d, noisy)], miss=2.0)
    assert choice.table[0][0] == d and choice.chosen == nr == choice.naive
    assert choice.as_dict()["confidence_over_naive"] < refmod.AUTO_CONFIDENCE and "naive rule is kept" in choice.why
    many = refmod.LoroScore(0.5, 4, 0, 4, 2.0, np.array([0.6, 0.5, 0.4, 0.5]))
    choice = refmod.pick([(nr, flat), (d, many)], miss=2.0)
    assert choice.chosen == d and choice.confidence == 1.0
    choice = refmod.pick([(d, flat), (nr, many)], miss=2.0)
    assert choice.chosen == nr and choice.as_dict()["confidence_over_naive"] is None

def test_loro_scores_a_clustering_by_the_other_references():
    refs = refmod.ReferenceSet(np.array(["A", "B", "C"]), np.array([[0.0, 0, 0], [1.0, 0, 0], [5.0, 0, 0]]),
                          np.array(["r:front:1:1", "r:front:1:2", "r:front:1:6"]))
    epcs = np.array(["A", "B", "C", "X"])
    s = refmod.loro_labels(np.array([1, 1, 2, 2]), epcs, refs, miss=10.0)
    assert s.located == 2 and s.adjacent == 2
    assert s.mean_m == pytest.approx((1.0 + 1.0 + 10.0) / 3)


@pytest.fixture(scope="module")
def auto_runs(synthetic, tmp_path_factory):
    """cluster in auto mode on the synthetic run, with its ground truth and with the non-reference rows' positions
    and blocks shuffled among themselves."""
    bag, gtp, gt = synthetic
    d = tmp_path_factory.mktemp("auto")
    rng = np.random.default_rng(11)
    nonref = np.flatnonzero(~gt.reference)
    perm = nonref.copy()
    rng.shuffle(perm)
    pos, blk = gt.position.copy(), gt.block.copy()
    pos[nonref], blk[nonref] = gt.position[perm], gt.block[perm]
    shuffled = str(d / "shuffled.csv")
    save_ground_truth(GroundTruth(gt.epc, pos, blk, gt.reference), shuffled)
    assert not np.array_equal(load_ground_truth(shuffled).block, gt.block)
    outs = []
    for name, g in (("true", gtp), ("shuffled", shuffled)):
        out = str(d / name)
        assert main(["cluster", bag, "--ground-truth", g, "--out-dir", out, "--quiet"]) == 0
        outs.append(out)
    return outs


def _rows(path, columns):
    with open(path, newline="") as f:
        return [tuple(r[c] for c in columns) for r in csv.DictReader(f)]


def test_auto_uses_only_the_reference_rows_of_the_ground_truth(auto_runs):
    true, shuffled = auto_runs
    est = ["epc", "cluster", "located_block", "x", "y", "z", "reference"]
    assert _rows(os.path.join(true, "clusters.csv"), est) == _rows(os.path.join(shuffled, "clusters.csv"), est)
    with open(os.path.join(true, "auto_choice.csv")) as a, open(os.path.join(shuffled, "auto_choice.csv")) as b:
        assert a.read() == b.read()
    with open(os.path.join(true, "cluster.json")) as a, open(os.path.join(shuffled, "cluster.json")) as b:
        ja, jb = json.load(a), json.load(b)
    assert ja["auto"] == jb["auto"] and ja["candidate"] == jb["candidate"]
    assert ja["result"]["error"] != jb["result"]["error"]  # the evaluation does see the ground truth


def test_auto_reports_its_choice_and_the_baselines(auto_runs):
    with open(os.path.join(auto_runs[0], "cluster.json")) as f:
        s = json.load(f)
    assert s["mode"] == s["auto"]["chosen"]["mode"]
    assert set(s["baselines"]) == {"nearest_reference BCn 0.5 s", "strongest_read"}
    table = s["auto"]["candidates"]
    modes = {c["mode"] for c in table}
    assert modes == {"nearest_reference", "strongest_read", "direct", "dendrogram"}
    assert table[0]["loro_mean_m"] == min(c["loro_mean_m"] for c in table)
    # on the synthetic run the references of neighbouring blocks find each other
    assert table[0]["adjacent_or_same"] >= table[0]["references"] // 2


def _shuffled_gt(gt, path, seed=11):
    """The ground truth with the non-reference rows' positions and blocks permuted among themselves."""
    rng = np.random.default_rng(seed)
    nonref = np.flatnonzero(~gt.reference)
    perm = nonref.copy()
    rng.shuffle(perm)
    pos, blk = gt.position.copy(), gt.block.copy()
    pos[nonref], blk[nonref] = gt.position[perm], gt.block[perm]
    save_ground_truth(GroundTruth(gt.epc, pos, blk, gt.reference), path)
    return path


def test_locate_auto_uses_only_the_reference_rows(synthetic, tmp_path):
    bag, gtp, gt = synthetic
    shuffled = _shuffled_gt(gt, str(tmp_path / "shuffled.csv"))
    model = str(tmp_path / "model.npz")
    assert main(["train", bag, "--ground-truth", gtp, "--model", model, "--quiet"]) == 0
    outs = []
    for name, g in (("true", gtp), ("shuffled", shuffled)):
        out = str(tmp_path / name)
        assert main(["locate", bag, "--ground-truth", g, "--model", model, "--max-tags", "12", "--k-min", "5",
                     "--d-max", "1.2", "--out-dir", out, "--quiet"]) == 0
        outs.append(out)
    cols = ["epc", "map_x", "map_y", "map_z", "mean_x", "mean_y", "mean_z", "spread_m"]
    a, b = (_rows(os.path.join(o, "estimates.csv"), cols) for o in outs)
    assert a == b and len(a) == 12
    with open(os.path.join(outs[0], "estimates.json")) as f, open(os.path.join(outs[1], "estimates.json")) as g:
        ja, jb = json.load(f), json.load(g)
    assert ja["auto"] == jb["auto"] and ja["auto"]["chosen"]["k_min"] == 5
    assert ja["candidate_source"] == "references"
    assert ja["error_map"] != jb["error_map"]


def test_evaluate_reports_auto_against_the_best_with_ground_truth(synthetic, tmp_path):
    bag, gtp, _gt = synthetic
    out = str(tmp_path / "ev")
    assert main(["evaluate", bag, "--ground-truth", gtp, "--k-values", "1,5", "--d-max-values", "1.2",
                 "--likelihoods", "gaussian", "--strongest", "0", "--max-tags", "10", "--out-dir", out,
                 "--quiet"]) == 0
    with open(os.path.join(out, "evaluate.json")) as f:
        ev = json.load(f)
    auto = ev["auto"]
    assert auto["choice"]["chosen"]["k_min"] in (1, 5)
    assert auto["best_with_ground_truth"]["mean_m"] <= auto["error"]["mean_m"] + 1e-9
    assert auto["gap_mean_m"] == pytest.approx(auto["error"]["mean_m"] - auto["best_with_ground_truth"]["mean_m"],
                                               abs=1e-3)
    assert len(_rows(os.path.join(out, "estimates_auto.csv"), ["epc"])) == 10


def test_rack_cells_cover_the_items_on_the_racks_only(tmp_path):
    from rfid_location import shelves

    world = tmp_path / "w.yaml"
    world.write_text("racks:\n- id: R1\n  pose: [2.0, 1.0, 0.0]\n  size: [3.0, 0.6, 1.2]\n")
    racks = shelves.load_racks(str(world))
    cells = shelves.rack_cells(racks, 0.3)
    # an item at the rack's front face (y = 1.3) and one inside are in candidate cells; the aisle is not
    keys = {tuple(np.round(c, 6)) for c in cells}
    for item in ((0.55, 1.29, 0.2), (3.4, 0.75, 1.1)):
        assert tuple(np.round((np.floor(np.array(item) / 0.3) + 0.5) * 0.3, 6)) in keys
    assert not any(c[1] > 1.3 + 0.3 or c[1] < 0.7 - 0.3 or c[2] > 1.2 for c in cells)
    csv_path = tmp_path / "racks.csv"
    csv_path.write_text("x,y,yaw,length,depth,height\n2.0,1.0,0,3.0,0.6,1.2\n")
    assert np.array_equal(shelves.rack_cells(shelves.load_racks(str(csv_path)), 0.3), cells)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,yaw,length,depth,height\n2.0,1.0,0,-3.0,0.6,1.2\n")
    with pytest.raises(LocationError, match="bad.csv:2"):
        shelves.load_racks(str(bad))


def test_sweep_writes_each_combinations_labels_and_reference_score(synthetic, tmp_path):
    bag, gtp, _gt = synthetic
    out = str(tmp_path / "sw")
    assert main(["sweep", bag, "--ground-truth", gtp, "--coefficients", "SMC", "--bin-widths", "1,3",
                 "--methods", "average", "--out-dir", out, "--quiet"]) == 0
    with open(os.path.join(out, "sweep_labels.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert set(rows[0]) == {"epc", "true_block", "reference", "SMC_1s_average", "SMC_3s_average"}
    with open(os.path.join(out, "sweep.csv"), newline="") as f:
        sw = list(csv.DictReader(f))
    assert all(float(r["loro_mean_m"]) >= 0 and int(r["references"]) > 0 for r in sw)
    with open(os.path.join(out, "sweep.json")) as f:
        assert len(json.load(f)["best_by_references"]) == 2
