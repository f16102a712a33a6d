"""The HTTP and websocket server against the in-memory fakes (no ROS master): login, roles, REST, rosbridge ops."""
import json

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect
from std_msgs.msg import String
from std_srvs.srv import SetBoolResponse

from advanrobot_hri import access, config, mock, protocol, server
from tests.harness.plugin import wait_for

# the shipped allow-list plus what these tests of the bridge's mechanics use (a topic both published and
# subscribed, a service of the fake backend, one that is missing): the access rules have their own tests
MECHANICS_RULES = [
    {"op": "publish", "name": "/task_manager/summary", "type": "std_msgs/String", "roles": ["operator", "admin"]},
    {"op": "call_service", "name": "/rfid_driven_nav/enable", "type": "std_srvs/SetBool", "roles": ["operator"]},
    {"op": "call_service", "name": "/missing", "type": "std_srvs/Trigger", "roles": ["operator", "admin"]}]


def mechanics_gate():
    import yaml

    with open(config.package_access_file(), encoding="utf-8") as stream:
        data = yaml.safe_load(stream)
    data["rules"] += MECHANICS_RULES
    return access.AccessGate(access.AccessPolicy.from_mapping(data, "test policy"))


class Clock:
    def __init__(self):
        self.t = 1.0e6

    def __call__(self):
        return self.t


@pytest.fixture
def world(tmp_path):
    web = tmp_path / "web"
    (web / "js").mkdir(parents=True)
    (web / "index.html").write_text("<html>advanrobot</html>")
    (web / "js" / "app.js").write_text("// app")
    backend = mock.FakeBackend(types={"/task_manager/summary": "std_msgs/String"},
                               services={"/rfid_driven_nav/enable": (
                                   "std_srvs/SetBool", lambda req: SetBoolResponse(success=req.data, message="ok"))})
    clock = Clock()
    services = mock.make_services(str(tmp_path), backend=backend,
                                  ros=mock.FakeRosState(site={"name": "demo", "zones": []}), clock=clock,
                                  login_max_failures=3, access_gate=mechanics_gate())
    client = TestClient(server.create_app(services))
    return client, services, backend, clock


def login(client, user="operator", password=None):
    password = password or f"{user}-demo"
    response = client.post("/api/login", json={"username": user, "password": password})
    assert response.status_code == 200, response.text
    return response.json()


def bearer(token):
    return {"Authorization": f"Bearer {token}"}


def test_login_sets_cookie_and_session(world):
    client, _services, _backend, _clock = world
    body = login(client)
    assert body["role"] == "operator" and body["username"] == "operator" and body["token"]
    cookie = client.cookies.get(server.COOKIE)
    assert cookie == body["token"]
    assert client.get("/api/session").json()["username"] == "operator"   # by cookie
    client.cookies.clear()
    assert client.get("/api/session").status_code == 401
    assert client.get("/api/session", headers=bearer(body["token"])).status_code == 200


def test_wrong_password_401_then_429_with_retry_after(world):
    client, *_ = world
    for _ in range(3):
        response = client.post("/api/login", json={"username": "admin", "password": "nope"})
        assert response.status_code == 401 and "wrong username or password" in response.json()["detail"]
    response = client.post("/api/login", json={"username": "admin", "password": "admin-demo"})
    assert response.status_code == 429 and int(response.headers["Retry-After"]) > 0


def test_session_expires_and_logout(world):
    client, services, _backend, clock = world
    token = login(client)["token"]
    clock.t += services.config.session_ttl_s + 1
    assert client.get("/api/tasks", headers=bearer(token)).status_code == 401
    token = login(client)["token"]
    assert client.post("/api/logout", headers=bearer(token)).status_code == 204
    assert client.get("/api/tasks", headers=bearer(token)).status_code == 401


PROTECTED = [("get", "/api/session"), ("post", "/api/logout"), ("get", "/api/tasks"), ("get", "/api/tasks/1"),
             ("get", "/api/site"), ("get", "/api/guidelines"), ("get", "/api/schedules"),
             ("post", "/api/schedules"), ("delete", "/api/schedules/1"), ("get", "/api/settings/operation"),
             ("put", "/api/settings/operation"), ("get", "/api/settings/wifi"), ("put", "/api/settings/wifi"),
             ("get", "/api/diagnostics"), ("get", "/api/tasks/1/export/items.csv"), ("get", "/api/tasks/1/report.html")]
ADMIN_ONLY = [("post", "/api/schedules", {"weekday": 1, "time": "08:00", "zones": ["zone_1"]}),
              ("delete", "/api/schedules/1", None),
              ("put", "/api/settings/operation", {"configuration": "C", "th_twist": 1.0, "th_journey": 0.0,
                                                  "low_battery_fraction": 0.2}),
              ("get", "/api/settings/wifi", None), ("put", "/api/settings/wifi", {"ssid": "s", "password": "12345678"}),
              ("get", "/api/diagnostics", None)]


