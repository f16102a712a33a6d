import numpy as np
import pytest

from rfid_location import clustering
from rfid_location.sku import sku_of


def test_table_6_6_example():
    # Cluster A: a1 a2 b1 a3 a4; cluster B: b2 b3 b4 b5 a5 a6
    classes = list("aabaa") + list("bbbbaa")
    labels = [1] * 5 + [2] * 6
    s = clustering.evaluate(classes, labels)
    assert (s.tp, s.fp, s.fn) == (13, 12, 12)
    assert s.tn == 18  # 55 pairs in all; the thesis' table prints 17 (its totals add up to 54)
    assert round(s.precision, 2) == round(s.recall, 2) == round(s.f1, 2) == 0.52
    assert s.purity == pytest.approx((4 / 5 + 4 / 6) / 2) and round(s.purity, 2) == 0.73


def test_relaxed_membership():
    assert clustering.blocks_adjacent("R1:front:2:3", "R1:front:2:4", "along")
    assert clustering.blocks_adjacent("R1:front:2:3", "R1:front:3:3", "along")
    assert not clustering.blocks_adjacent("R1:front:2:3", "R1:front:3:4", "along")
    assert not clustering.blocks_adjacent("R1:front:2:3", "R1:back:2:3", "along")
    assert clustering.blocks_adjacent("R1:front:2:3", "R1:back:2:3", "3d")
    assert not clustering.blocks_adjacent("R1:front:2:3", "R2:front:2:3", "3d")
    assert not clustering.blocks_adjacent("R1:front:2:3", "R1:front:2:4", "strict")
    blocks = np.array(["R1:front:1:1"] * 3 + ["R1:front:1:2"] + ["R1:back:1:1"] * 2 + ["R2:front:1:1"])
    labels = np.array([1, 1, 1, 1, 1, 1, 1])
    strict = clustering.evaluate(blocks, labels)
    along = clustering.evaluate(clustering.relaxed_classes(blocks, labels, "along"), labels)
    full = clustering.evaluate(clustering.relaxed_classes(blocks, labels, "3d"), labels)
    assert strict.purity == pytest.approx(3 / 7)
    assert along.purity == pytest.approx(4 / 7)
    assert full.purity == pytest.approx(6 / 7)
    assert strict.f1 < along.f1 < full.f1


def test_methods_and_cut():
    # two tight groups far apart: every linkage finds them
    d = np.array([0.1, 0.9, 0.9, 0.9, 0.9, 0.1])  # points 0,1 close; 2,3 close
    for m in (*clustering.METHODS, "ward.D2", "mcquitty"):
        labels, Z = clustering.cluster(d, 2, m)
        assert labels[0] == labels[1] != labels[2] == labels[3], m
    with pytest.raises(ValueError, match="unknown clustering method"):
        clustering.method_name("kmeans")


def test_ward_is_r_ward_d2():
    # R: hclust(dist(c(0, 1, 3, 7)), "ward.D2")$height == c(1, 2.886751, 6.480741)... computed by Lance-Williams
    from scipy.spatial.distance import pdist

    x = np.array([[0.0], [1.0], [3.0], [7.0]])
    _, Z = clustering.cluster(pdist(x), 1, "ward.D2")
    # merge {0,1} at 1; {0,1}+{3}: sqrt(2*1*2/3) * |0.5-3| ; then with {7}
    assert Z[0, 2] == pytest.approx(1.0)
    assert Z[1, 2] == pytest.approx(np.sqrt(2 * 2 * 1 / 3) * 2.5)
    c = (0 + 1 + 3) / 3
    assert Z[2, 2] == pytest.approx(np.sqrt(2 * 3 * 1 / 4) * (7 - c))


def test_pseudo_location_flags_the_odd_sku(synthetic):
    _bag, _gtp, gt = synthetic
    epcs = gt.epc[:6]
    labels = np.ones(6, dtype=int)
    # the first five items of the world share one block and one SKU unless a swap moved one of them
    skus = [sku_of(e) for e in epcs]
    rows = clustering.pseudo_location(labels, epcs)
    flagged = [r[0] for r in rows if r[-1]]
    major = max(set(skus), key=skus.count)
    assert flagged == [e for e, s in zip(epcs, skus) if s != major]
    assert len(flagged) >= 1  # item 6 belongs to the next block, another SKU


def test_sku_decoding():
    assert sku_of("3034257BF7194E4000001A85") == "0614141.812345"  # urn:epc:id:sgtin:0614141.812345.6789
    assert sku_of("E2801160600002054CC2096F") == "prefix:E280116060000205"


def test_location_from_references(synthetic):
    _bag, _gtp, gt = synthetic
    idx = np.flatnonzero(gt.block == gt.block[0])
    labels = np.ones(len(idx), dtype=int)
    rows = clustering.locate_from_references(labels, gt.epc[idx], gt)
    ref_pos = gt.position[idx][gt.reference[idx]].mean(axis=0)
    assert all(np.allclose(r[2:5], ref_pos) and r[5] == gt.block[0] for r in rows)
