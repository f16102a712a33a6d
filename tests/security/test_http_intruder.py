"""Intruder suite, HTTP (issue 17 findings 1-6): raw requests over a socket to the real hri_server node (login storms
from several loopback addresses, spoofed proxy headers, huge bodies, traversal, method override, foreign Host and
Origin), and the field launch parsed as the robot would start it."""
import contextlib
import http.client
import json
import os
import select
import socket

import pytest

from advanrobot_hri.server import COOKIE
from tests.harness.plugin import wait_for

EVIL = "http://evil.example"
SECURITY_HEADERS = ("content-security-policy", "x-frame-options", "x-content-type-options")


def raw(node, method, path, body=None, headers=None, token=None, source="127.0.0.1"):
    """(status, body bytes, headers) of one request on its own connection from the given loopback address."""
    conn = http.client.HTTPConnection("127.0.0.1", node.port, timeout=20, source_address=(source, 0))
    hdrs = dict(headers or {})
    if token:
        hdrs["Cookie"] = f"{COOKIE}={token}"
    if body is not None and not isinstance(body, bytes):
        body, hdrs["Content-Type"] = json.dumps(body).encode(), "application/json"
    try:
        conn.request(method, path, body=body, headers=hdrs)
        response = conn.getresponse()
        return response.status, response.read(), {k.lower(): v for k, v in response.getheaders()}
    finally:
        conn.close()


def login_status(node, user, password, source, headers=None):
    return raw(node, "POST", "/api/login", {"username": user, "password": password}, headers, source=source)[0]


# ---- finding 1, REST side: the operator's refusals hold
def test_operator_cannot_change_the_operation_settings(node):
    status, body, _ = raw(node, "PUT", "/api/settings/operation", {"th_twist": 42.0, "twist_enabled": False},
                          token=node.login("operator"))
    assert status == 403 and b"admin role" in body


# ---- finding 2: Origin on state-changing REST calls
@pytest.mark.parametrize("origin", [EVIL, "http://127.0.0.1:1", "null"])
def test_a_foreign_origin_cannot_change_state_even_with_the_admins_cookie(node, origin):
    admin = node.login("admin")
    body = {"weekday": 0, "time": "08:00", "zones": ["zone_1"]}
    assert raw(node, "POST", "/api/schedules", body, {"Origin": origin}, token=admin)[0] == 403
    assert raw(node, "POST", "/api/login", {"username": "admin", "password": "admin-demo"},
               {"Origin": origin})[0] == 403
    assert raw(node, "POST", "/api/logout", None, {"Origin": origin}, token=admin)[0] == 403
    status, schedules, _ = raw(node, "GET", "/api/schedules", token=admin)
    assert status == 200 and json.loads(schedules) == []
    assert raw(node, "GET", "/api/session", token=admin)[0] == 200   # the refused logout ended nothing


@pytest.mark.parametrize("host", ["evil.example", "evil.example:80", "127.0.0.1:1", "127.0.0.1.", ""])
def test_a_foreign_host_is_refused(node, host):
    status, body, headers = raw(node, "GET", "/", headers={"Host": host})
    assert status == 400 and b"Host" in body, (host, status)
    assert all(h in headers for h in SECURITY_HEADERS)


# ---- finding 3: login throttling keyed on the real peer
def test_a_spoofed_x_forwarded_for_does_not_escape_the_backoff(node):
    for i in range(3):
        assert login_status(node, "admin", "wrong", "127.0.0.2", {"X-Forwarded-For": f"10.0.0.{i}"}) == 401
    assert login_status(node, "admin", "admin-demo", "127.0.0.2", {"X-Forwarded-For": "10.9.9.9",
                                                                   "X-Real-IP": "10.9.9.8"}) == 429


def test_a_wrong_password_storm_does_not_lock_the_admin_out_elsewhere(node):
    for _ in range(5):
        assert login_status(node, "admin", "wrong", "127.0.0.3") in (401, 429)
    assert login_status(node, "admin", "admin-demo", "127.0.0.3") == 429
    assert login_status(node, "admin", "admin-demo", "127.0.0.4") == 200


def test_a_peer_guessing_many_accounts_is_stopped(node):
    for i in range(6):
        assert login_status(node, f"user{i}", "guess", "127.0.0.5") == 401
    assert login_status(node, "operator", "operator-demo", "127.0.0.5") == 429
    assert login_status(node, "operator", "operator-demo", "127.0.0.6") == 200


# ---- finding 4: no body limit before login
def _answered(sock):
    return bool(select.select([sock], [], [], 0)[0])


def test_four_concurrent_50_mb_logins_are_refused_early_and_others_are_served(node):
    limit = 65536   # conftest's max_incoming_bytes
    socks = [socket.create_connection(("127.0.0.1", node.port), timeout=20) for _ in range(4)]
    sent = [0] * 4
    chunk = b"x" * 65536
    frame = b"%x\r\n%s\r\n" % (len(chunk), chunk)
    with contextlib.ExitStack() as stack:
        for sock in socks:
            stack.enter_context(contextlib.closing(sock))
            sock.sendall(b"POST /api/login HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
                         b"Transfer-Encoding: chunked\r\n\r\n" % node.port)
        with contextlib.suppress(BrokenPipeError, ConnectionResetError):
            while any(s < 50 * 2 ** 20 and not _answered(sock) for s, sock in zip(sent, socks)):
                for i, sock in enumerate(socks):
                    if sent[i] < 50 * 2 ** 20 and not _answered(sock):
                        sock.sendall(frame)
                        sent[i] += len(chunk)
        assert node.request("GET", "/api/session", token=node.login("operator"))[0] == 200
        for sock in socks:
            wait_for(lambda s=sock: _answered(s), 20, what="the 413")
            assert sock.recv(4096).startswith(b"HTTP/1.1 413")
    assert max(sent) < limit + 8 * 2 ** 20, f"the server read {sent} bytes before refusing"


