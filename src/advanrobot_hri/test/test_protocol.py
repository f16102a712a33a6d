import json

import pytest

from advanrobot_hri import protocol


def parse(obj, max_bytes=10000):
    return protocol.parse_message(json.dumps(obj), max_bytes)


def test_subscribe_defaults_and_name_resolution():
    op = parse({"op": "subscribe", "id": "s1", "topic": "map", "type": "nav_msgs/OccupancyGrid",
                "throttle_rate": 1000, "compression": "png"})
    assert op == {"op": "subscribe", "id": "s1", "topic": "/map", "type": "nav_msgs/OccupancyGrid",
                  "throttle_rate": 1000, "queue_length": 0, "compression": "png"}


@pytest.mark.parametrize("obj, message", [
    ({"op": "fragment"}, "unsupported op"),
    ({"topic": "/x"}, "unsupported op None"),
    ({"op": "subscribe", "topic": "bad name"}, "not a ROS graph name"),
    ({"op": "subscribe", "topic": "/x", "compression": "cbor"}, "compression"),
    ({"op": "subscribe", "topic": "/x", "throttle_rate": -1}, "throttle_rate"),
    ({"op": "subscribe", "topic": "/x", "queue_length": "5"}, "queue_length"),
    ({"op": "advertise", "topic": "/x"}, "'type'"),
    ({"op": "advertise", "topic": "/x", "type": "Twist"}, "not a ROS type name"),
    ({"op": "publish", "topic": "/x", "msg": [1]}, "'msg' must be a JSON object"),
    ({"op": "call_service", "service": "/s", "args": 3}, "'args'"),
    ({"op": "auth"}, "'mac'"),
    ({"op": "publish", "id": [1], "topic": "/x"}, "'id'"),
])
def test_bad_ops_are_refused_with_the_reason(obj, message):
    with pytest.raises(protocol.ProtocolError, match=message):
        parse(obj)


def test_not_json_binary_and_too_big():
    with pytest.raises(protocol.ProtocolError, match="not valid JSON"):
        protocol.parse_message("{", 100)
    with pytest.raises(protocol.ProtocolError, match="JSON object"):
        protocol.parse_message("[1]", 100)
    with pytest.raises(protocol.ProtocolError, match="binary"):
        protocol.parse_message(b"{}", 100)
    with pytest.raises(protocol.ProtocolError, match="exceeds"):
        protocol.parse_message(json.dumps({"op": "publish", "pad": "x" * 200}), 100)


@pytest.mark.parametrize("text", ["", "a", "ab", "abc", '{"op":"publish"}', json.dumps({"data": list(range(5000))}),
                                  '{"s": "é ü 漢"}'])
def test_png_compression_roundtrips(text):
    assert protocol.png_decompress(protocol.png_compress(text)) == text


def test_png_frame_compresses_an_occupancy_grid_like_payload():
    text = protocol.publish_frame("/map", {"data": [0] * 40000 + [100] * 1000})
    frame = json.loads(protocol.png_frame(text))
    assert frame["op"] == "png"
    assert len(frame["data"]) < len(text) / 10
    assert json.loads(protocol.png_decompress(frame["data"]))["topic"] == "/map"


def test_throttle():
    throttle = protocol.Throttle(500)
    assert [throttle.admit(t) for t in (0.0, 0.2, 0.49, 0.5, 0.9, 1.1)] == [True, False, False, True, False, True]
    assert throttle.skipped == 3
    assert protocol.Throttle(0).admit(0.0) and protocol.Throttle(0).admit(0.0)


def test_queue_drops_oldest_per_key_and_counts():
    queue = protocol.OutgoingQueue(100, 10 ** 6)
    queue.set_limit("/pose", 2)
    for i in range(5):
        queue.put("/pose", f"p{i}")
    assert len(queue) == 2 and queue.dropped["/pose"] == 3
    assert [queue.pop(), queue.pop(), queue.pop()] == ["p3", "p4", None]


def test_queue_round_robin_lets_small_topics_past_a_large_one():
    queue = protocol.OutgoingQueue(100, 10 ** 6)
    for i in range(3):
        queue.put("/map", "M" * 1000 + str(i))
    for i in range(3):
        queue.put("/pose", f"p{i}")
    order = [queue.pop()[-1] if queue else None for _ in range(6)]
    assert order == ["0", "0", "1", "1", "2", "2"]


def test_queue_global_bounds_drop_the_oldest_and_keep_control():
    queue = protocol.OutgoingQueue(3, 10 ** 6)
    queue.put(protocol.CONTROL, "c0")
    for i in range(4):
        queue.put(f"/t{i}", f"m{i}")
    assert len(queue) == 3 and queue.total_dropped() == 2
    assert sorted(queue.pop() for _ in range(3)) == ["c0", "m2", "m3"]
    by_bytes = protocol.OutgoingQueue(100, 2500)
    for _ in range(5):
        by_bytes.put("/map", "x" * 1000)
        by_bytes.put("/pose", "p")
    assert by_bytes.queued_bytes <= 2500 and by_bytes.dropped["/map"] >= 3
    assert by_bytes.peak_bytes <= 2500 + 1000


def test_queue_notifies_and_forgets():
    calls = []
    queue = protocol.OutgoingQueue(10, 10 ** 6, notify=lambda: calls.append(1))
    queue.put("/a", "x")
    queue.put("/b", "y")   # not empty: the sender has not drained it yet, no wake-up needed
    queue.forget("/a")
    assert calls == [1] and len(queue) == 1 and queue.pop() == "y"
    assert queue.pop() is None
    queue.put("/a", "z")
    assert calls == [1, 1]


def test_replies():
    status = json.loads(protocol.status_frame("error", "bad", "id1", "publish"))
    assert status == {"op": "status", "level": "error", "msg": "bad", "id": "id1", "failed_op": "publish"}
    reply = json.loads(protocol.service_response_frame("/s", 7, True, {"a": 1}))
    assert reply == {"op": "service_response", "service": "/s", "result": True, "values": {"a": 1}, "id": 7}
