import numpy as np
import pytest
from scipy.special import i0

from rfid_location import bayes, phase
from rfid_location.bag import read_run
from rfid_location.data import Reads

F_KHZ = 866_300
LAMBDA_M = phase.SPEED_OF_LIGHT_M_S / (F_KHZ * 1e3)


def _tag_reads(antenna_xyz, stamps, tag_xyz, antennas=None, freqs=None, offset_rad=1.3, sign=1.0, noise=None):
    """Reads of one tag at `tag_xyz` with phase = sign * 4 pi d / lambda + offset (mod 2 pi), antennas facing +y."""
    n = len(stamps)
    pos = np.asarray(antenna_xyz, dtype=float)
    d = np.linalg.norm(pos - np.asarray(tag_xyz), axis=1)
    ph = sign * 4 * np.pi * d / LAMBDA_M + offset_rad + (0 if noise is None else noise)
    quat = np.tile([0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)], (n, 1))  # +x turned to +y
    return Reads(np.asarray(stamps, float), np.array(["E"] * n),
                 np.array(antennas if antennas is not None else ["ant"] * n),
                 np.full(n, -60.0), np.mod(ph, 2 * np.pi),
                 np.array(freqs if freqs is not None else [F_KHZ] * n, dtype=np.int64), pos, quat)


def test_pairs_need_the_same_antenna_and_channel_within_max_dt():
    r = _tag_reads(np.zeros((6, 3)), [0, 1, 4, 5, 20, 6], (0, 1, 0),
                   antennas=["a", "a", "a", "b", "a", "b"], freqs=[1, 2, 1, 1, 1, 1])
    p = phase.consecutive_pairs(r, max_dt_s=8.0)
    # a/ch1: reads 0 (t 0), 2 (t 4), 4 (t 20, too late); a/ch2: read 1 alone; b/ch1: reads 3 (t 5), 5 (t 6)
    assert sorted(zip(p.first.tolist(), p.second.tolist())) == [(0, 2), (3, 5)]
    assert len(phase.consecutive_pairs(r, max_dt_s=0.5)) == 0


def test_log_likelihood_by_hand():
    # two reads 0.10 m apart along x, tag 1 m ahead: measured change equals the predicted one at the true point
    ants = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    tag = np.array([0.0, 1.0, 0.0])
    r = _tag_reads(ants, [0.0, 1.0], tag)
    pairs = phase.consecutive_pairs(r, 8.0)
    kappa = 3.0
    other = np.array([0.5, 1.0, 0.0])
    ll = phase.log_likelihood(np.stack([tag, other]), r, pairs, kappa)
    assert ll[0] == pytest.approx(kappa - np.log(2 * np.pi * i0(kappa)))   # cos(0) = 1
    d_pred = np.linalg.norm(other - ants[1]) - np.linalg.norm(other - ants[0])
    d_true = np.linalg.norm(tag - ants[1]) - np.linalg.norm(tag - ants[0])
    resid = 4 * np.pi * (d_true - d_pred) / LAMBDA_M
    assert ll[1] == pytest.approx(kappa * np.cos(resid) - np.log(2 * np.pi * i0(kappa)))
    # the sub-grid term lowers the concentration: a point's log-likelihood moves towards -log(2 pi)
    ll_grid = phase.log_likelihood(tag[None], r, pairs, kappa, spacing_m=0.1)
    assert -np.log(2 * np.pi) < ll_grid[0] < ll[0]


def _flat_model():
    """One antenna 'ant' whose RSSI model is informed everywhere and tells nothing (uniform likelihood)."""
    cfg = bayes.ModelConfig(resolution_m=0.3, k_min=1, d_max_m=0.0, extent_m=(-3.0, 3.0, -3.0, 3.0, -3.0, 3.0))
    grid = bayes.Grid(np.array([-3.0, -3.0, -3.0]), 0.3, (20, 20, 20))
    shape = (1, 20, 20, 20)
    m = bayes.DetectionModel(cfg, grid, ["ant"], np.ones(shape), np.zeros(shape), np.zeros(shape), np.zeros(shape),
                             np.zeros(shape), (-80.0, -40.0), phase_fit=phase.PhaseFit(4.0, 1.0, 0.0, 0.9, 100))
    m.mean, m.std = np.full(shape, -60.0), np.full(shape, 2.0)
    m.informed, m.p_detect = np.ones(shape, dtype=bool), np.zeros(shape)
    return m


