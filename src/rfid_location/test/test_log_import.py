"""import-log: one reader log (CSV or JSON lines) of each preset into a bag, and the bad inputs of issue 19."""
import csv
import json
import os
import re

import numpy as np
import pytest

from rfid_location.bag import read_run
from rfid_location.cli import main
from rfid_location.data import LocationError, load_ground_truth, write_csv
from rfid_location.log_import import LogOptions, import_log, stamps_s

SAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "samples")
T0 = 1766188800.0  # 2025-12-20T00:00:00Z


def sample(name):
    return os.path.join(SAMPLES, name)


def _write(path, header, rows):
    write_csv(str(path), header, rows)
    return str(path)


def _err_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _import(tmp_path, log, *extra):
    bag, gt = str(tmp_path / "o.bag"), str(tmp_path / "gt.csv")
    try:
        rc = main(["import-log", log, "--bag", bag, *extra])
    except SystemExit as e:  # argparse: a usage error
        rc = e.code
    return rc, bag, gt


# --------------------------------------------------------------------------------------------------- presets
def test_llrp_tag_reports_of_a_fixed_reader(tmp_path, capsys):
    """sllurp's tag report dicts: EPC-96, AntennaID, PeakRSSI, LastSeenTimestampUTC [us], ChannelIndex, ImpinjPhase."""
    rc, bag, gt = _import(tmp_path, sample("llrp_tag_reports.jsonl"), "--preset", "llrp", "--items",
                          sample("llrp_items.csv"), "--ground-truth", str(tmp_path / "gt.csv"), "--antenna-poses",
                          sample("llrp_antenna_poses.csv"), "--channel-frequencies", "865700,866300,866900,867500")
    assert rc == 0
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert s["reads"] == 120 and s["time_unit"] == "us" and s["poses"] == "fixed per antenna"
    assert s["columns"]["epc"] == "epc-96" and s["columns"]["phase"] == "impinjphase"
    with open(sample("llrp_tag_reports.jsonl")) as f:
        first = json.loads(f.readline())
    run = read_run(bag, progress=False)
    r = run.reads
    assert r.stamp[0] == pytest.approx(first["LastSeenTimestampUTC"] * 1e-6)
    assert r.epc[0] == first["EPC-96"] and r.rssi[0] == first["PeakRSSI"]
    assert r.phase[0] == pytest.approx(first["ImpinjPhase"] * 2 * np.pi / 4096)
    assert r.frequency[0] == [865700, 866300, 866900, 867500][first["ChannelIndex"] - 1]
    assert r.antennas() == ["antenna_1", "antenna_2"]
    assert r.position[r.antenna == "antenna_2"] == pytest.approx(np.tile([2.0, 0.0, 1.0], ((r.antenna ==
                                                                                           "antenna_2").sum(), 1)))
    assert load_ground_truth(gt).block[0] == "wall:front:1:1"
    out = ["--quiet", "--out-dir", str(tmp_path / "out")]
    assert main(["cluster", bag, "--ground-truth", gt, "--bin-width", "1", *out]) == 0
    capsys.readouterr()
    assert main(["train", bag, "--ground-truth", gt, "--model", str(tmp_path / "m.npz"), *out]) == 2
    err = _err_line(capsys)
    assert "antenna poses that never change" in err and "train needs a moving antenna" in err
    assert not os.path.exists(tmp_path / "m.npz")


def test_older_sllurp_reports_wrap_values_in_lists(tmp_path):
    log = tmp_path / "old.jsonl"
    log.write_text("\n".join(json.dumps({"EPCData": {"EPC": f"30340000000000000000000{k}"}, "AntennaID": [1],
                                         "PeakRSSI": [-6000 - k], "LastSeenTimestampUTC": [int((T0 + k) * 1e6)]})
                             for k in range(3)) + "\n")
    s = import_log(str(log), str(tmp_path / "o.bag"), options=LogOptions(preset="llrp", columns="rssi=PeakRSSI"))
    assert s["reads"] == 3
    r = read_run(str(tmp_path / "o.bag"), progress=False).reads
    assert r.epc.tolist() == [f"30340000000000000000000{k}" for k in range(3)]
    assert r.rssi.tolist() == [-6000.0, -6001.0, -6002.0]  # PeakRSSI is dBm: mapped as it is


