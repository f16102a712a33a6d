"""Fixtures of the end-to-end tests of the page: the simulated demo_store with the inventory stack, the HRI
server, and headless Chromium driven by Playwright.

The stack comes up once per module (the simulator, navigation stand-ins and managers take tens of seconds to
start on two shared cores) through the harness master (`ros_master.spawn`, the process handles `spawn` uses),
and is torn down, parameters included, at the end of the module. The simulator publishes /clock itself
(sim.launch sets /use_sim_time), so the harness's `sim_time` clock helper is not used: two /clock publishers
would fight.

The site is demo_store's site.yaml with zone 1 mapped beforehand (world_to_map and two waypoints along its
aisle), so an inventory of zone 1 runs without a recognition first and takes seconds of wall time at rtf 10.
"""
import contextlib
import pathlib
import shutil
import sqlite3
import subprocess
import sys
import threading

import pytest
import yaml

from tests.harness.master import free_port
from tests.harness.plugin import _reset_params, wait_for

ROOT = pathlib.Path(__file__).resolve().parents[4]
WEB = ROOT / "src/advanrobot_hri/web"
ARTIFACTS = ROOT / "out/test-artifacts/hri"
CHROMIUM = "/usr/bin/chromium"
PHONE = {"width": 390, "height": 844}
SIM_ARGS = ["sim:=true", "world:=demo_store", "rtf:=10", "laser_rate:=10", "camera_rate:=2", "readers:=reader_1"]
ZONE_1_WAYPOINTS = [{"x": 2.4, "y": 1.1, "yaw": 0.0}, {"x": 3.6, "y": 1.1, "yaw": 0.0}]


def _missing():
    if not shutil.which(CHROMIUM):
        return f"{CHROMIUM} is not installed (Debian's chromium, installed by make setup)"
    if not (WEB / "node_modules/roslib/build/roslib.min.js").is_file():
        return "roslib is not installed for the page: run npm ci --prefix src/advanrobot_hri/web"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install playwright==1.66.0)"
    return None


def write_site(site_dir):
    """demo_store's site with zone 1 mapped (map of the world, two waypoints along the aisle)."""
    site_dir.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "src/advanrobot_sim/sites/demo_store/site.yaml", site_dir / "site.yaml")
    zone = site_dir / "zones" / "zone_1"
    zone.mkdir(parents=True)
    subprocess.run([sys.executable, str(ROOT / "src/advanrobot_sim/nodes/world_to_map"), "--world", "demo_store",
                    "--out", str(zone)], check=True, capture_output=True, timeout=60)
    (zone / "waypoints.yaml").write_text(yaml.safe_dump({"zone": "zone_1", "frame_id": "map",
                                                         "recorded_at": "2026-12-13T20:00:00Z",
                                                         "waypoints": ZONE_1_WAYPOINTS}))
    return site_dir


class HriStack:
    """The processes of the module; `hri()` (re)starts the HRI server on the same port."""

    def __init__(self, master, rospy, work):
        self.master, self.rospy, self.work = master, rospy, work
        self.procs = []
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.db_path = work / "tasks.sqlite"
        self.users_file = work / "users.yaml"
        self.server = None

    def spawn(self, argv, name):
        proc = self.master.spawn(argv, name=name)
        self.procs.append(proc)
        return proc

    def start(self):
        from advanrobot_hri.users import write_demo_users

        write_demo_users(str(self.users_file))
        site = write_site(self.work / "site")
        # everything starts at once (two shared cores: waiting for each in turn costs tens of seconds); sim time is
        # set first so that no node of the second launch starts on wall time before the simulator's launch sets it
        self.rospy.set_param("/use_sim_time", True)
        self.spawn(["roslaunch", "advanrobot_bringup", "robot.launch", *SIM_ARGS], "robot")
        # configuration B (stop, no twist, Table 5.3) keeps the page's short inventory quick; rfid_driven_nav stays
        # idle (never turns the robot) until the mission manager activates it in a zone.
        self.spawn(["roslaunch", "advanrobot_bringup", "inventory.launch", "sim:=true", f"site_dir:={site}",
                    f"map_file:={site}/zones/zone_1/map.yaml", f"db_path:={self.db_path}",
                    f"bag_dir:={self.work / 'bags'}", f"store_dir:={self.work / 'live'}", "configuration:=B",
                    "hri:=false"], "inventory")
        self.hri(wait=False)
        for service in ("/detect_zone", "/change_map", "/rfid_driven_nav/activate"):
            self.rospy.wait_for_service(service, timeout=120)
        self.wait_hri()

    def hri(self, wait=True):
        """Start the HRI server (and wait until it answers)."""
        self.server = self.spawn(["rosrun", "advanrobot_hri", "hri_server", "_bind_address:=127.0.0.1",
                                  f"_port:={self.port}", f"_users_file:={self.users_file}",
                                  f"_db_path:={self.db_path}", f"_settings_file:={self.work / 'settings.yaml'}"],
                                 "hri_server")
        if wait:
            self.wait_hri()
        return self.server

    def wait_hri(self):
        import urllib.error
        import urllib.request

        def up():
            assert self.server.running(), f"hri_server exited:\n{self.server.log_tail(30)}"
            try:
                with urllib.request.urlopen(f"{self.url}/api/guidelines", timeout=2):
                    return True
            except urllib.error.HTTPError:
                return True   # it answers (401 without a session)
            except OSError:
                return False

        wait_for(up, 90, period_s=0.2, what="hri_server answering")

    def stop_hri(self):
        self.server.stop()
        self.procs.remove(self.server)
        self.server = None

    def query(self, sql, *args):
        with contextlib.closing(sqlite3.connect(self.db_path)) as db:
            db.row_factory = sqlite3.Row
            return [dict(r) for r in db.execute(sql, args)]

    def close(self):
        for proc in reversed(self.procs):
            proc.stop()
        self.procs.clear()