def test_phase_picks_the_true_cell_that_rssi_cannot():
    # the antenna passes the tag along x, weaving up and down (a straight path leaves the angle about its axis
    # open); reads every 0.2 s, about 6 cm apart: short baselines, no wrap ambiguity
    xs = np.arange(-1.0, 1.0, 0.05)
    ants = np.stack([xs, np.zeros_like(xs), 0.3 * np.sin(3 * xs)], axis=1)
    cands = np.array([[x, y, 0.0] for x in (-0.45, -0.15, 0.15, 0.45) for y in (0.75, 1.05, 1.35)])
    true = cands[7]                        # (0.15, 1.05, 0)
    r = _tag_reads(ants, np.arange(len(xs)) * 0.2, true)
    model = _flat_model()
    no_phase = bayes.locate_tag(model, r, cands, bayes.LocateConfig(likelihood="uniform"))
    assert no_phase.map_prob == pytest.approx(1 / len(cands))       # every cell equally likely
    est = bayes.locate_tag(model, r, cands, bayes.LocateConfig(likelihood="uniform", phase=True))
    assert est.phase_pairs == len(xs) - 1
    np.testing.assert_allclose(est.map_xyz, true, atol=1e-9)       # the centre sub-point of the true cell
    # the posterior mean moves from the centroid of the cells (0.15 m away) towards the truth
    assert np.linalg.norm(est.mean_xyz - true) < 0.5 * np.linalg.norm(no_phase.mean_xyz - true)
    # without a learned concentration and without an explicit one the phase term stays off
    model.phase_fit = None
    off = bayes.locate_tag(model, r, cands, bayes.LocateConfig(likelihood="uniform", phase=True))
    assert off.phase_pairs == 0 and off.map_prob == pytest.approx(1 / len(cands))
    forced = bayes.locate_tag(model, r, cands, bayes.LocateConfig(likelihood="uniform", phase=True, phase_kappa=4))
    np.testing.assert_allclose(forced.map_xyz, true, atol=1e-9)


def test_mirror_positions_are_phase_ambiguous():
    # a straight antenna path cannot tell a point from its mirror image across the path
    xs = np.arange(-1.0, 1.0, 0.1)
    ants = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], axis=1)
    r = _tag_reads(ants, np.arange(len(xs)), (0.2, 1.0, 0.0))
    pairs = phase.consecutive_pairs(r, 8.0)
    ll = phase.log_likelihood(np.array([[0.2, 1.0, 0.0], [0.2, -1.0, 0.0]]), r, pairs, 2.0)
    assert ll[0] == pytest.approx(ll[1])


def _vonmises_log_likelihood(res, kappa, loc):
    return float(np.sum(kappa * np.cos(res - loc) - np.log(2 * np.pi * i0(kappa))))


@pytest.mark.parametrize("kappa", [0.3, 1.0, 4.0, 30.0])
def test_vonmises_fit_is_the_maximum_likelihood(kappa):
    # the closed form (circular mean, I1/I0 = mean resultant length) against the likelihood itself: no step in
    # kappa or in loc does better; on a large sample it finds the kappa and loc drawn
    rng = np.random.default_rng(11)
    res = phase.wrap(rng.vonmises(2.9, kappa, 4000))    # loc near pi: the wrap must not split the sample
    k, loc = phase._vonmises_kappa(res, kappa_max=50.0)
    assert k == pytest.approx(kappa, rel=0.1) and abs(phase.wrap(loc - 2.9)) < 3 / np.sqrt(4000 * kappa)
    assert -np.pi <= loc < np.pi
    best = _vonmises_log_likelihood(res, k, loc)
    for dk, dl in ((1e-4, 0), (-1e-4, 0), (0, 1e-4), (0, -1e-4)):
        assert _vonmises_log_likelihood(res, k * (1 + dk), loc + dl) < best
    # kappa is clipped to kappa_max; too few residuals give no fit
    assert phase._vonmises_kappa(res, kappa_max=0.5 * kappa)[0] == 0.5 * kappa
    assert phase._vonmises_kappa(res[:9], kappa_max=50.0) == (0.0, 0.0)


