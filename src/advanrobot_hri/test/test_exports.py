"""The store's exports of a task through the REST server (issue 18): per-zone results, item / missing / wrong-zone
lists as CSV a spreadsheet opens, the HTML report with its plots; role-checked GET endpoints, wall-clock dates."""
import csv
import datetime
import io

import pytest
from fastapi.testclient import TestClient

from advanrobot_hri import mock, server
from inventory_assessment.epc import decode_epc, sgtin96_hex
from inventory_assessment.zone_result import ZoneFilter
from task_manager.db import TaskDatabase

A = [sgtin96_hex("8410000", "000001", s) for s in range(4)]   # zone_1's product
B = [sgtin96_hex("9788400", "000051", s) for s in range(3)]   # zone_2's product
WALL = 1_797_000_000.0   # the task's wall-clock start [s, UTC epoch]; its ROS times are sim times from 100 s


@pytest.fixture
def client(tmp_path):
    path = tmp_path / "tasks.sqlite"
    db = TaskDatabase(str(path))
    f1 = ZoneFilter(products=frozenset({decode_epc(A[0]).sku}), expected=frozenset(A))
    f2 = ZoneFilter(products=frozenset({decode_epc(B[0]).sku}))
    # task 1: zone_2 inventoried alone (its previous inventory: B[0..2])
    t1 = db.create_task("INVENTORY", "zone_2", ["zone_2"], "op", 10.0, wall_start_s=WALL - 86400)
    db.save_task_zones(t1, [("zone_2", True, "SUCCEEDED", B, f2.to_json())])
    db.finish_task(t1, "SUCCEEDED", "done", 50.0, 5.0)
    # task 2: zone_1 reads A[0..2] and B[0] through the rack; zone_2 reads B[1] and A[3], which is zone_1's and was
    # not read in zone_1: in the wrong zone. B[0] is zone_2's, read only from zone_1: in the wrong zone too.
    t2 = db.create_task("INVENTORY", "zone_1", ["zone_1", "zone_2"], "op", 100.0, wall_start_s=WALL)
    db.add_reads(t2, [(e, 101.0 + i, "a1", -50.0) for i, e in enumerate(A[:3] + B[:1])], (1.0, 2.0, 0.0), "zone_1")
    db.add_reads(t2, [(B[1], 130.0, "a2", -60.0), (A[3], 131.0, "a2", -61.0)], (3.0, 4.0, 0.0), "zone_2")
    db.save_task_zones(t2, [("zone_1", True, "SUCCEEDED", A[:3] + B[:1], f1.to_json()),
                            ("zone_2", True, "SUCCEEDED", [B[1], A[3]], f2.to_json())])
    db.finish_task(t2, "SUCCEEDED", "done", 160.0, 20.0)
    db.close()
    (tmp_path / "hri").mkdir()
    c = TestClient(server.create_app(mock.make_services(str(tmp_path / "hri"), db_path=str(path))))
    assert c.post("/api/login", json={"username": "operator", "password": "operator-demo"}).status_code == 200
    return c


def _csv(response):
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "text/csv; charset=utf-8"
    assert response.headers["content-disposition"].startswith("attachment; filename=")
    return list(csv.DictReader(io.StringIO(response.content.decode("utf-8"))))


def test_the_task_report_has_the_zone_results_and_wall_clock_dates(client):
    task = client.get("/api/tasks/2").json()
    assert [(z["zone"], z["items_raw"], z["items_own"], z["items_other"], z["expected"], z["found"],
             z["accuracy_pct"]) for z in task["zone_results"]] == [
        ("zone_1", 4, 3, 1, 4, 3, 75.0), ("zone_2", 2, 1, 1, None, None, None)]
    assert task["items_by_zone"] == {"zone_1": 3, "zone_2": 1}
    start = datetime.datetime.fromtimestamp(WALL, tz=datetime.timezone.utc).isoformat()
    assert task["started_at"] == start   # not 1970: the ROS (sim) start is 100 s


def test_item_missing_and_wrong_zone_exports_open_as_spreadsheets(client):
    items = _csv(client.get("/api/tasks/2/export/items.csv"))
    assert len(items) == 6 and list(items[0]) == ["epc", "sku", "zone", "read_in_zones", "first_seen", "count",
                                                  "best_rssi_dbm", "x_m", "y_m", "antenna"]
    by_epc = {r["epc"]: r for r in items}
    assert by_epc[A[0]]["zone"] == "zone_1" and by_epc[A[0]]["read_in_zones"] == "zone_1"
    assert by_epc[A[0]]["first_seen"] == datetime.datetime.fromtimestamp(WALL + 1.0, tz=datetime.timezone.utc) \
        .isoformat() and by_epc[A[0]]["x_m"] == "1.000"
    # zone_1 against its expected list; zone_2 (no expected list) against its previous inventory (task 1)
    missing = _csv(client.get("/api/tasks/2/export/missing.csv"))
    assert [(r["zone"], r["epc"], r["against"]) for r in missing] == [
        ("zone_1", A[3], "expected"), ("zone_2", B[0], "previous inventory"), ("zone_2", B[2], "previous inventory")]
    wrong = _csv(client.get("/api/tasks/2/export/wrong_zone.csv"))
    assert sorted((r["epc"], r["belongs_to"], r["seen_in"]) for r in wrong) == sorted(
        [(B[0], "zone_2", "zone_1"), (A[3], "zone_1", "zone_2")])


def test_the_html_report_has_its_plots_and_links_and_no_script(client):
    response = client.get("/api/tasks/2/report.html")
    assert response.status_code == 200 and response.headers["content-type"] == "text/html; charset=utf-8"
    page = response.text
    assert "<svg" in page and "<script" not in page.lower()
    assert "<th>accuracy [%]</th>" in page and "<td>75.00</td>" in page
    for name in ("items", "missing", "wrong_zone"):
        assert f'href="/api/tasks/2/export/{name}.csv"' in page
    assert "script-src" not in response.headers["content-security-policy"]


def test_exports_need_a_session_and_a_known_task_and_export(client):
    assert client.get("/api/tasks/99/export/items.csv").status_code == 404
    assert client.get("/api/tasks/2/export/secrets.csv").status_code == 422
    assert client.post("/api/tasks/2/export/items.csv").status_code == 405
    client.cookies.clear()
    for path in ("/api/tasks/2/export/items.csv", "/api/tasks/2/report.html"):
        assert client.get(path).status_code == 401
