"""Read points (antenna pose + boresight distance) and their kernel on the read-time similarity (issue 19 item 6)."""
import json
import os

import numpy as np
import pytest
from scipy.spatial.distance import squareform

from rfid_location import readpoints
from rfid_location.cli import main
from rfid_location.data import Reads
from rfid_location.transforms import quat_from_yaw


def _reads(epcs, positions, yaws):
    n = len(epcs)
    return Reads(np.arange(n, dtype=float), np.array(epcs), np.array(["antenna_1"] * n), np.full(n, -60.0),
                 np.zeros(n), np.zeros(n, dtype=np.int64), np.array(positions, dtype=float),
                 np.array([quat_from_yaw(y) for y in yaws], dtype=float).reshape(n, 4))


def test_read_points_follow_the_boresight_and_skip_reads_without_pose():
    # antenna at the origin looking +y (yaw 90 deg) then +x; tag B's only read has no pose
    r = _reads(["A", "A", "B"], [[0, 0, 1], [1, 0, 1], [np.nan, np.nan, np.nan]], [np.pi / 2, 0.0, 0.0])
    pts = readpoints.read_points(r, ["A", "B"], 0.5)
    assert pts[0] == pytest.approx([(0 + 1.5) / 2, (0.5 + 0) / 2, 1.0])
    assert np.isnan(pts[1]).all()


def test_boresight_offset_is_learned_from_the_references_only():
    # references 0.4 m ahead of the antenna along its x axis; the other tag, 2 m ahead, does not count
    r = _reads(["R1", "R2", "T"], [[0, 0, 0], [5, 0, 0], [0, 0, 0]], [0.0, np.pi / 2, 0.0])
    d = readpoints.boresight_offset(r, ["R1", "R2"], [[0.4, 0, 0], [5, 0.4, 0]])
    assert d == pytest.approx(0.4)
    assert readpoints.boresight_offset(r, ["nobody"], np.zeros((1, 3))) == readpoints.DEFAULT_OFFSET_M


def test_kernel_is_the_product_of_the_two_gaussians_and_one_where_a_point_is_unknown():
    pts = np.array([[0, 0, 0], [0.3, 0.4, 0.2], [np.nan] * 3, [1, 0, 0.4]])
    k = squareform(readpoints.kernel(pts, 0.2, 0.5))
    assert k[0, 1] == pytest.approx(np.exp(-0.2 ** 2 / (2 * 0.2 ** 2)) * np.exp(-0.5 ** 2 / (2 * 0.5 ** 2)))
    assert k[0, 3] == pytest.approx(np.exp(-0.4 ** 2 / 0.08) * np.exp(-1 / 0.5))
    assert k[2, 0] == k[2, 1] == k[2, 3] == 1.0
    only_z = squareform(readpoints.kernel(pts, 0.2, 0.0))
    assert only_z[0, 3] == pytest.approx(np.exp(-0.4 ** 2 / 0.08))
    assert readpoints.kernel(pts, 0.0, 0.0) is None
    with pytest.raises(ValueError):
        readpoints.kernel(pts, -0.1, 0.0)


def test_combine_multiplies_the_similarity():
    d = np.array([0.0, 0.5, 1.0])
    assert readpoints.combine(d, np.array([0.5, 0.5, 0.5])) == pytest.approx([0.5, 0.75, 1.0])
    assert readpoints.combine(d, None) is d


def test_cluster_and_sweep_with_read_points(synthetic, tmp_path, capsys):
    bag, gtp, _ = synthetic
    out = str(tmp_path)
    common = ["--quiet", "--out-dir", out]
    assert main(["cluster", bag, "--ground-truth", gtp, "--bin-width", "3", "--read-point-sigma-z", "0.2",
                 *common]) == 0
    with open(os.path.join(out, "cluster.json")) as f:
        cand = json.load(f)["candidate"]
    assert (cand["mode"], cand["sigma_z"], cand["sigma_xy"]) == ("dendrogram", 0.2, 0.0)
    assert "read points" in cand["name"]
    assert main(["sweep", bag, "--ground-truth", gtp, "--coefficients", "SMC", "--bin-widths", "3",
                 "--methods", "average", "--read-point-sigma-z", "0.2", "--read-point-sigma-xy", "1", *common]) == 0
    with open(os.path.join(out, "sweep.json")) as f:
        rp = json.load(f)["read_points"]
    assert rp["sigma_z_m"] == 0.2 and rp["sigma_xy_m"] == 1.0 and np.isfinite(rp["offset_m"])
    capsys.readouterr()


SAMPLES = os.path.join(os.path.dirname(__file__), "..", "samples")


def test_read_points_are_refused_on_a_recording_without_poses(tmp_path, capsys):
    bag, gt = str(tmp_path / "h.bag"), str(tmp_path / "gt.csv")
    assert main(["import-log", os.path.join(SAMPLES, "sllurp_log_handheld.csv"), "--preset", "llrp", "--items",
                 os.path.join(SAMPLES, "handheld_items.csv"), "--ground-truth", gt, "--bag", bag]) == 0
    capsys.readouterr()
    out = ["--quiet", "--out-dir", str(tmp_path / "o")]
    assert main(["cluster", bag, "--ground-truth", gt, "--bin-width", "1", *out]) == 0  # without them it works
    capsys.readouterr()
    assert main(["cluster", bag, "--ground-truth", gt, "--bin-width", "1", "--read-point-sigma-z", "0.2", *out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no read has an antenna pose" in err[0]


@pytest.mark.parametrize("extra, message", [
    (["--read-point-sigma-z", "-0.1"], "--read-point-sigma-z -0.1: must be >= 0"),
    (["--read-point-sigma-z", "0.2", "--mode", "direct"], "give --mode dendrogram"),
    (["--read-point-offset", "nan", "--read-point-sigma-z", "0.2"], "--read-point-offset nan"),
])
def test_bad_read_point_options_exit_2_with_one_line(synthetic, tmp_path, capsys, extra, message):
    bag, gtp, _ = synthetic
    assert main(["cluster", bag, "--ground-truth", gtp, "--quiet", "--out-dir", str(tmp_path), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
