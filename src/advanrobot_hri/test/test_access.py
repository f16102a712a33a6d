"""The websocket's per-role allow-list (config/access.yaml, issue 17.1) through the real ClientBridge and the fake
backend (no master): every row of the shipped file allowed for its roles and refused for the others, what a
publisher may carry, the requester taken from the session, each finding of issue 17 item 1 refused, deny by
default, throttled logs, and a bad file refused with the rule named."""
import glob
import json
import os
import re

import pytest

from advanrobot_hri import access, bridge, config, mock, protocol, rostypes, sessions, users

POLICY = access.AccessPolicy.load(config.package_access_file())


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


# services of the findings, served by the fake backend so that a refusal is the bridge's, not a missing service
FINDING_SERVICES = (("/rfid_driven_nav/set_parameters", "dynamic_reconfigure/Reconfigure"),
                    ("/rfid_driven_nav/enable", "std_srvs/SetBool"),
                    ("/sim/inject_fault", "advanrobot_msgs/InjectFault"))


class World:
    """One client of `role` on a fake backend that serves every service a rule names (and the findings' ones)."""

    def __init__(self, role, username=None, policy=POLICY):
        self.clock = Clock()
        self.calls = []
        services = {g.name: g.type for _r, g in policy.grants() if g.kind == "call_service"}
        services.update(FINDING_SERVICES)
        self.backend = mock.FakeBackend(services={
            name: (type_name, self._handler(name, type_name)) for name, type_name in services.items()})
        store = sessions.SessionStore(3600.0, self.clock)
        self.session = store.create(users.User(username or role, role, "scrypt$"))
        self.logs = []
        self.gate = access.AccessGate(policy, log=self.logs.append, clock=self.clock, log_period_s=60.0)
        self.queue = protocol.OutgoingQueue(1000, 10 ** 7)
        self.client = bridge.ClientBridge(self.session, store, self.backend, bridge.TopicHub(self.backend, self.clock),
                                          self.queue, self.clock, 1.0, self.gate)

    def _handler(self, name, type_name):
        response_class = rostypes.service_class(type_name)._response_class

        def handle(request):
            self.calls.append((name, request))
            return response_class()
        return handle

    def send(self, **raw):
        job = self.client.handle(protocol.parse_message(json.dumps(raw), 10 ** 6))
        if job is not None:
            job()
        return self.frames()

    def frames(self):
        out = []
        while (text := self.queue.pop()) is not None:
            out.append(json.loads(text))
        return out

    def published(self, topic):
        return [msg for t, msg in self.backend.published if t == topic]


def refused(frames, request_id):
    statuses = [f for f in frames if f["op"] == "status"]
    return len(statuses) == 1 and statuses[0]["level"] == "error" and statuses[0]["id"] == request_id \
        and "refused" in statuses[0]["msg"]


def _set(msg, path, value):
    parts = path.split(".")
    for part in parts[:-1]:
        msg = msg.setdefault(part, {})
    msg[parts[-1]] = value


def allowed_message(grant, extreme):
    """A message at the edge of what `grant` lets through (every bounded field at its max, or its last value)."""
    msg = {}
    for bound in grant.bounds:
        path = f"{grant.prefix}.{bound.path}" if grant.prefix else bound.path
        _set(msg, path, bound.enum[-1] if bound.enum is not None else (bound.high if extreme else bound.low))
    return msg


ROWS = sorted({(g.kind, g.name, g.type) for _role, g in POLICY.grants()})


def test_the_shipped_file_loads_and_names_real_types_and_fields():
    POLICY.check_types(rostypes.message_class, rostypes.service_class)


_PAGE_CALL = re.compile(r"\.(subscribe|advertise|callService|actionClient)\('(/[^']+)',\s*'([^']+)'")
_ANY_CALL = re.compile(r"\.(subscribe|advertise|callService|actionClient)\(")
_KIND = {"subscribe": "subscribe", "advertise": "publish", "callService": "call_service"}


