#!/usr/bin/env python3
"""rostest of sim_node: interface contract, franka_gripper actions, a bottle grasp and lift."""

import threading
import time
import unittest

import actionlib
import numpy as np
import rospy
import rostest
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header
from std_srvs.srv import SetBool
from visualization_msgs.msg import Marker

from visgrasp_msgs.msg import (
    GraspAction,
    GraspEpsilon,
    GraspGoal,
    MoveAction,
    MoveGoal,
    SimObjectState,
    TrackedPoints,
)
from visgrasp_msgs.srv import ResetSim, StepSim


class Latest:
    def __init__(self, topic, msg_type):
        self.msg, self.count = None, 0
        self.lock = threading.Lock()
        rospy.Subscriber(topic, msg_type, self._cb, queue_size=5)

    def _cb(self, msg):
        with self.lock:
            self.msg, self.count = msg, self.count + 1

    def wait(self, timeout=60.0, until=None):
        end = rospy.Time.now() + rospy.Duration(timeout)
        while (
            self.msg is None or (until is not None and not until(self.msg))
        ) and not rospy.is_shutdown():
            if rospy.Time.now() > end:
                raise AssertionError("no message")
            rospy.sleep(0.05)
        return self.msg


class TestSimNode(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_node_rostest")
        cls.model = rospy.get_param("~timing_model", "ideal")
        cls.image = Latest("/camera/image_raw", Image)
        cls.info = Latest("/camera/camera_info", CameraInfo)
        cls.mask = Latest("/sim/gt_mask", Image)
        cls.points = Latest("/sim/gt_points", TrackedPoints)
        cls.state = Latest("/sim/object_state", SimObjectState)
        cls.joints = Latest("/joint_states", JointState)
        cls.fingers = Latest("/franka_gripper/joint_states", JointState)
        cls.clock = Latest("/clock", Clock)
        cls.marker = Latest("/sim/object_marker", Marker)
        cls.pose_pub = rospy.Publisher("/equilibrium_pose", PoseStamped, queue_size=1)
        cls.move = actionlib.SimpleActionClient("/franka_gripper/move", MoveAction)
        cls.grasp = actionlib.SimpleActionClient("/franka_gripper/grasp", GraspAction)
        assert cls.move.wait_for_server(rospy.Duration(60))
        assert cls.grasp.wait_for_server(rospy.Duration(60))
        rospy.wait_for_service("/sim/reset", 60)
        cls.reset = rospy.ServiceProxy("/sim/reset", ResetSim)
        cls.pause = rospy.ServiceProxy("/sim/pause", SetBool)
        cls.step = rospy.ServiceProxy("/sim/step", StepSim)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)

    def send(self, client, goal, timeout=30.0):
        client.send_goal(goal)
        self.assertTrue(client.wait_for_result(rospy.Duration(timeout)))
        return client.get_state(), client.get_result()

    def test_1_contract(self):
        img = self.image.wait()
        self.assertEqual((img.width, img.height, img.encoding), (320, 240, "rgb8"))
        self.assertEqual(len(img.data), 320 * 240 * 3)
        info = self.info.wait()
        self.assertEqual(info.header.frame_id, img.header.frame_id)
        self.assertGreater(info.K[0], 100)
        mask = np.frombuffer(self.mask.wait().data, np.uint8)
        self.assertGreater(np.count_nonzero(mask == 255), 500)  # the bottle is in view
        pts = self.points.wait()
        self.assertEqual(len(pts.points), len(pts.points_3d))
        self.assertGreater(sum(pts.visible), 3)
        self.assertEqual(pts.header.frame_id, "camera_optical_frame")
        joints = self.joints.wait()
        self.assertEqual(len(joints.name), 9)
        fingers = self.fingers.wait()
        self.assertEqual(list(fingers.name), ["panda_finger_joint1", "panda_finger_joint2"])
        self.assertAlmostEqual(fingers.position[0] + fingers.position[1], 0.08, places=2)
        tf = self.tf_buffer.lookup_transform(
            "world", "camera_optical_frame", rospy.Time(0), rospy.Duration(10)
        )
        self.assertGreater(tf.transform.translation.z, 0.1)
        self.assertTrue(rospy.has_param("/robot_description"))
        self.assertIn("panda_hand", rospy.get_param("/robot_description"))
        state = self.state.wait()
        self.assertEqual(state.name, "bottle")
        self.assertFalse(state.lifted)
        marker = self.marker.wait()  # the bottle's mesh where the object state says it is
        self.assertEqual((marker.type, marker.header.frame_id), (Marker.TRIANGLE_LIST, "world"))
        corners = np.array([[p.x, p.y, p.z] for p in marker.points])
        self.assertEqual(len(corners) % 3, 0)
        self.assertGreater(len(corners), 150)
        radial = np.linalg.norm(
            corners[:, :2] - [state.pose.position.x, state.pose.position.y], axis=1
        )
        self.assertLess(radial.max(), 0.031)

    def test_2_actions(self):
        state, result = self.send(self.move, MoveGoal(width=0.1, speed=0.1))
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("width", result.error)
        # The bottle is 0.06 m wide: grasp at 0.03 +- 0.005 fails, at its width succeeds.
        start = rospy.Time.now()
        state, result = self.send(
            self.grasp,
            GraspGoal(width=0.03, epsilon=GraspEpsilon(0.005, 0.005), speed=0.1, force=20.0),
        )
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertFalse(result.success)
        self.assertIn("outside", result.error)
        if self.model == "franka":
            self.assertGreater((rospy.Time.now() - start).to_sec(), 0.8)
        state, result = self.send(self.move, MoveGoal(width=0.08, speed=0.1))
        self.assertTrue(result.success, result.error)
        state, result = self.send(
            self.grasp,
            GraspGoal(width=0.061, epsilon=GraspEpsilon(0.005, 0.005), speed=0.1, force=20.0),
        )
        self.assertTrue(result.success, result.error)
        self.send(self.move, MoveGoal(width=0.08, speed=0.1))

    def test_3_squeeze_and_lift(self):
        self.assertTrue(self.reset("bottle", 0, 0, 0, 0, 0).success)
        rospy.sleep(0.3)
        self.move.send_goal(MoveGoal(width=0.03, speed=0.1))  # hard squeeze: stalls on the bottle
        rospy.sleep(2.0 if self.model == "franka" else 1.0)
        self.lift(0.1)
        state = self.state.wait()
        self.assertTrue(state.lifted, state)
        self.assertGreater(state.height_above_table, 0.07)
        self.assertFalse(state.damaged, state)  # rigid: never crushed

    def lift(self, height, duration=1.5):
        tf = self.tf_buffer.lookup_transform(
            "world", "panda_hand", rospy.Time(0), rospy.Duration(5)
        )
        msg = PoseStamped()
        msg.header.frame_id = "world"
        msg.pose.orientation = tf.transform.rotation
        for i in range(31):
            msg.header.stamp = rospy.Time.now()
            msg.pose.position.x = tf.transform.translation.x
            msg.pose.position.y = tf.transform.translation.y
            msg.pose.position.z = tf.transform.translation.z + height * i / 30
            self.pose_pub.publish(msg)
            rospy.sleep(duration / 30)
        rospy.sleep(0.5)

    def test_4_reset_pause_step(self):
        self.assertFalse(self.reset("no_such_object", 0, 0, 0, 0, 0).success)
        self.assertFalse(self.reset("can", 0, 2.0, 0, 0, 0).success)  # jitter out of range
        self.assertTrue(self.reset("can", 3, 0.5, 0.1, 0.1, 0).success)
        self.assertEqual(self.state.wait(10.0, lambda m: m.name == "can").name, "can")
        self.assertFalse(self.step(10).success)  # running
        self.assertTrue(self.pause(True).success)
        t0 = self.step(1).sim_time
        reply = self.step(24)
        self.assertTrue(reply.success)
        self.assertAlmostEqual(reply.sim_time - t0, 24 / 240.0, places=6)
        self.assertTrue(self.pause(False).success)

    def test_5_frame_pacing(self):
        """With a frame_done publisher connected, sim time waits for each frame's answer."""
        done = rospy.Publisher("/perception/frame_done", Header, queue_size=5)
        deadline = time.monotonic() + 30.0
        while not done.get_num_connections() and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(done.get_num_connections(), "sim_node does not listen to frame_done")

        def sim_time_over(wall):  # wall-clock waits: sim time may stand still
            time.sleep(0.5)
            t0 = self.clock.msg.clock.to_sec()
            time.sleep(wall)
            return self.clock.msg.clock.to_sec() - t0

        held = sim_time_over(1.0)
        self.assertLess(held, 0.05, "sim time ran on without a frame_done answer")
        answer = rospy.Subscriber(
            "/camera/image_raw", Image, lambda m: done.publish(m.header), queue_size=1
        )
        paced = sim_time_over(1.5)
        self.assertGreater(paced, 0.1, "answered frames did not let sim time go on")
        answer.unregister()
        # Unanswered past frame_ack_timeout (2 s): the sim stops waiting and runs on.
        unpaced = sim_time_over(3.5)
        self.assertGreater(unpaced, 0.2, "a missing answer stalled the sim for good")
        rospy.loginfo(f"frame pacing: sim s per wall s held {held:.3f}, paced {paced / 1.5:.3f}")
        done.unregister()


if __name__ == "__main__":
    rostest.rosrun("visgrasp_sim", "sim_node", TestSimNode)
