"""The task's launch files load (args, includes, substitutions) and wire the expected nodes."""

import os
import xml.etree.ElementTree as ElementTree

import pytest

roslaunch = pytest.importorskip("roslaunch")
rospkg = pytest.importorskip("rospkg")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
DEMO = os.path.join(ROOT, "src", "visgrasp_sim", "launch", "demo.launch")
ROBOT = os.path.join(ROOT, "src", "visgrasp_control", "launch", "robot.launch")


def load(path, *args):
    try:
        rospkg.RosPack().get_path("visgrasp_perception")
    except rospkg.ResourceNotFound:
        pytest.skip("workspace packages not on ROS_PACKAGE_PATH (source the devel space)")
    config = roslaunch.config.ROSLaunchConfig()
    loader = roslaunch.xmlloader.XmlLoader()
    loader.load(path, config, argv=["roslaunch", path, *args], verbose=False)
    return config


def names(config):
    return {node.name: node for node in config.nodes} | {t.name: t for t in config.tests}


def test_demo_stack():
    config = load(DEMO, "rviz:=false")
    nodes = names(config)
    for name in (
        "sim_node",
        "perception_pipeline",
        "stiffnet",
        "grasp_controller",
        "pick_and_place_server",
        "pick_place_demo",
        "visgrasp_manager",
    ):
        assert name in nodes, name
    assert "tracked_points_faults" not in nodes and "rviz" not in nodes
    assert config.params["/use_sim_time"].value is True
    assert config.params["/sim_node/gripper/timing_model"].value == "franka"
    assert config.params["/perception_pipeline/tracker/backend"].value == "lk"
    points = config.params["/grasp_controller/tracked_points_topic"].value
    assert points == "/perception/tracked_points"


def test_demo_with_faults_and_bag():
    config = load(
        DEMO, "rviz:=false", "driver:=false", "drop_probability:=0.2", "record_bag:=/tmp/x.bag"
    )
    nodes = names(config)
    assert "tracked_points_faults" in nodes and "recorder" in nodes
    assert "pick_place_demo" not in nodes
    points = config.params["/grasp_controller/tracked_points_topic"].value
    assert points == "/perception/tracked_points_faulty"


def test_robot_local_and_remote_perception():
    local = load(ROBOT, "rviz:=false")
    assert local.params["/use_sim_time"].value is False
    node = names(local)["perception_pipeline"]
    assert node.machine_name in (None, "")
    eq = local.params["/pick_and_place_server/names/equilibrium_pose"].value
    assert eq.endswith("equilibrium_pose")
    task = "/pick_and_place_server/"
    assert local.params[task + "names/camera_info"].value == "/usb_cam/camera_info"
    assert local.params[task + "arm_ee_offset"].value == pytest.approx(0.1034)
    assert local.params[task + "tcp_frame"].value == "panda_hand_tcp"
    assert local.params[task + "gripper/home_before_first_goal"].value is True
    assert "camera_in_hand" not in names(local)  # the user's hand-eye calibration, or none
    calibrated = load(ROBOT, "rviz:=false", "camera_in_hand:=0.05 0 0.04 0 0 0 1")
    node = names(calibrated)["camera_in_hand"]
    assert node.args.split() == "0.05 0 0.04 0 0 0 1 panda_hand camera_optical_frame".split()
    remote = load(ROBOT, "rviz:=false", "gpu_host:=gpu-box")
    assert "gpu" in remote.machines
    assert names(remote)["perception_pipeline"].machine_name == "gpu"
    assert names(remote)["grasp_controller"].machine_name in (None, "")


def test_robot_franka_start_passes_arm_id_only_to_franka_ros_that_takes_it():
    # franka_control is not installed here: the start_franka group is read as XML.
    group = ElementTree.parse(ROBOT).getroot().find("group[@if='$(arg start_franka)']")
    includes = {
        inc.get("if") or "unless " + inc.get("unless"): {a.get("name") for a in inc.iter("arg")}
        for inc in group.iter("include")
        if inc.get("file").endswith("franka_control.launch")
    }
    assert includes == {
        "$(arg franka_ros_takes_arm_id)": {"robot_ip", "arm_id", "load_gripper"},
        "unless $(arg franka_ros_takes_arm_id)": {"robot_ip", "load_gripper"},
    }


@pytest.mark.parametrize(
    "test_file",
    sorted(
        os.path.join(folder, f)
        for folder in ("e2e",)
        for f in os.listdir(os.path.join(ROOT, "tests", folder))
        if f.endswith(".test")
    ),
)
def test_e2e_files_load(test_file):
    config = load(os.path.join(ROOT, "tests", test_file))
    assert config.tests, f"{test_file} has no <test>"
