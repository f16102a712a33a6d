"""A stock rosbridge client from PyPI (roslibpy) with an operator's session, against the real hri_server and its
shipped allow-list (config/access.yaml): everything the page does works, and nothing more (issue 17.1): each
finding of issue 17 item 1 is refused and never reaches ROS."""
import threading

import pytest
import rosgraph
from actionlib_msgs.msg import GoalStatusArray
from dynamic_reconfigure.srv import Reconfigure, ReconfigureResponse
from geometry_msgs.msg import Twist
from std_msgs.msg import String
from std_srvs.srv import SetBool, SetBoolResponse

from advanrobot_msgs.msg import TaskActionGoal
from advanrobot_msgs.srv import DetectZone, DetectZoneResponse, InjectFault, InjectFaultResponse
from tests.harness.plugin import wait_for

roslibpy = pytest.importorskip("roslibpy")
actionlib = pytest.importorskip("roslibpy.actionlib")


@pytest.fixture
def ros_bridge(hri):
    client = roslibpy.Ros(hri.ws_url)
    # rosbridge's auth op, the first message (a token in the URL is not accepted)
    client.authenticate(hri.login("operator"), "roslibpy", "hri_server", "", 0, "user", 0)
    client.run(timeout=20)
    yield client
    client.close()


class Served:
    """Services served by this process, each recording its calls."""

    def __init__(self, rospy):
        self._rospy = rospy
        self._lock = threading.Lock()
        self.calls = []
        self._services = []

    def add(self, name, srv, response):
        def handle(request):
            with self._lock:
                self.calls.append((name, request))
            return response

        self._services.append(self._rospy.Service(name, srv, handle))

    def names(self):
        with self._lock:
            return [name for name, _request in self.calls]

    def shutdown(self):
        for service in self._services:
            service.shutdown()


@pytest.fixture
def served(ros_client):
    services = Served(ros_client)
    services.add("/detect_zone", DetectZone,
                 DetectZoneResponse(status=DetectZoneResponse.OK, payload="zone_1", message="found"))
    services.add("/rfid_driven_nav/set_parameters", Reconfigure, ReconfigureResponse())
    services.add("/rfid_driven_nav/enable", SetBool, SetBoolResponse(success=True, message="enabled"))
    services.add("/sim/inject_fault", InjectFault, InjectFaultResponse())
    yield services
    services.shutdown()


def detect_zone(ros_bridge):
    """The page's zone detection; its reply also means every op sent before it was handled (one op at a time
    per client, in order)."""
    return roslibpy.Service(ros_bridge, "/detect_zone", "advanrobot_msgs/DetectZone").call(
        roslibpy.ServiceRequest({}), timeout=20)


def hri_nodes_on(topic, kind):
    """The hri_server nodes the master lists as publishers ("pub") or subscribers ("sub") of `topic`."""
    publishers, subscribers, _services = rosgraph.Master("/hri_test").getSystemState()
    listing = dict(publishers if kind == "pub" else subscribers)
    return [node for node in listing.get(topic, []) if "hri_server" in node]


