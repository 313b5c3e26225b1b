"""rviz opens the demo stack's config on a screen and shows what the config names.

Runs `visgrasp_sim demo.launch driver:=false rviz:=true` on a virtual X screen (Xvfb), then
checks that rviz stays up, subscribes to every topic its config names, and that a screenshot
shows the wrist image in the image panel and the robot model in the 3D view. The screenshot is
kept in results/rviz/demo_view.png for a person to look at.
"""

import os
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

rospkg = pytest.importorskip("rospkg")
rosgraph = pytest.importorskip("rosgraph")
Image = pytest.importorskip("PIL.Image")
ImageGrab = pytest.importorskip("PIL.ImageGrab")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "src", "visgrasp_control", "python"))
from visgrasp_task.demo_stack import launch_demo_stack, stop_process_group  # noqa: E402

CONFIG = os.path.join(ROOT, "src", "visgrasp_control", "rviz", "visgrasp.rviz")
SCREEN = (1400, 900)  # the config's Window Geometry
# Screen regions (x0, y0, x1, y1) of the image panel and the 3D view in the config's layout.
IMAGE_PANEL = (5, 95, 330, 345)
VIEW_3D = (380, 80, 1370, 860)
BACKGROUND = np.array([48, 48, 48])  # the config's Background Color
DEADLINE_S = 240.0


def config_topics():
    with open(CONFIG) as handle:
        config = yaml.safe_load(handle)
    topics = {"/tf"}
    keys = ("Image Topic", "Marker Topic", "Topic")
    for display in config["Visualization Manager"]["Displays"]:
        topics.update(display[key] for key in keys if key in display)
    return topics


def free_display():
    for number in range(90, 200):
        paths = (f"/tmp/.X11-unix/X{number}", f"/tmp/.X{number}-lock")
        if not any(os.path.exists(path) for path in paths):
            return f":{number}"
    raise RuntimeError("no free X display number in :90-:199")


def free_port():
    with socket.socket() as sock:
        sock.bind(("localhost", 0))
        return sock.getsockname()[1]


def view_metrics(rgb):
    """Fractions of table-brown pixels in the image panel, background and robot-white in 3D."""
    x0, y0, x1, y1 = IMAGE_PANEL
    r, g, b = (rgb[y0:y1, x0:x1, c].astype(int) for c in range(3))
    table = float(((r > g) & (g > b) & (r - b > 40) & (r > 80)).mean())
    x0, y0, x1, y1 = VIEW_3D
    view = rgb[y0:y1, x0:x1].astype(int)
    background = float((np.abs(view - BACKGROUND).max(axis=2) <= 8).mean())
    white = float((view.min(axis=2) >= 200).mean())
    return {"table_in_image_panel": table, "background_in_3d": background, "white_in_3d": white}


def view_ok(metrics):
    # Measured: table 0.33, background 0.85, robot white 0.03; the broken layout (image panel over
    # the 3D view) had background 0.06; no robot model: white 0.
    return (
        metrics["table_in_image_panel"] > 0.1
        and metrics["background_in_3d"] > 0.3
        and metrics["white_in_3d"] > 0.005
    )


def subscribed_topics(master, node):
    _, subscribers, _ = master.getSystemState()
    return {topic for topic, nodes in subscribers if node in nodes}


def test_rviz_shows_the_demo_stack(tmp_path):
    try:
        rospkg.RosPack().get_path("visgrasp_sim")
    except rospkg.ResourceNotFound:
        pytest.skip("workspace packages not on ROS_PACKAGE_PATH (source the devel space)")
    for tool in ("rviz", "Xvfb"):
        assert shutil.which(tool), f"{tool} not installed: run tools/setup.sh (make test does)"
    display, port = free_display(), free_port()
    env = dict(os.environ, DISPLAY=display, ROS_MASTER_URI=f"http://localhost:{port}")
    env.update(ROS_HOME=str(tmp_path / "ros"), ROS_HOSTNAME="localhost")
    screen = subprocess.Popen(
        ["Xvfb", display, "-screen", "0", f"{SCREEN[0]}x{SCREEN[1]}x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    log_path = tmp_path / "roslaunch.log"
    launch = None
    try:
        with open(log_path, "w") as log:
            launch_args = ["driver:=false", "rviz:=true", f"out_dir:={tmp_path}"]
            launch = launch_demo_stack(port, launch_args, log, env)
        master = rosgraph.Master("/test_rviz_view", master_uri=env["ROS_MASTER_URI"])
        wanted, missing, metrics, rgb = config_topics(), None, None, None
        deadline = time.monotonic() + DEADLINE_S
        while time.monotonic() < deadline and launch.poll() is None:
            time.sleep(3.0)
            try:
                missing = wanted - subscribed_topics(master, "/rviz")
            except (OSError, rosgraph.MasterException):
                continue  # master not up yet
            rgb = np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"))
            metrics = view_metrics(rgb)
            if not missing and view_ok(metrics):
                break
        if rgb is not None:
            os.makedirs(os.path.join(ROOT, "results", "rviz"), exist_ok=True)
            shot = os.path.join(ROOT, "results", "rviz", "demo_view.png")
            Image.fromarray(rgb).save(shot)
            print(f"rviz screenshot: {shot} {metrics}")
        log_text = log_path.read_text()
        assert launch.poll() is None, f"roslaunch ended early:\n{log_text[-3000:]}"
        died = [line for line in log_text.splitlines() if "has died" in line]
        assert not died, "\n".join(died)
        assert missing == set(), f"rviz did not subscribe to {missing}"
        assert metrics is not None and view_ok(metrics), f"rviz view wrong: {metrics}"
    finally:
        if launch is not None:
            stop_process_group(launch, 60)
        screen.terminate()
        screen.wait(10)
