"""RosTaskIO's controller parameter set and restore, against a stand-in dynamic_reconfigure
client that clamps to the .cfg range and answers what it applied (as the server does)."""

import pytest

ros_io = pytest.importorskip("visgrasp_task.ros_io", reason="needs rospy (source devel)")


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
