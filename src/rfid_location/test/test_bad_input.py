"""The bad inputs of issue 18, one by one: each gives one line on stderr and exit 2, or is counted and said."""
import csv
import json
import os

import numpy as np
import pytest

from rfid_location import msgdefs
from rfid_location.bag import READS_TOPIC, BagWriter, read_run
from rfid_location.cli import main
from rfid_location.csv_import import import_csv
from rfid_location.data import LocationError, write_csv

T0 = 1510944342382526  # epoch microseconds


def _write(path, header, rows):
    write_csv(str(path), header, rows)
    return str(path)


def _thesis(tmp_path, scale=1.0, robot_frame="base-link"):
    """The four import-csv files; `scale` multiplies the stamps (1e-6: seconds where microseconds belong)."""
    poses = _write(tmp_path / "poses.csv", ["timestamp", "x", "y", "z", "qx", "qy", "qz", "qw"],
                   [[(T0 + k * 100000) * scale, 0.01 * k, 0, 0, 0, 0, 0, 1] for k in range(40)])
    reads = _write(tmp_path / "reads.csv", ["timestamp", "epc", "antenna", "rssi", "phase", "frequency"],
                   [[(T0 + 300000 + k * 90000) * scale, 1005144591 + k % 3, "reader-02.2", -60 - k % 5, 10 * k,
                     867341] for k in range(30)])
    trs = _write(tmp_path / "tf.csv", ["parent", "child", "x", "y", "z", "qx", "qy", "qz", "qw"],
                 [[robot_frame, "reader-02.2", 0.1, 0.2, 0.5, 0, 0, 0, 1]])
    items = _write(tmp_path / "items.csv", ["id", "x", "y", "z", "block", "reference"],
                   [[1005144591 + k, 0.2 * k, 0.6, 0.5, f"R1:front:1:{k + 1}", int(k == 0)] for k in range(3)])
    return reads, poses, trs, items


def _err_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_seconds_where_microseconds_are_expected_are_refused_or_converted(tmp_path, capsys):
    reads, poses, trs, items = _thesis(tmp_path, scale=1e-6)
    bag, gt = str(tmp_path / "o.bag"), str(tmp_path / "gt.csv")
    args = ["import-csv", "--reads", reads, "--poses", poses, "--transforms", trs, "--items", items, "--bag", bag,
            "--ground-truth", gt]
    assert main(args) == 2
    err = _err_line(capsys)
    assert "poses.csv:2: column 'timestamp'" in err and "looks like epoch seconds" in err and "--time-unit s" in err
    assert not os.path.exists(bag)
    assert main([*args, "--time-unit", "s"]) == 0
    assert read_run(bag, progress=False).reads.stamp[0] == pytest.approx(T0 * 1e-6 + 0.3, abs=1e-6)


def test_relative_stamps_in_seconds_are_refused_by_the_pose_rate(tmp_path):
    reads, poses, trs, items = _thesis(tmp_path, scale=1e-6)
    with open(poses, newline="") as f:
        rows = list(csv.reader(f))
    _write(tmp_path / "rel.csv", rows[0], [[round(float(r[0]) - T0 * 1e-6, 3), *r[1:]] for r in rows[1:]])
    with pytest.raises(LocationError, match="far too close for robot poses"):
        import_csv(reads, str(tmp_path / "rel.csv"), trs, items, str(tmp_path / "o.bag"), str(tmp_path / "g.csv"))


def test_short_row_in_the_ground_truth(synthetic, tmp_path, capsys):
    bag, gtp, _ = synthetic
    with open(gtp) as f:
        lines = f.read().splitlines()
    lines[3] = ",".join(lines[3].split(",")[:2])
    (tmp_path / "gt.csv").write_text("\n".join(lines) + "\n")
    assert main(["cluster", bag, "--ground-truth", str(tmp_path / "gt.csv"), "--quiet"]) == 2
    assert "gt.csv:4: 2 fields where the header has 6" in _err_line(capsys)


def test_all_reads_skipped_for_lack_of_a_pose_is_an_error(tmp_path, capsys):
    """The imported bag's antenna hangs off 'base-link': /amcl_pose gives base_footprint, so nothing is posed."""
    reads, poses, trs, items = _thesis(tmp_path)
    bag, gt = str(tmp_path / "o.bag"), str(tmp_path / "gt.csv")
    import_csv(reads, poses, trs, items, bag, gt)
    assert main(["train", bag, "--pose-source", "amcl", "--ground-truth", gt, "--model", str(tmp_path / "m.npz"),
                 "--quiet", "--out-dir", str(tmp_path)]) == 2
    err = _err_line(capsys)
    assert "all 30 reads were skipped" in err and "no transform chain map -> reader-02.2" in err
    assert "--pose-source tf" in err and not os.path.exists(tmp_path / "m.npz")