@pytest.fixture(scope="module")
def hri_stack(request, ros_master, ros_client, tmp_path_factory):
    missing = _missing()
    if missing:
        pytest.skip(missing)
    stack = HriStack(ros_master, ros_client, tmp_path_factory.mktemp("hri_e2e"))
    try:
        stack.start()
        yield stack
    finally:
        stack.close()
        _reset_params(ros_client, request.config)


@pytest.fixture(scope="module")
def browser(hri_stack):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield chromium
        chromium.close()


class Ui:
    """The page under test and the helpers of the tests (tests cannot import each other or conftest)."""

    def __init__(self, page, stack):
        self.page, self.stack = page, stack
        self.errors = []
        page.on("pageerror", lambda exc: self.errors.append(str(exc)))
        page.on("console", self._on_console)

    def _on_console(self, msg):
        # the server's CSP (no inline script or style): a violation is reported on the console only
        if msg.type == "error" and "Content Security Policy" in msg.text:
            self.errors.append(f"CSP: {msg.text}")

    def check_no_js_errors(self):
        assert not self.errors, f"JavaScript errors or CSP violations in the page: {self.errors}"

    def shot(self, name):
        """A screenshot kept as a test artifact (out/test-artifacts/hri/<name>.png)."""
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        self.page.screenshot(path=str(ARTIFACTS / f"{name}.png"), full_page=True)

    def login(self, username, password):
        self.page.goto("/")
        self.page.fill("#login-user", username)
        self.page.fill("#login-pass", password)
        self.page.click("form.login button[type=submit]")
        self.page.wait_for_selector("#view-home")

    def logout(self):
        self.page.click("#logout")
        self.page.wait_for_selector("form.login")

    def wait_link(self, state="connected", timeout_s=30):
        self.page.wait_for_function("(s) => window.advanrobotApp.status.link === s", arg=state,
                                    timeout=timeout_s * 1000)

    def go(self, view):
        self.page.goto(f"/#/{view}")
        self.page.wait_for_selector(f"#view-{view.split('/')[0]}")


@pytest.fixture
def ui(browser, hri_stack, request):
    context = browser.new_context(viewport=PHONE, base_url=hri_stack.url)
    context.set_default_timeout(30000)
    helper = Ui(context.new_page(), hri_stack)
    yield helper
    with contextlib.suppress(Exception):  # the last state of the page, also when the test failed
        helper.shot(f"{request.node.name}-last")
    context.close()


@pytest.fixture(scope="session")
def require_browser():
    """Skips the test, saying what to install, when chromium, the page's roslib or Playwright is missing."""
    missing = _missing()
    if missing:
        pytest.skip(missing)


@contextlib.contextmanager
def _serving(make_services):
    """The interface's app with fakes on uvicorn in a thread, on a free loopback port; yields (origin, services).

    `make_services(port, origin)` builds the HriServices: the server answers only the Host of its allowed origins
    (issue 17), so they must name the port it listens on.
    """
    import socket

    import uvicorn

    from advanrobot_hri import server

    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    origin = f"http://127.0.0.1:{port}"
    services = make_services(port, origin)
    srv = uvicorn.Server(server.uvicorn_config(server.create_app(services), services.config))
    thread = threading.Thread(target=srv.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    wait_for(lambda: srv.started, 30, what="the HRI server up")
    try:
        yield origin, services
    finally:
        srv.should_exit = True
        thread.join(10)
        sock.close()


@pytest.fixture(scope="session")
def serve_fakes(require_browser):
    """A context manager factory: `with serve_fakes(make_services) as (origin, services):` (see _serving)."""
    return _serving
