#!/usr/bin/env python3
"""Rostest of the real GraspControllerNodelet against a gripper with the Franka Hand's timing.

Shows that the commanded width follows the law frame by frame (scipy / numpy reference), that the
frame loop never waits for the ~1 s gripper goals (one GraspState per frame, small latency, far
fewer goals than frames), that the watchdog holds the width when points stop or turn invalid, and
that in rigid mode contact turns into a grasp goal instead of a long stalled move.
"""

import math
import os
import sys
import threading
import time
import unittest

import actionlib
import dynamic_reconfigure.client
import numpy as np
import rospy
import rostest
from scipy.spatial import procrustes
from std_srvs.srv import Trigger

from visgrasp_msgs.msg import (
    GraspActionGoal,
    GraspState,
    MoveActionGoal,
    StopAction,
    StopGoal,
    TrackedPoints,
)
from visgrasp_msgs.srv import StartGrasp, StartGraspRequest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import points_player as pp  # noqa: E402

NODE = "/grasp_controller"
GRIPPER = "/franka_gripper"


def scaling_factor(g0, gt):
    def double_sum(x):
        return np.sum((x[:, None, :] - x[None, :, :]) ** 2)

    return math.sqrt(double_sum(gt)) / math.sqrt(double_sum(g0))


class GraspControllerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("grasp_controller_test")
        cls.lock = threading.Lock()
        cls.states, cls.moves, cls.grasps, cls.sent = [], [], [], {}
        cls.pub = rospy.Publisher(
            rospy.get_param("~points_topic", "/perception/tracked_points"),
            TrackedPoints,
            queue_size=100,
            tcp_nodelay=True,
        )
        rospy.Subscriber(
            NODE + "/state", GraspState, cls.on_state, queue_size=1000, tcp_nodelay=True
        )
        rospy.Subscriber(GRIPPER + "/move/goal", MoveActionGoal, cls.on_move, queue_size=100)
        rospy.Subscriber(GRIPPER + "/grasp/goal", GraspActionGoal, cls.on_grasp, queue_size=100)
        rospy.wait_for_service(NODE + "/start", 30.0)
        cls.start_srv = rospy.ServiceProxy(NODE + "/start", StartGrasp)
        cls.reset_srv = rospy.ServiceProxy(NODE + "/reset", Trigger)
        deadline = time.time() + 20.0
        while cls.pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)
        cls.p = {
            k: rospy.get_param(NODE + "/" + k)
            for k in (
                "gamma",
                "omega",
                "adaptation_gain",
                "d_min",
                "safety_factor",
                "sf_min",
                "w_min",
                "w_max",
                "watchdog_timeout",
                "grasp_force",
                "epsilon_inner",
                "epsilon_outer",
            )
        }

    def setUp(self):
        only = rospy.get_param("~only", "")
        if only and only not in self._testMethodName:
            self.skipTest(f"not selected by ~only={only!r}")

    @classmethod
    def on_state(cls, msg):
        with cls.lock:
            cls.states.append((time.time(), msg))

    @classmethod
    def on_move(cls, msg):
        with cls.lock:
            cls.moves.append((time.time(), msg.goal))

    @classmethod
    def on_grasp(cls, msg):
        with cls.lock:
            cls.grasps.append((time.time(), msg.goal))

    def arm(self, mode, initial_width, object_width):
        rospy.set_param(GRIPPER + "/object_width", object_width)
        self.assertTrue(self.reset_srv().success)
        time.sleep(1.3)  # let a goal still running from an earlier test finish
        with self.lock:
            del self.states[:], self.moves[:], self.grasps[:]
            self.sent.clear()
        req = StartGraspRequest(
            mode=mode, object_text="test object", d_min=0.0, initial_width=initial_width
        )
        res = self.start_srv(req)
        self.assertTrue(res.success, res.message)

    def play(self, frames, epoch=1, rate_hz=30.0):
        """Publishes frames (arrays, or (array, visible)) at rate_hz; returns their stamps."""
        rate = rospy.Rate(rate_hz)
        stamps = []
        for frame in frames:
            points, visible = frame if isinstance(frame, tuple) else (frame, None)
            stamp = rospy.Time.now()
            with self.lock:
                self.sent[stamp.to_nsec()] = (time.time(), points)
            self.pub.publish(pp.to_msg(points, epoch, stamp, visible))
            stamps.append(stamp.to_nsec())
            rate.sleep()
        time.sleep(0.2)
        return stamps

    def play_until_grasped(self, frame, timeout=12.0):
        """Plays frame until a GraspState reports the grasp goal succeeded (the gripper's stop
        waits behind a stalled move, up to its 5 s timeout); returns the last state."""
        deadline = time.time() + timeout
        while True:
            last = self.frame_states(self.play([frame] * 15))[-1][1]
            if last.gripper_grasped or time.time() > deadline:
                return last

    def frame_states(self, stamps):
        with self.lock:
            by_stamp = {}
            for recv, msg in self.states:
                by_stamp.setdefault(msg.header.stamp.to_nsec(), []).append((recv, msg))
        for s in stamps:
            self.assertEqual(len(by_stamp.get(s, [])), 1, "exactly one GraspState per frame")
        return [by_stamp[s][0] for s in stamps]

    def test_1_deformable_law_follows_and_loop_never_blocks(self):
        p = self.p
        self.arm(StartGraspRequest.MODE_DEFORMABLE, 0.08, 0.0)
        g0 = pp.grid(6)
        frames = [g0] + [pp.squeezed(g0, 0.0005 * i) for i in range(1, 90)]
        t_play = time.time()
        stamps = self.play(frames)
        states = self.frame_states(stamps)
        time.sleep(1.2)
        first = states[0][1]
        self.assertEqual(first.status, "ok")
        self.assertAlmostEqual(first.commanded_width, 0.08, places=12)
        width = 0.08
        for (_, msg), points in zip(states[1:], frames[1:], strict=True):
            self.assertEqual(msg.status, "ok")
            self.assertIn(msg.phase, (GraspState.PHASE_GRASPING, GraspState.PHASE_CONVERGED))
            _, _, disparity = procrustes(g0, points)
            sf = scaling_factor(g0, points)
            d_ref = p["d_min"] * p["safety_factor"] + p["omega"] * (1 - sf)
            width = float(
                np.clip(
                    width - p["adaptation_gain"] * (d_ref - p["gamma"] * disparity),
                    p["w_min"],
                    p["w_max"],
                )
            )
            self.assertAlmostEqual(msg.dissimilarity / (p["gamma"] * disparity), 1.0, places=9)
            self.assertAlmostEqual(msg.scaling_factor, sf, places=12)
            self.assertAlmostEqual(msg.reference_dissimilarity, d_ref, places=9)
            self.assertAlmostEqual(msg.commanded_width, width, places=12)
        self.assertLess(width, 0.075, "the law closed the gripper")

        latencies = np.array(
            [recv - self.sent[s][0] for (recv, _), s in zip(states, stamps, strict=True)]
        )
        self.assertLess(float(np.percentile(latencies, 50)), 0.05, latencies)
        p99 = float(np.percentile(latencies, 99))
        self.assertLess(p99, 0.5, "frame loop waited for the gripper")
        with self.lock:
            moves = list(self.moves)
        commanded = np.array([m.commanded_width for _, m in states])
        self.assertGreaterEqual(len(moves), 2)
        self.assertLessEqual(len(moves), 7, "one goal per ~1 s command, latest wins")
        for recv, goal in moves:
            self.assertTrue(p["w_min"] <= goal.width <= p["w_max"])
            self.assertLess(np.min(np.abs(commanded - goal.width)), 1e-12)
            self.assertGreater(recv, t_play - 0.1)
        gaps = np.diff([recv for recv, _ in moves])
        self.assertTrue(np.all(gaps > 0.8), f"a goal was sent while one was running: {gaps}")

    def test_2_watchdog_holds_width_when_points_stop_or_turn_invalid(self):
        timeout = self.p["watchdog_timeout"]
        self.arm(StartGraspRequest.MODE_DEFORMABLE, 0.06, 0.0)
        g0 = pp.grid(6)
        valid = [g0] + [pp.squeezed(g0, 0.01 * i) for i in range(1, 20)]
        stamps = self.play(valid)
        held = self.frame_states(stamps)[-1][1].commanded_width
        t_last_valid = self.sent[stamps[-1]][0]

        nan_frame = pp.squeezed(g0, 0.2)
        nan_frame[0, 0] = float("nan")
        hidden = (pp.squeezed(g0, 0.2), [True, False, False, False, False, True])
        bad = [nan_frame] * 25 + [hidden] * 10 + [g0[:2]] * 5
        bad_stamps = self.play(bad)
        t_silence = time.time()
        time.sleep(1.0)  # no frames at all
        bad_states = self.frame_states(bad_stamps)
        codes = [m.status for _, m in bad_states]
        self.assertEqual(
            codes, ["non_finite"] * 25 + ["too_few_visible"] * 10 + ["too_few_points"] * 5
        )
        for _, msg in bad_states:
            self.assertEqual(msg.phase, GraspState.PHASE_FAULT)
            self.assertEqual(msg.commanded_width, held)
            self.assertTrue(msg.fault)
        with self.lock:
            watchdog = [(r, m) for r, m in self.states if m.status == "watchdog_timeout"]
            moves = list(self.moves)
        self.assertTrue(watchdog, "watchdog fault published")
        self.assertGreater(watchdog[0][0] - t_last_valid, timeout - 0.05)
        self.assertLess(watchdog[0][0] - t_last_valid, timeout + 0.5)
        self.assertTrue(any(r > t_silence + 0.5 for r, _ in watchdog), "fault kept while silent")
        for _, msg in watchdog:
            self.assertEqual(msg.phase, GraspState.PHASE_FAULT)
            self.assertEqual(msg.commanded_width, held)
        self.assertFalse(
            [g for r, g in moves if r > watchdog[0][0] + 0.05],
            "no new goal after the watchdog fired",
        )
        self.assertTrue(all(g.width == held or r < t_last_valid + 0.05 for r, g in moves))

        resumed = self.play([pp.squeezed(g0, 0.2)] * 15)
        resumed_states = self.frame_states(resumed)
        self.assertTrue(all(m.status == "ok" for _, m in resumed_states))
        self.assertNotEqual(resumed_states[-1][1].commanded_width, held)

    def test_3_rigid_contact_becomes_grasp(self):
        p = self.p
        object_width = 0.05
        self.arm(StartGraspRequest.MODE_RIGID, 0.08, object_width)
        g0 = pp.grid(4)
        frames = [pp.receding(g0, max(p["sf_min"], 1.0 - 0.15 * i / 75)) for i in range(240)]
        stamps = self.play(frames)
        states = self.frame_states(stamps)
        for (_, msg), points in zip(states, frames, strict=True):
            sf = scaling_factor(g0, points)
            want = np.clip(
                (sf - p["sf_min"]) * (p["w_max"] - p["w_min"]) / (1 - p["sf_min"]) + p["w_min"],
                p["w_min"],
                p["w_max"],
            )
            if msg is not states[0][1]:
                self.assertAlmostEqual(msg.commanded_width, want, places=12)
        with self.lock:
            moves, grasps = list(self.moves), list(self.grasps)
        self.assertEqual(len(grasps), 1, "contact produced one grasp goal")
        t_grasp, grasp = grasps[0]
        self.assertAlmostEqual(grasp.width, object_width, delta=0.004)
        self.assertAlmostEqual(grasp.force, p["grasp_force"])
        self.assertAlmostEqual(grasp.epsilon.inner, p["epsilon_inner"])
        self.assertAlmostEqual(grasp.epsilon.outer, p["epsilon_outer"])
        into_object = [r for r, g in moves if g.width < object_width - 0.003]
        self.assertTrue(into_object, "a move below the object's width was tried")
        self.assertLess(t_grasp - into_object[0], 3.5, "grasp came soon, not after a long stall")
        self.assertFalse([g for r, g in moves if r > t_grasp], "no move into the held object")
        last = states[-1][1]
        # Reported to the task: contact at once, grasped once the grasp goal succeeded (the
        # stop waits behind the stalled move in the gripper's queue, up to its 5 s timeout).
        self.assertTrue(last.gripper_contact, "contact reported")
        self.assertFalse(any(m.gripper_contact for _, m in states[:30]), "no contact while open")
        if not last.gripper_grasped:
            last = self.play_until_grasped(frames[-1])
        self.assertTrue(last.gripper_contact and last.gripper_grasped, "grasp reported")
        self.assertAlmostEqual(last.measured_width, object_width, delta=0.002)
        self.assertAlmostEqual(last.commanded_width, p["w_min"], places=9)

    def test_3b_rigid_contact_just_short_of_the_target_becomes_grasp(self):
        # The fingers stop 2.5 mm above the move's target: beyond the gripper's move tolerance
        # (2 mm, the move stalls) but within contact_tolerance (3 mm).
        p = self.p
        object_width = 0.05
        target = object_width - 0.0025
        sf = p["sf_min"] + (target - p["w_min"]) * (1 - p["sf_min"]) / (p["w_max"] - p["w_min"])
        self.arm(StartGraspRequest.MODE_RIGID, 0.08, object_width)
        g0 = pp.grid(4)
        stamps = self.play([g0] + [pp.receding(g0, sf)] * 120)
        states = self.frame_states(stamps)
        self.assertAlmostEqual(states[-1][1].commanded_width, target, places=9)
        # The grasp's result, before the next test moves the object.
        self.assertTrue(self.play_until_grasped(pp.receding(g0, sf)).gripper_grasped)
        with self.lock:
            moves, grasps = list(self.moves), list(self.grasps)
        self.assertEqual(len(grasps), 1, f"contact produced one grasp goal; moves {moves}")
        t_grasp, grasp = grasps[0]
        self.assertAlmostEqual(grasp.width, object_width, delta=0.001)
        t_move = next(r for r, g in moves if abs(g.width - target) < 1e-9)
        self.assertLess(t_grasp - t_move, 3.5, "grasp came soon, not after the stalled move")

    def test_3c_a_reset_during_a_closing_move_leaves_no_grasp_behind(self):
        # Reset while a rigid-mode move into the object runs: its stall, seen after the reset,
        # must not turn into a contact grasp (the task opens the hand right after a reset).
        object_width = 0.05
        self.arm(StartGraspRequest.MODE_RIGID, 0.08, object_width)
        g0 = pp.grid(4)
        self.play([g0])
        deadline = time.time() + 10.0
        while time.time() < deadline:
            self.play([pp.receding(g0, self.p["sf_min"])] * 3)  # commands w_min
            with self.lock:
                if any(g.width < object_width - 0.005 for _, g in self.moves):
                    break
        self.assertTrue(self.reset_srv().success)
        t_reset = time.time()
        with self.lock:
            self.assertTrue(self.moves and not self.grasps, "a move into the object, no grasp yet")
        time.sleep(7.0)  # the sim's blocked move stalls until its 5 s timeout
        with self.lock:
            grasps = list(self.grasps)
            later_moves = [g for r, g in self.moves if r > t_reset]
        self.assertEqual(grasps, [], "no contact grasp after the reset")
        self.assertEqual(later_moves, [], "no move after the reset")

    def test_4_aborted_and_timed_out_goals_are_reported(self):
        self.arm(StartGraspRequest.MODE_DEFORMABLE, 0.08, 0.0)
        rospy.set_param(GRIPPER + "/abort_moves", True)
        g0 = pp.grid(5)
        try:
            stamps = self.play([g0] * 60)
        finally:
            rospy.set_param(GRIPPER + "/abort_moves", False)
        states = self.frame_states(stamps)
        self.assertTrue(any("move goal failed" in m.fault for _, m in states), states[-1][1].fault)
        self.assertTrue(all(m.status == "ok" for _, m in states), "frames still processed")

        # A move into a rigid object in deformable mode stalls (no contact grasp): timeout.
        client = dynamic_reconfigure.client.Client(NODE, timeout=10)
        client.update_configuration({"goal_timeout": 1.0})
        rospy.set_param(GRIPPER + "/object_width", 0.079)
        stop = actionlib.SimpleActionClient(GRIPPER + "/stop", StopAction)
        self.assertTrue(stop.wait_for_server(rospy.Duration(5)))
        try:
            stamps = self.play([g0] * 75)
            states = self.frame_states(stamps)
        finally:
            client.update_configuration({"goal_timeout": 5.0})
            rospy.set_param(GRIPPER + "/object_width", 0.0)
            stop.send_goal_and_wait(StopGoal(), rospy.Duration(5))
        self.assertTrue(any("timed out" in m.fault for _, m in states), states[-1][1].fault)
        self.assertTrue(all(m.status == "ok" for _, m in states))
        self.assertTrue(all(0.01 <= m.commanded_width <= 0.08 for _, m in states))


if __name__ == "__main__":
    rostest.rosrun("visgrasp_control", "grasp_controller_rostest", GraspControllerTest)
