"""TopicHub with a backend that delivers a latched message inside subscribe(), as rospy.Subscriber does for a topic
the process already subscribes to: add() must return and the listener must get the message once."""
import threading

from std_msgs.msg import String

from advanrobot_hri import bridge
from advanrobot_hri.mock import FakeBackend


class LatchingBackend(FakeBackend):
    """Calls the new callback with the topic's last message before subscribe() returns."""

    def __init__(self, last):
        super().__init__(types={"/site": "std_msgs/String"})
        self.last = last

    def subscribe(self, topic, type_name, callback):
        handle = super().subscribe(topic, type_name, callback)
        callback(self.last, True)
        return handle


class Listener:
    def __init__(self):
        self.offers = []

    def offer(self, encoded, now_s):
        self.offers.append((encoded, now_s))


def test_a_latched_message_delivered_during_subscribe_does_not_deadlock():
    hub = bridge.TopicHub(LatchingBackend(String(data='{"zones": []}')), clock=lambda: 1.0)
    first, second = Listener(), Listener()
    done = threading.Event()

    def subscribe_both():
        hub.add("/site", "std_msgs/String", first)
        hub.add("/site", "std_msgs/String", second)   # a later client gets the kept latched message
        done.set()

    worker = threading.Thread(target=subscribe_both, daemon=True)
    worker.start()
    assert done.wait(10.0), "TopicHub.add deadlocked on a latched message delivered inside subscribe()"
    assert len(first.offers) == 1 and len(second.offers) == 1
    assert hub.topics() == {"/site": 2}
