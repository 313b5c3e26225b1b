"""plot_run's bag reader: episodes split per goal, series and phases read back, PNG written."""

import importlib.machinery
import importlib.util
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))
rosbag = pytest.importorskip("rosbag")
msgs = pytest.importorskip("visgrasp_msgs.msg", reason="visgrasp_msgs not built (source devel)")
rospy = pytest.importorskip("rospy")

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "scripts", "plot_run")


def write_bag(path, state_topic="/grasp_controller/state"):
    with rosbag.Bag(path, "w") as bag:
        for episode, prompt in enumerate(["bottle", "lettuce"]):
            t0 = 10.0 + 100 * episode
            goal = msgs.PickAndPlaceActionGoal()
            goal.goal.prompt = prompt
            bag.write("/pick_and_place/goal", goal, rospy.Time.from_sec(t0))
            for i, phase in enumerate(["approach", "grasp", "lift", "place"]):
                feedback = msgs.PickAndPlaceActionFeedback()
                feedback.feedback.phase = phase
                bag.write("/pick_and_place/feedback", feedback, rospy.Time.from_sec(t0 + 2 * i))
            for k in range(60):
                state = msgs.GraspState()
                state.phase = 2
                state.scaling_factor = 1.0 - 0.001 * k
                state.dissimilarity = 0.5 * k
                state.reference_dissimilarity = 75.0
                state.commanded_width = 0.08 - 0.0003 * k
                state.measured_width = state.commanded_width
                bag.write(state_topic, state, rospy.Time.from_sec(t0 + 2 + k / 30))
            result = msgs.PickAndPlaceActionResult()
            result.result.success, result.result.mode = True, "rigid"
            result.result.reason = "ok"
            bag.write("/pick_and_place/result", result, rospy.Time.from_sec(t0 + 9))


