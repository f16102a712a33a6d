"""The HTTP side hardened (issue 17, findings 2-5) against the in-memory fakes: Host and Origin checks, login
throttling per account and peer, body limits, binary frames, the static allow-list, security headers, no token in
the URL, TLS. The TestClient covers the app; a real uvicorn (the node's own uvicorn_config) in a thread covers
what only the server does: peer addresses and proxy headers, streamed bodies, websocket limits, TLS."""
import contextlib
import http.client
import json
import select
import socket
import ssl
import threading

import pytest
import uvicorn
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from advanrobot_hri import httpguard, mock, server, tls
from advanrobot_hri.config import ConfigError, HriConfig
from tests.harness.plugin import wait_for

EVIL = "http://evil.example"


def make_web(tmp_path):
    web = tmp_path / "web"
    (web / "js" / "views").mkdir(parents=True)
    (web / "css").mkdir()
    (web / "index.html").write_text("<html>advanrobot</html>")
    (web / "js" / "app.js").write_text("// app")
    (web / "js" / "views" / "home.js").write_text("// home")
    (web / "css" / "app.css").write_text("body {}")
    (web / "README.md").write_text("secret readme")
    (web / "package.json").write_text("{}")
    (web / "test").mkdir()
    (web / "test" / "x.test.js").write_text("// test")
    roslib = web / "node_modules" / "roslib" / "build"
    roslib.mkdir(parents=True)
    (roslib / "roslib.min.js").write_text("// roslib")
    (web / "node_modules" / "roslib" / "package.json").write_text("{}")
    return web


@pytest.fixture
def app(tmp_path):
    make_web(tmp_path)
    services = mock.make_services(str(tmp_path), login_max_failures=3)
    return TestClient(server.create_app(services)), services


def login(client, user="operator", **kwargs):
    response = client.post("/api/login", json={"username": user, "password": f"{user}-demo"}, **kwargs)
    assert response.status_code == 200, response.text
    return response.json()["token"]


# ---- finding 2: Origin and Host
def test_websocket_from_a_foreign_origin_is_refused_even_with_the_cookie(app):
    client, _services = app
    login(client)   # the cookie is in the client's jar, as in a browser
    for origin in (EVIL, "http://testserver:9999", "null", "https://testserver"):
        with pytest.raises(WebSocketDisconnect) as refused, \
                client.websocket_connect("/rosbridge", headers={"Origin": origin}):
            pass
        assert refused.value.code == httpguard.CLOSE_POLICY, origin
    with client.websocket_connect("/rosbridge", headers={"Origin": "http://testserver"}) as ws:
        ws.send_text(json.dumps({"op": "call_service", "id": "x", "service": "/missing"}))
        # the cookie authenticated it: the access list answers (refused, socket open), not close 4401
        answers = [json.loads(ws.receive_text()) for _ in range(2)]
        assert [a["op"] for a in answers] == ["status", "service_response"], answers


def test_state_changing_rest_calls_from_a_foreign_origin_are_refused(app):
    client, services = app
    admin = login(client, "admin")
    body = {"weekday": 0, "time": "08:00", "zones": ["a"]}
    for origin in (EVIL, "http://testserver:8081"):
        refused = client.post("/api/schedules", json=body, headers={"Origin": origin})
        assert refused.status_code == 403 and "not allowed" in refused.json()["detail"]
        assert client.put("/api/settings/wifi", json={"ssid": "x"}, headers={"Origin": origin}).status_code == 403
        assert client.delete("/api/schedules/1", headers={"Origin": origin}).status_code == 403
        assert client.post("/api/logout", headers={"Origin": origin}).status_code == 403
        assert client.post("/api/login", json={"username": "admin", "password": "admin-demo"},
                           headers={"Origin": origin}).status_code == 403
    assert services.reports.schedules() == []
    assert client.get("/api/session", headers={"Origin": EVIL}).status_code == 200   # reads are not state changes
    assert client.post("/api/schedules", json=body, headers={"Origin": "http://testserver"}).status_code == 201
    assert client.post("/api/schedules", json=body,
                       headers={"Authorization": f"Bearer {admin}"}).status_code == 201   # no Origin: no browser


