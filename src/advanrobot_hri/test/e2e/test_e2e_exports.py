"""The Reports view's task page in headless Chromium against the real server (its fakes, no ROS): the per-zone
results of zone_result, a zone without a filter said so, wall-clock dates, and the links to the store's exports,
which download as CSV with the page's session (issue 18)."""
import contextlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[4]
WEB = ROOT / "src/advanrobot_hri/web"
CHROMIUM = "/usr/bin/chromium"
WALL = 1_797_000_000.0


def _database(path):
    from inventory_assessment.epc import decode_epc, sgtin96_hex
    from inventory_assessment.zone_result import ZoneFilter
    from task_manager.db import TaskDatabase

    a = [sgtin96_hex("8410000", "000001", s) for s in range(4)]
    b = [sgtin96_hex("9788400", "000051", s) for s in range(3)]
    db = TaskDatabase(str(path))
    task = db.create_task("INVENTORY", "zone_1", ["zone_1", "zone_2", "zone_3"], "op", 100.0, wall_start_s=WALL)
    db.add_reads(task, [(e, 101.0, "a1", -50.0) for e in a[:3] + b[:1]], (1.0, 2.0, 0.0), "zone_1")
    db.save_task_zones(task, [
        ("zone_1", True, "SUCCEEDED", a[:3] + b[:1],
         ZoneFilter(products=frozenset({decode_epc(a[0]).sku}), expected=frozenset(a)).to_json()),
        ("zone_2", False, "SUCCEEDED", b[:1], ZoneFilter(products=frozenset({decode_epc(b[0]).sku})).to_json()),
        ("zone_3", True, "SUCCEEDED", a[:1], "{}")])
    db.finish_task(task, "SUCCEEDED", "done", 160.0, 20.0)
    db.close()
    return task


@pytest.fixture
def served(tmp_path, serve_fakes):
    from advanrobot_hri import mock

    task = _database(tmp_path / "tasks.sqlite")
    with serve_fakes(lambda port, origin: mock.make_services(str(tmp_path), web_dir=str(WEB), port=port,
                                                             allowed_origins=[origin])) as (origin, _services):
        yield origin, task


def test_the_task_page_shows_the_zone_results_and_links_the_exports(served):
    from playwright.sync_api import sync_playwright

    url, task = served
    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        context = chromium.new_context(base_url=url, accept_downloads=True)
        context.set_default_timeout(30000)
        page = context.new_page()
        errors = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        try:
            page.goto("/")
            page.fill("#login-user", "operator")
            page.fill("#login-pass", "operator-demo")
            page.click("form.login button[type=submit]")
            page.wait_for_selector("#view-home")
            page.goto(f"/#/reports/task/{task}")
            page.wait_for_selector("[data-test=zone-results] tr[data-zone=zone_1]")
            cells = page.locator("[data-test=zone-results] tr[data-zone=zone_1] td").all_inner_texts()
            assert cells == ["zone_1", "yes", "4", "3", "1", "4", "3", "1", "75.00"]
            crossed = page.locator("[data-test=zone-results] tr[data-zone=zone_2] td").all_inner_texts()
            assert crossed[:5] == ["zone_2", "crossed", "1", "1", "0"] and crossed[5:] == ["—"] * 4
            assert "zone_3: no product filter" in page.inner_text("[data-test=zone-results]")
            assert "1970" not in page.inner_text("[data-field=started_at]")
            links = page.locator("[data-test=task-exports] a")
            assert links.count() == 4
            with page.expect_download() as info:
                page.click("[data-test=task-exports] a:has-text('Items found')")
            download = info.value
            assert download.suggested_filename == f"task_{task}_items.csv"
            text = pathlib.Path(download.path()).read_text(encoding="utf-8")
            assert text.startswith("epc,sku,zone,read_in_zones,first_seen") and len(text.splitlines()) == 5
            assert not errors, errors
        finally:
            with contextlib.suppress(Exception):
                context.close()
            chromium.close()
