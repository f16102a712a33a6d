"""The operators' view (issue 17, item 7) in headless Chromium at phone (390x844) and desktop size, against the real
server with its fakes (no ROS): wall-clock history dates (never 1970), a phone layout without hidden overflow (the
menu wraps, a wide table says it scrolls), plain words instead of internal codes, latency colours, the guided drive
to the zone's QR code when detection finds no code, and a failed task showing why instead of an item list."""
import contextlib
import pathlib

import pytest

from tests.harness.plugin import wait_for

ROOT = pathlib.Path(__file__).resolve().parents[4]
WEB = ROOT / "src/advanrobot_hri/web"
CHROMIUM = "/usr/bin/chromium"
WALL = 1_797_000_000.0   # 2026-12-10, a wall-clock start
SIZES = {"phone": {"width": 390, "height": 844}, "desktop": {"width": 1280, "height": 800}}
INTERNAL = ("DISPATCH", "CROSS", "SWITCH_MAP", "Table 5.3", "SUCCEEDED", "ABORTED")
FAILURE = "localisation lost in zone_1: the robot could not find where it is"


def _database(path):
    """Three tasks: one with its wall-clock start, one recorded in simulation before tasks had one (its start is
    sim seconds: 722 s), one that failed with its reason."""
    from inventory_assessment.epc import sgtin96_hex
    from task_manager.db import TaskDatabase

    db = TaskDatabase(str(path))
    good = db.create_task("INVENTORY", "zone_1", ["zone_1", "zone_2"], "operator", 100.0, wall_start_s=WALL)
    db.add_reads(good, [(sgtin96_hex("8410000", "000001", s), 101.0, "a1", -50.0) for s in range(3)],
                 (1.0, 2.0, 0.0), "zone_1")
    db.finish_task(good, "SUCCEEDED", "done", 160.0, 20.0)
    old = db.create_task("RECOGNITION", "zone_1", ["zone_1"], "operator", 722.0)
    db.finish_task(old, "SUCCEEDED", "done", 800.0, 5.0)
    failed = db.create_task("INVENTORY", "zone_1", ["zone_1"], "operator", 200.0, wall_start_s=WALL + 3600)
    db.add_reads(failed, [(sgtin96_hex("8410000", "000001", s), 201.0, "a1", -50.0) for s in range(10, 14)],
                 (1.0, 2.0, 0.0), "zone_1")
    db.finish_task(failed, "FAILED", FAILURE, 230.0, 2.0)
    db.close()
    return good, old, failed


def _detect_no_code(_request):
    from advanrobot_msgs.srv import DetectZoneResponse

    return DetectZoneResponse(status=DetectZoneResponse.NO_CODE, message="No QR code in view.")


@pytest.fixture(scope="module")
def served(tmp_path_factory, serve_fakes):
    from advanrobot_hri import mock

    work = tmp_path_factory.mktemp("hri_operator_e2e")
    tasks = _database(work / "tasks.sqlite")
    backend = mock.FakeBackend(services={"/detect_zone": ("advanrobot_msgs/DetectZone", _detect_no_code)})
    with serve_fakes(lambda port, origin: mock.make_services(str(work), web_dir=str(WEB), backend=backend, port=port,
                                                             allowed_origins=[origin])) as (origin, _services):
        yield origin, tasks, backend


@pytest.fixture(scope="module")
def chromium(served):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield browser
        browser.close()


@pytest.fixture(params=sorted(SIZES))
def page(request, served, chromium):
    url, _tasks, _backend = served
    context = chromium.new_context(base_url=url, viewport=SIZES[request.param])
    context.set_default_timeout(30000)
    pg = context.new_page()
    pg.errors = []
    pg.on("pageerror", lambda exc: pg.errors.append(str(exc)))
    pg.size = request.param
    yield pg
    with contextlib.suppress(Exception):
        out = ROOT / "out/test-artifacts/hri"
        out.mkdir(parents=True, exist_ok=True)
        pg.screenshot(path=str(out / f"operator-{request.node.name}.png"), full_page=True)
    context.close()


def _login(page, user="operator"):
    page.goto("/")
    page.fill("#login-user", user)
    page.fill("#login-pass", f"{user}-demo")
    page.click("form.login button[type=submit]")
    page.wait_for_selector("#view-home")


def _no_horizontal_overflow(page):
    width = page.evaluate("() => [document.documentElement.scrollWidth, window.innerWidth]")
    assert width[0] <= width[1], f"the page is {width[0]} px wide in a {width[1]} px window"