def test_unknown_host_is_refused(app):
    client, _services = app
    for host in ("evil.example", "testserver.", "testserver:8080", "", "a/b"):
        response = client.get("/", headers={"Host": host})
        assert response.status_code == 400 and "Host" in response.json()["detail"], host
    with pytest.raises(WebSocketDisconnect), client.websocket_connect("/rosbridge",
                                                                      headers={"Host": "rebound.example"}):
        pass
    assert client.get("/").status_code == 200


def test_allowed_origins_parameter():
    cfg = HriConfig.from_mapping({})
    assert cfg.allowed_origins == ("http://127.0.0.1:8080", "http://localhost:8080")
    assert cfg.allowed_hosts == {"127.0.0.1:8080", "localhost:8080"}
    robot = HriConfig.from_mapping({"allowed_origins": "http://192.168.1.20:8080, https://Robot.Local:443",
                                    "port": 8443})
    assert robot.allowed_origins == ("http://192.168.1.20:8080", "https://robot.local")
    assert robot.allowed_hosts == {"192.168.1.20:8080", "robot.local", "robot.local:443"}
    wild = HriConfig.from_mapping({"bind_address": "0.0.0.0", "port": 80})
    assert "http://localhost" in wild.allowed_origins and "http://127.0.0.1" in wild.allowed_origins
    assert HriConfig.from_mapping({"bind_address": "::1"}).allowed_origins[0] == "http://[::1]:8080"
    for bad in (["http://a/path"], ["ftp://a"], ["http://user@a"], "http://", [3], 5, ["http://a b"]):
        with pytest.raises(ConfigError, match="~allowed_origins"):
            HriConfig.from_mapping({"allowed_origins": bad})
    with pytest.raises(ConfigError, match="~trusted_proxies"):
        HriConfig.from_mapping({"trusted_proxies": ["10.0.0.0/8"]})
    with pytest.raises(ConfigError, match="~tls_key_file"):
        HriConfig.from_mapping({"tls_cert_file": "/tmp/cert.pem"})


# ---- finding 5: files, headers, errors, the token out of the URL
def test_only_the_page_files_are_served(app):
    client, _services = app
    assert client.get("/static/js/app.js").text == "// app"
    assert client.get("/static/js/views/home.js").text == "// home"
    assert client.get("/static/css/app.css").status_code == 200
    assert client.get("/vendor/roslib.min.js").text == "// roslib"
    for path in ("/static/README.md", "/static/package.json", "/static/node_modules/roslib/build/roslib.min.js",
                 "/static/node_modules/roslib/package.json", "/static/test/x.test.js", "/static/index.html",
                 "/static/js/../README.md", "/static/js/%2e%2e/%2e%2e/package.json", "/static/",
                 "/vendor/package.json", "/node_modules/roslib/package.json"):
        response = client.get(path)
        assert response.status_code == 404, path
        assert "secret readme" not in response.text


PATHS = ["/static/%00", "/static/js/app.js%00.png", "/static/%2e%2e%2fusers.yaml", "/static/..%2f..%2fusers.yaml",
         "/static/%c0%ae%c0%ae/users.yaml", "/static/%ff%fe", "/static/" + "a" * 5000, "/static/" + "a/" * 2000,
         "/static/js/%5c..%5c..%5cREADME.md", "/%00", "/static/\u00e9\u6f22", "/static//etc/passwd",
         "/static/%252e%252e/README.md", "/static/js/app.js/", "/static/./js/app.js", "/api/%00",
         "/api/tasks/%00", "/api/tasks/99999999999999999999999", "/rosbridge", "/static/js/app.js?x=%00",
         "/static/%u002e", "/..", "/static/con", "/static/js/app.js;jsessionid=1", "/vendor/%00"]