def page_operations():
    """{role: {(kind, name, type)}} of every ROS call in the page's scripts: views/admin.js is the admin's only
    (the page refuses it to operators); the rest (app.js, widgets.js, the other views) every role's."""
    ops = {role: set() for role in users.ROLES}
    for path in glob.glob(os.path.join(config.package_web_dir(), "js", "**", "*.js"), recursive=True):
        with open(path, encoding="utf-8") as stream:
            text = stream.read()
        roles = ["admin"] if path.endswith(os.path.join("views", "admin.js")) else users.ROLES
        calls = _PAGE_CALL.findall(text)
        if os.path.basename(path) != "ros.js":   # RosLink itself calls roslibjs with its registry's names
            assert len(calls) == len(_ANY_CALL.findall(text)), f"{path}: a ROS call with a name that is not a literal"
        for call, name, type_name in calls:
            if call == "actionClient":   # roslibjs' ActionClient: goal and cancel out, status/feedback/result in
                base = type_name[:-len("Action")]
                found = {("publish", name + "/goal", base + "ActionGoal"),
                         ("publish", name + "/cancel", "actionlib_msgs/GoalID"),
                         ("subscribe", name + "/status", "actionlib_msgs/GoalStatusArray"),
                         ("subscribe", name + "/feedback", base + "ActionFeedback"),
                         ("subscribe", name + "/result", base + "ActionResult")}
            else:
                found = {(_KIND[call], name, type_name)}
            for role in roles:
                ops[role] |= found
    return ops


def test_each_role_gets_exactly_what_the_page_does():
    """Nothing granted that no view uses, nothing a view uses refused. The control pad is the one difference
    with the page on main: it publishes the twist_mux's /teleop/cmd_vel there (the mux branch), never /cmd_vel."""
    page = page_operations()
    for role in users.ROLES:
        granted = {(g.kind, g.name, g.type) for r, g in POLICY.grants() if r == role}
        wanted = {("publish", "/teleop/cmd_vel", t) if (k, n) == ("publish", "/cmd_vel") else (k, n, t)
                  for k, n, t in page[role]}
        assert granted == wanted, (role, granted ^ wanted)
    assert ("subscribe", "/camera/color/image_raw", "sensor_msgs/Image") in page["admin"] - page["operator"]


@pytest.mark.parametrize("role", users.ROLES)
@pytest.mark.parametrize("kind, name, type_name", ROWS, ids=[f"{k}:{n}" for k, n, _t in ROWS])
def test_every_row_is_allowed_for_its_roles_and_refused_for_the_others(kind, name, type_name, role):
    world = World(role)
    grant = POLICY.grant(role, kind, name)
    if kind == "subscribe":
        frames = world.send(op="subscribe", id="s", topic=name, type=type_name)
        if grant is not None:
            assert frames == [] and world.backend.subscriber_count(name) == 1
        else:
            assert refused(frames, "s") and world.backend.subscriber_count(name) == 0
    elif kind == "publish":
        frames = world.send(op="advertise", id="a", topic=name, type=type_name)
        if grant is not None:
            assert frames == []
            for extreme in (False, True):
                assert world.send(op="publish", id="p", topic=name, msg=allowed_message(grant, extreme)) == []
            assert len(world.published(name)) == 2
        else:
            assert refused(frames, "a")
            any_grant = next(g for _r, g in POLICY.grants() if (g.kind, g.name) == (kind, name))
            world.send(op="publish", id="p", topic=name, msg=allowed_message(any_grant, True))
            assert world.published(name) == []
    else:
        frames = world.send(op="call_service", id="c", service=name, type=type_name)
        responses = [f for f in frames if f["op"] == "service_response"]
        if grant is not None:
            assert responses[0]["result"] is True and [c[0] for c in world.calls] == [name]
        else:
            assert refused(frames, "c") and responses[0]["result"] is False and world.calls == []


BOUNDED = [(role, g) for role, g in POLICY.grants() if g.bounds]


@pytest.mark.parametrize("role, grant", BOUNDED, ids=[f"{r}:{g.name}" for r, g in BOUNDED])
def test_each_bounded_field_refuses_a_value_just_outside(role, grant):
    world = World(role)
    world.send(op="advertise", topic=grant.name, type=grant.type)
    for bound in grant.bounds:
        path = f"{grant.prefix}.{bound.path}" if grant.prefix else bound.path
        outside = [max(bound.enum) + 1, "x"] if bound.enum is not None else [bound.high + 0.01, bound.low - 0.01,
                                                                                 "0.1", True, None]
        for value in outside:
            msg = allowed_message(grant, False)
            if value is None:   # a NaN never passes a bound
                value = float("nan")
            _set(msg, path, value)
            frames = world.send(op="publish", id=f"{path}={value!r}", topic=grant.name, msg=msg)
            assert refused(frames, f"{path}={value!r}"), (path, value, frames)
    assert world.published(grant.name) == []


