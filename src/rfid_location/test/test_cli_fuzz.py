"""Fuzz test of the rfid-location command: mutated inputs give exit 0 with sane output, or exit 2 with exactly one
line on stderr; never a traceback.

A seeded mutator (deterministic, a few seconds) changes one thing in valid inputs: a short row, a bad number, NaN,
timestamps in the wrong unit, a truncated file, another encoding, a missing file or folder, a bad option value.
Most cases run in-process (main(argv)); a few as subprocesses, where a traceback would show on stderr.
"""
import contextlib
import csv
import io
import json
import os
import random
import subprocess
import sys

import pytest

from rfid_location.bag import read_run
from rfid_location.cli import main
from rfid_location.data import load_ground_truth

T0 = 1510944342382526  # epoch microseconds (Table 6.2)
EPCS = [f"{1005144591 + k}" for k in range(4)]


def _read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def _write(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def _thesis_csvs(d):
    """Valid inputs of `import-csv`: {name: path}."""
    files = {k: str(d / f"{k}.csv") for k in ("reads", "poses", "transforms", "items")}
    _write(files["poses"], ["timestamp", "x", "y", "z", "qx", "qy", "qz", "qw"],
           [[T0 + k * 100000, -2.73 + 0.01 * k, 4.81, 0, 0, 0, 0, 1] for k in range(30)])
    _write(files["reads"], ["timestamp", "epc", "antenna", "rssi", "phase", "frequency"],
           [[T0 + 200000 + k * 90000, EPCS[k % 4], "reader-02.2", -60 - k % 7, 10 * k % 360, 867341]
            for k in range(25)])
    _write(files["transforms"], ["parent", "child", "x", "y", "z", "qx", "qy", "qz", "qw"],
           [["map_robot", "reader-02.2", 0.15, 0.17, 0.03, 0.7071068, 0, 0, 0.7071068]])
    _write(files["items"], ["id", "x", "y", "z", "block", "reference"],
           [[e, 6.4 + k, -0.6, 0.64, f"R1:front:1:{k + 1}", k % 2] for k, e in enumerate(EPCS)])
    return files


BAD_CELLS = ("", "abc", "nan", "NaN", "inf", "-inf", "1e400", "-1", "0x1F", "1,5", "\u00e9", "99999999999999999999")


def _mutate_text(rng, text):
    """One mutation of a CSV text; returns (bytes, what)."""
    lines = text.splitlines()
    kind = rng.choice(["short_row", "long_row", "bad_cell", "seconds", "milliseconds", "truncate", "latin1",
                       "utf16", "empty", "header_only", "drop_header_column", "blank_lines", "nul_byte"])
    if kind in ("short_row", "long_row", "bad_cell") and len(lines) > 1:
        i = rng.randrange(1, len(lines))
        cells = lines[i].split(",")
        if kind == "short_row":
            cells = cells[:rng.randrange(0, len(cells))]
        elif kind == "long_row":
            cells.append("7")
        else:
            cells[rng.randrange(len(cells))] = rng.choice(BAD_CELLS)
        lines[i] = ",".join(cells)
    elif kind in ("seconds", "milliseconds") and lines and lines[0].startswith("timestamp"):
        div = 1e6 if kind == "seconds" else 1e3
        lines = [lines[0]] + [",".join([repr(float(c.split(",")[0]) / div)] + c.split(",")[1:]) for c in lines[1:]]
    elif kind == "truncate":
        return text.encode()[:rng.randrange(0, len(text))], kind
    elif kind == "latin1":
        return (text + "caf\u00e9,1,2\n").encode("latin-1"), kind
    elif kind == "utf16":
        return text.encode("utf-16"), kind
    elif kind == "empty":
        return b"", kind
    elif kind == "header_only":
        return (lines[0] + "\n").encode(), kind
    elif kind == "drop_header_column":
        lines[0] = ",".join(["x_" + h if j == 0 else h for j, h in enumerate(lines[0].split(","))])
    elif kind == "blank_lines":
        lines.insert(rng.randrange(1, len(lines) + 1), "")
    elif kind == "nul_byte":
        return text.encode().replace(b",", b"\x00", 1), kind
    return ("\n".join(lines) + "\n").encode(), kind


def run_cli(argv):
    """(exit status, stdout, stderr) of main(argv) in this process; any exception escapes (= a traceback)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse: --help (0) or a usage error (2)
            rc = e.code
    return rc, out.getvalue(), err.getvalue()


def _assert_outcome(rc, err, case):
    assert rc in (0, 2), f"{case}: exit {rc}, stderr {err!r}"
    assert "Traceback" not in err, f"{case}: {err}"
    if rc == 2:
        assert err.count("\n") == 1 and err.endswith("\n") and err.strip(), f"{case}: stderr {err!r}"


def test_import_csv_fuzz(tmp_path):
    rng = random.Random(20261219)
    base = tmp_path / "base"
    base.mkdir()
    files = _thesis_csvs(base)
    texts = {k: _read(p) for k, p in files.items()}
    outcomes = {0: 0, 2: 0}
    for case in range(60):
        d = tmp_path / f"case{case}"
        d.mkdir()
        paths = {}
        for k, text in texts.items():
            paths[k] = str(d / f"{k}.csv")
            with open(paths[k], "w") as f:
                f.write(text)
        target = rng.choice(sorted(paths))
        extra = []
        if rng.random() < 0.1:
            os.unlink(paths[target])
            what = "missing file"
        else:
            data, what = _mutate_text(rng, texts[target])
            with open(paths[target], "wb") as f:
                f.write(data)
        bag, gt = str(d / "out.bag"), str(d / "gt.csv")
        if rng.random() < 0.08:
            bag, what = str(d / "no" / "such" / "folder" / "out.bag"), "bag in a missing folder"
        if rng.random() < 0.1:
            extra, what = ["--time-unit", rng.choice(["s", "ms", "auto", "hours"])], what + " + --time-unit"
        argv = ["import-csv", "--reads", paths["reads"], "--poses", paths["poses"], "--transforms",
                paths["transforms"], "--items", paths["items"], "--bag", bag, "--ground-truth", gt, *extra]
        rc, out, err = run_cli(argv)
        label = f"case {case}: {target} {what}"
        _assert_outcome(rc, err, label)
        outcomes[rc] += 1
        if rc == 0:  # sane output: the summary, a bag that reads back, a ground truth that loads
            s = json.loads(out)
            assert s["reads"] >= 1 and os.path.isfile(bag), label
            run = read_run(bag, pose_source="tf", progress=False)
            assert len(run.reads) + sum(run.skipped.values()) == s["reads"], label
            assert len(load_ground_truth(gt).epc) == s["items"], label
        else:
            assert not os.path.exists(bag), f"{label}: a refused import left a bag"
    assert outcomes[0] >= 3 and outcomes[2] >= 30, outcomes  # both outcomes are exercised


def _bag_argvs(bag, gt, model, out):
    common = ["--out-dir", out, "--quiet"]
    return [["cluster", bag, "--ground-truth", gt, "--bin-width", "1", *common],
            ["sweep", bag, "--ground-truth", gt, "--coefficients", "SMC", "--bin-widths", "1", "--methods", "ward",
             *common],
            ["train", bag, "--ground-truth", gt, "--model", model, *common],
            ["locate", bag, "--ground-truth", gt, "--model", model, "--max-tags", "3", *common],
            ["locate", bag, "--ground-truth", gt, "--model", model, "--max-tags", "3", "--pose-source", "amcl",
             "--likelihood", "gaussian", *common]]


BAD_OPTIONS = [("--bin-width", "0"), ("--bin-width", "-3"), ("--bin-width", "nan"), ("--max-gap", "inf"),
               ("--k", "-1"), ("--max-blocks", "x"), ("--coefficient", "XYZ"), ("--method", "fastest"),
               ("--seed", "-5"), ("--bin-width", "1e400")]


def test_bag_commands_fuzz(synthetic, tmp_path):
    """cluster, sweep, train and locate on the synthetic bag with a mutated ground truth, bag or option."""
    bag, gtp, _gt = synthetic
    rng = random.Random(7)
    good_model = str(tmp_path / "model.npz")
    assert run_cli(["train", bag, "--ground-truth", gtp, "--model", good_model, "--quiet",
                    "--out-dir", str(tmp_path)])[0] == 0
    gt_text = _read(gtp)
    raw = _read(bag, "rb")
    outcomes = {0: 0, 2: 0}
    for case in range(24):
        d = tmp_path / f"case{case}"
        d.mkdir()
        cmd_bag, cmd_gt, model = bag, gtp, good_model
        kind = rng.choice(["gt", "gt", "bag", "option", "model", "missing"])
        if kind == "gt":
            data, what = _mutate_text(rng, gt_text)
            cmd_gt = str(d / "gt.csv")
            with open(cmd_gt, "wb") as f:
                f.write(data)
        elif kind == "bag":
            cmd_bag, what = str(d / "cut.bag"), "truncated bag"
            with open(cmd_bag, "wb") as f:
                f.write(raw[:rng.randrange(0, len(raw))])
        elif kind == "model":
            model, what = str(d / "model.npz"), "corrupt model"
            with open(good_model, "rb") as f:
                blob = f.read()
            with open(model, "wb") as f:
                f.write(blob[:rng.randrange(0, len(blob))])
        elif kind == "missing":
            cmd_bag, what = str(d / "nowhere" / "run.bag"), "missing bag folder"
        else:
            what = "bad option"
        argv = rng.choice(_bag_argvs(cmd_bag, cmd_gt, model, str(d / "out")))
        if argv[0] == "train":
            argv[argv.index("--model") + 1] = str(d / "trained.npz")
        if kind == "option":
            opt = rng.choice(BAD_OPTIONS)
            if argv[0] in ("train", "locate") and opt[0] in ("--bin-width", "--k", "--max-blocks", "--coefficient",
                                                             "--method"):
                opt = ("--max-gap", "-1")
            argv += list(opt)
            what = " ".join(opt)
        rc, _out, err = run_cli(argv)
        label = f"case {case}: {argv[0]} {what}"
        _assert_outcome(rc, err, label)
        outcomes[rc] += 1
        if rc == 0 and argv[0] in ("cluster", "locate"):
            name = "cluster.json" if argv[0] == "cluster" else "estimates.json"
            with open(os.path.join(str(d / "out"), name)) as f:
                assert json.load(f)["tags"] >= 1, label
    assert outcomes[0] >= 2 and outcomes[2] >= 10, outcomes


@pytest.mark.parametrize("case", ["missing-bag-folder", "short-row", "bad-option"])
def test_bad_input_in_a_subprocess_is_one_line_and_exit_2(tmp_path, case):
    files = _thesis_csvs(tmp_path)
    argv = ["import-csv", "--reads", files["reads"], "--poses", files["poses"], "--transforms", files["transforms"],
            "--items", files["items"], "--bag", str(tmp_path / "o.bag"), "--ground-truth", str(tmp_path / "g.csv")]
    if case == "missing-bag-folder":
        argv[argv.index("--bag") + 1] = str(tmp_path / "none" / "o.bag")
    elif case == "short-row":
        with open(files["items"], "a") as f:
            f.write("1005144599,1.0\n")
    else:
        argv += ["--time-unit", "fortnights"]
    r = subprocess.run([sys.executable, "-m", "rfid_location.cli", *argv], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    if case == "short-row":
        assert "items.csv:6:" in r.stderr and "2 fields where the header has 6" in r.stderr


SAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "samples")
#: (sample log, its options): one per preset and pose kind, cut to 40 lines to keep the fuzz quick
LOGS = [("thesis_log.csv", ["--preset", "thesis", "--transforms", os.path.join(SAMPLES, "thesis_transforms.csv"),
                            "--items", os.path.join(SAMPLES, "thesis_items.csv")]),
        ("sllurp_log_handheld.csv", ["--preset", "llrp", "--items", os.path.join(SAMPLES, "handheld_items.csv")]),
        ("llrp_tag_reports.jsonl", ["--preset", "llrp", "--antenna-poses",
                                    os.path.join(SAMPLES, "llrp_antenna_poses.csv"), "--channel-frequencies",
                                    "865700,866300,866900,867500"]),
        ("generic_2d_poses.csv", [])]
LOG_OPTIONS = [["--time-unit", "s"], ["--time-unit", "ms"], ["--time-unit", "us"], ["--time-unit", "iso"],
               ["--time-unit", "auto"], ["--time-unit", "weeks"], ["--column", "rssi=nothing"],
               ["--column", "colour=red"], ["--column", "epc"], ["--phase-unit", "deg"], ["--pose", "none"],
               ["--frequency-unit", "Hz"], ["--format", "csv"], ["--format", "jsonl"], ["--yaw-unit", "deg"],
               ["--channel-frequencies", "0,-1"]]
BAD_JSON_VALUES = ('""', "null", "[]", "[1, 2]", '{"a": 1}', '"abc"', "1e400", "-1", "true", '"\u00e9"', "NaN")


def _mutate_json(rng, text):
    """One mutation of a JSON-lines text that keeps it JSON: a value replaced, a key dropped; (bytes, what)."""
    lines = text.splitlines()
    i = rng.randrange(len(lines))
    obj = json.loads(lines[i])
    key = rng.choice(sorted(obj))
    if rng.random() < 0.3:
        del obj[key]
        lines[i], what = json.dumps(obj), f"line {i + 1} without {key}"
    else:
        lines[i] = json.dumps(obj).replace(f'"{key}": {json.dumps(obj[key])}',
                                           f'"{key}": {rng.choice(BAD_JSON_VALUES)}')
        what = f"line {i + 1} {key} replaced"
    return ("\n".join(lines) + "\n").encode(), what


def test_import_log_fuzz(tmp_path):
    """import-log on mutated sample logs of every preset, with random options: exit 0 and a bag that reads back,
    or exit 2 with one line."""
    rng = random.Random(19)
    texts = {}
    for name, _opts in LOGS:
        with open(os.path.join(SAMPLES, name)) as f:
            texts[name] = "".join(f.readlines()[:40])
    outcomes = {0: 0, 2: 0}
    for case in range(70):
        d = tmp_path / f"case{case}"
        d.mkdir()
        name, opts = rng.choice(LOGS)
        log = str(d / name)
        if name.endswith(".jsonl") and rng.random() < 0.5:
            data, what = _mutate_json(rng, texts[name])
        elif rng.random() < 0.1:
            data, what = texts[name].encode(), "unchanged"
        else:
            data, what = _mutate_text(rng, texts[name])
        with open(log, "wb") as f:
            f.write(data)
        bag, gt = str(d / "out.bag"), str(d / "gt.csv")
        extra = ["--ground-truth", gt] if "--items" in opts else []
        if rng.random() < 0.25:
            option = rng.choice(LOG_OPTIONS)
            extra += option
            what += " + " + " ".join(option)
        if rng.random() < 0.05:
            log, what = str(d / "missing.csv"), "missing log"
        argv = ["import-log", log, "--bag", bag, *opts, *extra]
        rc, out, err = run_cli(argv)
        label = f"case {case}: {name} {what}"
        _assert_outcome(rc, err, label)
        outcomes[rc] += 1
        if rc == 0:  # sane output: the summary, a bag that reads back with every read, a ground truth that loads
            s = json.loads(out.splitlines()[-1])
            assert s["reads"] >= 1 and os.path.isfile(bag), label
            run = read_run(bag, pose_source="tf", progress=False)
            assert len(run.reads) + sum(run.skipped.values()) == s["reads"], label
            if extra[:1] == ["--ground-truth"]:
                assert len(load_ground_truth(gt).epc) == s["items"], label
        else:
            assert not os.path.exists(bag), f"{label}: a refused import left a bag"
    assert outcomes[0] >= 10 and outcomes[2] >= 25, outcomes


@pytest.mark.parametrize("case", ["binary", "mixed-units", "unknown-columns"])
def test_import_log_bad_input_in_a_subprocess_is_one_line_and_exit_2(tmp_path, case):
    log = tmp_path / "r.csv"
    if case == "binary":
        log.write_bytes(bytes(range(256)) * 4)
    elif case == "mixed-units":
        log.write_text("timestamp,epc,antenna,rssi\n1766188800,AB,1,-60\n1766188801000,AB,1,-61\n")
    else:
        log.write_text("when,tag,where,level\n1766188800,AB,1,-60\n")
    r = subprocess.run([sys.executable, "-m", "rfid_location.cli", "import-log", str(log), "--bag",
                        str(tmp_path / "o.bag")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert not os.path.exists(tmp_path / "o.bag")