def test_impinj_peak_rssi_is_centi_dbm(tmp_path):
    log = _write(tmp_path / "r.csv", ["LastSeenTimestampUTC", "EPC", "AntennaID", "ImpinjPeakRSSI"],
                 [[int((T0 + k) * 1e6), "AB" * 12, 1, -6150] for k in range(3)])
    import_log(log, str(tmp_path / "o.bag"), options=LogOptions(preset="llrp"))
    assert read_run(str(tmp_path / "o.bag"), progress=False).reads.rssi.tolist() == [-61.5] * 3


def test_handheld_sllurp_log_without_poses_clusters_and_train_refuses(tmp_path, capsys):
    rc, bag, gt = _import(tmp_path, sample("sllurp_log_handheld.csv"), "--preset", "llrp", "--items",
                          sample("handheld_items.csv"), "--ground-truth", str(tmp_path / "gt.csv"))
    assert rc == 0
    text = capsys.readouterr().out
    s = json.loads(text.splitlines()[-1])
    assert s["time_unit"] == "s" and s["poses"] == "none" and s["antennas"] == ["192.168.0.20:5084.1"]
    assert "note: no poses: a handheld or fixed-reader recording" in text
    g = load_ground_truth(gt)
    assert np.isnan(g.position).all() and g.block[0] == "group A"  # free-form groups, positions unknown
    out = ["--quiet", "--out-dir", str(tmp_path / "out")]
    assert main(["cluster", bag, "--ground-truth", gt, "--bin-width", "1", *out]) == 0
    text = capsys.readouterr().out
    assert "has no poses" in text and "the phase cannot be used" in text
    with open(tmp_path / "out" / "cluster.json") as f:
        c = json.load(f)
    assert set(c["scores"]) == {"strict"}  # no neighbours known between free-form groups
    assert c["tags"] == 12 and c["scores"]["strict"]["f1"] > 0.5
    # with positions the references could train, but the recording has no poses
    placed = _write(tmp_path / "placed.csv", ["epc", "x", "y", "z", "block", "reference"],
                    [[e, 1.0, 2.0, 0.5, b, int(r)] for e, b, r in zip(g.epc, g.block, g.reference)])
    for cmd in (["train", bag, "--ground-truth", placed, "--model", str(tmp_path / "m.npz")],
                ["evaluate", bag, "--ground-truth", placed]):
        assert main([*cmd, *out]) == 2
        err = _err_line(capsys)
        assert "has no antenna poses" in err and f"{cmd[0]} needs a moving antenna" in err


def test_table_6_2_log_with_robot_poses_and_transforms(tmp_path, capsys):
    rc, bag, gt = _import(tmp_path, sample("thesis_log.csv"), "--preset", "thesis", "--items",
                          sample("thesis_items.csv"), "--ground-truth", str(tmp_path / "gt.csv"), "--transforms",
                          sample("thesis_transforms.csv"))
    assert rc == 0
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert s["poses"] == "3D robot pose" and s["time_unit"] == "us" and s["reads"] == 200
    with open(sample("thesis_log.csv"), newline="") as f:
        first = next(csv.DictReader(f))
    r = read_run(bag, progress=False).reads
    assert r.stamp[0] == pytest.approx(int(first["timestamp"]) * 1e-6)
    assert r.epc[0] == f"{int(first['epc']):024X}" and r.antenna[0] == first["antenna"]
    assert r.phase[0] == pytest.approx(np.deg2rad(float(first["phase"])))
    assert r.frequency[0] == int(first["frequency"])
    assert r.position[0] == pytest.approx([float(first["x"]) + 0.15, 4.81 + 0.17, 0.03])
    out = ["--quiet", "--out-dir", str(tmp_path / "out")]
    model = str(tmp_path / "m.npz")
    assert main(["train", bag, "--ground-truth", gt, "--model", model, *out]) == 0
    assert main(["cluster", bag, "--ground-truth", gt, "--bin-width", "1", *out]) == 0
    capsys.readouterr()
    fixed = str(tmp_path / "fixed.bag")
    assert main(["import-log", sample("llrp_tag_reports.jsonl"), "--preset", "llrp", "--bag", fixed,
                 "--antenna-poses", sample("llrp_antenna_poses.csv")]) == 0
    capsys.readouterr()
    assert main(["locate", fixed, "--ground-truth", gt, "--model", model, *out]) == 2
    assert "antenna poses that never change" in _err_line(capsys)


