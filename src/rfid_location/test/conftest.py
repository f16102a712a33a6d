"""Shared fixtures: one small synthetic run (bag + ground truth) per test session."""
import pytest

from rfid_location.synthetic import SyntheticConfig, write_synthetic_bag

SMALL = SyntheticConfig(racks=2, columns=3, shelf_heights=(0.3, 0.9), items_per_block=5, misplaced=2)


@pytest.fixture(scope="session")
def synthetic(tmp_path_factory):
    """(bag path, ground-truth path, GroundTruth) of a small synthetic inventory run."""
    d = tmp_path_factory.mktemp("synthetic")
    bag, gt_path = str(d / "run.bag"), str(d / "gt.csv")
    gt, n = write_synthetic_bag(bag, gt_path, SMALL, seed=3)
    assert n > 1000
    return bag, gt_path, gt