def load_script():
    loader = importlib.machinery.SourceFileLoader("plot_run", SCRIPT)
    spec = importlib.util.spec_from_loader("plot_run", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def test_read_bag_and_plot(tmp_path, capsys):
    from visgrasp_task.bag_io import read_bag

    path = str(tmp_path / "run.bag")
    write_bag(path)
    episodes = read_bag(path)
    assert [record.object_name for record, _ in episodes] == ["bottle", "lettuce"]
    record, info = episodes[1]
    assert len(record.states) == 60 and [p for p, _ in record.phases][-1] == "place"
    assert info["mode"] == "rigid" and info["reason"] == "ok"
    assert load_script().main([path, str(tmp_path / "plots")]) == 0
    assert sorted(os.listdir(tmp_path / "plots")) == ["00_bottle.png", "01_lettuce.png"]


def test_plot_run_errors(tmp_path):
    module = load_script()
    assert module.main([str(tmp_path / "missing.bag")]) == 2
    empty = str(tmp_path / "empty.bag")
    rosbag.Bag(empty, "w").close()
    assert module.main([empty]) == 1


def test_plot_run_refuses_a_bad_topic_override(tmp_path, capsys):
    path = str(tmp_path / "run.bag")
    write_bag(path)
    module = load_script()
    assert module.main([path, "--topic", "hand=/x"]) == 2
    assert "KEY one of" in capsys.readouterr().err
    assert module.main([path, "--topic", "state=no_slash"]) == 2
    assert module.main([path, "--topic", "state=/pick_and_place/goal"]) == 2
    assert "two kinds" in capsys.readouterr().err
    # Options between the positionals: the bag has no states there, so no plot is written.
    assert module.main([path, "--topic", "state=/robot/state", str(tmp_path / "p")]) == 1
    assert module.main([path, "--topic", "goal=/robot/goal", str(tmp_path / "p")]) == 1
    assert "no /robot/goal messages" in capsys.readouterr().err


def test_read_bag_takes_a_robots_topic_names(tmp_path):
    from visgrasp_task.bag_io import read_bag, topic_overrides

    path = str(tmp_path / "robot.bag")
    write_bag(path, state_topic="/robot/grasp_controller/state")
    ((_, _), (record, _)) = read_bag(path)
    assert record.states == []
    topics = topic_overrides(["state=/robot/grasp_controller/state"])
    ((_, _), (record, _)) = read_bag(path, topics)
    assert len(record.states) == 60
    with pytest.raises(ValueError, match="two kinds"):
        read_bag(path, {"state": "/pick_and_place/goal"})


def write_regrasp_bag(path):
    """One goal: a first grasp whose points shrink to 0.85 while the hand rises 20 mm and the
    object stays on the table (regrasp), then a second that holds it (lift)."""
    geometry = pytest.importorskip("geometry_msgs.msg")
    square = [(-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)]
    with rosbag.Bag(path, "w") as bag:
        goal = msgs.PickAndPlaceActionGoal()
        goal.goal.prompt = "mozzarella"
        bag.write("/pick_and_place/goal", goal, rospy.Time.from_sec(1.0))
        for phase, t in [("grasp", 2.0), ("regrasp", 6.0), ("grasp", 8.0), ("lift", 12.0)]:
            feedback = msgs.PickAndPlaceActionFeedback()
            feedback.feedback.phase = phase
            bag.write("/pick_and_place/feedback", feedback, rospy.Time.from_sec(t))
        for k in range(100):
            t = 2.0 + 0.1 * k
            first = t < 6.0
            progress = min(1.0, (t - 2.0) / 4.0) if first else min(1.0, (t - 8.0) / 4.0)
            scale = 1.0 - 0.15 * progress if first else 1.0
            points = msgs.TrackedPoints()
            points.epoch = 1 if first else 2
            points.points = [geometry.Point(160 + scale * x, 120 + scale * y, 0) for x, y in square]
            points.visible = [True, True, True, True]
            bag.write("/perception/tracked_points", points, rospy.Time.from_sec(t))
            state = msgs.GraspState()
            state.phase = 2
            state.scaling_factor = scale
            state.dissimilarity, state.reference_dissimilarity = 120.0, 150.0
            state.squeeze_limited = first
            bag.write("/grasp_controller/state", state, rospy.Time.from_sec(t + 0.01))
            hand = geometry.PoseStamped()
            hand.pose.position.z = 0.1 + 0.02 * max(progress, 0.0)
            bag.write("/equilibrium_pose", hand, rospy.Time.from_sec(t))
            sim = msgs.SimObjectState()
            sim.pose.position.z = 0.03 + (0.0 if first else 0.019 * max(progress, 0.0))
            # The sim counts slip from the contact's start and holds it while nothing touches.
            sim.in_contact = 2.5 <= t < 6.0 or t >= 8.5
            if t < 8.5:  # 20 mm in the first grasp, held after the fingers opened
                sim.slip = 0.02 * min(1.0, (t - 2.0) / 4.0)
            else:
                sim.slip = 0.001 * (progress > 0.5)
            bag.write("/sim/object_state", sim, rospy.Time.from_sec(t))


def test_grasp_phase_report_tells_a_left_behind_grasp_from_a_held_one(tmp_path, capsys):
    from visgrasp_task.bag_io import read_bag
    from visgrasp_task.grasp_phases import grasp_phase_signals

    path = str(tmp_path / "regrasp.bag")
    write_regrasp_bag(path)
    ((record, _),) = read_bag(path)
    assert len(record.points) == 100 and len(record.hand_heights) == 100
    assert record.states[0].squeeze_limited and not record.states[-1].squeeze_limited
    first, second = grasp_phase_signals(record)
    assert (first.next_phase, second.next_phase) == ("regrasp", "lift")
    assert first.scaling_ratio == pytest.approx(0.85, abs=0.01)
    assert first.receding == pytest.approx(0.85, abs=0.01)  # shrunk along both image axes
    assert first.shift == pytest.approx(0.0, abs=1e-9)  # about its own centre
    assert first.squeeze_limited and first.hand_rise == pytest.approx(0.0195, abs=1e-3)
    assert first.rise_share == pytest.approx(0.0, abs=1e-9)
    assert first.slip_change == pytest.approx(0.0195, abs=1e-3)
    assert second.scaling_ratio == pytest.approx(1.0) and second.receding == pytest.approx(1.0)
    assert second.rise_share == pytest.approx(0.95, abs=0.01)
    assert second.slip_change == pytest.approx(0.001)  # not the first grasp's 20 mm held over

    script = os.path.join(os.path.dirname(__file__), "..", "scripts", "grasp_phase_report")
    loader = importlib.machinery.SourceFileLoader("grasp_phase_report", script)
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
    loader.exec_module(module)
    assert module.main([path]) == 0
    out = capsys.readouterr().out
    assert "-> regrasp" in out and "-> lift" not in out and "# 1 grasp phases listed" in out
    assert module.main([path, "--all"]) == 0
    assert "-> lift" in capsys.readouterr().out
    assert module.main([str(tmp_path / "missing.bag")]) == 2
