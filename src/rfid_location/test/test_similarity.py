"""Coefficients against hand-computed values for four streams built after Fig. 6.2 and its discussion."""
import numpy as np
import pytest
from scipy import sparse
from scipy.spatial.distance import squareform

from rfid_location.similarity import COEFFICIENTS, condensed_distances, pair_similarity

# epc1: four bins with one read; epc2: the same bins, other counts; epc3: two bins (1 and 6 reads);
# epc4: nine bins with one read (text of §6.2.1: self wSMC 0.50 / 0.68 / 0.50, WwSMC 0.40 / 0.45)
E1 = [1, 1, 1, 1, 0, 0, 0, 0, 0]
E2 = [2, 1, 3, 1, 0, 0, 0, 0, 0]
E3 = [0, 0, 0, 0, 1, 6, 0, 0, 0]
E4 = [1, 1, 1, 1, 1, 1, 1, 1, 1]


@pytest.mark.parametrize("r, expected", [
    (E1, {"BC": 4, "SMC": 1, "BMC": 1, "wSMC": 0.5, "WBMC": 0.8, "WSMC": 0.8, "WwSMC": 0.4}),
    (E3, {"BC": 7, "SMC": 1, "BMC": 1, "wSMC": (1 / 2 + 6 / 7) / 2, "WwSMC": 2 / 3 * (1 / 2 + 6 / 7) / 2}),
    (E4, {"BC": 9, "SMC": 1, "BMC": 1, "wSMC": 0.5, "WBMC": 0.9, "WwSMC": 0.45}),
])
def test_self_similarities(r, expected):
    for coef, v in expected.items():
        assert pair_similarity(r, r, coef) == pytest.approx(v), coef


def test_values_quoted_in_the_text():
    assert pair_similarity(E3, E3, "wSMC") == pytest.approx(0.68, abs=0.005)
    assert pair_similarity(E1, E1, "WwSMC") == pytest.approx(0.40)
    assert pair_similarity(E4, E4, "WwSMC") == pytest.approx(0.45)
    # epc1 and epc2 share every bin: BMC 1, SMC below 1; epc1 and epc4 carry single reads: SMC == BMC
    assert pair_similarity(E1, E2, "BMC") == 1.0 and pair_similarity(E1, E2, "SMC") < 1.0
    assert pair_similarity(E1, E4, "SMC") == pair_similarity(E1, E4, "BMC")
    # wSMC examples of the text: (1, 1) -> SMC 1, wSMC 0.5; (7, 10) -> SMC 0.7, wSMC 0.6
    assert pair_similarity([1], [1], "wSMC") == 0.5
    assert pair_similarity([7], [10], "SMC") == pytest.approx(0.7)
    assert pair_similarity([7], [10], "wSMC") == pytest.approx(0.6125)


def test_cross_similarities_by_hand():
    # epc1 vs epc4: 4 shared bins of 9 occupied, all single reads; W = 4/5
    assert pair_similarity(E1, E4, "BC") == 4
    assert pair_similarity(E1, E4, "BMC") == pytest.approx(4 / 9)
    assert pair_similarity(E1, E4, "wSMC") == pytest.approx(2 / 9)
    assert pair_similarity(E1, E4, "WBMC") == pytest.approx(16 / 45)
    assert pair_similarity(E1, E4, "WwSMC") == pytest.approx(8 / 45)
    # epc2 vs epc4: ratios 1/2, 1, 1/3, 1 over 9 bins
    assert pair_similarity(E2, E4, "SMC") == pytest.approx((0.5 + 1 + 1 / 3 + 1) / 9)
    assert pair_similarity(E2, E4, "wSMC") == pytest.approx(0.5 * (0.5 + 1 + 1 / 3 + 1) / 9)
    assert pair_similarity(E2, E4, "BC") == pytest.approx(np.sqrt(2) + 1 + np.sqrt(3) + 1)
    # epc3 vs epc4: 2 shared bins (1/1 and 1/6) of 9; W = 2/3
    assert pair_similarity(E3, E4, "SMC") == pytest.approx((1 + 1 / 6) / 9)
    assert pair_similarity(E3, E4, "WSMC") == pytest.approx(2 / 3 * (1 + 1 / 6) / 9)
    # no shared bin: every coefficient is zero
    assert all(pair_similarity(E1, E3, c) == 0 for c in COEFFICIENTS)


@pytest.mark.parametrize("coef", COEFFICIENTS)
def test_sparse_distances_equal_the_equations(coef):
    rng = np.random.default_rng(0)
    X = rng.poisson(0.4, size=(25, 40)) * (rng.random((25, 40)) < 0.5)
    X[3] = 0
    X[3, 0] = 1  # a stream with a single read
    D = squareform(condensed_distances(sparse.csr_matrix(X), coef, dense=False))
    np.testing.assert_allclose(condensed_distances(sparse.csr_matrix(X), coef, dense=True), squareform(D),
                               atol=1e-12)
    sims = np.array([[pair_similarity(X[i], X[j], coef) for j in range(25)] for i in range(25)])
    iu = np.triu_indices(25, 1)
    if coef == "BC":
        expected = 1 - sims[iu] / sims[iu].max()  # eq. 6.19
    else:
        expected = 1 - sims[iu]  # eq. 6.20
    np.testing.assert_allclose(D[iu], expected, atol=1e-12)


def test_the_four_streams_end_to_end():
    D = squareform(condensed_distances(sparse.csr_matrix(np.array([E1, E2, E3, E4])), "BMC"))
    assert D[0, 1] == 0.0 and D[0, 2] == 1.0 and D[0, 3] == pytest.approx(1 - 4 / 9)
