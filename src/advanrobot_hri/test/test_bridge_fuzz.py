"""Whatever a client sends, the bridge answers (a reply or nothing) and never raises: property-based."""
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from advanrobot_hri import access, bridge, config, mock, protocol, sessions, users

POLICY = access.AccessPolicy.load(config.package_access_file())

TOPICS = st.sampled_from(["/cmd_vel", "/teleop/cmd_vel", "/task_manager/goal", "/map", "map", "/x", "", "bad name",
                          3, None])
TYPES = st.sampled_from(["geometry_msgs/Twist", "advanrobot_msgs/TaskActionGoal", "nav_msgs/OccupancyGrid",
                         "std_msgs/String", "no/Such", "Twist", 5, None])
JSON = st.recursive(st.none() | st.booleans() | st.integers(-2 ** 70, 2 ** 70) | st.floats() | st.text(max_size=5),
                    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                                 max_size=3), max_leaves=6)
MSGS = st.one_of(JSON, st.fixed_dictionaries({}, optional={
    "linear": st.fixed_dictionaries({}, optional={"x": JSON}), "goal": st.fixed_dictionaries(
        {}, optional={"type": st.integers(-1, 300) | JSON, "zones": JSON}), "data": JSON, "header": JSON}))
OPS = st.fixed_dictionaries({"op": st.sampled_from([*protocol.OPS, "fragment", 1])}, optional={
    "id": st.none() | st.text(max_size=4) | st.integers() | JSON, "topic": TOPICS, "type": TYPES, "msg": MSGS,
    "service": st.sampled_from(["/svc", "detect_zone", "", 4]), "args": JSON, "throttle_rate": JSON | st.integers(),
    "queue_length": JSON | st.integers(), "compression": st.sampled_from(["none", "png", "cbor", None, 1]),
    "latch": JSON, "queue_size": JSON | st.integers(), "mac": JSON})


def make_client(role):
    clock = lambda: 100.0  # noqa: E731 - a frozen clock
    store = sessions.SessionStore(3600.0, clock)
    session = store.create(users.User("u", role, "scrypt$"))
    backend = mock.FakeBackend(types={"/x": "std_msgs/String"})
    queue = protocol.OutgoingQueue(1000, 10 ** 7)
    client = bridge.ClientBridge(session, store, backend, bridge.TopicHub(backend, clock), queue, clock, 1.0,
                                 access.AccessGate(POLICY, log=lambda _text: None, clock=clock))
    return client, backend, queue


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ops=st.lists(OPS, min_size=1, max_size=6), role=st.sampled_from(["operator", "admin"]))
def test_any_sequence_of_ops_is_answered_never_raised(ops, role):
    client, backend, queue = make_client(role)
    for raw in ops:
        try:
            text = json.dumps(raw)
        except ValueError:
            continue
        try:
            op = protocol.parse_message(text, 10 ** 6)
        except protocol.ProtocolError:
            continue
        job = client.handle(op)
        if job is not None:
            job()
    for topic, msg in backend.published:   # only what the role's rules allow reached the backend
        grant = POLICY.grant(role, "publish", topic)
        assert grant is not None, topic
        if topic == "/task_manager/goal":
            assert msg.goal.type in (0, 1) or role == "admin" and msg.goal.type <= 5
            assert msg.goal.requested_by == "u"
        if topic == "/teleop/cmd_vel":
            assert abs(msg.linear.x) <= 0.3 and msg.linear.y == 0 and abs(msg.angular.z) <= 1.0
    while (frame := queue.pop()) is not None:
        assert json.loads(frame)["op"] in ("status", "service_response", "publish", "png")
    client.close()
