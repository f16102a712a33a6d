"""The assessment end to end on a small data set with hand-computed answers; reports and the command."""
import csv
import json
import subprocess
import sys

import pytest

from inventory_assessment.assessment import ground_truth_accuracy, task_ground_truth_accuracy
from inventory_assessment.cli import main
from inventory_assessment.report import merit_table


def _assess(dataset, *extra, plots=False):
    f = dataset["files"]
    extra = (*extra, *(() if plots else ("--no-plots",)))
    out = dataset["tmp"] / "out"
    rc = main(["assess", "--robot-csv", f"A={f['robot_A.csv']}", "--robot-csv", f"B={f['robot_B.csv']}",
               "--handheld", f"A={f['hand_A.csv']}", "--zones", f["zones.csv"], "--perpetual", f["perpetual.csv"],
               "--layout", f["layout.csv"], "--rounds", f["rounds.csv"], "--out", str(out), *extra])
    with open(out / "assessment.json") as fh:
        return rc, out, json.load(fh)


def test_assessment_numbers(dataset, capsys):
    rc, out, a = _assess(dataset, "--verification", dataset["files"]["verification.csv"])
    assert rc == 0
    za = a["zones"]["A"]
    assert za["sizes"] == {"raw": 7, "filtered": 6, "verified": 6}
    assert za["baseline_in_use"] == "verified"
    assert za["alleged_misses"] == {dataset["gtin"][("8412345", "012345")]: 1}
    assert za["out_of_zone"] == 1 and za["verified_misses"] == []
    assert (za["aisles_length_m"], za["intricacy"], za["items_density"], za["lineal_density"]) == (10.0, 0.5, 0.3, 0.6)
    robot, hand = za["rounds"]
    assert robot["accuracy"] == {"raw": 1.0, "filtered": 1.0, "verified": 1.0}
    assert hand["accuracy"]["raw"] == pytest.approx(4 / 7) and hand["accuracy"]["verified"] == pytest.approx(4 / 6)
    assert robot["speed_m_s"] == pytest.approx(0.2) and robot["effective_speed_m_s"] == pytest.approx(0.1)
    assert robot["effective_read_speed"] == pytest.approx(0.06)
    assert hand["effective_speed_m_s"] == pytest.approx(10 / 200 * (2 ** (2 / 3) - 1))
    assert hand["effective_read_speed"] == pytest.approx(0.02)
    assert robot["curve_acc"][-1] == pytest.approx(1.0) and robot["curve_t_s"][0] == 0.0
    assert za["baseline_growth"] == [6, 6]
    printed = capsys.readouterr().out
    assert "Robot" in printed and "Handheld" in printed and "v_eff [m/s]" in printed