def test_every_api_endpoint_needs_a_session(world):
    client, *_ = world
    paths = {path for path, item in client.get("/openapi.json").json()["paths"].items() for _m in item}
    assert {p.replace("1", "{task_id}") if p == "/api/tasks/1" else p for _m, p in PROTECTED} >= paths - {
        "/api/login", "/api/tasks/{task_id}", "/api/schedules/{schedule_id}", "/api/tasks/{task_id}/report.html",
        "/api/tasks/{task_id}/export/{name}.csv"}
    for method, path in PROTECTED:
        response = getattr(client, method)(path, headers=bearer("forged"))
        assert response.status_code == 401, (method, path, response.text)
        assert "POST /api/login" in response.json()["detail"]


@pytest.mark.parametrize("method, path, body", ADMIN_ONLY)
def test_operator_gets_403_on_admin_endpoints(world, method, path, body):
    client, *_ = world
    token = login(client)["token"]
    kwargs = {"headers": bearer(token)}
    if body is not None:
        kwargs["json"] = body
    response = getattr(client, method)(path, **kwargs)
    assert response.status_code == 403 and "admin role" in response.json()["detail"]


def test_admin_schedules_and_settings(world):
    client, services, *_ = world
    headers = bearer(login(client, "admin")["token"])
    created = client.post("/api/schedules", json={"weekday": 4, "time": "22:15", "zones": ["zone_2"]},
                          headers=headers)
    assert created.status_code == 201 and created.json()["source"] == "hri"
    assert [s["id"] for s in client.get("/api/schedules", headers=headers).json()] == [created.json()["id"]]
    bad = client.post("/api/schedules", json={"weekday": 9, "time": "22:15", "zones": ["z"]}, headers=headers)
    assert bad.status_code == 422 and "weekday" in bad.json()["detail"]
    assert client.delete(f"/api/schedules/{created.json()['id']}", headers=headers).status_code == 204
    assert client.delete(f"/api/schedules/{created.json()['id']}", headers=headers).status_code == 404
    op = {"configuration": "B", "th_twist": 2.0, "th_journey": 3.0, "low_battery_fraction": 0.3}
    refused = client.put("/api/settings/operation", json=op, headers=headers)
    assert refused.status_code == 422 and "smaller than th_twist" in refused.json()["detail"]
    op["th_journey"] = 1.0
    stored = client.put("/api/settings/operation", json=op, headers=headers).json()
    assert stored["configuration"] == "B" and stored["applied"] is False and services.ros.applied == [
        {k: float(v) if k != "configuration" else v for k, v in op.items()}]
    wifi = client.put("/api/settings/wifi", json={"ssid": "shop", "password": "secret123"}, headers=headers)
    assert wifi.json() == {"ssid": "shop", "security": "wpa2", "has_password": True}
    assert "secret123" not in client.get("/api/settings/wifi", headers=headers).text


def test_reports_site_guidelines_and_static(world):
    client, *_ = world
    headers = bearer(login(client)["token"])
    assert client.get("/api/tasks", headers=headers).json() == []
    assert client.get("/api/tasks/5", headers=headers).status_code == 404
    assert client.get("/api/site", headers=headers).json()["name"] == "demo"
    ids = [g["id"] for g in client.get("/api/guidelines", headers=headers).json()]
    assert {"recognition", "inventory", "teleoperation", "low_battery", "emergency_stop", "lost_robot"} <= set(ids)
    assert "advanrobot" in client.get("/").text
    assert client.get("/static/js/app.js").text == "// app"
    assert client.get("/static/../users.yaml").status_code == 404
    assert client.get("/static/%2e%2e/users.yaml").status_code == 404
    assert client.get("/vendor/roslib.min.js").status_code == 404
    bad = client.get("/api/tasks?limit=0", headers=headers)
    assert bad.status_code == 422 and isinstance(bad.json()["detail"], str)


# ---- websocket
def receive(ws):
    return json.loads(ws.receive_text())


def sync(ws):
    """Ops run in order: once the reply to this call arrives, the ops sent before it have been handled."""
    ws.send_text(json.dumps({"op": "call_service", "id": "sync", "service": "/missing"}))
    reply = receive(ws)
    assert reply["op"] == "service_response" and reply["id"] == "sync", reply