def test_generic_log_with_iso_stamps_and_2d_antenna_poses(tmp_path, capsys):
    rc, bag, _gt = _import(tmp_path, sample("generic_2d_poses.csv"))
    assert rc == 0
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert s["time_unit"] == "iso" and s["poses"] == "2D antenna pose" and s["columns"]["timestamp"] == "time"
    r = read_run(bag, progress=False).reads
    assert r.stamp[0] == pytest.approx(T0) and r.stamp[1] == pytest.approx(T0 + 0.2)
    assert r.frequency[0] == 866900  # MHz in the log
    assert r.position[1] == pytest.approx([0.02, 0.5, 0.0])
    assert r.quat[0] == pytest.approx([0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)], abs=1e-4)


def test_columns_are_mapped_by_option(tmp_path):
    log = _write(tmp_path / "r.csv", ["When", "Tag", "Port", "Strength", "Deg"],
                 [[(T0 + k) * 1e3, "AB" * 12, 2, -60 - k, 90] for k in range(4)])
    s = import_log(log, str(tmp_path / "o.bag"), options=LogOptions(
        columns="timestamp=When,epc=Tag,antenna=Port,rssi=Strength,phase=Deg", phase_unit="deg", reader="r1"))
    assert s["time_unit"] == "ms" and s["antennas"] == ["r1.2"]
    r = read_run(str(tmp_path / "o.bag"), progress=False).reads
    assert r.rssi.tolist() == [-60, -61, -62, -63] and r.stamp[1] == pytest.approx(T0 + 1)
    assert np.isnan(r.phase).all()  # 90 degrees on every read: constant, switched off by the loading path


def test_tags_missing_from_the_items_are_counted(tmp_path, capsys):
    items = _write(tmp_path / "items.csv", ["id", "x", "y", "z", "block"],
                   [["3034F8000000000000000000", "", "", "", "group A"], ["FFFF", "", "", "", "group B"]])
    rc, _bag, _gt = _import(tmp_path, sample("sllurp_log_handheld.csv"), "--preset", "llrp", "--items", items,
                            "--ground-truth", str(tmp_path / "gt.csv"))
    assert rc == 0
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert s["tags_not_in_items"] == 11 and s["items_not_read"] == 1
    assert any("11 of the log's 12 tags are not in the items file" in n for n in s["notes"])


def test_constant_phase_is_not_learned(tmp_path):
    """A reader that reports phase 0: the model learns no phase term from it (0 pairs), and says why."""
    rows = [[1510944342382526 + k * 50000, 1005144591 + k % 2, "reader-02.1", -60 - k % 9, 0, 866300,
             f"{0.004 * k:.3f}", 0, 0, 0, 0, 0, 1] for k in range(200)]
    log = _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi", "phase", "frequency", "x", "y", "z",
                                      "qx", "qy", "qz", "qw"], rows)
    items = _write(tmp_path / "i.csv", ["id", "x", "y", "z", "block", "reference"],
                   [[1005144591, 0.2, 0.6, 0.0, "R1:front:1:1", 1], [1005144592, 0.5, 0.6, 0.0, "R1:front:1:2", 1]])
    gt = str(tmp_path / "gt.csv")
    s = import_log(log, str(tmp_path / "o.bag"), items, gt, LogOptions(preset="thesis"))
    assert s["constant_columns"] == ["phase", "frequency"]
    run = read_run(str(tmp_path / "o.bag"), progress=False)
    assert np.isnan(run.reads.phase).all() and any("phase: the same value" in n for n in run.notes)
    from rfid_location import bayes

    g = load_ground_truth(gt)
    model = bayes.train(run.reads, dict(zip(g.epc, g.position)), tf=run.tf)
    assert model.phase_fit.pairs == 0 and model.phase_fit.kappa == 0


