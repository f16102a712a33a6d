"""Intruder suite, the websocket (issue 17 findings 1, 2, 5): every attack replayed against the real hri_server node
on a private master, over a socket, as a raw rosbridge client would send it; then the ROS graph is checked for what
the server did (never advertised, subscribed or called)."""
import json

import pytest
import rosgraph
from websockets.exceptions import InvalidStatus

from tests.harness.plugin import wait_for
from tests.security.wsutil import assert_refused, assert_unauthenticated, close_code, open_socket

EVIL = "http://evil.example"


def _graph():
    publishers, subscribers, services = rosgraph.Master("/security_suite").getSystemState()
    return ({t: set(n) for t, n in publishers}, {t: set(n) for t, n in subscribers},
            {s: set(n) for s, n in services})


def _advertise_and_publish(ws, topic, type_name, msg, op_id):
    """Both refused: the advertise (nothing advertised on ROS) and the publish (nothing sent: the topic has no
    advertisement a publish could use)."""
    assert_refused(ws, {"op": "advertise", "id": f"{op_id}-adv", "topic": topic, "type": type_name})
    assert_refused(ws, {"op": "publish", "id": op_id, "topic": topic, "msg": msg},
                   ("refused", "is not advertised by this client"))


# ---- finding 1: an operator had the whole ROS graph
SERVICES = [("/rfid_driven_nav/set_parameters", "dynamic_reconfigure/Reconfigure",
             {"config": {"doubles": [{"name": "th_twist", "value": 42.0}],
                         "bools": [{"name": "twist_enabled", "value": False}]}}),
            ("/rfid_driven_nav/enable", "std_srvs/SetBool", {"data": False}),
            ("/sim/inject_fault", None, {}),
            ("/rosapi/topics", None, {})]


@pytest.mark.parametrize("service, type_name, args", SERVICES, ids=[s[0] for s in SERVICES])
def test_operator_cannot_call_the_graphs_services(node, service, type_name, args):
    with open_socket(node, node.login("operator")) as ws:
        op = {"op": "call_service", "id": "svc", "service": service, "args": args}
        if type_name:
            op["type"] = type_name
        frame = assert_refused(ws, op)
        assert "not allowed for operator (operator)" in frame["msg"]


PUBLISHES = [("/mission/goal", "advanrobot_msgs/MissionActionGoal", {"goal": {"zones": ["zone_1"]}}),
             ("/cmd_vel", "geometry_msgs/Twist", {"linear": {"x": 0.3}}),
             ("/emergency_stop", "std_msgs/Bool", {"data": False}),
             ("/mission_manager/site", "std_msgs/String", {"data": "{\"name\": \"forged\"}"})]


@pytest.mark.parametrize("role", ["operator", "admin"])
def test_nobody_publishes_goals_velocities_emergency_stop_or_the_site(node, role):
    """/mission/goal (a mission with no task row), /cmd_vel (the twist_mux's output), the e-stop and the site are
    refused to both roles; the server never becomes a publisher of them on the master."""
    with open_socket(node, node.login(role)) as ws:
        for i, (topic, type_name, msg) in enumerate(PUBLISHES):
            _advertise_and_publish(ws, topic, type_name, msg, f"pub-{i}")
    publishers = _graph()[0]
    for topic, _type, _msg in PUBLISHES:
        assert "/hri_server" not in publishers.get(topic, set()), topic


def test_the_site_served_to_every_user_cannot_be_forged(node, ros_client):
    """Finding 1: a spoofed mission_manager/site was then served by GET /api/site to every user. The robot's own
    site is published; an admin's forged one is refused and the robot's stays served."""
    from std_msgs.msg import String

    real = {"site": "robot_store", "zones": [{"name": "zone_1"}]}
    pub = ros_client.Publisher("/mission_manager/site", String, queue_size=1, latch=True)
    try:
        pub.publish(String(data=json.dumps(real)))
        token = node.login("operator")
        wait_for(lambda: node.request("GET", "/api/site", token=token)[:2] == (200, real), 30, period_s=0.2,
                 what="the robot's site served by GET /api/site")
        with open_socket(node, node.login("admin")) as ws:
            _advertise_and_publish(ws, "/mission_manager/site", "std_msgs/String",
                                   {"data": json.dumps({"site": "forged", "zones": []})}, "forge")
            # the socket still works after the refusals: a later op is answered, so the forgery was handled
            assert_refused(ws, {"op": "call_service", "id": "after", "service": "/nothing_here"})
        assert node.request("GET", "/api/site", token=token)[:2] == (200, real)
    finally:
        pub.unregister()