def test_a_declared_huge_body_is_refused_before_it_is_sent(node):
    with contextlib.closing(socket.create_connection(("127.0.0.1", node.port), timeout=20)) as sock:
        sock.sendall(b"POST /api/login HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
                     b"Content-Length: %d\r\n\r\n{" % (node.port, 50 * 2 ** 20))
        wait_for(lambda: _answered(sock), 20, what="the 413")
        assert sock.recv(4096).startswith(b"HTTP/1.1 413")


# ---- finding 5: files, errors, headers, token in the URL, cookie
@pytest.mark.parametrize("path", [
    "/static/%00", "/static/README.md", "/static/package.json", "/static/package-lock.json",
    "/static/node_modules/roslib/package.json", "/static/test/", "/static/../README.md", "/static/%2e%2e/README.md",
    "/static/%2e%2e/%2e%2e/%2e%2e/setup.py", "/static/..%2f..%2f..%2fpackage.xml", "/static//etc/passwd",
    "/static/js/../../README.md", "/static/js/%2e%2e%2f%2e%2e%2fREADME.md", "/static/" + "%c0%af" * 50,
    "/static/js/app.js%00.png", "/vendor/../package.json", "/vendor/roslib.js", "/../../etc/passwd",
    "/api/../static/README.md", "/static/js/app.js/"])
def test_traversal_and_private_files_are_not_served_and_never_500(node, path):
    status, body, headers = raw(node, "GET", path)
    assert status in (400, 404), (path, status, body[:200])
    assert all(h in headers for h in SECURITY_HEADERS), path


def test_the_page_is_served_with_its_security_headers_and_no_session(node):
    for path in ("/", "/static/js/app.js", "/vendor/roslib.min.js"):
        status, _body, headers = raw(node, "GET", path)
        assert status == 200, path
        csp = headers["content-security-policy"]
        assert "script-src 'self'" in csp and "unsafe-inline" not in csp.split("script-src")[1].split(";")[0]
        assert headers["x-frame-options"] == "DENY" and headers["x-content-type-options"] == "nosniff"


def test_the_session_cookie_is_httponly_strict_and_the_url_token_is_ignored(node):
    status, body, headers = raw(node, "POST", "/api/login", {"username": "operator", "password": "operator-demo"})
    assert status == 200
    cookie = headers["set-cookie"].lower()
    assert cookie.startswith(f"{COOKIE}=") and "httponly" in cookie and "samesite=strict" in cookie
    token = json.loads(body)["token"]
    assert raw(node, "GET", f"/api/session?token={token}")[0] == 401
    assert raw(node, "GET", f"/api/session?access_token={token}")[0] == 401
    assert raw(node, "GET", "/api/session", token=token)[0] == 200


@pytest.mark.parametrize("method, path, headers", [
    ("POST", "/api/settings/operation", {"X-HTTP-Method-Override": "PUT"}),
    ("POST", "/api/settings/operation?_method=PUT", {}),
    ("GET", "/api/settings/operation?_method=PUT", {}),
    ("POST", "/api/schedules/1", {"X-HTTP-Method-Override": "DELETE"}),
    ("POST", "/api/schedules/1", {"X-Method-Override": "DELETE", "X-HTTP-Method": "DELETE"}),
    ("PATCH", "/api/settings/operation", {}),
])
def test_method_override_tricks_change_nothing(node, method, path, headers):
    body = {"th_twist": 42.0} if method != "GET" else None
    status, _body, _headers = raw(node, method, path, body, headers, token=node.login("operator"))
    if method == "GET":   # a read stays a read: the operator may read the settings, never write them
        assert status == 200
    else:
        assert status in (403, 404, 405), (method, path, status)
    status, settings, _headers = raw(node, "GET", "/api/settings/operation", token=node.login("admin"))
    assert status == 200 and json.loads(settings)["th_twist"] != 42.0


@pytest.mark.parametrize("method", ["TRACE", "OPTIONS", "HEAD", "PROPFIND", "CONNECT"])
def test_odd_methods_never_500_nor_echo(node, method):
    status, body, headers = raw(node, method, "/api/session", headers={"X-Probe": "echo-me"},
                                token=node.login("operator"))
    assert status < 500 and b"echo-me" not in body, (method, status)
    assert all(h in headers for h in SECURITY_HEADERS)


# ---- finding 6: the field launch opens no unauthenticated port
def test_the_field_launch_starts_no_stock_rosbridge_and_no_demo_users():
    import roslaunch.config
    import roslaunch.xmlloader

    launch = os.path.join(os.path.dirname(__file__), "..", "..", "src", "advanrobot_bringup", "launch",
                          "inventory.launch")
    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader(resolve_anon=False).load(
        launch, config, argv=["sim:=false", "site_dir:=/tmp/site", "map_file:=/tmp/m.yaml",
                              "hri_bind_address:=0.0.0.0"], verbose=False)
    assert not {n.package for n in config.nodes} & {"rosbridge_server", "rosapi"}
    params = {p.key: p.value for p in config.params.values()}
    listening = sorted(k for k in params if k.rsplit("/", 1)[-1] in ("address", "bind_address", "host", "port"))
    assert listening == ["/hri_server/bind_address", "/hri_server/port"]
    assert params["/hri_server/create_demo_users"] is False