# --------------------------------------------------------------------------------------------------- stamps
@pytest.mark.parametrize("values,unit,expect", [
    (["1766188800", "1766188801.5"], "s", T0),
    (["1766188800000", "1766188801500"], "ms", T0),
    (["1766188800000000", "1766188801500000"], "us", T0),
    (["1766188800000000000", "1766188801500000000"], "ns", T0),
    (["2025-12-20T00:00:00Z", "2025-12-20T00:00:01.5Z"], "iso", T0),
    (["2025-12-20T01:00:00+01:00", "2025-12-20 00:00:01.5"], "iso", T0),
])
def test_the_time_unit_is_detected(values, unit, expect):
    rows = [(n, {"t": v}) for n, v in enumerate(values, start=2)]
    t, found = stamps_s("log.csv", rows, "t", "auto")
    assert found == unit and t[0] == pytest.approx(expect) and t[1] == pytest.approx(expect + 1.5)


@pytest.mark.parametrize("values,unit,message", [
    (["0.0", "12.5"], "auto", "log.csv:2: column 't': cannot tell the unit of '0.0'.*give --time-unit"),
    (["1766188800", "1766188801000"], "auto", "mixed units \\(line 2 seconds, line 3 milliseconds\\)"),
    (["1766188800", "2025-12-20T00:00:01Z"], "auto", "mixed units"),
    (["1766188800000", "1766188801000"], "us", "log.csv:2: column 't'.*looks like milliseconds, not microseconds"),
    (["soon", "1766188801"], "auto", "log.csv:2: column 't': 'soon' is neither a finite number nor an ISO 8601"),
    (["nan", "1766188801"], "auto", "'nan' is neither a finite number"),
    (["2025-13-40T00:00:00", "1766188801"], "auto", "is neither"),
    (["-1766188800", "1766188801"], "s", "outside the ROS time range"),
])
def test_bad_or_ambiguous_stamps_are_refused(values, unit, message):
    rows = [(n, {"t": v}) for n, v in enumerate(values, start=2)]
    with pytest.raises(LocationError, match=message):
        stamps_s("log.csv", rows, "t", unit)


def test_a_stated_unit_takes_relative_stamps(tmp_path):
    log = _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi"], [[k * 0.5, "AB" * 12, 1, -60]
                                                                              for k in range(3)])
    with pytest.raises(LocationError, match="cannot tell the unit"):
        import_log(log, str(tmp_path / "o.bag"))
    assert import_log(log, str(tmp_path / "o.bag"), options=LogOptions(time_unit="s"))["reads"] == 3


# --------------------------------------------------------------------------------------------------- bad inputs
def _good_rows(n=6):
    return [[f"{T0 + k:.3f}", "AB" * 12, 1, -60 - k] for k in range(n)]


