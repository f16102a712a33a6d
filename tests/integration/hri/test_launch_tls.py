"""hri.launch with tls_self_signed:=true: the node makes a certificate in ROS_HOME at first start and serves only
HTTPS/wss with Secure cookies; the guard's Host and Origin checks and the login backoff (X-Forwarded-For not
believed) hold on the real node as in test_http_guard.py."""
import http.client
import json
import os
import ssl

import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from tests.harness.master import free_port
from tests.harness.plugin import wait_for

pytest.importorskip("cryptography")


def _https(port, context, method, path, body=None, headers=None):
    conn = http.client.HTTPSConnection("127.0.0.1", port, timeout=10, context=context)
    try:
        conn.request(method, path, None if body is None else json.dumps(body),
                     {"content-type": "application/json", **(headers or {})})
        response = conn.getresponse()
        return response.status, response.read(), response
    finally:
        conn.close()


def test_self_signed_tls_launch(spawn, tmp_path, ros_master):
    port = free_port()
    cert = os.path.join(ros_master.env()["ROS_HOME"], "advanrobot", "hri_tls_cert.pem")
    proc = spawn(["roslaunch", "advanrobot_hri", "hri.launch", "sim:=true", f"port:={port}", "tls_self_signed:=true",
                  f"db_path:={tmp_path / 'tasks.sqlite'}", f"settings_file:={tmp_path / 'settings.yaml'}"],
                 name="hri_launch_tls")
    wait_for(lambda: proc.running() and os.path.isfile(cert), 180, what="the generated certificate")
    context = ssl.create_default_context(cafile=cert)   # trust exactly the robot's certificate

    def login():
        try:
            return _https(port, context, "POST", "/api/login", {"username": "admin", "password": "admin-demo"})
        except OSError:
            return None

    status, body, response = wait_for(login, 180, period_s=0.3, what="HTTPS logins")
    assert status == 200, body
    cookie = response.getheader("set-cookie")
    assert "Secure" in cookie and "HttpOnly" in cookie
    token = json.loads(body)["token"]
    assert response.getheader("x-frame-options") == "DENY"
    # the guard on the node: another Host, a page of another port, a forged X-Forwarded-For
    assert _https(port, context, "GET", "/", headers={"Host": "rebound.example"})[0] == 400
    origin = f"https://127.0.0.1:{port}"
    for bad in ("https://127.0.0.1:9999", f"http://127.0.0.1:{port}", "http://evil.example"):
        with pytest.raises(InvalidStatus) as refused, connect(
                f"wss://127.0.0.1:{port}/rosbridge", ssl=context, origin=bad, open_timeout=20,
                additional_headers={"Cookie": f"advanrobot_session={token}"}):
            pass
        assert refused.value.response.status_code == 403, bad
    with connect(f"wss://127.0.0.1:{port}/rosbridge", ssl=context, origin=origin, open_timeout=20,
                 additional_headers={"Cookie": f"advanrobot_session={token}"}) as ws:
        ws.send(json.dumps({"op": "call_service", "id": "x", "service": "/nothing_here"}))
        # authenticated by the cookie: the access list refuses the service and the socket stays open (no 4401)
        answers = [json.loads(ws.recv(timeout=20)) for _ in range(2)]
        assert [a["op"] for a in answers] == ["status", "service_response"], answers
    for i in range(5):
        status = _https(port, context, "POST", "/api/login", {"username": "operator", "password": "wrong"},
                        {"X-Forwarded-For": f"10.1.0.{i}"})[0]
        assert status == 401
    assert _https(port, context, "POST", "/api/login", {"username": "operator", "password": "operator-demo"},
                  {"X-Forwarded-For": "10.1.0.99"})[0] == 429
