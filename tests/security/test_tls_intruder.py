"""Intruder suite, TLS (issue 17 finding 5: no TLS option, no Secure cookie): the real node with a self-signed
certificate answers nothing in plain text, a listener cannot downgrade a login to HTTP, and its cookie is Secure."""
import http.client
import json
import socket
import ssl

import pytest

from advanrobot_hri.server import COOKIE
from advanrobot_hri.users import write_demo_users
from tests.harness.master import free_port
from tests.harness.plugin import wait_for

pytest.importorskip("cryptography")


def _https(port, context, method, path, body=None):
    conn = http.client.HTTPSConnection("127.0.0.1", port, timeout=10, context=context)
    try:
        conn.request(method, path, None if body is None else json.dumps(body), {"content-type": "application/json"})
        response = conn.getresponse()
        return response.status, response.read(), {k.lower(): v for k, v in response.getheaders()}
    finally:
        conn.close()


def test_tls_serves_no_plain_text_and_secure_cookies(spawn, tmp_path):
    port = free_port()
    cert, key, users_file = tmp_path / "cert.pem", tmp_path / "key.pem", tmp_path / "users.yaml"
    write_demo_users(str(users_file))
    proc = spawn(["rosrun", "advanrobot_hri", "hri_server", "__name:=hri_tls_intruder", "_bind_address:=127.0.0.1",
                  f"_port:={port}", f"_users_file:={users_file}", f"_db_path:={tmp_path / 'tasks.sqlite'}",
                  f"_settings_file:={tmp_path / 'settings.yaml'}", "_tls_self_signed:=true",
                  f"_tls_cert_file:={cert}", f"_tls_key_file:={key}"], name="hri_tls_intruder")

    def up():
        assert proc.running(), proc.log_tail(30)
        if not cert.is_file():
            return None
        ctx = ssl.create_default_context(cafile=str(cert))
        try:
            return ctx if _https(port, ctx, "GET", "/openapi.json")[0] == 200 else None
        except OSError:
            return None

    context = wait_for(up, 180, period_s=0.3, what="HTTPS answering")
    status, body, headers = _https(port, context, "POST", "/api/login",
                                   {"username": "operator", "password": "operator-demo"})
    assert status == 200
    cookie = headers["set-cookie"]
    assert cookie.startswith(f"{COOKIE}=") and "Secure" in cookie and "HttpOnly" in cookie
    # a plain-text client (a downgrade, a mistyped http://) gets no HTTP answer: no page, no cookie, no session
    login = json.dumps({"username": "operator", "password": "operator-demo"}).encode()
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
        sock.sendall(b"POST /api/login HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nContent-Type: application/json\r\n"
                     b"Content-Length: %d\r\n\r\n%s" % (port, len(login), login))
        try:
            answer = sock.recv(4096)
        except (ConnectionResetError, socket.timeout):
            answer = b""
    assert not answer.startswith(b"HTTP/"), answer[:80]
    assert b"set-cookie" not in answer.lower()
    # a certificate nobody trusts is refused by a checking client (the robot's own, pinned above, is the one)
    with pytest.raises(ssl.SSLError):
        _https(port, ssl.create_default_context(), "GET", "/")
