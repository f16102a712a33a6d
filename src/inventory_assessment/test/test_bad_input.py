"""The bad inputs of issue 18 for inventory-assessment: one line on stderr and exit 2, or a counted note."""
import pytest

from inventory_assessment import inputs as rd
from inventory_assessment.cli import main
from inventory_assessment.issues import KEPT, InputError, IssueLog


def _one_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_microsecond_stamps_where_seconds_are_expected_are_refused(tmp_path, dataset, capsys):
    j = dataset["jeans"]
    p = tmp_path / "robot.csv"
    p.write_text(f"epc,timestamp\n{j[0]},1510944342382526\n{j[1]},1510944342482526\n")
    with pytest.raises(InputError) as exc:
        rd.read_epc_csv(str(p), rd.ROBOT, IssueLog(), zone="A")
    assert (exc.value.issue.line, exc.value.issue.column) == (2, "timestamp")
    assert "looks like epoch microseconds" in exc.value.issue.message
    assert main(["assess", "--robot-csv", f"A={p}", "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    assert "robot.csv:2 column 'timestamp'" in _one_line(capsys)
    p.write_text(f"epc,timestamp\n{j[0]},1510944342382\n")
    with pytest.raises(InputError, match="looks like epoch milliseconds"):
        rd.read_epc_csv(str(p), rd.ROBOT, IssueLog(), zone="A")


def test_nan_stamp_keeps_the_epc_without_a_stamp(tmp_path, dataset):
    j = dataset["jeans"]
    p = tmp_path / "robot.csv"
    p.write_text(f"epc,timestamp\n{j[0]},nan\n{j[1]},12\n")
    log = IssueLog()
    (r,) = rd.read_epc_csv(str(p), rd.ROBOT, log, zone="A")
    assert r.first_seen == {j[0]: None, j[1]: 12.0}
    (issue,) = log.issues
    assert (issue.line, issue.column, issue.action) == (2, "timestamp", KEPT) and "finite" in issue.message


def test_a_file_that_is_not_utf8_names_the_line(tmp_path, dataset, capsys):
    p = tmp_path / "hand.csv"
    p.write_bytes(("epc\n" + dataset["jeans"][0] + "\n").encode() + "Caf\u00e9\n".encode("latin-1"))
    assert main(["assess", "--robot-csv", f"A={p}", "--out", str(tmp_path / "o"), "--no-plots"]) == 2
    assert "hand.csv:3: byte 0xe9 is not UTF-8 text" in _one_line(capsys)


def test_short_rows_in_the_ground_truth_do_not_crash(tmp_path, dataset, capsys):
    j = dataset["jeans"]
    gt = tmp_path / "gt.csv"
    gt.write_text(f"epc,zone,x,y,z\n{j[0]},A,1,2,3\n{j[1]}\n{j[2]},A\n")
    rc = main(["assess", "--robot-csv", f"A={dataset['files']['robot_A.csv']}", "--ground-truth", str(gt),
               "--out", str(tmp_path / "o"), "--no-plots"])
    assert rc == 0
    assert "Traceback" not in capsys.readouterr().err


def test_missing_inputs_are_refused_before_anything_is_read(tmp_path, dataset, capsys):
    """The zones file is missing: said before the (also missing) bag would be opened."""
    assert main(["assess", "--robot-csv", f"A={dataset['files']['robot_A.csv']}", "--zones",
                 str(tmp_path / "missing_zones.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "--zones" in _one_line(capsys)
    assert main(["assess", "--robot-bag", str(tmp_path / "no" / "such.bag"), "--out", str(tmp_path / "o")]) == 2
    assert "such.bag: no such file" in _one_line(capsys)
    assert main(["assess", "--out", str(tmp_path / "o")]) == 2
    assert "no robot or handheld rounds to assess" in _one_line(capsys)