def test_a_twist_without_some_fields_is_checked_at_their_defaults():
    world = World("operator")
    world.send(op="advertise", topic="/teleop/cmd_vel", type="geometry_msgs/Twist")
    assert world.send(op="publish", id="p", topic="/teleop/cmd_vel", msg={"linear": {"x": 0.2}}) == []
    assert world.published("/teleop/cmd_vel")[0].linear.x == pytest.approx(0.2)


@pytest.mark.parametrize("role", users.ROLES)
def test_the_task_goal_carries_the_session_user_whatever_the_client_wrote(role):
    world = World(role, username=f"{role}-7")
    world.send(op="advertise", topic="/task_manager/goal", type="advanrobot_msgs/TaskActionGoal")
    for goal in ({"type": 1, "zones": ["zone_1"], "requested_by": "mallory"}, {"type": 0}):
        assert world.send(op="publish", topic="/task_manager/goal", msg={"goal": goal}) == []
    world.send(op="publish", topic="/task_manager/goal", msg={})   # no goal at all: RECOGNITION, still the user's
    assert [g.goal.requested_by for g in world.published("/task_manager/goal")] == [f"{role}-7"] * 3


def test_operator_admin_task_types_refused_with_the_role_needed():
    world = World("operator")
    world.send(op="advertise", topic="/task_manager/goal", type="advanrobot_msgs/TaskActionGoal")
    for task_type in (2, 3, 4, 5):
        frames = world.send(op="publish", id=f"g{task_type}", topic="/task_manager/goal",
                            msg={"goal": {"type": task_type}})
        assert refused(frames, f"g{task_type}") and "needs the admin role" in frames[0]["msg"]
    assert world.published("/task_manager/goal") == []
    admin = World("admin")
    admin.send(op="advertise", topic="/task_manager/goal", type="advanrobot_msgs/TaskActionGoal")
    frames = admin.send(op="publish", id="g6", topic="/task_manager/goal", msg={"goal": {"type": 6}})
    assert refused(frames, "g6") and "needs" not in frames[0]["msg"]   # DIAGNOSE: no view asks for it


# ---- issue 17, item 1: what an operator did with the whole ROS graph, one test each
def test_finding_operator_set_rfid_driven_nav_parameters_refused():
    for role in users.ROLES:   # operation settings go through REST PUT /api/settings/operation (admin, 403 else)
        world = World(role)
        frames = world.send(op="call_service", id="set", service="/rfid_driven_nav/set_parameters",
                            type="dynamic_reconfigure/Reconfigure",
                            args={"config": {"doubles": [{"name": "th_twist", "value": 42.0}],
                                             "bools": [{"name": "twist_enabled", "value": False}]}})
        assert refused(frames, "set") and world.calls == []


def test_finding_rfid_driven_nav_enable_answered_refused():
    for role in users.ROLES:
        world = World(role)
        assert refused(world.send(op="call_service", id="en", service="/rfid_driven_nav/enable",
                                  args={"data": False}), "en")
        assert world.calls == []


def test_finding_sim_inject_fault_answered_refused():
    for role in users.ROLES:
        world = World(role)
        assert refused(world.send(op="call_service", id="f", service="/sim/inject_fault"), "f")
        assert world.calls == []


def test_finding_mission_goal_started_a_mission_without_a_task_row_refused():
    """Missions and recognitions start only as tasks of the task manager: no role reaches mission_manager's
    actions (mission, recognition) directly."""
    for role in users.ROLES:
        world = World(role)
        for action, kind in (("/mission", "Mission"), ("/recognition", "Recognition")):
            for suffix, type_name in (("goal", f"advanrobot_msgs/{kind}ActionGoal"),
                                      ("cancel", "actionlib_msgs/GoalID")):
                topic = f"{action}/{suffix}"
                assert refused(world.send(op="advertise", id=topic, topic=topic, type=type_name), topic)
                world.send(op="publish", topic=topic, msg={})
        assert world.backend.published == []


def test_finding_cmd_vel_drove_the_robot_refused():
    for role in users.ROLES:
        world = World(role)
        assert refused(world.send(op="advertise", id="a", topic="/cmd_vel", type="geometry_msgs/Twist"), "a")
        world.send(op="publish", id="p", topic="/cmd_vel", msg={"linear": {"x": 0.5}})
        # the pad's own topic neither takes a speed beyond the base's limits
        world.send(op="advertise", topic="/teleop/cmd_vel", type="geometry_msgs/Twist")
        assert refused(world.send(op="publish", id="fast", topic="/teleop/cmd_vel", msg={"linear": {"x": 6.4}}),
                       "fast")
        assert world.backend.published == []


