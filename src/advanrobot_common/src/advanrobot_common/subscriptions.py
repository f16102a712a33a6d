"""Repair of subscriptions that rospy's registration race left without a connection.

rospy keeps a queue of the publisher lists it learns for a topic and acts only on the newest entry of
each topic. When a node subscribes while a publisher of that topic registers (every node of a launch
file starts at once), the master's `publisherUpdate` naming the new publisher can be queued before
the reply of `registerSubscriber`, which the master computed just before. The stale list then wins,
the newer one is thrown away, and the subscriber never connects to that publisher: the topic stays
silent for the node's whole life, with no error anywhere. CI met it as an amcl stand-in that never
received `/sim/localization_jump`.

The repair asks the master which nodes publish each topic this node subscribes to, compares that
with the node's own inbound connections (its slave API `getBusInfo`), and when a publisher has been
missing at two checks in a row it tells the node's slave API `publisherUpdate` the master's current
list, the very call the master makes. rospy then connects as it would have; it keeps connections it
already has, so a repair never duplicates or drops one. Two strikes, because a connection that is
being set up right now is missing once.

The race can only strike when the node subscribes, so checks come quickly at first (after 1, 2, 4 s,
...) and then every `max_period_s`, which still catches a subscription made later; a node that subscribes
on demand (the web interface's bridge) calls `kick()` after it, and the quick checks start again.

Plain Python on the ROS master/slave XML-RPC APIs: no rospy. A node starts it with
`SubscriptionRepair.for_node(rospy).start()` right after `rospy.init_node`.
"""
from __future__ import annotations

import contextlib
import threading
import xmlrpc.client

RACE_MARK = "rospy's registration race"  # in every repair's log line, for whoever counts them


class _TimeoutTransport(xmlrpc.client.Transport):
    """An XML-RPC transport whose sockets time out, so a hung node cannot hang the repair thread."""

    def __init__(self, timeout_s):
        super().__init__()
        self._timeout_s = timeout_s

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self._timeout_s
        return conn


def _proxy(uri, timeout_s):
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout_s))


def _value(reply, what):
    """The value of a ROS XML-RPC reply (code, status message, value); ValueError when code is not 1."""
    code, message, value = reply
    if code != 1:
        raise ValueError(f"{what}: {message}")
    return value


def inbound_connections(bus_info):
    """{(topic, publisher URI)} of a node's getBusInfo value (rows [id, endpoint URI, direction, transport, topic,
    ...]; direction "i" is a subscription's connection to a publisher)."""
    return {(row[4], row[1]) for row in bus_info if len(row) > 4 and row[2] == "i"}


def missing_publishers(caller_id, system_state, connected):
    """{topic: [publisher node names]} of the topics `caller_id` subscribes to that lack an inbound connection.

    `system_state` is the master's getSystemState value ([publishers, subscribers, services], each a list
    of [name, [node names]]); `connected` the node's `inbound_connections`. Only topics with fewer inbound
    connections than publishers are returned, with all their publishers: which of them is missing needs their
    URIs (see `SubscriptionRepair`).
    """
    publishers = {topic: list(nodes) for topic, nodes in system_state[0]}
    inbound = {}
    for topic, _uri in connected:
        inbound[topic] = inbound.get(topic, 0) + 1
    out = {}
    for topic, nodes in system_state[1]:
        pubs = publishers.get(topic, [])
        if caller_id in nodes and pubs and inbound.get(topic, 0) < len(pubs):
            out[topic] = pubs
    return out


