"""A real rosbridge client from PyPI (roslibpy) subscribes, publishes and calls a service through hri_server."""
import threading

import pytest
from std_msgs.msg import String
from std_srvs.srv import SetBool, SetBoolResponse

from tests.harness.plugin import wait_for

roslibpy = pytest.importorskip("roslibpy")


@pytest.fixture
def ros_bridge(hri):
    client = roslibpy.Ros(hri.ws_url)
    # rosbridge's auth op, the first message (a token in the URL is not accepted)
    client.authenticate(hri.login("operator"), "roslibpy", "hri_server", "", 0, "user", 0)
    client.run(timeout=20)
    yield client
    client.close()


def test_roslibpy_subscribes_publishes_and_calls_a_service(ros_client, hri, ros_bridge):
    rospy = ros_client
    # ROS -> page: a topic published by this process arrives through the bridge
    summary = rospy.Publisher("/task_manager/summary", String, queue_size=10, latch=True)
    received = []
    listener = roslibpy.Topic(ros_bridge, "/task_manager/summary", "std_msgs/String")
    listener.subscribe(received.append)
    wait_for(lambda: summary.get_num_connections() > 0, 20, what="hri_server subscribing to the summary")
    summary.publish(String(data='{"state": "IDLE"}'))
    wait_for(lambda: {"data": '{"state": "IDLE"}'} in received, 20, what="summary through the bridge")

    # page -> ROS: a publish through the bridge reaches a rospy subscriber here
    heard = []
    rospy.Subscriber("/hri_test/cmd", String, lambda msg: heard.append(msg.data))
    talker = roslibpy.Topic(ros_bridge, "/hri_test/cmd", "std_msgs/String")
    talker.advertise()
    wait_for(lambda: rospy.get_published_topics() and any(t == "/hri_test/cmd" for t, _ in
                                                         rospy.get_published_topics()), 20,
             what="hri_server advertising /hri_test/cmd")

    def published():
        talker.publish(roslibpy.Message({"data": "forward"}))
        return "forward" in heard

    wait_for(published, 20, period_s=0.2, what="a publish through the bridge reaching rospy")

    # a service served here, called through the bridge
    calls = []
    lock = threading.Lock()

    def handle(request):
        with lock:
            calls.append(request.data)
        return SetBoolResponse(success=True, message=f"enabled={request.data}")

    service = rospy.Service("/hri_test/enable", SetBool, handle)
    try:
        reply = roslibpy.Service(ros_bridge, "/hri_test/enable", "std_srvs/SetBool").call(
            roslibpy.ServiceRequest({"data": True}), timeout=20)
        assert reply["success"] is True and reply["message"] == "enabled=True" and calls == [True]
        with pytest.raises(Exception, match="not available"):
            roslibpy.Service(ros_bridge, "/hri_test/missing", "std_srvs/SetBool").call(
                roslibpy.ServiceRequest({"data": True}), timeout=20)
    finally:
        service.shutdown()
