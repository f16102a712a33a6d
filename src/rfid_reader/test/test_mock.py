"""The emulated reader itself, with a bare socket (no sllurp): it must stay up while idle, as a reader does.

A real reader keeps an idle LLRP connection open and keeps listening between clients. The emulator waits on
socket timeouts for both; on Python 3.8 those raise `socket.timeout`, which is not yet `TimeoutError` (it is
only since 3.10), and an emulator that caught only the latter closed every connection after 10 ms of silence
and stopped listening after 0.1 s without a client. These tests fail on 3.8 with such an emulator.
"""
import socket
import struct

from rfid_reader.mock import (
    GET_READER_CAPABILITIES,
    GET_READER_CAPABILITIES_RESPONSE,
    KEEPALIVE,
    READER_EVENT_NOTIFICATION,
    encode_message,
)
from tests.harness.plugin import wait_for

RECV_TIMEOUT_S = 5.0


def _recv_exactly(sock, n):
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        assert chunk, f"the emulator closed the connection (had {len(data)} of {n} bytes)"
        data += chunk
    return data


def recv_message(sock):
    """One LLRP message from `sock`: (type, body)."""
    type_word, length, _ = struct.unpack("!HII", _recv_exactly(sock, 10))
    return type_word & 0x3FF, _recv_exactly(sock, length - 10)


def connect(emulator):
    sock = socket.create_connection(("127.0.0.1", emulator.port), timeout=RECV_TIMEOUT_S)
    msg_type, _ = recv_message(sock)
    assert msg_type == READER_EVENT_NOTIFICATION  # a reader greets every connection with ConnectionAttemptEvent
    return sock


def test_an_idle_connection_stays_open_and_is_answered(emulator):
    emulator.keepalive_period_s = 0.05  # each KEEPALIVE comes after several idle 10 ms receive timeouts
    with connect(emulator) as sock:
        assert [recv_message(sock)[0] for _ in range(3)] == [KEEPALIVE] * 3
        sock.sendall(encode_message(GET_READER_CAPABILITIES, 7, b"\x00"))
        msg_type = KEEPALIVE
        while msg_type == KEEPALIVE:
            msg_type, _ = recv_message(sock)
        assert msg_type == GET_READER_CAPABILITIES_RESPONSE
    assert emulator.connections == 1


def test_the_listener_outlives_idle_time_and_takes_the_next_client(emulator):
    with connect(emulator):
        pass
    idle_before = emulator.idle_accepts
    wait_for(lambda: emulator.idle_accepts >= idle_before + 2, 5.0, what="two idle accept() timeouts")
    with connect(emulator):
        pass
    wait_for(lambda: emulator.connections == 2, 5.0, what="the second connection counted")