class SubscriptionRepair:
    """Checks this node's subscriptions against the master and reconnects what rospy's race lost.

    Args:
        caller_id: this node's resolved name (`rospy.get_name()`).
        node_uri: this node's slave API URI (`rospy.get_node_uri()`).
        master_uri: the master's URI; `rosgraph.get_master_uri()` when None.
        log_warning: called with one line per repair (e.g. `rospy.logwarn`); None logs nothing.
        first_period_s: wall time before the first check [s]; doubled after each check ...
        max_period_s: ... up to this [s].
        timeout_s: socket timeout of each XML-RPC call [s].
    """

    def __init__(self, caller_id, node_uri, master_uri=None, log_warning=None, first_period_s=1.0,
                 max_period_s=30.0, timeout_s=5.0):
        if not (0 < first_period_s <= max_period_s):
            raise ValueError(f"SubscriptionRepair: need 0 < first_period_s <= max_period_s [s], got "
                             f"{first_period_s}, {max_period_s}")
        if master_uri is None:
            import rosgraph

            master_uri = rosgraph.get_master_uri()
        self.caller_id, self.node_uri, self.master_uri = caller_id, node_uri, master_uri
        self._log = log_warning
        self._first_period_s, self._max_period_s, self._timeout_s = first_period_s, max_period_s, timeout_s
        self._suspects = set()  # (topic, publisher URI) missing at the previous check
        self._announced = set()  # (topic, publisher URI) announced and not seen connected since
        self._stop = threading.Event()
        self._wake = threading.Event()  # set by kick() and stop()
        self._checking = threading.Lock()
        self._thread = None
        self.repairs = []  # (topic, publisher URI) announced so far, oldest first
        self.last_error = None  # the last check's failure (str), None after a good check

    @classmethod
    def for_node(cls, rospy, **kwargs):
        """The repair of the node `rospy` has just initialised (name, slave URI, `rospy.logwarn` unless
        `log_warning` is given). `rospy` is passed in, so this module itself never imports it."""
        kwargs.setdefault("log_warning", rospy.logwarn)
        return cls(rospy.get_name(), rospy.get_node_uri(), **kwargs)

    def check(self):
        """One check; returns the (topic, publisher URI) pairs announced to the node by this check.

        A master or node that does not answer is not an error of the node's: the check is skipped and
        the reason kept in `last_error`.
        """
        with self._checking:
            try:
                announced = self._check()
            except (OSError, xmlrpc.client.Error, ValueError) as e:
                self.last_error = f"subscription check of {self.caller_id} skipped: {e}"
                return []
            self.last_error = None
            return announced

    @contextlib.contextmanager
    def paused(self):
        """No check runs inside this block (one under way is waited for): for a caller that takes its own
        subscriptions apart on purpose, e.g. a test making the race's state."""
        with self._checking:
            yield self

    def _check(self):
        master = _proxy(self.master_uri, self._timeout_s)
        state = _value(master.getSystemState(self.caller_id), "getSystemState")
        node = _proxy(self.node_uri, self._timeout_s)
        connected = inbound_connections(_value(node.getBusInfo(self.caller_id), "getBusInfo"))
        suspects, announced = set(), []
        for topic, names in sorted(missing_publishers(self.caller_id, state, connected).items()):
            uris = []
            for name in names:
                try:
                    uris.append(_value(master.lookupNode(self.caller_id, name), f"lookupNode({name})"))
                except ValueError:
                    continue  # the publisher went away meanwhile
            missing = {u for u in uris if (topic, u) not in connected}
            # once per pair: a publisher that died without unregistering stays listed and unreachable
            again = sorted(u for u in missing if (topic, u) in self._suspects and (topic, u) not in self._announced)
            suspects |= {(topic, u) for u in missing}
            if again:
                # the master's own call to a subscriber: rospy connects to every listed URI it lacks
                _value(node.publisherUpdate("/master", topic, uris), f"publisherUpdate({topic})")
                for u in again:
                    announced.append((topic, u))
                    if self._log is not None:
                        self._log(f"{self.caller_id}: subscription to {topic} had no connection to its "
                                  f"publisher at {u} ({RACE_MARK}); reconnecting")
        self._suspects = suspects
        self._announced = (self._announced & suspects) | set(announced)
        self.repairs.extend(announced)
        return announced

    def start(self):
        """Checks in a daemon thread on wall time (sim time may be the very thing not arriving); returns self."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="subscription_repair", daemon=True)
            self._thread.start()
        return self

    def kick(self):
        """A subscription was just made: check again soon (after `first_period_s`, then doubling).

        Cheap and thread-safe, for a node that subscribes on demand; without it such a subscription waits
        for the next `max_period_s` check.
        """
        self._wake.set()

    def stop(self):
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=self._timeout_s * 3)

    def _run(self):
        period = self._first_period_s
        while True:
            kicked = self._wake.wait(period)
            if self._stop.is_set():
                return
            if kicked:
                self._wake.clear()
                period = self._first_period_s  # the first check of the new round comes after this
                continue
            self.check()
            period = min(2.0 * period, self._max_period_s)
