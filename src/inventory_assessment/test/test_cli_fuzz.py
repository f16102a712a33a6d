"""Fuzz test of the inventory-assessment command: mutated inputs give exit 0 with sane output, or exit 2 with
exactly one line on stderr; never a traceback.

A seeded mutator (deterministic, a few seconds) changes one thing in a valid two-zone data set: a short row, a bad
number, NaN, stamps in milliseconds or microseconds, a truncated file, another encoding, a missing file, a bag cut
short or written with another TagRead layout. Most cases run in-process (main(argv)); a few as subprocesses.
"""
import contextlib
import io
import json
import os
import random
import sqlite3
import subprocess
import sys

import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from inventory_assessment import inputs as rd
from inventory_assessment import msgdefs
from inventory_assessment.cli import main
from inventory_assessment.epc import decode_epc, sgtin96_hex
from inventory_assessment.issues import IssueLog

JEANS, SHIRTS, DRESSES = ("8412345", "012345"), ("8412345", "012346"), ("8412345", "054321")


def _read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def _dataset(d):
    """Valid inputs of `assess`: {name: path} (the data set of conftest.py, written here to mutate it)."""
    j = [sgtin96_hex(*JEANS, i) for i in range(1, 6)]
    s = [sgtin96_hex(*SHIRTS, i) for i in range(1, 3)]
    dr = [sgtin96_hex(*DRESSES, i) for i in range(1, 3)]
    g = {k: decode_epc(sgtin96_hex(*k, 1)).sku for k in (JEANS, SHIRTS, DRESSES)}
    texts = {
        "robot_A.csv": "epc,timestamp\n" + "".join(f"{e},{10 + k}\n" for k, e in enumerate(j[:4] + s + dr[:1])),
        "robot_B.csv": "epc\n" + "".join(f"{e}\n" for e in dr),
        "hand_A.csv": "EPC,timestamp\n" + "".join(f"{e},{100 + k}\n" for k, e in enumerate([*j[:3], s[0]])),
        "zones.csv": f"zone,sku\nA,{g[JEANS]}\nA,{g[SHIRTS]}\nB,{g[DRESSES]}\n",
        "perpetual.csv": f"sku,quantity\n{g[JEANS]},5\n{g[SHIRTS]},2\n{g[DRESSES]},2\n",
        "layout.csv": "zone,area_m2,aisle_length_m\nA,20,6\nA,,4\nB,10,5\n",
        "rounds.csv": "device,round,zone,duration_s,distance_m\nrobot,robot_A,A,100,20\nhandheld,hand_A,A,200,10\n"
                      "robot,robot_B,B,50,8\n",
        "verification.csv": f"zone,sku,found,readable,epc\nA,{g[JEANS]},no,no,\n",
        "ground_truth.csv": "epc,zone,x,y,z\n" + "".join(f"{e},A,1,2,0.5\n" for e in j + s)
                            + "".join(f"{e},B,5,2,0.5\n" for e in dr),
    }
    paths = {}
    for name, text in texts.items():
        paths[name] = str(d / name)
        with open(paths[name], "w") as f:
            f.write(text)
    return paths, texts, j


def _argv(paths, out, bag=None):
    argv = ["assess", "--robot-csv", f"A={paths['robot_A.csv']}", "--robot-csv", f"B={paths['robot_B.csv']}",
            "--handheld", f"A={paths['hand_A.csv']}", "--zones", paths["zones.csv"], "--perpetual",
            paths["perpetual.csv"], "--layout", paths["layout.csv"], "--rounds", paths["rounds.csv"],
            "--verification", paths["verification.csv"], "--ground-truth", paths["ground_truth.csv"],
            "--out", out, "--no-plots"]
    if bag:
        argv += ["--robot-bag", f"A={bag}"]
    return argv


BAD_CELLS = ("", "abc", "nan", "NaN", "inf", "-inf", "1e400", "-1", "2.5", "\u00e9", "1510944342382526",
             "1510944342382", "99999999999999999999", "yes")


