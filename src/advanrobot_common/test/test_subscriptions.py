"""advanrobot_common.subscriptions: the repair of subscriptions rospy's registration race left unconnected.

Against a fake master and a fake node served over XML-RPC on loopback (no ROS master): the two-strike rule,
the once-per-pair rule, the lookups, and a master that does not answer.
"""
import threading
import time
from xmlrpc.server import SimpleXMLRPCServer

import pytest

from advanrobot_common.subscriptions import SubscriptionRepair, inbound_connections, missing_publishers

ME = "/listener"
PUB_A, PUB_B = "http://localhost:1111/", "http://localhost:2222/"


class FakeGraph:
    """A fake master (getSystemState, lookupNode) and a fake slave API of ME (getBusInfo, publisherUpdate)."""

    def __init__(self):
        self.publishers = {"/chatter": ["/talker_a", "/talker_b"]}
        self.subscribers = {"/chatter": [ME, "/other"]}
        self.uris = {"/talker_a": PUB_A, "/talker_b": PUB_B}
        self.inbound = [("/chatter", PUB_A)]
        self.updates = []
        self.servers = []

    def _serve(self, functions):
        server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False, allow_none=True)
        for f in functions:
            server.register_function(f)
        threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True).start()
        self.servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/"

    def start(self):
        def getSystemState(_caller):
            return 1, "state", [[[t, n] for t, n in self.publishers.items()],
                                [[t, n] for t, n in self.subscribers.items()], []]

        def lookupNode(_caller, name):
            if name in self.uris:
                return 1, "node", self.uris[name]
            return -1, f"unknown node [{name}]", ""

        def getBusInfo(_caller):
            return 1, "bus info", [[i, uri, "i", "TCPROS", topic, True, ""]
                                   for i, (topic, uri) in enumerate(self.inbound)]

        def publisherUpdate(caller, topic, uris):
            self.updates.append((caller, topic, list(uris)))
            return 1, "", 0

        return self._serve([getSystemState, lookupNode]), self._serve([getBusInfo, publisherUpdate])

    def close(self):
        for s in self.servers:
            s.shutdown()
            s.server_close()


@pytest.fixture
def graph():
    g = FakeGraph()
    yield g
    g.close()


def _repair(graph, **kwargs):
    master_uri, node_uri = graph.start()
    return SubscriptionRepair(ME, node_uri, master_uri, **kwargs)


def test_missing_publishers_counts_inbound_connections_per_topic():
    state = [[["/a", ["/p1", "/p2"]], ["/b", ["/p1"]], ["/c", ["/p3"]]],
             [["/a", [ME]], ["/b", [ME]], ["/c", ["/someone_else"]], ["/d", [ME]]], []]
    bus = [[0, "http://p1/", "i", "TCPROS", "/a", True, ""], [1, "http://p1/", "i", "TCPROS", "/b", True, ""],
           [2, "http://x/", "o", "TCPROS", "/a", True, ""]]  # an outbound connection is not an inbound one
    assert missing_publishers(ME, state, inbound_connections(bus)) == {"/a": ["/p1", "/p2"]}


def test_a_publisher_missing_twice_is_announced_with_the_masters_full_list(graph):
    logs = []
    repair = _repair(graph, log_warning=logs.append)
    assert repair.check() == []  # first strike: it may be connecting right now
    assert graph.updates == []
    assert repair.check() == [("/chatter", PUB_B)]
    assert graph.updates == [("/master", "/chatter", [PUB_A, PUB_B])]
    assert len(logs) == 1 and "/chatter" in logs[0] and PUB_B in logs[0]
    assert repair.repairs == [("/chatter", PUB_B)]


def test_a_connection_made_between_checks_is_left_alone(graph):
    repair = _repair(graph)
    assert repair.check() == []
    graph.inbound.append(("/chatter", PUB_B))
    assert repair.check() == []
    assert graph.updates == []


def test_a_pair_is_announced_once_until_it_was_seen_connected(graph):
    repair = _repair(graph)
    repair.check()
    assert repair.check() == [("/chatter", PUB_B)]
    assert repair.check() == []  # a dead publisher still listed by the master: not announced every check
    graph.inbound.append(("/chatter", PUB_B))
    assert repair.check() == []
    graph.inbound.remove(("/chatter", PUB_B))  # lost again later (e.g. the node subscribed anew)
    repair.check()
    assert repair.check() == [("/chatter", PUB_B)]
    assert len(graph.updates) == 2


def test_a_publisher_that_went_away_is_skipped(graph):
    repair = _repair(graph)
    del graph.uris["/talker_b"]  # listed in the state, gone at lookupNode
    graph.inbound.clear()
    repair.check()
    assert repair.check() == [("/chatter", PUB_A)]
    assert graph.updates == [("/master", "/chatter", [PUB_A])]


def test_topics_the_node_does_not_subscribe_are_not_its_business(graph):
    graph.subscribers["/chatter"] = ["/other"]
    repair = _repair(graph)
    repair.check()
    assert repair.check() == []
    assert graph.updates == []


def test_a_master_that_does_not_answer_skips_the_check():
    repair = SubscriptionRepair(ME, "http://127.0.0.1:9/", "http://127.0.0.1:9/", timeout_s=0.5)
    assert repair.check() == []
    assert repair.last_error and "skipped" in repair.last_error


def test_the_thread_checks_with_back_off_and_stops(graph):
    repair = _repair(graph, first_period_s=0.05, max_period_s=0.1).start()
    try:
        deadline = threading.Event()
        for _ in range(100):
            if repair.repairs:
                break
            deadline.wait(0.05)
    finally:
        repair.stop()
    assert repair.repairs == [("/chatter", PUB_B)]


@pytest.mark.parametrize(("first", "most"), [(0.0, 1.0), (2.0, 1.0), (-1.0, 5.0)])
def test_bad_periods_are_refused(first, most):
    with pytest.raises(ValueError, match="first_period_s"):
        SubscriptionRepair(ME, "http://x/", "http://y/", first_period_s=first, max_period_s=most)


def test_no_check_runs_while_paused(graph):
    repair = _repair(graph)
    repair.check()
    results = []
    with repair.paused():
        worker = threading.Thread(target=lambda: results.append(repair.check()))
        worker.start()
        worker.join(0.3)
        assert worker.is_alive() and results == []  # held until the block ends
    worker.join(5)
    assert results == [[("/chatter", PUB_B)]]


def test_a_kick_starts_the_quick_checks_again(graph):
    """Without the kick the lost connection below would wait for the checks at 3.15 and 6.35 s (two strikes)."""
    repair = _repair(graph, first_period_s=0.05, max_period_s=30.0).start()
    try:
        ticker = threading.Event()
        while len(repair.repairs) < 1:
            ticker.wait(0.02)
        graph.inbound.append(("/chatter", PUB_B))  # reconnected
        ticker.wait(1.6)  # the checks at 0.35, 0.75 and 1.55 s see it connected
        graph.inbound.remove(("/chatter", PUB_B))  # a new subscription lost to the race
        kicked_at = time.monotonic()
        repair.kick()
        while len(repair.repairs) < 2 and time.monotonic() - kicked_at < 10:
            ticker.wait(0.02)
        assert len(repair.repairs) == 2
        assert time.monotonic() - kicked_at < 3.0, "the kick did not bring the next checks forward"
    finally:
        repair.stop()
