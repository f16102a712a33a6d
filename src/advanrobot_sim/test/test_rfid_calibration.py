"""The calibration guarded (issue 20 item 2): the offline calibration scenario stays where it was calibrated.

The scenario is rfid_scenarios.calibration_run (library_aisle, two passes, rfid_driven_nav's own control
and twist with the node's config yaml, thesis Table 5.3's configurations A/B/C). The mean over SEEDS of each
configuration's accuracy after passes 1 and 2 must stay inside its band, and A < B < C after each pass.
BANDS are the spread measured over the seeds with the current defaults (min and max over seeds 1 to 5 of each
configuration after each pass, widened by 0.1 point and rounded outwards to 0.1; `bench/sim_rfid.py --runs 5`
of 2026-12-20, out/bench/sim_rfid.json, docs/rfid_model.md "Calibration guard"): a model change that moves a
configuration's mean outside the seeds' own spread, or breaks the ordering, fails here. After a deliberate
recalibration, re-measure and update them together with docs/rfid_model.md. About 50 s of CPU per seed; the
runs use two processes.
"""
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from advanrobot_sim.rfid_scenarios import calibration_run

SEEDS = (1, 2)
#: (configuration, pass) -> (low, high) accuracy [%]
BANDS = {
    ("A", 1): (91.5, 92.6), ("A", 2): (96.5, 97.3),
    ("B", 1): (97.8, 98.8), ("B", 2): (98.6, 99.3),
    ("C", 1): (97.9, 99.2), ("C", 2): (98.7, 99.6),
}


pytestmark = [pytest.mark.slow, pytest.mark.skip_py38_layer(
    reason="numbers of a numeric model, the same on any Python; calibration_run, node_nav_config and drive_passes "
           "under the control run on 3.8 in test_rfid_scenarios.py and test_rfid_read_statistics.py (a second "
           "against a minute)")]


@pytest.fixture(scope="module")
def runs():
    jobs = [(c, s) for c in ("A", "B", "C") for s in SEEDS]
    with ProcessPoolExecutor(2) as ex:
        results = list(ex.map(calibration_run, [c for c, _ in jobs], [s for _, s in jobs]))
    return {(r["scenario"], r["seed"]): r for r in results}


def _mean(runs, configuration, pass_no):
    return float(np.mean([runs[(configuration, s)]["accuracy_pct_per_pass"][pass_no - 1] for s in SEEDS]))


def test_every_configuration_stays_in_its_band(runs):
    outside = {}
    for (c, p), (lo, hi) in BANDS.items():
        mean = _mean(runs, c, p)
        if not lo <= mean <= hi:
            outside[f"{c} pass {p}"] = (round(mean, 2), (lo, hi))
    assert not outside, f"calibration moved: mean accuracy [%] outside its band: {outside}"


def test_a_below_b_below_c_after_each_pass(runs):
    for p in (1, 2):
        a, b, c = (_mean(runs, conf, p) for conf in ("A", "B", "C"))
        assert a < b < c, f"pass {p}: A {a:.2f}, B {b:.2f}, C {c:.2f} (thesis Table 5.4: A < B < C)"


def test_s2_reads_per_book_near_the_thesis(runs):
    """Thesis Table 6.1: about 5 reads per book in the S2 rounds (4.8 and 5.0), configuration C's pass 1 here."""
    per_tag = [np.mean(list(runs[("C", s)]["reads_per_tag_per_pass"][0].values())) for s in SEEDS]
    assert 3.0 <= float(np.mean(per_tag)) <= 8.0, per_tag


@pytest.mark.xfail(strict=True, reason="known gap (docs/rfid_model.md, Known limits): the model's reads per tag "
                                       "per pass are not heavy-tailed; every book's count is bounded by its time in "
                                       "view over the flag persistence, and those times are alike along the aisle")
def test_reads_per_tag_per_pass_are_heavy_tailed(runs):
    """Heavy tail (docs/rfid_model.md, "Read statistics"): skewness >= 1 and the 99th percentile >= 4 x the median."""
    from scipy.stats import skew

    for s in SEEDS:
        counts = np.array(list(runs[("C", s)]["reads_per_tag_per_pass"][0].values()), dtype=float)
        assert skew(counts) >= 1.0 and np.percentile(counts, 99) >= 4 * np.median(counts), (
            skew(counts), np.percentile(counts, 99), np.median(counts))
