#!/usr/bin/env python3
"""Standalone grasp_controller_node: auto start, live gain tuning, diagnostics, absent gripper."""

import os
import sys
import threading
import time

import dynamic_reconfigure.client
import rospy
import rostest
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from visgrasp_msgs.msg import GraspState
from visgrasp_msgs.srv import (
    EstimateStiffness,
    EstimateStiffnessResponse,
    StartGrasp,
    StartGraspRequest,
)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import points_player as pp  # noqa: E402
from controller_test_case import ControllerNodeTestCase  # noqa: E402


class NodeSmokeTest(ControllerNodeTestCase):
    NODE_NAME = "grasp_controller_node_smoke"
    SERVICES = ("start", "stop", "reset", "set_parameters")

    def publish_fingers(self, stop):
        """Finger joint_states of a hand that follows the commanded width at once (its actions
        stay absent)."""
        pub = rospy.Publisher("/franka_gripper/joint_states", JointState, queue_size=10)
        while not stop.is_set() and not rospy.is_shutdown():
            with self.lock:
                width = self.states[-1].commanded_width if self.states else 0.08
            pub.publish(JointState(name=["j1", "j2"], position=[width / 2, width / 2]))
            time.sleep(0.02)

    def test_node(self):
        g0 = pp.grid(4)
        # No finger width yet: no law step (its windup bounds need it), the fault says why.
        states = self.play([g0] * 3)
        self.assertTrue(all(s.status == "gripper_state_stale" for s in states), states)
        self.assertTrue(all(s.phase == GraspState.PHASE_FAULT for s in states))
        self.assertIn("no finger width on /franka_gripper/joint_states", states[-1].fault)
        self.assertTrue(all(s.commanded_width == 0.08 for s in states))
        stop = threading.Event()
        fingers = threading.Thread(target=self.publish_fingers, args=(stop,), daemon=True)
        fingers.start()
        self.addCleanup(stop.set)
        time.sleep(1.0)
        with self.lock:
            del self.states[:]

        states = self.play([g0] * 5)
        self.assertEqual(len(states), 5)
        self.assertTrue(all(s.status == "ok" for s in states), [s.status for s in states])
        self.assertIn("not connected", states[-1].fault, "absent gripper reported")
        # Pure shape (D = 0, s_f = 1): each frame closes by lambda * D_min * safety.
        steps = [
            a.commanded_width - b.commanded_width for a, b in zip(states, states[1:], strict=False)
        ]
        for step in steps[1:]:
            self.assertAlmostEqual(step, 7e-6 * 75.0, places=12)

        client = dynamic_reconfigure.client.Client("/grasp_controller", timeout=10)
        config = client.update_configuration({"adaptation_gain": 2e-5})
        self.assertAlmostEqual(config["adaptation_gain"], 2e-5)
        with self.lock:
            del self.states[:]
        states = self.play([g0] * 4)
        steps = [
            a.commanded_width - b.commanded_width for a, b in zip(states, states[1:], strict=False)
        ]
        for step in steps:
            self.assertAlmostEqual(step, 2e-5 * 75.0, places=12)

        config = client.update_configuration({"w_min": 0.09})  # >= w_max: rejected
        self.assertAlmostEqual(config["w_min"], 0.01)

        stop = rospy.ServiceProxy("/grasp_controller/stop", Trigger)()
        self.assertTrue(stop.success)
        with self.lock:
            del self.states[:]
        states = self.play([g0] * 3)
        self.assertTrue(all(s.phase == GraspState.PHASE_IDLE for s in states))
        keys = {kv.key for kv in self.wait_for_diagnostics(3.0)[-1].values}
        self.assertTrue({"latency_p50_us", "latency_p99_us", "gripper_connected"} <= keys)

        # Mode from StiffNET: absent -> the `mode` parameter; present -> its answer.
        start = rospy.ServiceProxy("/grasp_controller/start", StartGrasp)
        req = StartGraspRequest(mode=StartGraspRequest.MODE_FROM_STIFFNESS, object_text="steel cup")
        res = start(req)
        self.assertTrue(res.success, res.message)
        self.assertEqual(res.mode, StartGraspRequest.MODE_DEFORMABLE)
        self.assertIn("absent", res.message)
        asked = []

        def estimate(request):
            asked.append(request.text)
            return EstimateStiffnessResponse(
                success=True, youngs_modulus_gpa=200.0, log10_youngs_modulus=2.3, mode="rigid"
            )

        service = rospy.Service("/stiffnet/estimate", EstimateStiffness, estimate)
        try:
            res = start(req)
        finally:
            service.shutdown()
        self.assertTrue(res.success, res.message)
        self.assertEqual(res.mode, StartGraspRequest.MODE_RIGID)
        self.assertEqual(asked, ["steel cup"])
        with self.lock:
            del self.states[:]
        states = self.play([g0] * 3)
        self.assertTrue(all(s.mode == GraspState.MODE_RIGID for s in states))
        self.assertAlmostEqual(states[-1].commanded_width, 0.08)  # s_f = 1 -> W_max


if __name__ == "__main__":
    rostest.rosrun("visgrasp_control", "grasp_controller_node_smoke", NodeSmokeTest)