def test_finding_operator_subscribed_the_camera_refused():
    world = World("operator")
    frames = world.send(op="subscribe", id="cam", topic="/camera/color/image_raw", type="sensor_msgs/Image")
    assert refused(frames, "cam") and "needs the admin role" in frames[0]["msg"]
    frames = world.send(op="subscribe", id="cam2", topic="/camera/color/image_raw")   # without a type too
    assert refused(frames, "cam2") and world.backend.subscriber_count("/camera/color/image_raw") == 0
    admin = World("admin")
    assert admin.send(op="subscribe", topic="/camera/color/image_raw") == []   # the admin's teleoperation view


def test_finding_emergency_stop_spoofed_refused():
    for role in users.ROLES:
        world = World(role)
        assert refused(world.send(op="advertise", id="e", topic="/emergency_stop", type="std_msgs/Bool"), "e")
        world.send(op="publish", topic="/emergency_stop", msg={"data": False})
        assert world.backend.published == []
        assert world.send(op="subscribe", topic="/emergency_stop") == []   # reading it is every view's status


def test_finding_mission_manager_site_spoofed_refused():
    for role in users.ROLES:
        world = World(role)
        assert refused(world.send(op="advertise", id="s", topic="/mission_manager/site", type="std_msgs/String"),
                       "s")
        world.send(op="publish", topic="/mission_manager/site", msg={"data": '{"zones": ["forged"]}'})
        assert world.backend.published == []


# ---- deny by default, types, logs
def test_a_name_or_type_not_in_the_list_is_refused():
    world = World("admin")
    assert refused(world.send(op="subscribe", id="t", topic="/tf"), "t")
    assert refused(world.send(op="subscribe", id="m", topic="/map", type="std_msgs/String"), "m")
    assert refused(world.send(op="subscribe", id="ns", topic="map_extra"), "ns")
    assert refused(world.send(op="call_service", id="z", service="/detect_zone", type="std_srvs/Trigger"), "z")
    assert world.send(op="subscribe", id="msg", topic="/map", type="nav_msgs/msg/OccupancyGrid") == []
    assert world.backend.types["/map"] == "nav_msgs/OccupancyGrid"


@pytest.mark.parametrize("op", ["set_level", "advertise_service", "unadvertise_service", "service_response",
                                "fragment", "send_action_goal"])
def test_ops_outside_the_bridge_are_refused(op):
    world = World("admin")
    with pytest.raises(protocol.ProtocolError):   # the parser knows only the subset
        protocol.parse_message(json.dumps({"op": op, "id": "x"}), 10 ** 6)
    world.client.handle({"op": op, "id": "x", "service": "/detect_zone"})   # and the bridge refuses it too
    assert refused(world.frames(), "x")


def test_no_policy_refuses_everything():
    world = World("admin")
    client = bridge.ClientBridge(world.session, world.client._sessions, world.backend,
                                 bridge.TopicHub(world.backend, world.clock), world.queue, world.clock, 1.0)
    client.handle(protocol.parse_message('{"op": "subscribe", "id": "b", "topic": "/battery_state"}', 10 ** 6))
    assert refused(world.frames(), "b") and world.backend.subscriber_count("/battery_state") == 0


def test_refusals_are_logged_with_the_user_once_per_period():
    world = World("operator", username="olga")
    world.client.peer = "10.0.0.9:5555"
    for i in range(5):
        world.send(op="advertise", id=i, topic="/cmd_vel", type="geometry_msgs/Twist")
    world.send(op="call_service", service="/sim/inject_fault")
    assert len(world.logs) == 2 and world.gate.refused == 6
    assert "advertise /cmd_vel for olga (operator) from 10.0.0.9:5555" in world.logs[0]
    assert "call_service /sim/inject_fault for olga" in world.logs[1]
    world.clock.t += 61.0
    world.send(op="advertise", topic="/cmd_vel", type="geometry_msgs/Twist")
    assert len(world.logs) == 3 and "(and 4 more like it since the last report)" in world.logs[2]


