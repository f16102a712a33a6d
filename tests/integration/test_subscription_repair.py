"""advanrobot_common.subscriptions against a real master: a subscription left unconnected is reconnected.

rospy's registration race (see the module) cannot be provoked on demand, so the test makes the state it
leaves: the subscriber stays registered with the master while its connection to the publisher is gone.
"""
import time

from tests.harness.plugin import wait_for


def test_a_registered_subscription_without_its_connection_is_reconnected(ros_client, spawn,
                                                                         client_subscription_repair):
    from std_msgs.msg import String

    from advanrobot_common.subscriptions import SubscriptionRepair

    got = []
    sub = ros_client.Subscriber("/repair_probe", String, got.append)
    publisher = spawn(["rostopic", "pub", "-r", "20", "/repair_probe", "std_msgs/String", "data: probe"],
                      name="probe_publisher")
    wait_for(lambda: len(got) >= 3, 30, what=lambda: f"the probe's messages\n{publisher.log_tail()}")

    # the harness's own repair of this process is held: the checks below are this test's
    with client_subscription_repair.paused():
        # what the race leaves: rospy forgets the connection and does not reconnect by itself
        for conn in list(sub.impl.connections):
            sub.impl.remove_connection(conn)
            conn.close()
        assert sub.get_num_connections() == 0
        time.sleep(0.3)
        silent_from = len(got)
        time.sleep(0.5)
        assert len(got) == silent_from, "rospy reconnected by itself: the test no longer makes the race's state"

        logs = []
        repair = SubscriptionRepair.for_node(ros_client, log_warning=logs.append)
        assert repair.check() == [], "a first miss may be a connection being made: no repair yet"
        announced = repair.check()
        assert [topic for topic, _uri in announced] == ["/repair_probe"], (announced, repair.last_error)
        assert len(logs) == 1 and "/repair_probe" in logs[0]
    wait_for(lambda: len(got) >= silent_from + 3, 10, what="the probe's messages after the repair")
    assert sub.get_num_connections() == 1
    assert repair.check() == [] and repair.check() == []  # connected: nothing more to do
    sub.unregister()