def test_html_report_contains_the_tables_and_plots(dataset):
    _, out, _ = _assess(dataset, plots=True)
    page = (out / "report.html").read_text()
    for needle in ("Table 5.1", "laid out like Table 5.6", "v_eff [m/s]", "rs_eff [items/s]", "Alleged misses",
                   "like Fig 5.9", "data:image/png;base64,", "What was left out"):
        assert needle in page, needle
    assert (out / "fig5_9.png").stat().st_size > 1000 and (out / "time_A.png").exists()
    with open(out / "alleged_misses.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["zone"], r["found"]) for r in rows] == [("A", "")]
    with open(out / "table_5_6.csv") as fh:
        t = [r for r in csv.DictReader(fh) if r["zone"] == "A"]
    # the label says [%]: the value is percent (issue 18: it was the fraction 1.0)
    assert t[0]["measure"] == "Acc filtered [%]" and float(t[0]["robot"]) == 100.0


def test_filled_alleged_misses_list_is_the_verification_input(dataset):
    _, out, _ = _assess(dataset)
    with open(out / "alleged_misses.csv") as fh:
        rows = list(csv.DictReader(fh))
    rows[0].update(found="yes", readable="yes", epc=dataset["jeans"][4])
    ver = dataset["tmp"] / "filled.csv"
    with open(ver, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    _, _, a = _assess(dataset, "--verification", str(ver))
    za = a["zones"]["A"]
    assert za["sizes"]["verified"] == 7 and za["verified_misses"] == [dataset["jeans"][4]]
    assert za["rounds"][0]["accuracy"]["verified"] == pytest.approx(6 / 7)


def test_report_states_what_was_left_out(dataset):
    bad = dataset["tmp"] / "bad_hand.csv"
    bad.write_text("tag number\n123\n")
    per = dataset["tmp"] / "bad_perpetual.csv"
    with open(dataset["files"]["perpetual.csv"]) as fh:
        per.write_text(fh.read() + "99999999999,many\n")
    _, out, a = _assess(dataset, "--handheld", f"A={bad}", "--perpetual", str(per))
    msgs = [i["message"] for i in a["issues"]]
    assert any("no EPC column" in m for m in msgs) and any("'many'" in m for m in msgs)
    page = (out / "report.html").read_text()
    assert str(bad) in page and "not a whole number" in page
    assert (out / "issues.txt").read_text().count("\n") == len(a["issues"])


def test_strict_mode_fails_on_issues(dataset):
    dup = dataset["tmp"] / "dup.csv"
    with open(dataset["files"]["hand_A.csv"]) as fh:
        dup.write_text(fh.read() + dataset["jeans"][0] + "\n")
    rc, _, _ = _assess(dataset, "--handheld", f"A={dup}", "--strict")
    assert rc == 1


def test_compare_report_decode_subcommands(dataset, capsys):
    _, out, a = _assess(dataset)
    capsys.readouterr()
    assert main(["compare", str(out / "assessment.json"), "--zone", "A", "--table-mode", "mean"]) == 0
    text = capsys.readouterr().out
    assert "zone A (mean round per device" in text and "ΔT [s]" in text and "zone B" not in text
    assert main(["report", str(out / "assessment.json"), "--out", str(out / "again"), "--no-plots"]) == 0
    assert (out / "again" / "report.html").exists()
    capsys.readouterr()
    assert main(["decode", "3074257BF7194E4000001A85", "E2801160600002054CC2096F", "--json"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert lines[0]["sku"] == "80614141123458" and lines[1]["kind"] == "not-gs1"
    assert main(["compare", str(out / "missing.json")]) == 2  # bad input: one line on stderr, exit 2


def test_merit_table_best_round_is_the_most_accurate(dataset):
    from inventory_assessment.report import assessment_from_dict

    _, out, d = _assess(dataset)
    a = assessment_from_dict(d)
    t = merit_table(a.zones["A"], "best")
    assert t["acc"] == {"robot": 1.0, "handheld": pytest.approx(4 / 6)}
    assert t["aisles_length_m"]["robot"] == 10.0


def test_ground_truth_accuracy_api(dataset, tmp_path):
    j = dataset["jeans"]
    gt = tmp_path / "gt.csv"
    gt.write_text("epc,zone,x,y,z\n" + "".join(f"{e},A,0,0,0\n" for e in j) + f"{dataset['dresses'][0]},B,1,1,1\n")
    g = ground_truth_accuracy([*j[:4], dataset["dresses"][0]], str(gt), zone="A")
    assert (g.accuracy, g.identified, g.ground_truth, g.missed, g.out_of_scope) == (0.8, 4, 5, [j[4]], 1)
    assert ground_truth_accuracy(j[:1], j[:2]).accuracy == 0.5  # a plain list of EPCs
    assert ground_truth_accuracy([], []).accuracy is None


def test_task_accuracy_command(dataset, tmp_path, capsys):
    import sqlite3

    j = dataset["jeans"]
    db = tmp_path / "t.db"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE inventories (task_id INTEGER, epc TEXT, first_seen REAL, zone TEXT)")
    con.executemany("INSERT INTO inventories VALUES (7, ?, 1.0, 'A')", [(e,) for e in j[:3]])
    con.commit()
    con.close()
    gt = tmp_path / "gt.csv"
    gt.write_text("epc,zone\n" + "".join(f"{e},A\n" for e in j))
    res = task_ground_truth_accuracy(str(db), 7, str(gt))
    assert res["A"].accuracy == pytest.approx(0.6)
    assert main(["accuracy", "--robot-db", str(db), "--task", "7", "--ground-truth", str(gt)]) == 0
    assert "accuracy 60.00 %" in capsys.readouterr().out


def test_no_rospy_import_and_module_entry_point():
    code = ("import sys, runpy, inventory_assessment.cli, inventory_assessment.report,"
            "inventory_assessment.inputs as i;"
            "i.tag_read_typestore(); assert 'rospy' not in sys.modules, 'rospy imported';"
            "sys.argv = ['inventory-assessment', 'decode', '3074257BF7194E4000001A85'];"
            "runpy.run_module('inventory_assessment', run_name='__main__')")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "80614141123458" in res.stdout


@pytest.mark.parametrize("sub", ["assess", "report", "compare", "decode", "accuracy"])
def test_every_subcommand_has_help(sub, capsys):
    with pytest.raises(SystemExit) as exc:
        main([sub, "--help"])
    assert exc.value.code == 0
    assert f"usage: inventory-assessment {sub}" in capsys.readouterr().out


def test_the_ground_truth_accuracy_is_in_the_merit_tables_in_percent(dataset, tmp_path, capsys):
    # issue 18: `assess` printed only "Acc raw [%] 100.0"; the accuracy against the true items was in rounds.csv only
    gt = tmp_path / "gt.csv"
    gt.write_text("epc,zone,x,y,z\n" + "".join(f"{e},A,0,0,0\n" for e in dataset["jeans"]))
    rc, out, _ = _assess(dataset, "--ground-truth", str(gt))
    assert rc == 0
    text = capsys.readouterr().out
    assert "Acc ground truth [%]" in text
    with open(out / "table_5_6.csv") as fh:
        rows = {(r["zone"], r["measure"]): r for r in csv.DictReader(fh)}
    with open(out / "rounds.csv") as fh:
        robot_a = next(r for r in csv.DictReader(fh) if r["zone"] == "A" and r["device"] == "robot")
    value = float(rows[("A", "Acc ground truth [%]")]["robot"])   # percent; rounds.csv's acc_* are fractions
    assert 0.0 < value <= 100.0 and value == pytest.approx(100.0 * float(robot_a["acc_ground_truth"]))
