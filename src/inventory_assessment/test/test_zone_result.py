"""The one definition of a zone's result (issue 18): the rule, the site's filter keys, the task database's record."""
import json
import sqlite3

import pytest

from inventory_assessment import zone_result as zr
from inventory_assessment.cli import main
from inventory_assessment.epc import decode_epc, sgtin96_hex

# two product types per zone, three items each (SGTIN-96; the SKU is the GTIN-14)
A1 = [sgtin96_hex("8410000", "000001", s) for s in range(3)]
A2 = [sgtin96_hex("8410000", "000002", s) for s in range(3)]
B1 = [sgtin96_hex("9788400", "000051", s) for s in range(3)]
GTIN_A1, GTIN_A2, GTIN_B1 = (decode_epc(x[0]).sku for x in (A1, A2, B1))
STRANGER = sgtin96_hex("5000000", "000009", 1)   # no zone lists its product


def _filters():
    return {"a": zr.ZoneFilter(products=frozenset({GTIN_A1, GTIN_A2})),
            "b": zr.ZoneFilter(products=frozenset({GTIN_B1}))}


def test_own_items_are_the_raw_items_of_the_zone_s_products_and_the_rest_names_its_zone():
    f = _filters()
    # zone a reads its own items but one, and two of zone b through the rack; zone b reads its items and one of a
    inputs = [zr.ZoneInput("a", True, frozenset(A1 + A2[:2] + B1[:2] + [STRANGER]), f["a"]),
              zr.ZoneInput("b", False, frozenset(B1 + A1[:1]), f["b"])]
    a, b = zr.zone_results(inputs)
    assert (a.filter, len(a.raw), len(a.own), len(a.other)) == ("products", 8, 5, 3)
    assert a.other == {B1[0]: "b", B1[1]: "b", STRANGER: ""}
    assert set(a.own) == set(A1 + A2[:2]) and a.reference is None and a.accuracy_pct is None
    assert (len(b.raw), len(b.own), b.other) == (4, 3, {A1[0]: "a"})
    # the item read from both zones is in both raw sets, and counts as zone a's own only
    assert A1[0] in a.own and A1[0] in b.raw and A1[0] not in b.own


def test_a_code_that_is_not_hex_is_read_but_belongs_to_no_zone():
    (a,) = zr.zone_results([zr.ZoneInput("a", True, frozenset(A1[:1] + ["not-an-epc"]), _filters()["a"])])
    assert a.own == (A1[0],) and a.other == {"not-an-epc": ""}


def test_accuracy_against_a_reference_is_found_over_expected_in_percent():
    f = _filters()
    (a,) = zr.zone_results([zr.ZoneInput("a", True, frozenset(A1 + A2[:2]), f["a"])],
                           references={"a": frozenset(A1 + A2)})
    assert (a.found, len(a.reference), a.missing) == (5, 6, (A2[2],))
    assert a.accuracy_pct == pytest.approx(100 * 5 / 6)
    assert a.counts()["accuracy_pct"] == 83.33   # percent, not a fraction


def test_the_expected_list_filters_when_the_zone_lists_no_products_and_is_its_reference():
    expected = zr.ZoneFilter(expected=frozenset(A1))
    (a,) = zr.zone_results([zr.ZoneInput("a", True, frozenset(A1[:2] + B1), expected)])
    assert (a.filter, len(a.own), len(a.other), a.found, a.missing) == ("expected", 2, 3, 2, (A1[2],))
    assert a.counts()["accuracy_pct"] == 66.67


def test_a_zone_without_a_filter_says_so_and_has_no_own_items():
    (z,) = zr.zone_results([zr.ZoneInput("z", True, frozenset(A1), zr.ZoneFilter())])
    assert z.filter == "none" and z.own is None and z.counts()["items_own"] is None
    assert "not this zone's stock" in z.note and z.counts()["items_raw"] == 3


def test_site_keys_are_validated_naming_the_file_and_key(tmp_path):
    where = "site.yaml: zones[0]"
    f = zr.parse_zone_filter({"products": [GTIN_A1, GTIN_A2[1:]]}, str(tmp_path), where)
    assert f.products == frozenset({GTIN_A1, GTIN_A2})   # a GTIN-13 is its GTIN-14
    with pytest.raises(zr.ZoneFilterError, match=r"zones\[0\]: products\[0\]: .*quoted"):
        zr.parse_zone_filter({"products": [int(GTIN_A1)]}, str(tmp_path), where)
    bad_check = GTIN_A1[:-1] + str((int(GTIN_A1[-1]) + 1) % 10)
    with pytest.raises(zr.ZoneFilterError, match=r"products\[0\]: expected a GTIN"):
        zr.parse_zone_filter({"products": [bad_check]}, str(tmp_path), where)
    with pytest.raises(zr.ZoneFilterError, match="non-empty list"):
        zr.parse_zone_filter({"products": []}, str(tmp_path), where)
    (tmp_path / "a.csv").write_text("epc,name\n" + "\n".join(f"{e},pullover" for e in A1) + "\n", encoding="utf-8")
    assert zr.parse_zone_filter({"expected": "a.csv"}, str(tmp_path), where).expected == frozenset(A1)
    (tmp_path / "bad.csv").write_text(f"epc\n{A1[0]}\nnot-hex!\n")
    with pytest.raises(zr.ZoneFilterError, match=r"bad.csv: line 3: column 'epc'"):
        zr.parse_zone_filter({"expected": "bad.csv"}, str(tmp_path), where)
    with pytest.raises(zr.ZoneFilterError, match="missing.csv: cannot read"):
        zr.parse_zone_filter({"expected": "missing.csv"}, str(tmp_path), where)


