
import numpy as np
import pytest

from rfid_location.bag import read_run
from rfid_location.csv_import import import_csv
from rfid_location.data import LocationError, load_ground_truth, write_csv


def _write(path, header, rows):
    write_csv(str(path), header, rows)
    return str(path)


def test_import_thesis_layout(tmp_path):
    t0 = 1510944342382526  # epoch microseconds (Table 6.2)
    poses = _write(tmp_path / "poses.csv", ["timestamp", "x", "y", "z", "qx", "qy", "qz", "qw"],
                   [[t0 + k * 100000, -2.73 + 0.01 * k, 4.81, 0, 0, 0, 0, 1] for k in range(30)])
    reads = _write(tmp_path / "reads.csv", ["timestamp", "epc", "antenna", "rssi", "phase", "frequency"],
                   [[t0 + 1000000, "1005144591", "reader-02.2", -78, 149, 867341],
                    [t0 + 1500000, "1005144591", "reader-02.2", -70, 90, 867341000]])
    trs = _write(tmp_path / "tf.csv", ["parent", "child", "x", "y", "z", "qx", "qy", "qz", "qw"],
                 [["base-link", "reader-02.2", 0.15, 0.17, 0.03, 0.7071068, 0, 0, 0.7071068]])
    items = _write(tmp_path / "items.csv", ["id", "x", "y", "z", "block"],
                   [["1005144591", 6.40, -0.60, 0.64, "R1:front:1:1"]])
    bag, gtp = str(tmp_path / "d.bag"), str(tmp_path / "gt.csv")
    s = import_csv(reads, poses, trs, items, bag, gtp)
    assert s["reads"] == 2
    run = read_run(bag, progress=False)
    r = run.reads
    assert len(r) == 2 and r.epc[0] == f"{1005144591:024X}"
    assert r.stamp[0] == pytest.approx(t0 * 1e-6 + 1.0)
    assert r.position[0] == pytest.approx([-2.73 + 0.1 + 0.15, 4.81 + 0.17, 0.03])
    assert r.phase[0] == pytest.approx(np.deg2rad(149))
    assert r.frequency.tolist() == [867341, 867341]  # kHz, also when given in Hz
    gt = load_ground_truth(gtp)
    assert gt.epc[0] == r.epc[0] and gt.block[0] == "R1:front:1:1"


def test_import_names_missing_columns(tmp_path):
    bad = _write(tmp_path / "p.csv", ["timestamp", "x"], [[1, 2]])
    with pytest.raises(LocationError, match="lacks the columns"):
        import_csv(bad, bad, bad, bad, str(tmp_path / "o.bag"), str(tmp_path / "o.csv"))