def test_operator_cannot_subscribe_the_camera_nor_unlisted_topics(node):
    with open_socket(node, node.login("operator")) as ws:
        for i, (topic, type_name) in enumerate([("/camera/color/image_raw", "sensor_msgs/Image"),
                                                ("/rosout", "rosgraph_msgs/Log"), ("/tf", "tf2_msgs/TFMessage"),
                                                ("/rfid/reads", None)]):
            op = {"op": "subscribe", "id": f"sub-{i}", "topic": topic}
            if type_name:
                op["type"] = type_name
            assert_refused(ws, op)
    subscribers = _graph()[1]
    for topic in ("/camera/color/image_raw", "/rosout", "/tf", "/rfid/reads"):
        assert "/hri_server" not in subscribers.get(topic, set()), topic


def test_a_listed_topic_with_another_type_is_refused(node):
    with open_socket(node, node.login("operator")) as ws:
        frame = assert_refused(ws, {"op": "subscribe", "id": "t", "topic": "/battery_state", "type": "std_msgs/String"})
        assert "allowed as sensor_msgs/BatteryState only" in frame["msg"]


@pytest.mark.parametrize("msg, field", [
    ({"linear": {"x": 6.4}}, "linear.x"), ({"linear": {"x": -0.31}}, "linear.x"),
    ({"angular": {"z": 3.0}}, "angular.z"), ({"linear": {"y": 0.1}}, "linear.y"),
    ({"linear": {"x": "NaN"}}, "linear.x"), ({"linear": {"x": 1e308}}, "linear.x")])
def test_the_pad_topic_refuses_a_value_outside_its_bounds(node, msg, field):
    with open_socket(node, node.login("operator")) as ws:
        ws.send(json.dumps({"op": "advertise", "id": "adv", "topic": "/teleop/cmd_vel",
                            "type": "geometry_msgs/Twist"}))
        frame = assert_refused(ws, {"op": "publish", "id": "bad", "topic": "/teleop/cmd_vel", "msg": msg})
        assert field in frame["msg"]


def test_operator_cannot_start_an_admin_task_nor_forge_the_requester(node, ros_client):
    from advanrobot_msgs.msg import TaskActionGoal

    goals = []
    ros_client.Subscriber("/task_manager/goal", TaskActionGoal, goals.append)
    with open_socket(node, node.login("operator")) as ws:
        ws.send(json.dumps({"op": "advertise", "id": "adv", "topic": "/task_manager/goal",
                            "type": "advanrobot_msgs/TaskActionGoal"}))
        for task_type in (2, 3, 4, 5, 6, 99):
            frame = assert_refused(ws, {"op": "publish", "id": f"g{task_type}", "topic": "/task_manager/goal",
                                        "msg": {"goal": {"type": task_type}}})
            assert "goal.type" in frame["msg"], frame
        forged = json.dumps({"op": "publish", "id": "ok", "topic": "/task_manager/goal",
                             "msg": {"goal": {"type": 1, "zones": ["zone_1"], "requested_by": "admin"}}})

        def delivered():   # resent until the new publisher's connection to this subscriber is up
            ws.send(forged)
            return goals

        wait_for(delivered, 30, period_s=0.2, what="the operator's inventory goal on /task_manager/goal")
    assert {(g.goal.type, g.goal.requested_by) for g in goals} == {(1, "operator")}


# ---- finding 2: cross-site websocket hijacking
@pytest.mark.parametrize("origin", [EVIL, "http://127.0.0.1:9999", "null", "https://127.0.0.1"])
@pytest.mark.parametrize("with_cookie", [True, False])
def test_a_foreign_origin_cannot_open_the_websocket(node, origin, with_cookie):
    token = node.login("operator") if with_cookie else None
    with pytest.raises(InvalidStatus) as refused, open_socket(node, token, origin=origin):
        pass
    assert refused.value.response.status_code == 403


