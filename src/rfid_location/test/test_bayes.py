import numpy as np
import pytest

from rfid_location import bayes
from rfid_location.bag import read_run
from rfid_location.data import Reads


def test_imputation_on_a_small_grid():
    # a row of five 0.30 m voxels: 3 samples in voxel 0 (RSSI -50, -52, -54), one in voxel 4 (-70)
    count = np.array([3, 0, 0, 0, 1], dtype=float).reshape(5, 1, 1)
    total = np.array([-156, 0, 0, 0, -70], dtype=float).reshape(5, 1, 1)
    total_sq = np.array([2500 + 2704 + 2916, 0, 0, 0, 4900], dtype=float).reshape(5, 1, 1)
    mean, std, ok = bayes.impute(count, total, total_sq, k_min=2, d_max_m=0.3, resolution_m=0.3)
    assert ok.ravel().tolist() == [True, True, False, False, False]
    assert mean.ravel()[:2] == pytest.approx([-52, -52])
    assert std.ravel()[0] == pytest.approx(np.std([-50, -52, -54]))
    # with Dmax 0.60 m voxel 2 reaches all four samples; voxel 3 and 4 still see only two rings
    mean, _, ok = bayes.impute(count, total, total_sq, k_min=2, d_max_m=0.6, resolution_m=0.3)
    assert ok.ravel().tolist() == [True, True, True, False, False]
    assert mean.ravel()[2] == pytest.approx(-226 / 4)
    # K = 1: every voxel within Dmax of a sample gets one (over-imputation, Fig. 6.16)
    _, _, ok = bayes.impute(count, total, total_sq, k_min=1, d_max_m=0.3, resolution_m=0.3)
    assert ok.ravel().tolist() == [True, True, False, True, True]


def _one_antenna_model(mean_by_x):
    """A model whose antenna sees voxels 0.30 m wide along x; mean_by_x maps voxel x index -> mean RSSI."""
    cfg = bayes.ModelConfig(resolution_m=0.3, k_min=1, d_max_m=0.0, sigma_min_db=2.0,
                            extent_m=(0.0, 3.0, -0.15, 0.15, -0.15, 0.15))
    grid = bayes.Grid(np.array([0.0, -0.15, -0.15]), 0.3, (10, 1, 1))
    shape = (1, 10, 1, 1)
    model = bayes.DetectionModel(cfg, grid, ["ant"], np.zeros(shape), np.zeros(shape), np.zeros(shape),
                                 np.zeros(shape), np.zeros(shape), (-80.0, -40.0))
    model.mean = np.full(shape, np.nan)
    model.std = np.full(shape, 2.0)
    model.informed = np.zeros(shape, dtype=bool)
    for i, m in mean_by_x.items():
        model.mean[0, i] = m
        model.informed[0, i] = True
    model.p_detect = np.zeros(shape)
    return model


def _reads(rssis):
    n = len(rssis)
    return Reads(np.arange(n, dtype=float), np.array(["E"] * n), np.array(["ant"] * n), np.array(rssis, float),
                 np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros((n, 3)), np.tile([0, 0, 0, 1.0], (n, 1)))


def test_bayes_update_with_a_known_answer():
    model = _one_antenna_model({1: -50.0, 5: -60.0})      # voxel 1: x 0.3-0.6 m, voxel 5: x 1.5-1.8 m
    cands = np.array([[0.45, 0, 0], [1.65, 0, 0], [-1.0, 0, 0]])  # the third is behind the antenna
    # Gaussian: one read at -50 dBm; likelihoods N(-50; -50, 2), N(-50; -60, 2), floor
    cfg = bayes.LocateConfig(likelihood="gaussian", floor=1e-4)
    est = bayes.locate_tag(model, _reads([-50.0]), cands, cfg)
    lik = np.array([1 / (2 * np.sqrt(2 * np.pi)), np.exp(-0.5 * 25) / (2 * np.sqrt(2 * np.pi)), 1e-4])
    lik[1] = max(lik[1], 1e-4)
    post = lik / lik.sum()
    assert est.map_prob == pytest.approx(post[0])
    assert est.mean_xyz == pytest.approx(post @ cands)
    np.testing.assert_allclose(est.map_xyz, cands[0])
    # two reads multiply (eq. 6.24): the second at -60 dBm brings the far voxel level
    est2 = bayes.locate_tag(model, _reads([-50.0, -60.0]), cands[:2], cfg)
    assert est2.map_prob == pytest.approx(0.5)
    # uniform: informed voxels share the mass, the uninformed candidate keeps only the floor
    u = bayes.locate_tag(model, _reads([-50.0]), cands, bayes.LocateConfig(likelihood="uniform", floor=1e-4))
    lu = np.array([1 / 40, 1 / 40, 1e-4])
    assert u.map_prob == pytest.approx((lu / lu.sum())[0])


def test_strongest_reads_only():
    model = _one_antenna_model({1: -50.0, 5: -60.0})
    cands = np.array([[0.45, 0, 0], [1.65, 0, 0]])
    cfg = bayes.LocateConfig(likelihood="gaussian", strongest=1)
    est = bayes.locate_tag(model, _reads([-60.0, -60.0, -50.0]), cands, cfg)
    assert est.n_reads == 1 and est.map_xyz[0] == pytest.approx(0.45)


def test_train_and_locate_synthetic(synthetic):
    bag, _gtp, gt = synthetic
    run = read_run(bag, progress=False)
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r}
    model = bayes.train(run.reads, refs, bayes.ModelConfig(k_min=5, d_max_m=1.2), tf=run.tf)
    assert model.count.sum() == np.isin(run.reads.epc, list(refs)).sum()
    cands = bayes.candidate_cells(gt.position, 0.3)
    test = gt.epc[~gt.reference]
    est = bayes.locate(model, run.reads, cands, test, bayes.LocateConfig(likelihood="gaussian"), progress=False)
    s = bayes.error_summary(bayes.errors(est, gt))
    assert s["n"] == len(test)
    assert s["mean_m"] < 0.5  # blocks are 0.90 m wide: a working model lands within a block
    est_neg = bayes.locate(model, run.reads, cands, test[:10], bayes.LocateConfig(likelihood="gaussian",
                                                                                 negative=True),
                           tf=run.tf, progress=False)
    assert len(est_neg) == 10


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="k_min"):
        bayes.ModelConfig(k_min=0).validate()
    with pytest.raises(ValueError, match="likelihood"):
        bayes.LocateConfig(likelihood="cauchy").validate()
