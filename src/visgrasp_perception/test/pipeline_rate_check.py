#!/usr/bin/env python3
"""rostest: camera -> pipeline_node (offline backends) -> TrackedPoints at >= min_rate Hz of sim
time, stamped with image stamps, one epoch per start; empty prompt refused; stop stops. With
~every_frame (the simulator's frame pacing), no image in the window goes without its points;
every tracked frame is also reported on /perception/frame_done."""

import sys
import threading
import time
import unittest

import rospy
import rostest
from sensor_msgs.msg import Image
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from visgrasp_msgs.msg import TrackedPoints
from visgrasp_msgs.srv import StartTracking


class PipelineRate(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.points = []
        self.image_stamps = set()
        self.done_stamps = set()
        rospy.Subscriber("/perception/frame_done", Header, self.on_done, queue_size=100)
        rospy.Subscriber(
            "/perception/tracked_points", TrackedPoints, self.on_points, queue_size=100
        )
        rospy.Subscriber("/camera/image_raw", Image, self.on_image, queue_size=100, buff_size=2**24)
        rospy.wait_for_service("/perception/start", timeout=60)
        self.start = rospy.ServiceProxy("/perception/start", StartTracking)
        self.stop = rospy.ServiceProxy("/perception/stop", Trigger)

    def on_points(self, msg):
        with self.lock:
            self.points.append(msg)

    def on_done(self, msg):
        with self.lock:
            self.done_stamps.add(msg.stamp.to_nsec())

    def on_image(self, msg):
        with self.lock:
            self.image_stamps.add(msg.header.stamp.to_nsec())

    def wait_sim(self, seconds, wall_limit):
        t_end = rospy.Time.now() + rospy.Duration(seconds)
        deadline = time.monotonic() + wall_limit
        while rospy.Time.now() < t_end and time.monotonic() < deadline:
            time.sleep(0.02)

    def test_rate_and_contract(self):
        k = rospy.get_param("~k", 4)
        min_rate = rospy.get_param("~min_rate", 25.0)
        duration = rospy.get_param("~duration", 4.0)
        prompt = rospy.get_param("~prompt", "red ball")
        self.assertFalse(self.start("").success, "empty prompt must be refused")
        first = self.start(prompt)
        self.assertTrue(first.success, first.message)
        second = self.start(prompt)  # re-assignment: a new epoch
        self.assertTrue(second.success, second.message)
        self.assertEqual(second.epoch, first.epoch + 1)
        with self.lock:
            self.points.clear()
        self.wait_sim(duration, wall_limit=4 * duration + 10)
        with self.lock:
            msgs = list(self.points)
            images = set(self.image_stamps)
        self.assertGreater(len(msgs), 10, "too few TrackedPoints")
        stamps = [m.header.stamp.to_sec() for m in msgs]
        self.assertTrue(
            all(b > a for a, b in zip(stamps, stamps[1:], strict=False)), "stamps not increasing"
        )
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
        rospy.loginfo(f"TrackedPoints rate {rate:.1f} Hz sim time over {len(msgs)} messages")
        self.assertGreaterEqual(rate, min_rate)
        for m in msgs:
            self.assertEqual(m.epoch, second.epoch)
            self.assertEqual(len(m.points), k)
            self.assertEqual(len(m.visible), k)
            self.assertEqual(len(m.confidence), k)
            self.assertIn(m.header.stamp.to_nsec(), images, "stamp is not an image stamp")
        if rospy.get_param("~every_frame", False):
            tracked = {m.header.stamp.to_nsec() for m in msgs}
            window = [s for s in images if tracked and min(tracked) <= s <= max(tracked)]
            missed = sorted(set(window) - tracked)
            self.assertFalse(missed, f"{len(missed)} of {len(window)} frames had no points")
        time.sleep(0.2)
        with self.lock:
            unanswered = {m.header.stamp.to_nsec() for m in msgs} - self.done_stamps
        self.assertFalse(unanswered, f"{len(unanswered)} tracked frames not on frame_done")
        visible = sum(sum(m.visible) for m in msgs) / (k * len(msgs))
        self.assertGreater(visible, 0.5)
        self.assertTrue(self.stop().success)
        time.sleep(0.5)
        with self.lock:
            n = len(self.points)
        self.wait_sim(0.5, wall_limit=3)
        with self.lock:
            self.assertLessEqual(len(self.points) - n, 1, "points published after stop")


if __name__ == "__main__":
    rospy.init_node("pipeline_rate_check")
    rostest.rosrun("visgrasp_perception", "pipeline_rate", PipelineRate, sys.argv)