def test_history_dates_are_wall_clock_and_the_table_fits_or_says_it_scrolls(page, served):
    _url, (good, old, failed), _backend = served
    _login(page)
    page.goto("/#/reports/tasks")
    page.wait_for_selector(f"tr[data-task='{good}']")
    rows = {t: page.locator(f"tr[data-task='{t}'] td").all_inner_texts() for t in (good, old, failed)}
    text = page.inner_text("#view-reports")
    assert "1970" not in text
    assert any("2026" in c for c in rows[good]), rows[good]
    assert "date unknown" in rows[old], rows[old]
    assert any(FAILURE in c for c in rows[failed]), rows[failed]   # a failed task says why in the history
    for word in INTERNAL:
        assert word not in text, word
    _no_horizontal_overflow(page)
    wrap = page.evaluate("() => { const w = document.querySelector('.table-wrap');"
                         " return [w.scrollWidth, w.clientWidth]; }")
    if wrap[0] > wrap[1] + 1:   # wider than the phone: the hint says so, visibly
        page.wait_for_selector("[data-test=scroll-hint]", state="visible")
    assert not page.errors, page.errors


def test_the_menu_is_all_visible(page):
    _login(page, "admin")
    links = page.evaluate("() => [...document.querySelectorAll('nav.menu a')].filter((a) => a.offsetParent)"
                          ".map((a) => { const r = a.getBoundingClientRect();"
                          " return [a.textContent, r.left, r.right]; })")
    assert len(links) >= 5
    for name, left, right in links:
        assert left >= 0 and right <= SIZES[page.size]["width"], (name, left, right)
    _no_horizontal_overflow(page)
    page.goto("/#/admin")
    page.wait_for_selector("#view-admin")
    assert not page.errors, page.errors


def test_plain_words_in_the_settings_and_status(page):
    _login(page, "admin")
    page.goto("/#/admin/operation")
    page.wait_for_selector("#view-admin")
    page.wait_for_selector("#o-configuration", state="attached")
    text = page.inner_text("body")
    assert "How the robot reacts to new items" in text
    assert "Table 5.3" not in text
    bar = page.evaluate("""() => {
      const app = window.advanrobotApp;
      app.status.set({summary: {task: {state: 'RUNNING', task_type: 'INVENTORY', message: '', items: 3}}});
      return document.getElementById('statusbar').innerText; }""")
    assert "inventory working" in bar and "RUNNING" not in bar and "INVENTORY" not in bar
    assert not page.errors, page.errors


@pytest.mark.parametrize("latency_ms, colour", [(120, "good"), (900, "warn"), (2900, "bad")])
def test_the_network_pill_colours_by_latency(page, latency_ms, colour):
    _login(page)
    page.wait_for_function("() => window.advanrobotApp.status.link === 'connected'")
    pill = page.evaluate("""(ms) => {
      window.advanrobotApp.status.set({latencyMs: ms});
      const el = document.querySelector('[data-test=network]');
      return [el.className, el.innerText]; }""", latency_ms)
    assert colour in pill[0].split(), pill
    assert not ({"good", "warn", "bad"} - {colour}) & set(pill[0].split()), pill
    if latency_ms == 2900:
        assert "2.9 s" in pill[1]


def test_an_operator_away_from_a_qr_code_gets_a_guided_drive(page, served):
    _url, _tasks, backend = served
    _login(page)
    page.goto("/#/inventory")
    page.wait_for_selector("[data-test=detect-zone]")
    page.wait_for_function("() => window.advanrobotApp.status.link === 'connected'")
    page.click("[data-test=detect-zone]")
    page.click("[data-test=drive-to-code]")
    guide = page.wait_for_selector("[data-test=guided-drive]")
    assert "Drive to the zone's QR code" in guide.inner_text()
    published = len(backend.published)
    forward = page.locator("[data-test=guided-drive] .pad-btn[data-dir=forward]")
    forward.scroll_into_view_if_needed()
    box = forward.bounding_box()
    assert box and box["x"] >= 0 and box["x"] + box["width"] <= SIZES[page.size]["width"]
    forward.dispatch_event("pointerdown")
    forward.dispatch_event("pointerup")
    # the pad's twists reached the backend through the access list (an operator may, within its bounds)
    wait_for(lambda: len(backend.published) > published, 10, what="the pad's twist on /teleop/cmd_vel")
    assert {topic for topic, _msg in backend.published[published:]} == {"/teleop/cmd_vel"}
    _no_horizontal_overflow(page)
    assert not page.errors, page.errors


def test_a_failed_task_shows_why_not_its_items(page, served):
    _url, (_good, _old, failed), _backend = served
    _login(page)
    page.goto(f"/#/reports/task/{failed}")
    reason = page.wait_for_selector("[data-test=failure-reason]")
    assert FAILURE in reason.inner_text()
    assert page.locator("[data-test=zone-results]").count() == 0
    assert "items identified over time" not in page.inner_text("#view-reports").lower()
    assert "1970" not in page.inner_text("[data-field=started_at]")
    _no_horizontal_overflow(page)
    assert not page.errors, page.errors