BAD = {
    "short row": (["timestamp", "epc", "antenna", "rssi"], _good_rows()[:3] + [["1766188810", "AB" * 12]],
                  "r.csv:5: 2 fields where the header has 4"),
    "bad timestamp": (["timestamp", "epc", "antenna", "rssi"], _good_rows()[:2] + [["yesterday", "AB" * 12, 1, -60]],
                      "r.csv:4: column 'timestamp': 'yesterday' is neither"),
    "unknown columns": (["when", "tag", "port", "level"], _good_rows(),
                        "r.csv:1: no column for timestamp, epc, rssi .*the log has when, tag, port, level"),
    "mixed units": (["timestamp", "epc", "antenna", "rssi"],
                    [*_good_rows(2), [f"{(T0 + 3) * 1000.0:.0f}", "AB" * 12, 1, -60]],
                    "mixed units \\(line 2 seconds, line 4 milliseconds\\)"),
    "empty epc": (["timestamp", "epc", "antenna", "rssi"], [*_good_rows(2), [f"{T0 + 3}", "", 1, -60]],
                  "r.csv:4: column 'epc' is empty"),
    "bad rssi": (["timestamp", "epc", "antenna", "rssi"], [*_good_rows(2), [f"{T0 + 3}", "AB" * 12, 1, "loud"]],
                 "r.csv:4: column 'rssi': 'loud' is not a number"),
    "pose without yaw": (["timestamp", "epc", "antenna", "rssi", "x", "y"], [[*r, 0, 0] for r in _good_rows()],
                         "pose columns x, y: a pose needs x, y and yaw"),
    "frequency in no unit": (["timestamp", "epc", "antenna", "rssi", "frequency"],
                             [[*r, 5] for r in _good_rows()], "column 'frequency': 5 is not a UHF carrier"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_logs_give_one_line_and_exit_2(tmp_path, capsys, case):
    header, rows, message = BAD[case]
    rc, bag, _gt = _import(tmp_path, _write(tmp_path / "r.csv", header, rows))
    assert rc == 2
    err = _err_line(capsys)
    assert re.search(message, err), err
    assert err.startswith("rfid-location import-log: ") and not os.path.exists(bag)


@pytest.mark.parametrize("content,message", [
    (b"", "the log is empty"),
    (b"  \n\n", "the log is empty"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "a NUL byte: this is binary data"),
    (b"\xff\xd8\xff\xe0garbage,1,2\n1,2,3\n", "is not UTF-8 text"),
    ("timestamp,epc\n".encode("utf-16"), "r.log:1: UTF-16 text; save the log as UTF-8"),
    (b"timestamp,epc,antenna,rssi\n", "has a header but no rows"),
    (b'{"EPC-96": "AB", "AntennaID": 1\n', "r.log:1: not a JSON object"),
    (b'{"EPC-96": "AB"}\n[1, 2]\n', "r.log:2: a JSON list, not an object"),
])
def test_empty_binary_and_broken_files(tmp_path, capsys, content, message):
    log = tmp_path / "r.log"
    log.write_bytes(content)
    rc, bag, _gt = _import(tmp_path, str(log), "--preset", "llrp")
    assert rc == 2 and message in _err_line(capsys) and not os.path.exists(bag)


def test_nan_rssi_is_skipped_and_counted(tmp_path, capsys):
    rows = _good_rows()
    rows[2][3] = "NaN"
    rc, bag, _gt = _import(tmp_path, _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi"], rows))
    assert rc == 0
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert s["reads"] == 5 and s["skipped_nan_reads"] == 1
    assert len(read_run(bag, progress=False).reads) == 5
    rows = [r[:3] + ["nan"] for r in rows]
    rc, bag, _gt = _import(tmp_path, _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi"], rows))
    assert rc == 2 and "every read has a NaN or infinite rssi" in _err_line(capsys)


@pytest.mark.parametrize("argv,message", [
    (["--column", "colour=red"], "role 'colour' unknown; roles are timestamp, epc"),
    (["--column", "epc"], "--column 'epc': expected ROLE=NAME"),
    (["--column", "epc=Tag"], "--column epc=Tag: no column 'Tag'; the log has timestamp, epc, antenna, rssi"),
    (["--items", "nowhere.csv", "--ground-truth", "gt.csv"], "--items 'nowhere.csv' does not exist"),
    (["--ground-truth", "gt.csv"], "--items and --ground-truth go together"),
    (["--time-unit", "fortnights"], "invalid choice"),
    (["--antenna-poses", "PLACEHOLDER", "--transforms", "PLACEHOLDER"], "exclude each other"),
    (["--channel-frequencies", "a,b"], "--channel-frequencies 'a,b': expected kHz"),
])
def test_bad_options_give_one_line_and_exit_2(tmp_path, capsys, argv, message):
    log = _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi"], _good_rows())
    argv = [sample("llrp_antenna_poses.csv") if a == "PLACEHOLDER" else a for a in argv]
    rc, _bag, _gt = _import(tmp_path, log, *argv)
    assert rc == 2 and message in _err_line(capsys)


def test_an_antenna_without_a_fixed_pose_is_refused(tmp_path, capsys):
    rows = [r[:2] + [3] + r[3:] for r in _good_rows()]
    log = _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi"], rows)
    rc, _bag, _gt = _import(tmp_path, log, "--antenna-poses", sample("llrp_antenna_poses.csv"))
    assert rc == 2 and "no pose for the antenna antenna_3 of the log" in _err_line(capsys)


def test_reads_seconds_apart_keep_the_pose_given_on_their_row(tmp_path):
    """Each row's antenna pose is sampled at the read itself: a long gap to the next read does not drop it."""
    log = _write(tmp_path / "r.csv", ["timestamp", "epc", "antenna", "rssi", "x", "y", "yaw"],
                 [[T0 + 3 * k, "AB" * 12, 1, -60, 0.5 * k, 1.0, 0] for k in range(4)])
    import_log(log, str(tmp_path / "o.bag"))
    run = read_run(str(tmp_path / "o.bag"), progress=False)
    assert run.skipped == {} and run.reads.position[:, 0].tolist() == [0.0, 0.5, 1.0, 1.5]
