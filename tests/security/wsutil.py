"""Websocket helpers of the intruder suite: a raw client (websockets) speaking rosbridge v2 to the real server."""
import json

import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from advanrobot_hri.server import COOKIE


def open_socket(node, token=None, origin=None, headers=None):
    extra = dict(headers or {})
    if token:
        extra["Cookie"] = f"{COOKIE}={token}"
    return connect(node.ws_url, open_timeout=20, origin=origin, additional_headers=extra, max_size=2 ** 24)


def reply_to(ws, op_id, op="status"):
    """The first frame answering op_id with the given op (other frames, e.g. a status before a service_response,
    are skipped); raises when the socket closes first."""
    while True:
        frame = json.loads(ws.recv(timeout=20))
        if frame.get("id") == op_id and frame.get("op") == op:
            return frame


def assert_refused(ws, op, reasons=("refused",)):
    """Sends op (with an id) and checks the server refused it with a status error giving one of the reasons."""
    ws.send(json.dumps(op))
    frame = reply_to(ws, op["id"])
    assert frame["level"] == "error" and any(r in frame["msg"] for r in reasons), frame
    if op["op"] == "call_service":
        response = reply_to(ws, op["id"], "service_response")
        assert response["result"] is False and "refused" in json.dumps(response["values"]), response
    return frame


def close_code(ws):
    with pytest.raises(ConnectionClosed) as closed:
        while True:
            ws.recv(timeout=20)
    return closed.value.rcvd.code if closed.value.rcvd else None


def assert_unauthenticated(ws, op):
    """Sends op on a socket without a valid session: only error statuses come back, then close 4401."""
    ws.send(json.dumps(op))
    frames = []
    with pytest.raises(ConnectionClosed) as closed:
        while True:
            frames.append(json.loads(ws.recv(timeout=20)))
    assert frames and all(f["op"] == "status" and f["level"] == "error" for f in frames), frames
    assert closed.value.rcvd.code == 4401
    return frames