@pytest.mark.parametrize("path", PATHS)
def test_path_fuzz_never_500_and_every_response_has_the_security_headers(app, path):
    client, services = app
    response = client.get(path)
    assert response.status_code < 500, (path, response.status_code, response.text[:200])
    assert "secret readme" not in response.text
    for name, value in httpguard.security_headers(services.config.allowed_origins):
        assert response.headers[name.decode()] == value.decode(), (path, name)


def test_security_headers_on_page_api_and_errors(app):
    client, _services = app
    for response in (client.get("/"), client.get("/api/session"), client.post("/api/login", json={}),
                     client.get("/", headers={"Host": "evil.example"})):
        csp = response.headers["content-security-policy"]
        assert "script-src 'self'" in csp and "unsafe-inline" not in csp and "frame-ancestors 'none'" in csp
        assert "connect-src 'self' ws://testserver;" in csp
        assert response.headers["x-frame-options"] == "DENY"
        assert response.headers["x-content-type-options"] == "nosniff"
        assert response.headers["referrer-policy"] == "no-referrer"


def test_the_real_page_has_no_inline_script_or_style():
    import html.parser
    import os

    class Page(html.parser.HTMLParser):
        def __init__(self):
            super().__init__()
            self.inline = []
            self.scripts = []

        def handle_starttag(self, tag, attrs):
            attrs = dict(attrs)
            self.inline += [f"{tag} {k}" for k in attrs if k.startswith("on") or k == "style"]
            if tag == "script":
                self.scripts.append(attrs.get("src"))
                if not attrs.get("src"):
                    self.inline.append("inline <script>")
            if tag == "style":
                self.inline.append("inline <style>")

    page = Page()
    with open(os.path.join(HriConfig.from_mapping({}).web_dir, "index.html"), encoding="utf-8") as f:
        page.feed(f.read())
    assert page.inline == []
    assert page.scripts == ["/vendor/roslib.min.js", "/static/js/app.js"]


