"""A scripted operator for recognition runs: drives /teleop/cmd_vel (the twist_mux's teleop input) along a
route, watching the robot in the shop: the simulator's ground truth (/sim/ground_truth, world frame), as a person
sees the world and not the robot's map (gmapping's map frame starts where the odometry started).

Plays the person who steers the robot with the control interface during recognition (thesis §4.3.1).
Run as a node on the simulator's clock:

    python -m tests.integration.waypoints.scripted_operator _route:="[[4.35, 1.1], [dwell, 4], [8.1, 2.7, 3.14]]"

Route steps: [x, y] drive there (turning towards it first); [x, y, yaw] drive there, then face yaw;
[dwell, s] stand still for s seconds. Exits 0 when the route is done, 1 when a step takes longer
than `_step_timeout_s` (sim seconds). Route coordinates are in the world frame.
"""
import math
import sys
import time

from advanrobot_sim.operator import steer as command  # the simulated operator's steering (shared with make demo)


def main():
    import rospy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    rospy.init_node("scripted_operator")
    route = rospy.get_param("~route")
    step_timeout_s = float(rospy.get_param("~step_timeout_s", 120.0))
    seen = {}

    def on_truth(msg):
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        seen["pose"] = (p.x, p.y, math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)))

    rospy.Subscriber("/sim/ground_truth", Odometry, on_truth, queue_size=1)
    pub = rospy.Publisher("/teleop/cmd_vel", Twist, queue_size=1)
    rate = rospy.Rate(10.0)

    while not rospy.is_shutdown() and rospy.Time.now().is_zero():
        time.sleep(0.01)  # no /clock yet: step timeouts would count from zero
    last_pose = None
    for step in route:
        started = rospy.get_time()
        if step[0] == "dwell":
            while rospy.get_time() - started < float(step[1]) and not rospy.is_shutdown():
                pub.publish(Twist())
                rate.sleep()
            continue
        while not rospy.is_shutdown():
            if rospy.get_time() - started > step_timeout_s:
                rospy.logerr("scripted_operator: step %s not done within %.0f s; pose %s", step, step_timeout_s,
                             last_pose)
                pub.publish(Twist())
                return 1
            last_pose = seen.get("pose")
            if last_pose is None:
                rate.sleep()
                continue
            linear, angular, done = command(last_pose, step)
            rospy.loginfo_throttle(5.0, "scripted_operator: step %s pose (%.2f, %.2f, %.2f) cmd %.2f %.2f", step,
                                   *last_pose, linear, angular)
            twist = Twist()
            twist.linear.x, twist.angular.z = linear, angular
            pub.publish(twist)
            if done:
                break
            rate.sleep()
    for _ in range(3):
        pub.publish(Twist())
        rate.sleep()
    rospy.loginfo("scripted_operator: route done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
