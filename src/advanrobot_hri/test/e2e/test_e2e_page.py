"""End to end: the page in headless Chromium (phone viewport) against the HRI server and the simulated demo_store
(issue 7 "Done when"): log in, detect a zone, start a short inventory, watch its progress, open its report; an
operator is refused the Administration pages and the admin-only tasks; the page reconnects by itself after the
link drops and after the server restarts. Screenshots: out/test-artifacts/hri/.
"""
import pytest

from tests.harness.plugin import wait_for

OPERATOR = ("operator", "operator-demo")
ADMIN = ("admin", "admin-demo")
pytestmark = pytest.mark.integration
# how many white pixels a canvas holds (a drawn map's free space; the camera's card): (selector) => count
WHITE_PIXELS = """(sel) => { const c = document.querySelector(sel); if (!c || !c.width) return 0;
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0;
  for (let i = 0; i < d.length; i += 4) if (d[i] > 250 && d[i + 1] > 250 && d[i + 2] > 250) n += 1; return n; }"""


class Recorder:
    def __init__(self, rospy, topic, msg_type):
        self.msgs = []
        self.sub = rospy.Subscriber(topic, msg_type, self.msgs.append, queue_size=20)

    def close(self):
        self.sub.unregister()


def test_operator_runs_an_inventory_and_opens_its_report(ui, hri_stack):
    page = ui.page
    ui.login(*OPERATOR)
    ui.wait_link()
    # Home: battery from the simulated base, network latency, e-stop from the task manager, current task idle
    page.wait_for_function("() => /\\d+ %/.test(document.querySelector('[data-test=battery]').textContent)")
    page.wait_for_selector("[data-test=estop].good")
    assert "free" in page.inner_text("[data-test=task]")   # plain words: no IDLE
    ui.shot("01-home-phone")

    ui.go("inventory")
    assert "Step 1 of 6" in page.inner_text(".guide-now")
    page.click("[data-test=detect-zone]")
    page.wait_for_selector("text=Detected zone zone_1", timeout=40000)
    assert "Step 2 of 6" in page.inner_text(".guide-now")
    ui.shot("02-inventory-zone-detected")
    page.click("[data-test=confirm-zone]")
    page.wait_for_selector(".zone-choice:not([hidden]) input[value=zone_1]")
    assert page.is_checked("input[value=zone_1]")
    assert page.is_disabled("input[value=zone_2]"), "an unmapped zone must not be selectable"
    assert "not mapped" in page.inner_text(".zone-choice")
    page.wait_for_selector("[data-test=start-inventory]:not([disabled])")
    assert "Step 5 of 6" in page.inner_text(".guide-now")
    ui.shot("03-inventory-zones-chosen")
    page.click("[data-test=start-inventory]")

    # progress: Mission block (items), Current area block (zone 1), the curve; then the result
    page.wait_for_selector(".mission-block")
    page.wait_for_selector("[data-test=current-zone]:has-text('zone_1')", timeout=60000)
    page.wait_for_function("() => Number(document.querySelector('[data-test=items]').textContent) > 0",
                           timeout=90000)
    # the zone's map (OccupancyGrid PNG-compressed through the server) drawn on the canvas: its free cells are white
    page.wait_for_function(f"(sel) => ({WHITE_PIXELS})(sel) > 2000", arg="#view-inventory canvas.map",
                           timeout=30000)
    ui.shot("04-inventory-progress")
    page.wait_for_selector("[data-test=open-report]", timeout=150000)
    status = page.inner_text("[data-test=mission-status]")
    items = int(page.inner_text("[data-test=items]"))
    ui.shot("05-inventory-done")
    assert status == "done", page.inner_text("#view-inventory")   # plain words for SUCCEEDED
    row = hri_stack.query("SELECT * FROM tasks WHERE type = 'INVENTORY' ORDER BY id DESC LIMIT 1")[0]
    assert row["status"] == "SUCCEEDED" and row["items"] == items > 0
    assert row["requested_by"] == "operator"

    page.click("[data-test=open-report]")
    report = page.wait_for_selector("[data-test=task-report]")
    assert f"Task {row['id']}: inventory" in report.inner_text()
    assert page.inner_text("[data-field=items]") == str(items)
    assert page.inner_text("[data-field=status]") == "done"
    assert "zone_1" in page.inner_text("#view-reports")
    ui.shot("06-report-task")
    ui.go("reports/tasks")
    page.wait_for_selector(f"tr[data-task='{row['id']}']")
    page.click("text=Columns")
    page.uncheck("input[data-column=items]")
    assert "Items" not in page.inner_text("thead")
    page.check("input[data-column=items]")
    ui.go("reports/maps")
    page.wait_for_selector("tr[data-zone=zone_2]:has-text('not mapped')")
    ui.shot("07-report-maps")
    page.set_viewport_size({"width": 1280, "height": 800})   # the same page on a desktop: guide beside the procedure
    ui.go("recognition")
    page.wait_for_selector("[data-test=detect-zone]")
    guide, work = page.locator("aside.guide").bounding_box(), page.locator("section.detector").bounding_box()
    assert guide["x"] > work["x"] + work["width"] - 1, "on a desktop the guide sits beside the procedure"
    ui.shot("07b-recognition-desktop")
    ui.check_no_js_errors()