def test_a_token_in_the_url_is_not_accepted(app):
    client, _services = app
    token = login(client)
    client.cookies.clear()
    with client.websocket_connect(f"/rosbridge?token={token}") as ws:
        ws.send_text(json.dumps({"op": "subscribe", "topic": "/task_manager/summary"}))
        reply = json.loads(ws.receive_text())
        assert reply["op"] == "status" and "not authenticated" in reply["msg"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_text()
        assert closed.value.code == server.CLOSE_UNAUTHORIZED
    assert client.get(f"/api/session?token={token}").status_code == 401


@pytest.mark.parametrize("authenticated", [True, False])
def test_binary_frame_gets_close_1003(app, authenticated):
    client, _services = app
    if authenticated:
        login(client)
    with client.websocket_connect("/rosbridge") as ws:
        ws.send_bytes(b"\x00\x01 not json")
        reply = json.loads(ws.receive_text())
        assert reply["op"] == "status" and "binary frames are not supported" in reply["msg"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_text()
        assert closed.value.code == server.CLOSE_UNSUPPORTED


def test_body_over_the_limit_is_413_before_parsing(app):
    client, services = app
    limit = services.config.max_incoming_bytes
    big = json.dumps({"username": "admin", "password": "x" * limit})
    response = client.post("/api/login", content=big, headers={"content-type": "application/json"})
    assert response.status_code == 413 and "max_incoming_bytes" in response.json()["detail"]
    assert client.post("/api/login", content=b"{}", headers={"content-length": "x1"}).status_code == 400


# ---- a real uvicorn with the node's settings
class LiveServer:
    def __init__(self, tmp_path, scheme="http", **config):
        make_web(tmp_path)
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.origin = f"{scheme}://127.0.0.1:{self.port}"
        self.services = mock.make_services(str(tmp_path), port=self.port, allowed_origins=[self.origin], **config)
        self.server = uvicorn.Server(server.uvicorn_config(server.create_app(self.services), self.services.config))
        self.thread = threading.Thread(target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True)
        self.thread.start()
        wait_for(lambda: self.server.started, 30, what="uvicorn started")

    def stop(self):
        self.server.should_exit = True
        self.thread.join(30)
        self.sock.close()

    def post_login(self, password, source="127.0.0.1", headers=None):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=20, source_address=(source, 0))
        try:
            conn.request("POST", "/api/login", json.dumps({"username": "admin", "password": password}),
                         {"content-type": "application/json", **(headers or {})})
            response = conn.getresponse()
            return response.status, response.read()
        finally:
            conn.close()


@pytest.fixture
def live(tmp_path):
    servers = []

    def start(**config):
        servers.append(LiveServer(tmp_path / str(len(servers)), **config))
        return servers[-1]

    yield start
    for s in servers:
        s.stop()


def test_wrong_password_storm_from_one_peer_leaves_the_right_password_working_from_another(live):
    srv = live(login_max_failures=5)
    for _ in range(5):
        assert srv.post_login("wrong", source="127.0.0.2")[0] == 401
    assert srv.post_login("admin-demo", source="127.0.0.2")[0] == 429   # that peer waits
    assert srv.post_login("admin-demo", source="127.0.0.3")[0] == 200   # the admin elsewhere does not


def test_wrong_passwords_of_one_account_do_not_lock_another_account_out_of_the_same_peer(app):
    # several staff behind one address (the shop's NAT, a proxy): one mistyping must not lock the admin out
    client, _services = app
    for _ in range(5):
        assert client.post("/api/login", json={"username": "operator", "password": "nope"}).status_code in (401, 429)
    assert client.post("/api/login", json={"username": "operator", "password": "operator-demo"}).status_code == 429
    login(client, "admin")


def test_x_forwarded_for_is_ignored_without_a_trusted_proxy(live):
    srv = live(login_max_failures=3)
    for i in range(3):
        assert srv.post_login("wrong", headers={"X-Forwarded-For": f"10.0.0.{i}"})[0] == 401
    assert srv.post_login("admin-demo", headers={"X-Forwarded-For": "10.0.0.99"})[0] == 429


def test_x_forwarded_for_counts_from_a_trusted_proxy(live):
    srv = live(login_max_failures=3, trusted_proxies=["127.0.0.1"])
    for _ in range(3):
        assert srv.post_login("wrong", headers={"X-Forwarded-For": "10.0.0.1"})[0] == 401
    assert srv.post_login("admin-demo", headers={"X-Forwarded-For": "10.0.0.1"})[0] == 429
    assert srv.post_login("admin-demo", headers={"X-Forwarded-For": "10.0.0.2"})[0] == 200
    # from a peer that is not the proxy, the header is not believed
    for _ in range(3):
        assert srv.post_login("wrong", source="127.0.0.5", headers={"X-Forwarded-For": "10.0.0.3"})[0] == 401
    assert srv.post_login("admin-demo", source="127.0.0.5", headers={"X-Forwarded-For": "10.0.0.4"})[0] == 429


def _response_arrived(sock):
    return bool(select.select([sock], [], [], 0)[0])


def test_streamed_50_mb_login_is_refused_early(live):
    srv = live()
    limit = srv.services.config.max_incoming_bytes
    sock = socket.create_connection(("127.0.0.1", srv.port), timeout=20)
    sent = 0
    with contextlib.closing(sock):
        sock.sendall(b"POST /api/login HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
                     b"Transfer-Encoding: chunked\r\n\r\n" % srv.port)
        chunk = b"x" * 65536
        frame = b"%x\r\n%s\r\n" % (len(chunk), chunk)
        with contextlib.suppress(BrokenPipeError, ConnectionResetError):
            while sent < 50 * 2 ** 20 and not _response_arrived(sock):
                sock.sendall(frame)
                sent += len(chunk)
        wait_for(lambda: _response_arrived(sock), 20, what="the 413")
        head = sock.recv(4096)
    assert head.startswith(b"HTTP/1.1 413"), head[:100]
    assert sent < limit + 8 * 2 ** 20, f"the server read {sent} bytes before refusing"


def test_declared_50_mb_login_is_refused_before_the_body(live):
    srv = live()
    with contextlib.closing(socket.create_connection(("127.0.0.1", srv.port), timeout=20)) as sock:
        sock.sendall(b"POST /api/login HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
                     b"Content-Length: %d\r\n\r\n{" % (srv.port, 50 * 2 ** 20))
        wait_for(lambda: _response_arrived(sock), 20, what="the 413")
        assert sock.recv(4096).startswith(b"HTTP/1.1 413")


def test_websocket_message_limit_and_binary_close_on_the_real_server(live):
    srv = live(max_incoming_bytes=4096)
    token = json.loads(srv.post_login("admin-demo")[1])["token"]
    with connect(f"ws://127.0.0.1:{srv.port}/rosbridge", open_timeout=20,
                 additional_headers={"Cookie": f"{server.COOKIE}={token}"}) as ws:
        ws.send("x" * 5000)
        with pytest.raises(ConnectionClosed) as closed:
            ws.recv(timeout=20)
        assert closed.value.rcvd.code == 1009
    with connect(f"ws://127.0.0.1:{srv.port}/rosbridge", open_timeout=20,
                 additional_headers={"Cookie": f"{server.COOKIE}={token}"}) as ws:
        ws.send(b"\x00binary")
        assert "binary" in json.loads(ws.recv(timeout=20))["msg"]
        with pytest.raises(ConnectionClosed) as closed:
            ws.recv(timeout=20)
        assert closed.value.rcvd.code == 1003
    with pytest.raises(InvalidStatus) as refused, connect(
            f"ws://127.0.0.1:{srv.port}/rosbridge", open_timeout=20, origin="http://127.0.0.1:9999",
            additional_headers={"Cookie": f"{server.COOKIE}={token}"}):
        pass
    assert refused.value.response.status_code == 403


def test_nul_path_on_the_real_server_is_404(live):
    srv = live()
    conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=20)
    for path in ("/static/%00", "/static/%2e%2e/%2e%2e/etc/passwd", "/static/" + "%c0%af" * 100):
        conn.request("GET", path)
        response = conn.getresponse()
        response.read()
        assert response.status == 404, path
    conn.close()


