"""auto's cross-validation looks its models up from neighbourhood sums computed once per model (tuning._levels):
they must give exactly what Algorithm 3 (bayes.impute) gives for every K and Dmax."""
import numpy as np
import pytest

from rfid_location import bayes, tuning


def _model(shape, antennas=2, seed=0):
    rng = np.random.default_rng(seed)
    count = rng.poisson(0.4, (antennas, *shape)).astype(float)
    rssi = rng.uniform(-80.0, -40.0, (antennas, *shape))
    cfg = bayes.ModelConfig(resolution_m=0.3)
    grid = bayes.Grid(np.zeros(3), 0.3, shape)
    return bayes.DetectionModel(cfg, grid, [f"a{i}" for i in range(antennas)], count, count * rssi,
                                count * rssi ** 2 + count, count, count, (-80.0, -40.0))


@pytest.mark.parametrize("shape", [(9, 7, 5), (1, 4, 2)])
def test_levels_give_algorithm_3_for_every_k_and_dmax(shape):
    model = _model(shape)
    levels = tuning._levels(model, 1.8)
    for k in (1, 5, 10):
        for d_max in (0.0, 0.3, 0.6, 1.2, 1.8):
            informed, mean, sd = tuning._imputed(levels, k, d_max, 0.3, sigma_min_db=1.0)
            for a in range(2):
                m, s, ok = bayes.impute(model.count[a], model.total[a], model.total_sq[a], k, d_max, 0.3)
                assert np.array_equal(informed[a].reshape(shape), ok), (k, d_max, a)
                np.testing.assert_array_equal(mean[a].reshape(shape)[ok], m[ok])
                np.testing.assert_array_equal(sd[a].reshape(shape)[ok], np.maximum(s[ok], 1.0))
    # a coarse model (0 m Dmax) holds the voxels' own sums only
    own = tuning._levels(model, 0.0)
    assert own.shape == (3, 1, 2, int(np.prod(shape)))
    np.testing.assert_array_equal(own[0, 0], model.count.reshape(2, -1))