def test_operator_is_refused_administration_and_admin_tasks(ui, hri_stack, ros_client):
    page = ui.page
    ui.login(*OPERATOR)
    ui.wait_link()
    assert not page.is_visible("nav.menu a[href='#/admin']"), "operators must not be offered Administration"
    ui.go("admin/wifi")
    assert "needs an administrator account" in page.inner_text("[data-test=admin-refused]")
    assert not page.query_selector("#w-ssid")
    ui.shot("08-operator-refused-admin")
    # the server refuses too: the REST settings and a HALT goal over the websocket
    status = page.evaluate("""async () => (await fetch('/api/settings/wifi', {method: 'PUT',
        headers: {'Content-Type': 'application/json', Authorization: 'Bearer ' + window.advanrobotApp.api.token},
        body: JSON.stringify({ssid: 'x', security: 'open', password: ''})})).status""")
    assert status == 403
    before = len(hri_stack.query("SELECT id FROM tasks"))
    page.evaluate("() => window.advanrobotApp.startTask(4, {})")   # HALT
    page.wait_for_selector(".toast.error")
    assert len(hri_stack.query("SELECT id FROM tasks WHERE type = 'HALT'")) == 0
    assert len(hri_stack.query("SELECT id FROM tasks")) == before
    ui.check_no_js_errors()

    ui.logout()
    ui.login(*ADMIN)   # same browser: the admin gets the tools
    ui.go("admin/operation")
    page.wait_for_selector("#o-th_twist")
    page.fill("#o-th_journey", "5")
    page.click("form button[type=submit]")
    assert "must be below the twist threshold" in page.inner_text(".field-error")
    ui.shot("09-admin-operation-validation")

    # teleoperation: the live camera on a canvas, the pad driving /teleop/cmd_vel, stopped by the operator
    from geometry_msgs.msg import Twist

    cmd_vel = Recorder(ros_client, "/teleop/cmd_vel", Twist)  # the pad's input of the twist_mux
    try:
        ui.go("admin/teleop")
        page.click("text=Start teleoperation")
        page.wait_for_selector("text=Camera 640×480", timeout=30000)
        # a zone's white QR card is in view (zone 1's at the start, zone 2's at the end of zone 1)
        page.wait_for_function(f"(sel) => ({WHITE_PIXELS})(sel) > 1000", arg="canvas.camera")
        forward = page.locator(".pad-btn[data-dir=forward]")
        wait_for(lambda: forward.dispatch_event("pointerdown") or any(m.linear.x > 0.05 for m in cmd_vel.msgs), 30,
                 period_s=0.5, what="the pad's forward command on /teleop/cmd_vel")
        forward.dispatch_event("pointerup")
        ui.shot("09b-admin-teleoperation")
        page.click("text=Stop teleoperation")
        page.wait_for_selector("text=Teleoperation succeeded", timeout=30000)
    finally:
        cmd_vel.close()
    row = hri_stack.query("SELECT * FROM tasks WHERE type = 'TELEOP' ORDER BY id DESC LIMIT 1")[0]
    assert (row["status"], row["requested_by"]) == ("SUCCEEDED", "admin")
    ui.check_no_js_errors()


def test_page_reconnects_and_resubscribes(ui, hri_stack, ros_client):
    from actionlib_msgs.msg import GoalID
    from std_msgs.msg import Bool

    page = ui.page
    live = []

    def route(ws):  # the Wi-Fi link: every socket goes through here, so the test can cut it
        live.append((ws, ws.connect_to_server()))

    page.route_web_socket("**/rosbridge*", route)
    ui.login(*OPERATOR)
    ui.wait_link()
    estop = ros_client.Publisher("/emergency_stop", Bool, queue_size=1, latch=True)
    cancels = Recorder(ros_client, "/task_manager/cancel", GoalID)
    try:
        # 1. the link drops (Wi-Fi): the page says so, reconnects with backoff and subscribes again
        page_side, server_side = live[-1]
        server_side.close()
        page_side.close()
        ui.wait_link("reconnecting", timeout_s=10)
        assert "reconnecting" in page.inner_text("#banner")
        ui.shot("10-reconnecting")
        ui.wait_link("connected", timeout_s=30)
        assert len(live) >= 2
        estop.publish(Bool(data=True))
        page.wait_for_selector("[data-test=estop]:has-text('PRESSED')", timeout=20000)
        # ... and the home page brings the procedure for a pressed emergency stop (Guidelines, in context)
        page.wait_for_selector("[data-guide=emergency_stop]")
        ui.shot("10b-estop-pressed-guide")
        estop.publish(Bool(data=False))
        page.wait_for_selector("[data-test=estop]:has-text('released')", timeout=20000)
        page.wait_for_selector("[data-guide=emergency_stop]", state="detached")
        # ... and advertises again: a cancel from the page reaches ROS
        # (sent again until it arrives: the first may go out before ROS has connected the new publisher to us)
        wait_for(lambda: page.evaluate("() => window.advanrobotApp.cancelAllTasks()") or cancels.msgs, 60,
                 period_s=0.5, what="the page's cancel on /task_manager/cancel after reconnecting")

        # 2. the server restarts: its sessions are gone, so the page asks to log in again, then is back
        hri_stack.stop_hri()
        ui.wait_link("reconnecting", timeout_s=15)
        hri_stack.hri()
        page.wait_for_selector("form.login", timeout=40000)
        assert "log in" in page.inner_text("form.login").lower()
        ui.shot("11-after-server-restart")
        ui.login(*OPERATOR)
        ui.wait_link()
        estop.publish(Bool(data=True))
        page.wait_for_selector("[data-test=estop]:has-text('PRESSED')", timeout=20000)
        ui.check_no_js_errors()
    finally:
        estop.publish(Bool(data=False))
        estop.unregister()
        cancels.close()