def test_operator_does_what_the_page_does(ros_client, hri, ros_bridge, served):
    rospy = ros_client
    # status: ROS -> page, as app.js subscribes it
    summary = rospy.Publisher("/task_manager/summary", String, queue_size=10, latch=True)
    received = []
    listener = roslibpy.Topic(ros_bridge, "/task_manager/summary", "std_msgs/String")
    listener.subscribe(received.append)
    wait_for(lambda: summary.get_num_connections() > 0, 20, what="hri_server subscribing to the summary")
    summary.publish(String(data='{"state": "IDLE"}'))
    wait_for(lambda: {"data": '{"state": "IDLE"}'} in received, 20, what="summary through the bridge")

    # zone detection, as the inventory and recognition views call it
    reply = detect_zone(ros_bridge)
    assert reply["status"] == 0 and reply["payload"] == "zone_1" and served.names() == ["/detect_zone"]

    # the control pad on the twist_mux's teleop input, within the base's limits; a faster twist is refused
    heard = []
    rospy.Subscriber("/teleop/cmd_vel", Twist, heard.append)
    pad = roslibpy.Topic(ros_bridge, "/teleop/cmd_vel", "geometry_msgs/Twist")
    pad.advertise()

    def drove():
        pad.publish(roslibpy.Message({"linear": {"x": 6.4, "y": 0, "z": 0}, "angular": {"x": 0, "y": 0, "z": 0}}))
        pad.publish(roslibpy.Message({"linear": {"x": 0.18, "y": 0, "z": 0}, "angular": {"x": 0, "y": 0, "z": 0.4}}))
        return bool(heard)

    wait_for(drove, 30, period_s=0.2, what="the pad's twist reaching /teleop/cmd_vel")
    assert all(m.linear.x == pytest.approx(0.18) and m.angular.z == pytest.approx(0.4) for m in heard), heard

    # an inventory through the task manager's action (roslibpy's ActionClient, as roslibjs'): the goal carries
    # the session's user whatever the client wrote; an admin task type (HALT) is refused
    goals = []
    rospy.Subscriber("/task_manager/goal", TaskActionGoal, goals.append)
    # the task manager's status, latched (roslibpy's ActionClient waits for one before it is usable)
    status = rospy.Publisher("/task_manager/status", GoalStatusArray, queue_size=1, latch=True)
    status.publish(GoalStatusArray())
    tasks = actionlib.ActionClient(ros_bridge, "/task_manager", "advanrobot_msgs/TaskAction")

    def requested():
        actionlib.Goal(tasks, roslibpy.Message({"type": 4, "requested_by": "admin"})).send()
        actionlib.Goal(tasks, roslibpy.Message(
            {"type": 1, "start_zone": "zone_1", "zones": ["zone_1"], "requested_by": "mallory"})).send()
        return bool(goals)

    wait_for(requested, 30, period_s=0.5, what="an INVENTORY goal reaching /task_manager/goal")
    assert [(g.goal.type, g.goal.requested_by) for g in goals] == [(1, "operator")] * len(goals)
    cancel = roslibpy.Topic(ros_bridge, "/task_manager/cancel", "actionlib_msgs/GoalID")   # app.js cancelPub
    cancel.advertise()
    detect_zone(ros_bridge)
    assert hri_nodes_on("/task_manager/cancel", "pub") and hri_nodes_on("/task_manager/status", "sub")


def test_operator_is_refused_each_finding(ros_client, hri, ros_bridge, served):
    """Issue 17 item 1, through a stock client: the services are served here, so each refusal is the bridge's."""
    calls = [("/rfid_driven_nav/set_parameters", "dynamic_reconfigure/Reconfigure",
              {"config": {"doubles": [{"name": "th_twist", "value": 42.0}]}}),
             ("/rfid_driven_nav/enable", "std_srvs/SetBool", {"data": False}),
             ("/sim/inject_fault", "advanrobot_msgs/InjectFault", {})]
    for name, type_name, args in calls:
        with pytest.raises(roslibpy.core.ServiceException, match="refused"):
            roslibpy.Service(ros_bridge, name, type_name).call(roslibpy.ServiceRequest(args), timeout=20)
    spoofs = [("/mission/goal", "advanrobot_msgs/MissionActionGoal", {"goal": {"zones": ["zone_1"]}}),
              ("/cmd_vel", "geometry_msgs/Twist", {"linear": {"x": 0.3}}),
              ("/emergency_stop", "std_msgs/Bool", {"data": False}),
              ("/mission_manager/site", "std_msgs/String", {"data": '{"zones": ["forged"]}'})]
    for name, type_name, msg in spoofs:
        topic = roslibpy.Topic(ros_bridge, name, type_name)
        topic.advertise()
        topic.publish(roslibpy.Message(msg))
    camera = roslibpy.Topic(ros_bridge, "/camera/color/image_raw", "sensor_msgs/Image")
    camera.subscribe(lambda _msg: None)
    detect_zone(ros_bridge)   # every op above has been handled
    assert served.names() == ["/detect_zone"]
    for name, _type, _msg in spoofs:
        assert hri_nodes_on(name, "pub") == [], name
    assert hri_nodes_on("/camera/color/image_raw", "sub") == []