def test_vonmises_fit_of_degenerate_residuals():
    # all equal: as concentrated as allowed; balanced opposite pairs: no concentration at all
    assert phase._vonmises_kappa(np.full(12, 0.4), kappa_max=50.0) == (50.0, pytest.approx(0.4))
    assert phase._vonmises_kappa(np.array([0.0, np.pi] * 6), kappa_max=50.0)[0] == pytest.approx(0.0, abs=1e-12)


def test_fit_recovers_concentration_and_sign():
    rng = np.random.default_rng(5)
    tags, positions = [], {}
    for k in range(40):
        tag = np.array([rng.uniform(-1, 1), rng.uniform(0.5, 2.0), rng.uniform(-0.5, 0.5)])
        xs = np.sort(rng.uniform(-2, 2, 30))
        ants = np.stack([xs, np.zeros(30), np.zeros(30)], axis=1)
        # phase falls with distance (sign -1); per-read von Mises noise of kappa 8 -> pair residual kappa ~ 4
        r = _tag_reads(ants, np.arange(30.0), tag, sign=-1.0, noise=rng.vonmises(0.0, 8.0, 30),
                       offset_rad=rng.uniform(0, 2 * np.pi))
        r.epc[:] = f"T{k}"
        tags.append((f"T{k}", r))
        positions[f"T{k}"] = tag
    fit = phase.fit(tags, positions, max_dt_s=8.0)
    assert fit.sign == -1.0 and fit.pairs == 40 * 29
    res = phase.residuals(tags, positions, 8.0, sign=-1.0)
    expected = np.abs(np.mean(np.exp(1j * res)))
    assert fit.resultant == pytest.approx(expected)
    assert 3.0 < fit.kappa < 5.5 and abs(fit.loc_rad) < 0.1
    # the noise does not grow with the baseline here: every class with pairs finds about the same kappa
    learned = [k for k in fit.kappa_by_baseline if k > 0]
    assert len(learned) >= 3 and all(2.5 < k < 6.5 for k in learned)
    assert fit.kappa_for([0.0, 0.2, 9.0]).tolist() == [fit.kappa_by_baseline[0], fit.kappa_by_baseline[3],
                                                       fit.kappa_by_baseline[-1]]
    assert phase.PhaseFit.from_array(fit.as_array()) == fit
    # pure noise: nothing to learn
    for _, r in tags:
        r.phase[:] = rng.uniform(0, 2 * np.pi, len(r))
    assert phase.fit(tags, positions, 8.0).kappa < 0.3


def test_model_keeps_its_phase_fit(tmp_path, synthetic):
    bag, _gtp, gt = synthetic
    run = read_run(bag, progress=False)
    refs = {e: p for e, p, r in zip(gt.epc, gt.position, gt.reference) if r}
    model = bayes.train(run.reads, refs, bayes.ModelConfig(k_min=5, d_max_m=1.2, phase_max_dt_s=2.0))
    # the synthetic phase is 4 pi d / lambda + offset without noise: the fit finds it, capped at kappa 50
    assert model.phase_fit.sign == 1.0 and model.phase_fit.kappa == pytest.approx(50.0)
    model.save(tmp_path / "m.npz")
    back = bayes.DetectionModel.load(tmp_path / "m.npz")
    assert back.phase_fit == model.phase_fit and back.config.phase_max_dt_s == 2.0
    cands = bayes.candidate_cells(gt.position, 0.3)
    test = gt.epc[~gt.reference][:40]
    base = bayes.locate(model, run.reads, cands, test, bayes.LocateConfig(likelihood="uniform"), progress=False)
    with_phase = bayes.locate(model, run.reads, cands, test, bayes.LocateConfig(likelihood="uniform", phase=True),
                              progress=False)
    assert all(e.phase_pairs > 0 for e in with_phase)
    e0, e1 = bayes.errors(base, gt).mean(), bayes.errors(with_phase, gt).mean()
    assert e1 < e0  # clean phase must help where the uniform RSSI likelihood is vague


def test_bad_phase_config_is_refused():
    with pytest.raises(ValueError, match="phase_kappa"):
        bayes.LocateConfig(phase_kappa=-1).validate()
    with pytest.raises(ValueError, match="phase_subdivision"):
        bayes.LocateConfig(phase_subdivision=0).validate()
    with pytest.raises(ValueError, match="phase_max_dt_s"):
        bayes.ModelConfig(phase_max_dt_s=0).validate()
