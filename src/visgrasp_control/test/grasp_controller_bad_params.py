#!/usr/bin/env python3
"""Bad startup parameters: the controller reports them, never arms and commands nothing."""

import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from visgrasp_msgs.msg import GraspActionGoal, GraspState, MoveActionGoal, TrackedPoints
from visgrasp_msgs.srv import StartGrasp, StartGraspRequest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import points_player as pp  # noqa: E402


class BadParametersTest(unittest.TestCase):
    def setUp(self):
        rospy.init_node("grasp_controller_bad_params", anonymous=True)
        self.lock = threading.Lock()
        self.states, self.diagnostics = [], []
        self.pub = rospy.Publisher("/perception/tracked_points", TrackedPoints, queue_size=50)
        rospy.Subscriber("/grasp_controller/state", GraspState, self.on_state, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=10)
        self.goals = []
        for kind, msg_type in (("move", MoveActionGoal), ("grasp", GraspActionGoal)):
            rospy.Subscriber(f"/franka_gripper/{kind}/goal", msg_type, self.goals.append)
        rospy.wait_for_service("/grasp_controller/start", 30.0)
        deadline = time.time() + 20
        while self.pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)

    def on_state(self, msg):
        with self.lock:
            self.states.append(msg)

    def on_diag(self, msg):
        with self.lock:
            self.diagnostics.extend(s for s in msg.status if "grasp_controller" in s.name)

    def test_bad_parameters_are_reported_and_never_armed(self):
        start = rospy.ServiceProxy("/grasp_controller/start", StartGrasp)
        res = start(StartGraspRequest(mode=StartGraspRequest.MODE_DEFORMABLE))
        self.assertFalse(res.success)
        for text in (
            "windup_margin is not a number",
            "move_speed = nan",
            "converge_window = 1 outside [2, 10000]",
            "w_initial",
            "rigid_contact_grasp is not true or false",
            "contact_stall_band = -0.001 must be >= 0",
            "will not arm",
        ):
            self.assertIn(text, res.message)

        rate = rospy.Rate(30)
        for _ in range(6):
            self.pub.publish(pp.to_msg(pp.grid(4), 3, rospy.Time.now()))
            rate.sleep()
        time.sleep(0.5)
        with self.lock:
            states = list(self.states)
        self.assertGreaterEqual(len(states), 5)
        for state in states:
            self.assertEqual(state.phase, GraspState.PHASE_FAULT)
            self.assertEqual(state.status, "bad_parameters")
            self.assertIn("windup_margin", state.fault)
        self.assertEqual(len({s.commanded_width for s in states}), 1, "the width never moved")
        self.assertEqual(self.goals, [], "no goal reached the (simulated) hand")
        # The given values stay on the parameter server: a restart finds them bad again.
        self.assertEqual(rospy.get_param("/grasp_controller/windup_margin"), "3e-3")
        self.assertEqual(rospy.get_param("/grasp_controller/w_initial"), 0.03)

        deadline = time.time() + 5
        while time.time() < deadline:
            with self.lock:
                if self.diagnostics:
                    break
            time.sleep(0.1)
        with self.lock:
            self.assertTrue(self.diagnostics, "no diagnostics")
            self.assertEqual(self.diagnostics[-1].level, DiagnosticStatus.ERROR)


if __name__ == "__main__":
    rostest.rosrun("visgrasp_control", "grasp_controller_bad_params", BadParametersTest)