def test_the_task_database_record_gives_the_same_results_and_the_cli_prints_them(tmp_path, capsys):
    f = _filters()
    inputs = [zr.ZoneInput("a", True, frozenset(A1 + B1[:1]), f["a"]), zr.ZoneInput("b", True, frozenset(B1), f["b"])]
    path = tmp_path / "tasks.sqlite"
    with sqlite3.connect(path) as db:
        db.executescript(zr.SCHEMA)
        zr.save_task_zones(db, 4, [(z.zone, z.selected, "SUCCEEDED", sorted(z.raw), z.filter.to_json())
                                   for z in inputs])
    with sqlite3.connect(path) as db:
        loaded = zr.task_zone_results(db, 4)
        assert zr.task_zone_results(db, 5) == []
    assert [r.counts() for r in loaded] == [r.counts() for r in zr.zone_results(inputs)]
    gt = tmp_path / "gt.csv"
    gt.write_text("epc,zone,x,y,z\n" + "".join(f"{e},a,0,0,0\n" for e in A1 + A2) +
                  "".join(f"{e},b,0,0,0\n" for e in B1))
    assert main(["zones", "--robot-db", str(path), "--task", "4", "--ground-truth", str(gt), "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["zone"], r["items_raw"], r["items_own"], r["items_other"], r["found"], r["expected"],
             r["accuracy_pct"]) for r in rows] == [("a", 4, 3, 1, 3, 6, 50.0), ("b", 3, 3, 0, 3, 3, 100.0)]
    assert main(["zones", "--robot-db", str(path), "--task", "5"]) == 2  # bad input: one line, exit 2
    assert "recorded no zones" in capsys.readouterr().err


def test_export_writes_the_store_reports_of_a_task(tmp_path, capsys):
    f = _filters()
    path = tmp_path / "tasks.sqlite"
    with sqlite3.connect(path) as db:
        db.executescript(zr.SCHEMA)
        db.execute('CREATE TABLE tasks (id INTEGER PRIMARY KEY, type TEXT, status TEXT, start REAL, "end" REAL, '
                   "wall_start REAL)")
        db.execute("CREATE TABLE inventories (task_id INTEGER, epc TEXT, first_seen REAL, zone TEXT)")
        db.execute("INSERT INTO tasks VALUES (4, 'INVENTORY', 'SUCCEEDED', 10.0, 70.0, 1797000000.0)")
        db.executemany("INSERT INTO inventories VALUES (4, ?, 12.0, 'a')", [(e,) for e in A1 + B1[:1]])
        a = zr.ZoneFilter(products=f["a"].products, expected=frozenset(A1 + A2))
        zr.save_task_zones(db, 4, [("a", True, "SUCCEEDED", A1 + B1[:1], a.to_json()),
                                   ("b", False, "SUCCEEDED", [], f["b"].to_json())])
    out = tmp_path / "out"
    assert main(["export", "--robot-db", str(path), "--task", "4", "--out", str(out)]) == 0
    assert "4 items, 3 missing, 1 in the wrong zone" in capsys.readouterr().out
    text = (out / "missing.csv").read_bytes().decode("utf-8")
    assert text.splitlines()[0] == "zone,epc,sku,against" and len(text.splitlines()) == 4
    items = (out / "items.csv").read_text(encoding="utf-8").splitlines()
    assert items[1].split(",")[4] == "2026-12-11T14:40:02+00:00"   # wall_start + 2 s, ISO 8601 UTC
    assert "<svg" in (out / "report.html").read_text(encoding="utf-8")
    assert main(["export", "--robot-db", str(path), "--task", "5", "--out", str(out)]) == 2


def test_assess_reads_a_robot_round_per_inventoried_zone_from_the_recorded_zones(tmp_path):
    from inventory_assessment.inputs import read_task_db
    from inventory_assessment.issues import IssueLog

    f = _filters()
    path = tmp_path / "tasks.sqlite"
    with sqlite3.connect(path) as db:
        db.executescript(zr.SCHEMA)
        db.execute("CREATE TABLE inventories (task_id INTEGER, epc TEXT, first_seen REAL, zone TEXT)")
        # B1[0] first seen from zone a (its first-sighting zone), read again while in zone b
        db.executemany("INSERT INTO inventories VALUES (4, ?, ?, ?)",
                       [(e, 1.0, "a") for e in A1 + B1[:1]] + [(e, 5.0, "b") for e in B1[1:]])
        zr.save_task_zones(db, 4, [("a", True, "SUCCEEDED", A1 + B1[:1], f["a"].to_json()),
                                   ("b", True, "SUCCEEDED", B1, f["b"].to_json()),
                                   ("c", False, "SUCCEEDED", A1, "{}")])
    rounds = {r.zone: r for r in read_task_db(str(path), IssueLog(), [4])}
    assert set(rounds) == {"a", "b"}   # the crossed zone c is no inventory round
    assert rounds["a"].epcs == set(A1 + B1[:1]) and rounds["b"].epcs == set(B1)
    assert rounds["b"].first_seen[B1[0]] == 1.0
