"""Bad input: each problem names the file, line and column; nothing is lost silently."""
import sqlite3

import pytest

from inventory_assessment import inputs as rd
from inventory_assessment.issues import KEPT, LEFT_OUT, InputError, IssueLog


def test_handheld_file_without_epc_column_is_refused_with_the_columns_found(tmp_path):
    p = tmp_path / "hh.csv"
    p.write_text("code,when\nXYZ,1\n")
    with pytest.raises(InputError) as exc:
        rd.read_epc_csv(str(p), rd.HANDHELD, IssueLog())
    issue = exc.value.issue
    assert issue.file == str(p) and issue.line == 1
    assert "no EPC column" in issue.message and "code, when" in issue.message


def test_headerless_epc_list_is_read(tmp_path, dataset):
    p = tmp_path / "plain.csv"
    p.write_text("\n".join(dataset["jeans"][:2]) + "\n")
    (r,) = rd.read_epc_csv(str(p), rd.HANDHELD, IssueLog(), zone="A")
    assert r.epcs == set(dataset["jeans"][:2])


def test_duplicate_rows_are_counted_once_and_reported(tmp_path, dataset):
    e = dataset["jeans"][0]
    p = tmp_path / "hh.csv"
    p.write_text(f"epc,timestamp\n{e},5\n{dataset['jeans'][1]},6\n{e},3\nnothex!,7\n")
    log = IssueLog()
    (r,) = rd.read_epc_csv(str(p), rd.HANDHELD, log, zone="A")
    assert len(r.epcs) == 2 and r.first_seen[e] == 3.0  # the earliest stamp is kept
    dup, bad = log.issues
    assert (dup.line, dup.column, dup.action) == (4, "epc", KEPT) and "already on line 2" in dup.message
    assert (bad.line, bad.column, bad.action) == (5, "epc", LEFT_OUT)


def test_quantities_that_are_not_numbers_duplicates_and_unknown_skus(tmp_path):
    p = tmp_path / "perpetual.csv"
    p.write_text("SKU;Qty\n80614141123458;3\n80614141123458;4\n08412345123450;abc\n08412345123450;2.5\nREF-1;2\n")
    log = IssueLog()
    per = rd.read_perpetual_csv(str(p), log, known_skus={"80614141123458", "08412345123450"})
    assert per.quantities == {"80614141123458": 3}
    msgs = [(i.line, i.column) for i in log]
    assert msgs == [(3, "sku"), (4, "qty"), (5, "qty"), (6, "sku")]
    assert "first on line 2" in log.issues[0].message
    assert "'abc'" in log.issues[1].message and "not a whole number" in log.issues[1].message
    assert "unknown SKU REF-1" in log.issues[3].message
    assert all(i.file == str(p) for i in log)


def test_verification_rows(tmp_path, dataset):
    g = dataset["gtin"]
    jeans_gtin = next(iter(v for k, v in g.items() if k[1] == "012345"))
    p = tmp_path / "ver.csv"
    p.write_text(f"sku,found,readable,epc\n{jeans_gtin},yes,yes,\n{jeans_gtin},maybe,yes,\nREF-9,yes,yes,\n"
                 f"{jeans_gtin},1,0,\n")
    log = IssueLog()
    out = rd.read_verification_csv(str(p), log, {jeans_gtin: {"A"}})
    assert out == {"A": {jeans_gtin: [None]}}
    assert [(i.line, i.column) for i in log] == [(3, "found"), (4, "sku")]
    assert "unknown SKU REF-9" in log.issues[1].message


def test_layout_sums_the_aisles_eq_5_9(dataset):
    lay = rd.read_layout_csv(dataset["files"]["layout.csv"], IssueLog())
    assert lay["A"].aisles_length_m == 10.0 and lay["A"].area_m2 == 20.0 and lay["A"].n_aisles == 2


def test_task_database_with_extra_columns(tmp_path, dataset):
    db = tmp_path / "tasks.db"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE inventories (task_id INTEGER, epc TEXT, first_seen REAL, x REAL, y REAL, yaw REAL, "
                "antenna TEXT, count INTEGER, best_rssi REAL, zone TEXT, extra_col TEXT)")
    con.execute("CREATE TABLE tasks (id INTEGER, type TEXT, zones TEXT, start REAL, end REAL, status TEXT, "
                "result TEXT, duration REAL, distance REAL, items INTEGER, bag TEXT, operator TEXT)")
    j = dataset["jeans"]
    rows = [(1, j[0], 100.5, "A"), (1, j[1], 101.0, "A"), (1, j[1], 99.0, "A"), (2, j[2], 200.0, "A"),
            (2, j[3], 210.0, "B")]
    con.executemany("INSERT INTO inventories (task_id, epc, first_seen, zone) VALUES (?, ?, ?, ?)", rows)
    con.execute("INSERT INTO tasks VALUES (1, 'INVENTORY', 'A', 100.0, 160.0, 'SUCCEEDED', '', 60.0, 42.0, 2, '', 'x')")
    con.commit()
    con.close()
    log = IssueLog()
    rounds = {r.key: r for r in rd.read_task_db(str(db), log)}
    r1 = rounds[("robot", "task1", "A")]
    assert r1.epcs == {j[0], j[1]} and r1.first_seen[j[1]] == 99.0
    assert (r1.duration_s, r1.distance_m, r1.start_s) == (60.0, 42.0, 100.0)
    assert rounds[("robot", "task2", "B")].duration_s is None  # no tasks row; two zones
    assert len(log) == 1 and log.issues[0].line == 3
    only2 = rd.read_task_db(str(db), IssueLog(), [2])
    assert {r.name for r in only2} == {"task2"}


def test_task_database_without_inventories_table(tmp_path):
    db = tmp_path / "empty.db"
    sqlite3.connect(db).close()
    with pytest.raises(InputError, match="no table 'inventories'"):
        rd.read_task_db(str(db), IssueLog())


def test_bag_reading_with_types_from_msg_text(tmp_path, dataset):
    from rosbags.rosbag1 import Writer

    store = rd.tag_read_typestore()
    TagRead = store.types["advanrobot_msgs/msg/TagRead"]
    TagReadArray = store.types["advanrobot_msgs/msg/TagReadArray"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    path = tmp_path / "inv.bag"
    j = dataset["jeans"]
    with Writer(path) as w:
        conn = w.add_connection("/rfid/reads", "advanrobot_msgs/msg/TagReadArray", typestore=store)
        for k, (epc, sec) in enumerate([(j[0], 10), (j[1], 11), (j[0], 12)]):
            read = TagRead(stamp=Time(sec=sec, nanosec=500), epc=epc, reader="reader_1", antenna=1,
                           antenna_frame="antenna_1_1", rssi=-50.0, phase=0.1, frequency=865700)
            msg = TagReadArray(header=Header(seq=k, stamp=Time(sec=sec, nanosec=0), frame_id=""), reads=[read])
            w.write(conn, sec * 10**9, store.serialize_ros1(msg, "advanrobot_msgs/msg/TagReadArray"))
    (r,) = rd.read_bag(str(path), IssueLog(), zone="A")
    assert r.epcs == {j[0], j[1]} and r.first_seen[j[0]] == pytest.approx(10.0000005)
    assert r.duration_s == pytest.approx(2.0)
