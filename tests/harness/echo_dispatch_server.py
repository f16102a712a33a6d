"""A tiny DispatchWaypoints action server for the harness tests: it 'reaches' every waypoint.

Run as a separate node so the tests prove that nodes started by the harness see its master.
"""
import time

import actionlib
import rospy

from advanrobot_msgs.msg import DispatchWaypointsAction, DispatchWaypointsFeedback, DispatchWaypointsResult


def main():
    rospy.init_node("echo_dispatch_server")

    def execute(goal):
        n = len(goal.waypoints)
        # feedback sent before the client's subscription is connected would be lost
        feedback_pub = server.action_server.feedback_pub
        deadline = time.monotonic() + 10.0
        while feedback_pub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        for i in range(n):
            server.publish_feedback(DispatchWaypointsFeedback(index=i, reached=i, remaining=n - i))
        server.set_succeeded(DispatchWaypointsResult(total=n, reached=n, message=f"echo: {goal.zone}"))

    server = actionlib.SimpleActionServer("goal_dispatcher", DispatchWaypointsAction, execute, auto_start=False)
    server.start()
    rospy.spin()


if __name__ == "__main__":
    main()
