"""A client's close() and an op of the same client running in another worker thread: whichever starts first,
nothing the client subscribed stays subscribed. The server's websocket task can be cancelled while it waits for
an op (a server shutting down, a test client leaving), so close() may come while a subscribe is half done."""
import threading

import pytest

from advanrobot_hri import access, bridge, config, mock, protocol, sessions, users


class SlowBackend(mock.FakeBackend):
    """subscribe() waits until the test lets it go, like a master call on a busy machine."""

    def __init__(self):
        super().__init__(types={"/map": "nav_msgs/OccupancyGrid"})
        self.entered = threading.Event()
        self.release = threading.Event()

    def subscribe(self, topic, type_name, callback):
        self.entered.set()
        assert self.release.wait(10), "the test did not release subscribe()"
        return super().subscribe(topic, type_name, callback)


def _client(backend):
    clock = lambda: 100.0  # noqa: E731 - a frozen clock
    store = sessions.SessionStore(3600.0, clock)
    session = store.create(users.User("u", "operator", "scrypt$"))
    gate = access.AccessGate(access.AccessPolicy.load(config.package_access_file()))   # operators get /map
    return bridge.ClientBridge(session, store, backend, bridge.TopicHub(backend, clock),
                               protocol.OutgoingQueue(100, 10 ** 6), clock, 1.0, gate)


def _subscribe_op():
    return protocol.parse_message('{"op": "subscribe", "topic": "/map"}', 10 ** 6)


def test_close_during_a_subscribe_releases_the_subscription():
    backend = SlowBackend()
    client = _client(backend)
    op = threading.Thread(target=client.handle, args=(_subscribe_op(),))
    op.start()
    assert backend.entered.wait(10)
    closer = threading.Thread(target=client.close)
    closer.start()
    closer.join(0.2)     # close() waits for the op instead of running past it
    backend.release.set()
    op.join(10)
    closer.join(10)
    assert not op.is_alive() and not closer.is_alive()
    assert backend.subscriber_count("/map") == 0


def test_an_op_after_close_is_refused_and_subscribes_nothing():
    backend = SlowBackend()
    backend.release.set()
    client = _client(backend)
    client.close()
    with pytest.raises(bridge.SessionExpiredError):
        client.handle(_subscribe_op())
    assert backend.subscriber_count("/map") == 0
