"""No REST endpoint (but login, the OpenAPI spec and the page's files) and no websocket op works without a valid
session; an operator is refused the admin endpoints (403) and the admin-only task goals (a status error)."""
import json

import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

OPEN = {("post", "/api/login")}
ADMIN = {("post", "/api/schedules"), ("delete", "/api/schedules/{schedule_id}"), ("put", "/api/settings/operation"),
         ("get", "/api/settings/wifi"), ("put", "/api/settings/wifi"), ("get", "/api/diagnostics")}


def operations(shared_hri):
    status, spec, _headers = shared_hri.request("GET", "/openapi.json")
    assert status == 200
    return {(method, path) for path, item in spec["paths"].items() for method in item}


def concrete(path):
    return path.replace("{task_id}", "1").replace("{schedule_id}", "1")


def test_every_rest_endpoint_needs_a_session(shared_hri):
    ops = operations(shared_hri)
    assert ops >= ADMIN and len(ops) >= 13
    for method, path in sorted(ops - OPEN):
        for token in (None, "forged-token"):
            status, body, headers = shared_hri.request(method.upper(), concrete(path), body={}, token=token)
            assert status == 401, (method, path, status, body)
            assert headers["WWW-Authenticate"] == "Bearer"
    status, _body, _headers = shared_hri.request("GET", "/api/session", token=shared_hri.login("operator"))
    assert status == 200


def test_operator_gets_403_on_admin_endpoints(shared_hri):
    token = shared_hri.login("operator")
    for method, path in sorted(ADMIN):
        status, body, _headers = shared_hri.request(method.upper(), concrete(path), body={}, token=token)
        assert status == 403 and "admin role" in body["detail"], (method, path, status, body)
    admin = shared_hri.login("admin")
    status, _body, _headers = shared_hri.request("GET", "/api/diagnostics", token=admin)
    assert status == 200


def frames_until_close(ws):
    frames = []
    with pytest.raises(ConnectionClosed) as closed:
        while True:
            frames.append(json.loads(ws.recv(timeout=20)))
    return frames, closed.value.rcvd.code


OPS = [{"op": "subscribe", "topic": "/task_manager/summary", "type": "std_msgs/String"},
       {"op": "advertise", "topic": "/teleop/cmd_vel", "type": "geometry_msgs/Twist"},
       {"op": "publish", "topic": "/teleop/cmd_vel", "msg": {"linear": {"x": 1.0}}},
       {"op": "call_service", "service": "/detect_zone"},
       {"op": "unsubscribe", "topic": "/task_manager/summary"}, {"op": "unadvertise", "topic": "/teleop/cmd_vel"},
       {"op": "auth", "mac": "forged"}]


@pytest.mark.parametrize("op", OPS, ids=[o["op"] for o in OPS])
@pytest.mark.parametrize("query", ["", "?token=forged"])
def test_no_websocket_op_works_without_a_session(shared_hri, op, query):
    with connect(shared_hri.ws_url + query, open_timeout=20) as ws:
        ws.send(json.dumps(op))
        frames, code = frames_until_close(ws)
    assert code == 4401
    assert [f["op"] for f in frames] == ["status"] and frames[0]["level"] == "error"


def test_operator_refused_admin_task_goal_without_losing_the_socket(ros_client, shared_hri):
    from advanrobot_msgs.msg import TaskActionGoal

    goals = []
    ros_client.Subscriber("/task_manager/goal", TaskActionGoal, goals.append)
    with connect(shared_hri.ws_url, open_timeout=20,
                 additional_headers={"Cookie": f"advanrobot_session={shared_hri.login('operator')}"}) as ws:
        ws.send(json.dumps({"op": "advertise", "topic": "/task_manager/goal",
                            "type": "advanrobot_msgs/TaskActionGoal"}))
        for task_type in (4, 5, 3, 2):   # HALT, REBOOT, TELEOP, MANUAL_INVENTORY
            ws.send(json.dumps({"op": "publish", "id": f"goal-{task_type}", "topic": "/task_manager/goal",
                                "msg": {"goal": {"type": task_type}}}))
            reply = json.loads(ws.recv(timeout=20))
            assert reply["op"] == "status" and reply["level"] == "error" and reply["id"] == f"goal-{task_type}"
            assert "needs the admin role" in reply["msg"]
        ws.send(json.dumps({"op": "call_service", "id": "still-open", "service": "/nothing_here"}))
        assert json.loads(ws.recv(timeout=20))["id"] == "still-open"   # refused ops do not close the socket
    assert goals == []