def _mutate_text(rng, text):
    """One mutation of a CSV text; returns (bytes, what)."""
    lines = text.splitlines()
    kind = rng.choice(["short_row", "long_row", "bad_cell", "bad_cell", "microseconds", "truncate", "latin1",
                       "utf16", "empty", "header_only", "rename_header", "blank_lines", "nul_byte", "semicolons"])
    if kind in ("short_row", "long_row", "bad_cell") and len(lines) > 1:
        i = rng.randrange(1, len(lines))
        cells = lines[i].split(",")
        if kind == "short_row":
            cells = cells[:rng.randrange(0, len(cells))]
        elif kind == "long_row":
            cells += ["7", "x"]
        else:
            cells[rng.randrange(len(cells))] = rng.choice(BAD_CELLS)
        lines[i] = ",".join(cells)
    elif kind == "microseconds" and "timestamp" in lines[0]:
        col = lines[0].split(",").index("timestamp")
        lines = [lines[0]] + [",".join(str(int(float(c)) * 10**6 + 1510944342000000) if k == col else c
                                       for k, c in enumerate(line.split(","))) for line in lines[1:]]
    elif kind == "truncate":
        return text.encode()[:rng.randrange(0, len(text))], kind
    elif kind == "latin1":
        return (text + "caf\u00e9,1\n").encode("latin-1"), kind
    elif kind == "utf16":
        return text.encode("utf-16"), kind
    elif kind == "empty":
        return b"", kind
    elif kind == "header_only":
        return (lines[0] + "\n").encode(), kind
    elif kind == "rename_header":
        lines[0] = lines[0].replace(rng.choice(lines[0].split(",")), "something_else", 1)
    elif kind == "blank_lines":
        lines.insert(rng.randrange(1, len(lines) + 1), " , ")
    elif kind == "nul_byte":
        return text.encode().replace(b",", b"\x00", 1), kind
    elif kind == "semicolons":
        lines[-1] = lines[-1].replace(",", ";")
    return ("\n".join(lines) + "\n").encode(), kind


def run_cli(argv, stdin=""):
    """(exit status, stdout, stderr) of main(argv) in this process; any exception escapes (= a traceback)."""
    out, err = io.StringIO(), io.StringIO()
    old_stdin = sys.stdin
    sys.stdin = io.StringIO(stdin)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv)
            except SystemExit as e:  # argparse: --help (0) or a usage error (2)
                rc = e.code
    finally:
        sys.stdin = old_stdin
    return rc, out.getvalue(), err.getvalue()


def _assert_outcome(rc, err, case):
    assert rc in (0, 2), f"{case}: exit {rc}, stderr {err!r}"
    assert "Traceback" not in err, f"{case}: {err}"
    if rc == 2:
        assert err.count("\n") == 1 and err.endswith("\n") and err.strip(), f"{case}: stderr {err!r}"


def write_bag(path, epcs, tag_read_text=None):
    """A bag with /rfid/reads; its TagRead has the definition `tag_read_text` (default: this version's)."""
    if tag_read_text is None:
        store = rd.tag_read_typestore()
    else:
        store = get_typestore(Stores.ROS1_NOETIC)
        types = dict(get_types_from_msg(tag_read_text, msgdefs.TAG_READ))
        types.update(get_types_from_msg(msgdefs.MSG_TEXT[msgdefs.TAG_READ_ARRAY], msgdefs.TAG_READ_ARRAY))
        store.register(types)
    T = store.types
    fields = [f for f in T[msgdefs.TAG_READ].__dataclass_fields__ if f != "__msgtype__"]
    values = {"reader": "reader_1", "antenna": 1, "antenna_frame": "antenna_1_1", "rssi": -50.0, "phase": 0.1,
              "frequency": 865700, "channel": 3, "serial": 9}
    with Writer(str(path)) as w:
        conn = w.add_connection("/rfid/reads", msgdefs.TAG_READ_ARRAY, typestore=store)
        for k, epc in enumerate(epcs):
            stamp = T["builtin_interfaces/msg/Time"](sec=10 + k, nanosec=500)
            read = T[msgdefs.TAG_READ](**{f: {"stamp": stamp, "epc": epc}.get(f, values.get(f)) for f in fields})
            msg = T[msgdefs.TAG_READ_ARRAY](header=T["std_msgs/msg/Header"](seq=k, stamp=stamp, frame_id=""),
                                            reads=[read])
            w.write(conn, (10 + k) * 10**9, store.serialize_ros1(msg, msgdefs.TAG_READ_ARRAY))
    return str(path)


