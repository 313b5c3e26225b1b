"""Base of the controller node rostests: records /grasp_controller/state and the controller's
diagnostics, and plays generated TrackedPoints at 30 Hz."""

import threading
import time
import unittest

import points_player as pp
import rospy
from diagnostic_msgs.msg import DiagnosticArray

from visgrasp_msgs.msg import GraspState, TrackedPoints


class ControllerNodeTestCase(unittest.TestCase):
    NODE_NAME = "grasp_controller_test"
    SERVICES = ("start",)  # of /grasp_controller, waited for in setUp

    def setUp(self):
        rospy.init_node(self.NODE_NAME, anonymous=True)
        self.lock = threading.Lock()
        self.states, self.diagnostics = [], []
        self.pub = rospy.Publisher("/perception/tracked_points", TrackedPoints, queue_size=50)
        rospy.Subscriber("/grasp_controller/state", GraspState, self.on_state, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=10)
        for name in self.SERVICES:
            rospy.wait_for_service("/grasp_controller/" + name, 30.0)
        deadline = time.time() + 20
        while self.pub.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)

    def on_state(self, msg):
        with self.lock:
            self.states.append(msg)

    def on_diag(self, msg):
        with self.lock:
            self.diagnostics.extend(s for s in msg.status if "grasp_controller" in s.name)

    def play(self, frames):
        """Publishes the frames (epoch 3) and returns every state recorded so far."""
        rate = rospy.Rate(30)
        for points in frames:
            self.pub.publish(pp.to_msg(points, 3, rospy.Time.now()))
            rate.sleep()
        time.sleep(0.3)
        with self.lock:
            return list(self.states)

    def wait_for_diagnostics(self, seconds=5.0):
        deadline = time.time() + seconds
        while time.time() < deadline:
            with self.lock:
                if self.diagnostics:
                    return list(self.diagnostics)
            time.sleep(0.1)
        with self.lock:
            return list(self.diagnostics)