def test_https_login_against_a_generated_certificate(live, tmp_path):
    pytest.importorskip("cryptography")
    cert, key = tmp_path / "tls" / "cert.pem", tmp_path / "tls" / "key.pem"
    assert tls.ensure_certificate(str(cert), str(key), generate=True, names=["127.0.0.1"])
    assert (key.stat().st_mode & 0o777) == 0o600
    assert not tls.ensure_certificate(str(cert), str(key), generate=True)   # kept at the next start
    srv = live(scheme="https", tls_cert_file=str(cert), tls_key_file=str(key))
    context = ssl.create_default_context(cafile=str(cert))   # the client trusts that one certificate
    conn = http.client.HTTPSConnection("127.0.0.1", srv.port, timeout=20, context=context)
    conn.request("POST", "/api/login", json.dumps({"username": "admin", "password": "admin-demo"}),
                 {"content-type": "application/json", "Origin": srv.origin})
    response = conn.getresponse()
    assert response.status == 200, response.read()
    cookie = response.getheader("set-cookie")
    assert "HttpOnly" in cookie and "Secure" in cookie and "SameSite=strict" in cookie
    conn.close()
    with pytest.raises(ssl.SSLError):   # plain HTTP clients get no answer on the TLS port
        ssl.create_default_context().wrap_socket(socket.create_connection(("127.0.0.1", srv.port), timeout=20),
                                                 server_hostname="127.0.0.1").close()


def test_tls_without_files_and_without_self_signed_is_refused(tmp_path):
    with pytest.raises(tls.TlsError, match="~tls_self_signed"):
        tls.ensure_certificate(str(tmp_path / "c.pem"), str(tmp_path / "k.pem"), generate=False)
    cfg = HriConfig.from_mapping({"tls_self_signed": True, "port": 8443})
    assert cfg.tls and cfg.tls_cert_file.endswith("hri_tls_cert.pem")
    assert cfg.allowed_origins == ("https://127.0.0.1:8443", "https://localhost:8443")
