"""RosTaskIO's controller parameter set and restore, against a stand-in dynamic_reconfigure
client that clamps to the .cfg range and answers what it applied (as the server does), and its
gripper homing against a stand-in action client."""

import pytest

ros_io = pytest.importorskip("visgrasp_task.ros_io", reason="needs rospy (source devel)")
from visgrasp_msgs.msg import HomingResult  # noqa: E402 (after the skip)


class ClampingClient:
    def __init__(self, config, ranges):
        self.config, self.ranges, self.updates = dict(config), ranges, []
        self.reachable = True

    def get_configuration(self, timeout=None):
        if not self.reachable:
            raise ros_io.rospy.ROSException("timed out")
        return dict(self.config)

    def update_configuration(self, changes):
        if not self.reachable:
            raise ros_io.rospy.ServiceException("service did not answer")
        self.updates.append(dict(changes))
        for name, value in changes.items():
            low, high = self.ranges[name]
            self.config[name] = min(max(value, low), high)
        return dict(self.config)


def task_io(client):
    io = ros_io.RosTaskIO.__new__(ros_io.RosTaskIO)  # no node: only the parameter path
    io.controller_name, io.service_timeout = "/grasp_controller", 1.0
    io._reconfigure, io._saved_params = client, {}
    return io


def test_set_and_restore_through_dynamic_reconfigure():
    client = ClampingClient({"w_min": 0.01}, {"w_min": (0.0, 0.2)})
    io = task_io(client)
    assert io.controller_set_param("w_min", 0.04) == (True, "")
    assert io.controller_set_param("w_min", 0.05) == (True, "")
    assert io.controller_get_param("w_min") == 0.01  # the configured value, before the sets
    assert client.config["w_min"] == 0.05
    assert io.controller_set_param("w_min", None) == (True, "")
    assert client.config["w_min"] == 0.01
    assert io.controller_set_param("w_min", None) == (True, "nothing to restore")


def test_a_clamped_value_is_reported_not_taken_as_set():
    client = ClampingClient({"max_squeeze": 0.25}, {"max_squeeze": (0.0, 0.3)})
    io = task_io(client)
    ok, message = io.controller_set_param("max_squeeze", 0.35)
    assert not ok and "applied max_squeeze 0.3, not 0.35" in message
    assert io.controller_set_param("max_squeeze", None) == (True, "")  # still restorable
    assert client.config["max_squeeze"] == 0.25


def test_a_lost_restore_is_kept_for_a_retry():
    client = ClampingClient({"d_min": 10.0}, {"d_min": (0.0, 1e6)})
    io = task_io(client)
    assert io.controller_set_param("d_min", 3.0)[0]
    client.reachable = False
    ok, message = io.controller_set_param("d_min", None)
    assert not ok and "dynamic_reconfigure d_min" in message
    client.reachable = True
    assert io.controller_set_param("d_min", None) == (True, "")
    assert client.config["d_min"] == 10.0


class RecordingPublisher:
    def __init__(self):
        self.messages = []

    def publish(self, msg):
        self.messages.append(msg)


def test_the_equilibrium_pose_is_of_the_arm_controllers_end_effector_frame(monkeypatch):
    monkeypatch.setattr(ros_io.rospy.Time, "now", staticmethod(lambda: ros_io.rospy.Time(0)))
    io = ros_io.RosTaskIO.__new__(ros_io.RosTaskIO)
    io.world_frame, io.pose_pub = "panda_link0", RecordingPublisher()
    hand_down = ros_io.Pose([0.5, 0.0, 0.3], [1.0, 0.0, 0.0, 0.0])  # hand z points down
    io.arm_ee_offset = 0.0  # the sim takes the hand's own pose
    io.command_pose(hand_down)
    io.arm_ee_offset = ros_io.arm_ee_offset(0.1034)  # franka's O_T_EE with the Franka Hand
    io.command_pose(hand_down)
    sent = [m.pose.position for m in io.pose_pub.messages]
    assert (sent[0].x, sent[0].y, sent[0].z) == pytest.approx((0.5, 0.0, 0.3))
    assert (sent[1].x, sent[1].y, sent[1].z) == pytest.approx((0.5, 0.0, 0.3 - 0.1034))
    assert io.pose_pub.messages[1].pose.orientation.x == pytest.approx(1.0)
    assert io.pose_pub.messages[1].header.frame_id == "panda_link0"


@pytest.mark.parametrize("value", [-0.01, 0.5, float("nan"), "0.1", True])
def test_a_bad_arm_ee_offset_is_a_clear_error(value):
    with pytest.raises(RuntimeError, match="arm_ee_offset"):
        ros_io.arm_ee_offset(value)


class HomingClient:
    """Answers like actionlib's SimpleActionClient: `result` None = no result in time."""

    def __init__(self, result, server=True):
        self.result, self.server, self.cancelled, self.goals = result, server, False, []

    def wait_for_server(self, timeout):
        return self.server

    def send_goal(self, goal):
        self.goals.append(goal)

    def wait_for_result(self, timeout):
        return self.result is not None

    def cancel_goal(self):
        self.cancelled = True

    def get_result(self):
        return self.result

    def get_state(self):
        return 3


def homing_io(client):
    io = ros_io.RosTaskIO.__new__(ros_io.RosTaskIO)
    io.service_timeout, io.homing_client, io.gripper_homed = 1.0, client, False
    return io


def test_homing_counts_only_a_successful_result():
    io = homing_io(HomingClient(HomingResult(success=True, error="")))
    assert io.gripper_home(30.0) == (True, "")
    assert io.gripper_homed and len(io.homing_client.goals) == 1
    io.homing_client.result = HomingResult(success=False, error="fingers blocked")
    assert io.gripper_home(30.0) == (False, "fingers blocked")
    assert not io.gripper_homed


def test_homing_timeout_cancels_the_goal():
    io = homing_io(HomingClient(None))
    ok, error = io.gripper_home(2.0)
    assert not ok and "homing timed out after 2.0 s" in error
    assert io.homing_client.cancelled and not io.gripper_homed


def test_homing_without_a_server_is_an_error():
    io = homing_io(HomingClient(None, server=False))
    ok, error = io.gripper_home(2.0)
    assert not ok and "not available for homing" in error and not io.homing_client.goals