def test_assess_fuzz(tmp_path):
    rng = random.Random(1812)
    base = tmp_path / "base"
    base.mkdir()
    _paths, texts, jeans = _dataset(base)
    good_bag = write_bag(tmp_path / "good.bag", jeans[:3])
    raw_bag = _read(good_bag, "rb")
    outcomes = {0: 0, 2: 0}
    for case in range(45):
        d = tmp_path / f"case{case}"
        d.mkdir()
        paths, _t, _j = _dataset(d)
        target = rng.choice([*sorted(paths), "bag", "bag"])
        bag = good_bag
        if target == "bag":
            bag, what = str(d / "cut.bag"), "truncated bag"
            with open(bag, "wb") as f:
                f.write(raw_bag[:rng.randrange(0, len(raw_bag))])
        elif rng.random() < 0.1:
            os.unlink(paths[target])
            what = "missing file"
        else:
            data, what = _mutate_text(rng, texts[target])
            with open(paths[target], "wb") as f:
                f.write(data)
        out = str(d / "out")
        rc, stdout, err = run_cli(_argv(paths, out, bag))
        label = f"case {case}: {target} {what}"
        _assert_outcome(rc, err, label)
        outcomes[rc] += 1
        if rc == 0:  # sane output: the report, and an assessment.json that `compare` reads back
            assert "report:" in stdout and os.path.getsize(os.path.join(out, "report.html")) > 500, label
            with open(os.path.join(out, "assessment.json")) as f:
                assert set(json.load(f)["zones"]) <= {"A", "B"}, label
            rc2, text, err2 = run_cli(["compare", os.path.join(out, "assessment.json")])
            assert rc2 == 0 and text.strip() and not err2, label
    assert outcomes[0] >= 10 and outcomes[2] >= 5, outcomes


def test_report_compare_decode_accuracy_fuzz(tmp_path):
    rng = random.Random(99)
    paths, _texts, jeans = _dataset(tmp_path)
    out = str(tmp_path / "out")
    assert run_cli(_argv(paths, out))[0] == 0
    assessment = _read(os.path.join(out, "assessment.json"))
    db = str(tmp_path / "tasks.sqlite")
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE inventories (task_id INTEGER, epc TEXT, first_seen REAL, zone TEXT)")
    con.executemany("INSERT INTO inventories VALUES (?, ?, ?, ?)", [(7, e, 10.0 + k, "A") for k, e in enumerate(jeans)])
    con.commit()
    con.close()
    gt_text = _read(paths["ground_truth.csv"])
    for case in range(30):
        kind = rng.choice(["json", "decode", "accuracy", "accuracy"])
        if kind == "json":
            p = tmp_path / f"a{case}.json"
            cut = rng.randrange(0, len(assessment))
            p.write_text(rng.choice([assessment[:cut], assessment.replace('"zones"', '"zonez"'), "[]", "{}",
                                     assessment.replace(": ", ": [", 1)]))
            argv = rng.choice([["compare", str(p)], ["report", str(p), "--out", str(tmp_path / f"r{case}"),
                                                      "--no-plots"], ["compare", str(p), "--zone", "Q"]])
            stdin = ""
        elif kind == "decode":
            words = [rng.choice([jeans[0], "zz", "", "30" * 40, "E280 1160", "\u00e9\u00e9",
                                 "3074257BF7194E4000001A85"]) for _ in range(rng.randrange(1, 4))]
            argv, stdin = (["decode", *[w for w in words if w]] if rng.random() < 0.5 else ["decode"]), "\n".join(words)
        else:
            g = tmp_path / f"gt{case}.csv"
            data, _what = _mutate_text(rng, gt_text)
            g.write_bytes(data)
            argv = ["accuracy", "--robot-db", rng.choice([db, db, str(tmp_path / "none.sqlite"), paths["zones.csv"]]),
                    "--task", rng.choice(["7", "7", "8", "x"]), "--ground-truth", str(g)]
            stdin = ""
        rc, _out, err = run_cli(argv, stdin)
        _assert_outcome(rc, err, f"case {case}: {argv}")