# ---- the file itself
GOOD = {"op": "subscribe", "name": "/map", "type": "nav_msgs/OccupancyGrid", "roles": ["operator"]}
BAD_RULES = [
    ({**GOOD, "op": "set_level"}, "op must be one of"),
    ({**GOOD, "name": "/map/*"}, "exact global ROS name"),
    ({**GOOD, "name": "map"}, "exact global ROS name"),
    ({**GOOD, "type": "OccupancyGrid"}, "type must be"),
    ({**GOOD, "roles": ["guest"]}, "roles must be"),
    ({**GOOD, "roles": []}, "roles must be"),
    ({**GOOD, "role": ["admin"]}, "unknown key"),
    ({**GOOD, "fields": {"data": {"min": 0, "max": 1}}}, "only publish and action rules bound fields"),
    ({**GOOD, "op": "publish", "type": "geometry_msgs/Twist", "fields": {"linear.x": {"min": 1, "max": 0}}},
     "min <= max"),
    ({**GOOD, "op": "publish", "type": "geometry_msgs/Twist", "fields": {"linear.x": {"max": 1}}}, "min and max"),
    ({**GOOD, "op": "publish", "type": "geometry_msgs/Twist", "fields": {"linear.x": {"enum": []}}}, "enum"),
    ({**GOOD, "op": "action", "type": "advanrobot_msgs/TaskActionGoal"}, "the action's"),
    ({**GOOD, "requester": "requested_by"}, "requester"),
    ("subscribe /map", "must be a mapping"),
]


@pytest.mark.parametrize("rule, message", BAD_RULES, ids=[m for _r, m in BAD_RULES])
def test_a_bad_rule_is_refused_naming_it(rule, message):
    with pytest.raises(access.AccessError, match=message) as error:
        access.AccessPolicy.from_mapping({"rules": [GOOD, rule]}, "access.yaml")
    assert "access.yaml: rules[1]" in str(error.value)


def test_a_duplicate_grant_and_a_bad_layout_are_refused():
    with pytest.raises(access.AccessError, match=r"rules\[1\].*already granted by access.yaml: rules\[0\]"):
        access.AccessPolicy.from_mapping({"rules": [GOOD, {**GOOD, "roles": ["admin", "operator"]}]}, "access.yaml")
    for data in (None, [], {"rules": {}}, {"rules": [], "extra": 1}):
        with pytest.raises(access.AccessError, match="one key, 'rules'"):
            access.AccessPolicy.from_mapping(data, "access.yaml")


@pytest.mark.parametrize("rule, message", [
    ({**GOOD, "type": "nav_msgs/NoSuchGrid"}, "unknown message type"),
    ({**GOOD, "op": "call_service", "name": "/detect_zone", "type": "advanrobot_msgs/NoSuch"}, "unknown service"),
    ({**GOOD, "op": "publish", "type": "geometry_msgs/Twist", "fields": {"linear.w": {"min": 0, "max": 1}}},
     "has no field linear.w"),
    ({**GOOD, "op": "publish", "type": "std_msgs/String", "fields": {"data": {"min": 0, "max": 1}}}, "does not fit"),
    ({**GOOD, "op": "action", "name": "/task_manager", "type": "advanrobot_msgs/TaskAction",
      "requester": "type"}, "requester goal.type is not a string"),
])
def test_a_rule_naming_an_unknown_type_or_field_is_refused(rule, message):
    policy = access.AccessPolicy.from_mapping({"rules": [rule]}, "access.yaml")
    with pytest.raises(access.AccessError, match=message) as error:
        policy.check_types(rostypes.message_class, rostypes.service_class)
    assert "access.yaml: rules[0]" in str(error.value)


def test_a_missing_or_broken_file_is_refused(tmp_path):
    with pytest.raises(access.AccessError, match="cannot read"):
        access.AccessPolicy.load(str(tmp_path / "none.yaml"))
    broken = tmp_path / "broken.yaml"
    broken.write_text("rules: [\n")
    with pytest.raises(access.AccessError, match="not valid YAML"):
        access.AccessPolicy.load(str(broken))


def test_the_access_file_is_a_documented_parameter(tmp_path):
    assert config.HriConfig.from_mapping({}).access_file == config.package_access_file()
    assert config.HriConfig.from_mapping({"access_file": str(tmp_path / "a.yaml")}).access_file.endswith("a.yaml")
    with pytest.raises(config.ConfigError, match="~access_file"):
        config.HriConfig.from_mapping({"access_file": 3})