def _nan_bag(path, monkeypatch):
    """A small synthetic run with the RSSI of its 6th read NaN; (bag, ground truth)."""
    from rfid_location import synthetic

    written = []
    original = BagWriter.write_reads

    def write_reads(self, stamp_s, reads):
        reads = [list(r) for r in reads]
        for r in reads:
            written.append(r)
            if len(written) == 6:
                r[5] = float("nan")
        original(self, stamp_s, reads)

    monkeypatch.setattr(BagWriter, "write_reads", write_reads)
    synthetic.write_synthetic_bag(str(path), str(path) + ".gt.csv", synthetic.SyntheticConfig(
        racks=1, columns=2, shelf_heights=(0.3, 0.9), items_per_block=3, misplaced=0), seed=3)
    monkeypatch.undo()
    return str(path), str(path) + ".gt.csv"


def test_one_nan_rssi_is_skipped_and_counted(tmp_path, capsys, monkeypatch):
    nan_bag, gtp = _nan_bag(tmp_path / "nan.bag", monkeypatch)
    run = read_run(nan_bag, progress=False)
    assert run.skipped["RSSI or phase is NaN or infinite"] == 1
    assert np.isfinite(run.reads.rssi).all()
    model = str(tmp_path / "m.npz")
    out = ["--quiet", "--out-dir", str(tmp_path / "out")]
    assert main(["train", nan_bag, "--ground-truth", gtp, "--model", model, *out]) == 0
    capsys.readouterr()
    assert main(["locate", nan_bag, "--ground-truth", gtp, "--model", model, "--likelihood", "uniform", *out]) == 0
    text = capsys.readouterr()
    assert "skipped 1 reads without a pose: {'RSSI or phase is NaN or infinite': 1}" in text.out
    assert text.err == ""
    with open(tmp_path / "out" / "estimates.json") as f:
        assert json.load(f)["tags"] >= 1


def test_bag_epcs_missing_from_the_ground_truth_are_counted(synthetic, tmp_path, capsys):
    bag, gtp, _ = synthetic
    with open(gtp) as f:
        lines = f.read().splitlines()
    (tmp_path / "gt.csv").write_text("\n".join(lines[:-3]) + "\n")  # 3 tags fewer
    assert main(["cluster", bag, "--ground-truth", str(tmp_path / "gt.csv"), "--quiet", "--out-dir",
                 str(tmp_path / "out")]) == 0
    n_tags = len(np.unique(read_run(bag, progress=False).reads.epc))
    assert f"3 of the bag's {n_tags} tags are not in the ground truth" in capsys.readouterr().out
    (tmp_path / "other.csv").write_text("epc,x,y,z,block,reference\nAAAA,1,1,1,R1:front:1:1,1\n"
                                        "BBBB,1,2,1,R1:front:1:2,0\n")
    assert main(["cluster", bag, "--ground-truth", str(tmp_path / "other.csv"), "--quiet"]) == 2
    assert f"0 of the bag's {n_tags} tags are in the ground truth" in _err_line(capsys)


def test_options_are_checked_before_the_bag_is_read(tmp_path, capsys):
    """The bag does not even exist: a bad option is what is reported."""
    assert main(["cluster", str(tmp_path / "none.bag"), "--ground-truth", "gt.csv", "--bin-width", "-1"]) == 2
    assert "--bin-width -1.0: must be > 0" in _err_line(capsys)
    assert main(["sweep", str(tmp_path / "none.bag"), "--ground-truth", "gt.csv", "--methods", "fast"]) == 2
    assert "fast not among" in _err_line(capsys)


def test_a_bag_without_a_stored_definition_and_another_md5_is_refused():
    class Conn:
        topic, msgtype, msgdef, digest = READS_TOPIC, msgdefs.TAG_READ_ARRAY, "", "0" * 32

    with pytest.raises(msgdefs.DefinitionError, match="stores no definition of advanrobot_msgs/TagReadArray"):
        msgdefs.bag_typestore([Conn()])