OTHER_LAYOUT = "uint16 channel\ntime stamp\nstring epc\nuint16 antenna\nfloat32 rssi\n"
NO_EPC = "time stamp\nuint64 serial\nfloat32 rssi\n"


def test_a_bag_is_read_by_its_own_definition(tmp_path, capsys):
    """A TagRead with another layout (another md5) is read when stamp and epc are there; else refused by name."""
    _paths, _texts, jeans = _dataset(tmp_path)
    ours = rd.tag_read_typestore().generate_msgdef(msgdefs.TAG_READ_ARRAY)[1]
    bag = write_bag(tmp_path / "other.bag", jeans[:3], OTHER_LAYOUT)
    log = IssueLog()
    (r,) = rd.read_bag(bag, log, zone="A")
    assert r.epcs == set(jeans[:3]) and r.first_seen[jeans[1]] == pytest.approx(11.0000005)
    (note,) = log.issues
    assert ours in note.message and "read with the bag's own definition" in note.message

    bad = write_bag(tmp_path / "noepc.bag", [], NO_EPC)
    rc = main(["assess", "--robot-bag", f"A={bad}", "--out", str(tmp_path / "o"), "--no-plots"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "advanrobot_msgs/TagReadArray" in err and ours in err and "lacks the fields epc" in err
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register({**get_types_from_msg(NO_EPC, msgdefs.TAG_READ),
                    **get_types_from_msg(msgdefs.MSG_TEXT[msgdefs.TAG_READ_ARRAY], msgdefs.TAG_READ_ARRAY)})
    assert store.generate_msgdef(msgdefs.TAG_READ_ARRAY)[1] in err


def test_shipped_definition_equals_the_message_files():
    msg_dir = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "advanrobot_msgs", "msg"))
    if not os.path.isdir(msg_dir):
        pytest.skip("no advanrobot_msgs checkout next to this package (pip-installed copy)")
    for name, text in msgdefs.MSG_TEXT.items():
        with open(os.path.join(msg_dir, name.rsplit("/", 1)[1] + ".msg")) as f:
            assert f.read() == text


@pytest.mark.parametrize("case", ["missing-bag", "bag-without-zone", "bad-option"])
def test_bad_input_in_a_subprocess_is_one_line_and_exit_2(tmp_path, case):
    _paths, _texts, jeans = _dataset(tmp_path)
    bag = write_bag(tmp_path / "r.bag", jeans[:2])
    argv = {"missing-bag": ["assess", "--robot-bag", f"A={tmp_path / 'none.bag'}", "--out", str(tmp_path / "o")],
            "bag-without-zone": ["assess", "--robot-bag", bag, "--out", str(tmp_path / "o"), "--no-plots"],
            "bad-option": ["assess", "--robot-bag", bag, "--out", str(tmp_path / "o"), "--table-mode", "worst"]}[case]
    r = subprocess.run([sys.executable, "-m", "inventory_assessment", *argv], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    if case == "bag-without-zone":
        assert "nothing assessed" in r.stderr and "has no zone" in r.stderr
    if case == "missing-bag":
        assert "none.bag: no such file" in r.stderr