def test_a_foreign_host_cannot_open_the_websocket(node):
    """DNS rebinding: the page's own origin under another name."""
    with pytest.raises(InvalidStatus) as refused, open_socket(node, node.login("operator"),
                                                              headers={"Host": "rebound.example"}):
        pass
    assert refused.value.response.status_code == 400


def test_no_session_no_op(node):
    """An anonymous socket (no cookie, no auth op) gets nothing: not even the battery; close 4401."""
    with open_socket(node, origin=f"http://127.0.0.1:{node.port}") as ws:
        assert_unauthenticated(ws, {"op": "subscribe", "id": "b", "topic": "/battery_state"})


# ---- finding 5 and more of the kind: sessions, tokens and frames
def test_a_logged_out_sessions_cookie_is_dead_and_the_other_session_lives(node):
    first, second = node.login("operator"), node.login("operator")
    assert node.request("POST", "/api/logout", token=first)[0] == 204
    assert node.request("GET", "/api/session", token=first)[0] == 401
    with open_socket(node, first) as ws:
        assert_unauthenticated(ws, {"op": "subscribe", "id": "s", "topic": "/battery_state"})
    assert node.request("GET", "/api/session", token=second)[0] == 200
    with open_socket(node, second) as ws:   # the access list answers (a refusal), the socket stays open
        assert_refused(ws, {"op": "call_service", "id": "x", "service": "/nothing_here"})


@pytest.mark.parametrize("tamper", [lambda t: t[:-1] + ("A" if t[-1] != "A" else "B"), lambda t: t + "x",
                                    lambda t: t[:8], lambda t: "", lambda t: "%00" + t, lambda t: t.upper()])
def test_a_tampered_cookie_is_no_session(node, tamper):
    forged = tamper(node.login("admin"))
    if forged:
        assert node.request("GET", "/api/session", token=forged)[0] == 401
    with open_socket(node, forged or None) as ws:
        assert_unauthenticated(ws, {"op": "subscribe", "id": "s", "topic": "/battery_state"})


def test_a_token_in_the_url_or_a_forged_auth_op_is_no_session(node):
    token = node.login("operator")
    from websockets.sync.client import connect

    with connect(f"{node.ws_url}?token={token}", open_timeout=20) as ws:
        frames = assert_unauthenticated(ws, {"op": "subscribe", "id": "s", "topic": "/battery_state"})
        assert "not authenticated" in frames[0]["msg"]
    with open_socket(node) as ws:
        assert_unauthenticated(ws, {"op": "auth", "mac": token[:-2] + "zz"})


def test_an_oversized_frame_closes_1009_and_a_binary_frame_1003(node):
    token = node.login("operator")
    with open_socket(node, token) as ws:
        ws.send(json.dumps({"op": "publish", "topic": "/teleop/cmd_vel", "msg": {"pad": "x" * 70000}}))
        assert close_code(ws) == 1009
    with open_socket(node, token) as ws:
        ws.send(b"\x00\x01binary")
        assert "binary" in json.loads(ws.recv(timeout=20))["msg"]
        assert close_code(ws) == 1003
    with open_socket(node, token) as ws:   # the server survived both
        assert_refused(ws, {"op": "call_service", "id": "alive", "service": "/nothing_here"})


@pytest.mark.parametrize("frame", ["not json", "[]", "{}", "{\"op\": 3}", "{\"op\": \"subscribe\"}",
                                   "{\"op\": \"call_service\", \"service\": 7}", "{\"op\": \"set_level\"}",
                                   "{\"op\": \"fragment\", \"data\": \"x\"}"])
def test_malformed_and_unsupported_ops_are_refused_and_the_socket_stays(node, frame):
    with open_socket(node, node.login("operator")) as ws:
        ws.send(frame)
        reply = json.loads(ws.recv(timeout=20))
        assert reply["op"] == "status" and reply["level"] == "error", reply
        assert_refused(ws, {"op": "call_service", "id": "after", "service": "/nothing_here"})
