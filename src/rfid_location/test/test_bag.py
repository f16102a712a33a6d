import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rfid_location.bag import BagWriter, read_run
from rfid_location.data import LocationError
from rfid_location.transforms import DynamicEdge, TfTree, quat_from_yaw


def test_pose_interpolation_and_chain():
    tree = TfTree()
    tree.dynamic["base"] = DynamicEdge("map", np.array([0.0, 1.0, 3.0]),
                                       np.array([[0, 0, 0], [1, 0, 0], [1, 2, 0]], float),
                                       quat_from_yaw([0.0, np.pi / 2, np.pi / 2]))
    tree.static["ant"] = ("base", np.array([0.0, 0.5, 1.0]), quat_from_yaw(np.pi / 2)[0])
    p, q, ok = tree.lookup("map", "ant", np.array([0.5, 2.0, 3.5, 10.0]))
    assert ok.tolist() == [True, False, False, False]  # gap of 2 s > max_gap 1 s; beyond the samples
    # at 0.5 s: base at (0.5, 0, 0) with yaw pi/4, antenna 0.5 m to its left, yaw 3 pi/4
    expected = np.array([0.5, 0, 0]) + Rotation.from_euler("z", np.pi / 4).apply([0, 0.5, 1.0])
    np.testing.assert_allclose(p[0], expected, atol=1e-12)
    assert Rotation.from_quat(q[0]).as_euler("xyz")[2] == pytest.approx(3 * np.pi / 4)
    tree.max_gap_s = 5.0
    p, _q, ok = tree.lookup("map", "ant", np.array([2.0]))
    assert ok[0] and p[0][1] == pytest.approx(1.0)


def test_synthetic_bag_antenna_positions(synthetic):
    bag, _gtp, _gt = synthetic
    run = read_run(bag, progress=False)
    assert run.skipped == {}
    r = run.reads
    # the synthetic robot drives along y = -1, 1, ... ; antennas sit 0.22 m to the side, at fixed heights
    assert set(np.round(r.position[:, 2], 6)) <= {0.3, 0.9, 1.5, 2.1}
    off = np.abs(np.abs(r.position[:, 1] - np.round(r.position[:, 1])) - 0.22)
    assert np.median(off) < 1e-9
    amcl = read_run(bag, pose_source="amcl", progress=False).reads
    assert len(amcl) == len(r)
    assert np.median(np.linalg.norm(amcl.position - r.position, axis=1)) < 1e-6


def test_missing_topics_error_lists_the_topics(tmp_path):
    path = str(tmp_path / "no_amcl.bag")
    with BagWriter(path) as w:
        w.write_tf(1.0, [("map", "antenna_1_1", (0, 0, 0), (0, 0, 0, 1))])
        w.write_reads(1.0, [(1.0, "AB" * 12, "reader_1", 1, "antenna_1_1", -60.0, 1.0, 866300)])
    with pytest.raises(LocationError) as e:
        read_run(path, pose_source="amcl", progress=False)
    msg = str(e.value)
    assert "/amcl_pose" in msg and "/rfid/reads (advanrobot_msgs/msg/TagReadArray)" in msg
    assert "--pose-source tf" in msg


def test_a_bag_of_reads_only_is_a_recording_without_poses(tmp_path):
    """A handheld reader's log: the reads are kept without a pose (NaN), and a note says so."""
    path = str(tmp_path / "only_reads.bag")
    with BagWriter(path) as w:
        w.write_reads(1.0, [(1.0, "AB" * 12, "reader_1", 1, "antenna_1_1", -60.0, 1.0, 866300),
                            (1.5, "AB" * 12, "reader_1", 1, "antenna_1_1", -61.0, 2.0, 866300)])
    run = read_run(path, progress=False)
    assert len(run.reads) == 2 and np.isnan(run.reads.position).all() and run.skipped == {}
    assert any("has no poses" in n for n in run.notes)


def test_reads_without_pose_are_counted(tmp_path):
    path = str(tmp_path / "gap.bag")
    with BagWriter(path) as w:
        w.write_static(0.0, [("base_footprint", "antenna_1_1", (0, 0.2, 1), (0, 0, 0, 1))])
        for t in np.arange(0.0, 2.0, 0.1):
            w.write_tf(t, [("map", "base_footprint", (t, 0, 0), (0, 0, 0, 1))])
        w.write_reads(1.0, [(1.0, "AB" * 12, "reader_1", 1, "antenna_1_1", -60.0, 1.0, 866300),
                            (5.0, "AB" * 12, "reader_1", 1, "antenna_1_1", -60.0, 1.0, 866300),
                            (1.0, "AB" * 12, "reader_9", 1, "antenna_9_1", -60.0, 1.0, 866300)])
    run = read_run(path, progress=False)
    assert len(run.reads) == 1
    assert sum(run.skipped.values()) == 2
    assert run.reads.position[0] == pytest.approx([1.0, 0.2, 1.0])


def test_truncated_bag_is_an_error(synthetic, tmp_path):
    bag, _gtp, _gt = synthetic
    cut = str(tmp_path / "cut.bag")
    with open(bag, "rb") as f:
        data = f.read()
    with open(cut, "wb") as f:
        f.write(data[: len(data) // 2])
    with pytest.raises(LocationError, match="corrupt or truncated|could not be decoded"):
        read_run(cut, progress=False)
    with pytest.raises(LocationError, match="does not exist"):
        read_run(str(tmp_path / "nope.bag"), progress=False)


def test_writer_leaves_no_bag_on_error(tmp_path):
    path = str(tmp_path / "x.bag")
    with pytest.raises(RuntimeError), BagWriter(path) as w:
        w.write_tf(0.0, [("map", "base_footprint", (0, 0, 0), (0, 0, 0, 1))])
        raise RuntimeError("boom")
    assert not os.path.exists(path) and not os.path.exists(path + ".part")