def test_websocket_refuses_ops_without_a_session(world):
    client, *_ = world
    with client.websocket_connect("/rosbridge") as ws:
        ws.send_text(json.dumps({"op": "subscribe", "topic": "/task_manager/summary"}))
        reply = receive(ws)
        assert reply["op"] == "status" and reply["level"] == "error" and "not authenticated" in reply["msg"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_text()
        assert closed.value.code == server.CLOSE_UNAUTHORIZED
    with client.websocket_connect("/rosbridge?token=forged") as ws:
        ws.send_text(json.dumps({"op": "auth", "mac": "forged"}))
        assert "unknown or expired" in receive(ws)["msg"]
        with pytest.raises(WebSocketDisconnect):
            ws.receive_text()


def test_websocket_auth_op_subscribe_publish(world):
    client, _services, backend, _clock = world
    token = login(client)["token"]
    client.cookies.clear()
    with client.websocket_connect("/rosbridge") as ws:
        ws.send_text(json.dumps({"op": "auth", "mac": token, "client": "x", "dest": "y", "rand": "r", "t": 0,
                                 "level": "user", "end": 0}))
        ws.send_text(json.dumps({"op": "subscribe", "id": "s1", "topic": "/task_manager/summary"}))
        ws.send_text(json.dumps({"op": "advertise", "topic": "/task_manager/summary", "type": "std_msgs/String"}))
        ws.send_text(json.dumps({"op": "publish", "topic": "/task_manager/summary", "msg": {"data": "{}"}}))
        assert receive(ws) == {"op": "publish", "topic": "/task_manager/summary", "msg": {"data": "{}"}}
        backend.inject("/task_manager/summary", String(data="ext"))
        assert receive(ws)["msg"] == {"data": "ext"}
        ws.send_text(json.dumps({"op": "publish", "topic": "/task_manager/summary", "msg": {"data": 3}}))
        reply = receive(ws)
        assert reply["op"] == "status" and "msg.data: expected a string" in reply["msg"]
        ws.send_text(json.dumps({"op": "publish", "topic": "/other", "msg": {}}))
        assert "advertise first" in receive(ws)["msg"]
        ws.send_text("not json")
        assert "not valid JSON" in receive(ws)["msg"]


def test_websocket_png_subscription_and_latched_message(world):
    client, _services, backend, _clock = world
    login(client)   # the cookie authenticates the websocket
    backend.types["/map"] = "nav_msgs/OccupancyGrid"
    first = client.websocket_connect("/rosbridge")
    with first as ws:
        ws.send_text(json.dumps({"op": "subscribe", "topic": "/map", "compression": "png"}))
        sync(ws)
        from nav_msgs.msg import OccupancyGrid
        grid = OccupancyGrid()
        grid.info.width, grid.info.height = 200, 200
        grid.data = [0] * 40000
        backend.inject("/map", grid, latched=True)
        frame = receive(ws)
        assert frame["op"] == "png"
        assert json.loads(protocol.png_decompress(frame["data"]))["msg"]["info"]["width"] == 200
        with client.websocket_connect("/rosbridge") as late:   # a later client gets the latched map
            late.send_text(json.dumps({"op": "subscribe", "topic": "/map"}))
            assert receive(late)["msg"]["info"]["height"] == 200
            late.send_text(json.dumps({"op": "subscribe", "id": "again", "topic": "/map"}))   # and again, on a
            assert receive(late)["msg"]["info"]["height"] == 200                           # second subscription
    # both clients gone: the ROS subscription is released (the server does it after the socket closed)
    wait_for(lambda: backend.subscriber_count("/map") == 0, 30, what="the /map subscription released")


def test_websocket_call_service(world):
    client, *_ = world
    login(client)
    with client.websocket_connect("/rosbridge") as ws:
        ws.send_text(json.dumps({"op": "call_service", "id": "c1", "service": "/rfid_driven_nav/enable",
                                 "args": {"data": True}}))
        reply = receive(ws)
        assert reply == {"op": "service_response", "service": "/rfid_driven_nav/enable", "id": "c1", "result": True,
                         "values": {"success": True, "message": "ok"}}
        ws.send_text(json.dumps({"op": "call_service", "id": "c2", "service": "/missing", "args": {}}))
        reply = receive(ws)
        assert reply["result"] is False and "not available" in reply["values"]


@pytest.mark.parametrize("user, task_type, allowed", [
    ("operator", 1, True), ("operator", 0, True), ("operator", 4, False), ("operator", 5, False),
    ("operator", 3, False), ("operator", 2, False), ("admin", 4, True), ("admin", 2, True)])
def test_task_goal_roles(world, user, task_type, allowed):
    client, _services, backend, _clock = world
    login(client, user)
    with client.websocket_connect("/rosbridge") as ws:
        ws.send_text(json.dumps({"op": "advertise", "topic": "/task_manager/goal",
                                 "type": "advanrobot_msgs/TaskActionGoal"}))
        ws.send_text(json.dumps({"op": "publish", "id": "g", "topic": "/task_manager/goal",
                                 "msg": {"goal": {"type": task_type, "zones": ["zone_1"], "requested_by": "mallory"}}}))
        if allowed:
            sync(ws)
            topic, goal = backend.published[-1]
            assert topic == "/task_manager/goal" and goal.goal.type == task_type and goal.goal.requested_by == user
        else:
            reply = receive(ws)
            assert reply["op"] == "status" and "needs the admin role" in reply["msg"]
            assert not backend.published


def test_websocket_closed_when_session_expires(world):
    client, _services, _backend, clock = world
    login(client)
    with client.websocket_connect("/rosbridge") as ws:
        clock.t += 10 ** 5
        ws.send_text(json.dumps({"op": "subscribe", "topic": "/task_manager/summary"}))
        assert "expired" in receive(ws)["msg"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_text()
        assert closed.value.code == server.CLOSE_UNAUTHORIZED
