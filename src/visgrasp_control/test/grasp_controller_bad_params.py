#!/usr/bin/env python3
"""Bad startup parameters: the controller reports them, never arms and commands nothing."""

import os
import sys

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus

from visgrasp_msgs.msg import GraspActionGoal, GraspState, MoveActionGoal
from visgrasp_msgs.srv import StartGrasp, StartGraspRequest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import points_player as pp  # noqa: E402
from controller_test_case import ControllerNodeTestCase  # noqa: E402


class BadParametersTest(ControllerNodeTestCase):
    NODE_NAME = "grasp_controller_bad_params"

    def setUp(self):
        super().setUp()
        self.goals = []
        for kind, msg_type in (("move", MoveActionGoal), ("grasp", GraspActionGoal)):
            rospy.Subscriber(f"/franka_gripper/{kind}/goal", msg_type, self.goals.append)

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

        states = self.play([pp.grid(4)] * 6)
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

        diagnostics = self.wait_for_diagnostics()
        self.assertTrue(diagnostics, "no diagnostics")
        self.assertEqual(diagnostics[-1].level, DiagnosticStatus.ERROR)


if __name__ == "__main__":
    rostest.rosrun("visgrasp_control", "grasp_controller_bad_params", BadParametersTest)
