"""Pick-and-place sequencing, failure paths and calibration against a fake world."""

import json
import os

import numpy as np
import pytest
import yaml
from task_fakes import FakeWorld
from visgrasp_task.calibration import CalibrationStore, StiffnessPrior
from visgrasp_task.config import ConfigError, config_from_dict, config_from_node_params
from visgrasp_task.geometry import Pose, quaternion_to_matrix
from visgrasp_task.state_machine import (
    MODE_DEFORMABLE,
    MODE_RIGID,
    PHASE_IDLE,
    Goal,
    HeldObjectWatch,
    PerceptionStalled,
    PickAndPlaceTask,
    StiffnessEstimate,
    TaskFailure,
    TrackedFrame,
)

PICK = {"position": [0.5, 0.0, 0.0]}
PLACE = {"position": [0.5, 0.2, 0.0]}
HAND_Z = 0.04 + 0.105  # grasp height + tcp offset, hand pointing down


def make_task(world, tmp_path, prior=None, **overrides):
    values = {"pick_pose": PICK, "place_pose": PLACE, "timeouts": {"total": 120.0}}
    values.update(overrides)
    config = config_from_dict(values)
    store = CalibrationStore(str(tmp_path / "calib.json"))
    return PickAndPlaceTask(config, world, store, prior), store


def test_full_sequence_places_object(tmp_path):
    world = FakeWorld()
    world.object_points = ring(PICK["position"], 0.015, 0.05)
    task, _ = make_task(world, tmp_path, center_on_object=True)
    result = task.run(Goal("Lettuce"))
    assert result.success, result.reason
    phases = [p for p, _ in result.phases]
    assert phases == [
        "open",
        "approach",
        "locate",
        "descend",
        "mode",
        "detect",
        "grasp",
        "lift",
        "transport",
        "place",
        "release",
        "retreat",
        "done",
    ]
    assert result.mode == "deformable"
    assert result.d_min_source == "default" and result.d_min == 10.0
    assert world.controller_calls[1] == ("start", MODE_DEFORMABLE, "lettuce", 10.0)
    # Opened first and last, never a command outside the gripper range.
    assert world.gripper_calls[0][0] == pytest.approx(0.08)
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)
    assert 0.0 < result.final_width < 0.08
    # Released at the place pose, retreated above it.
    release = [c for c in world.commands if abs(c.position[1] - 0.2) < 1e-9]
    assert min(c.position[2] for c in release) == pytest.approx(HAND_Z + 0.003)
    assert world.hand.position[2] == pytest.approx(HAND_Z + 0.1)
    # The configured orientation (hand z down).
    assert all(abs(abs(c.orientation[0]) - 1.0) < 1e-9 for c in world.commands)


@pytest.mark.parametrize("acceleration", [0.25, 1.0])
def test_a_held_object_is_carried_without_speed_steps(tmp_path, acceleration):
    """Lift, transport and place start and end at rest (a croissant slid out 0.3 s into a
    transport that stepped to 0.1 m/s)."""
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, acceleration=acceleration)
    assert task.run(Goal("Lettuce")).success
    carried = [
        pose.position
        for pose, phase in zip(world.commands, world.command_phases, strict=True)
        if phase in ("lift", "transport", "place")
    ]
    velocities = np.diff(np.array(carried), axis=0) * task.config.rate_hz
    changes = np.linalg.norm(np.diff(velocities, axis=0), axis=1) * task.config.rate_hz
    assert changes.max() <= acceleration * 1.01
    assert np.linalg.norm(velocities, axis=1).max() == pytest.approx(0.08, rel=0.01)


def test_slow_lift_during_grasp(tmp_path):
    world = FakeWorld()
    world.converge_after = 45  # 1.5 s at 30 FPS
    task, _ = make_task(world, tmp_path)
    assert task.run(Goal("bottle", mode_override=MODE_RIGID)).success
    # During the grasp phase the hand rose at the slow lift speed (0.01 m/s): ~1.5 cm.
    grasp_start = [t for p, t in task._result.phases if p == "grasp"][0]
    lift_start = [t for p, t in task._result.phases if p == "lift"][0]
    assert lift_start - grasp_start == pytest.approx(1.5, abs=0.15)
    assert world.controller_calls[1][1] == MODE_RIGID


def test_converged_with_open_fingers_is_no_grasp(tmp_path):
    world = FakeWorld()
    world.converge_after = 1  # s_f steady from the start (the arm hesitating), fingers stay open
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("bottle", mode_override=MODE_RIGID))
    assert result.reason.startswith("grasp_timeout"), result.reason
    assert "lift" not in dict(task._result.phases)


def test_mode_from_stiffness_rigid(tmp_path):
    world = FakeWorld()
    world.stiffness = StiffnessEstimate(True, "", 2.5, "rigid")
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("glass bottle"))
    assert result.success and result.mode == "rigid"
    assert result.youngs_modulus_gpa == 2.5


def test_stiffness_failure_without_override(tmp_path):
    world = FakeWorld()
    world.stiffness = StiffnessEstimate(False, "stiffnet_node not running")
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert not result.success
    assert result.reason.startswith("stiffness_error") and "not running" in result.reason
    # With an override the grasp goes on without the stiffness service.
    assert task.run(Goal("lettuce", mode_override=MODE_DEFORMABLE)).success


def test_object_not_detected_opens_and_retreats(tmp_path):
    world = FakeWorld()
    world.detect_ok = False
    task, _ = make_task(world, tmp_path, center_on_object=True)
    result = task.run(Goal("unicorn"))
    assert not result.success and result.reason.startswith("object_not_detected")
    assert world.controller_calls[-1] == ("reset",)
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)
    # Not seen from the approach height: never descended, retreated from there.
    assert min(c.position[2] for c in world.commands) == pytest.approx(HAND_Z + 0.1)
    assert world.hand.position[2] == pytest.approx(HAND_Z + 0.2)


def ring(centre, radius, z, count=4):
    angles = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    return np.column_stack(
        [
            centre[0] + radius * np.cos(angles),
            centre[1] + radius * np.sin(angles),
            np.full(count, z),
        ]
    )


def test_hand_is_centred_on_the_object_seen(tmp_path):
    world = FakeWorld()
    # The top of a tall object 20 mm along x and -10 mm along y from the pick pose, 0.15 m above
    # the table: its points seen from two hand poses are triangulated. (Cast onto the grasp plane
    # from one view they would land 2.2 x farther from the camera axis.)
    # Two more points on the rim at 30 and 60 deg would pull their median off the axis; a point
    # tracked below the table (on the background) is dropped.
    rim = [[0.52 + 0.013, -0.01 + 0.0075, 0.15], [0.52 + 0.0075, -0.01 + 0.013, 0.15]]
    world.object_points = np.vstack([ring([0.52, -0.01], 0.015, 0.15), rim, [[0.6, 0.1, -0.05]]])
    task, _ = make_task(world, tmp_path, center_on_object=True, center_axes="both")
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    assert "locate" in [phase for phase, _ in result.phases]
    grasp = min(world.commands, key=lambda c: c.position[2])
    assert grasp.position[0] == pytest.approx(0.52, abs=1e-6)
    assert grasp.position[1] == pytest.approx(-0.01, abs=1e-6)
    assert grasp.position[2] == pytest.approx(HAND_Z)
    assert np.allclose(result.located_point, [0.52, -0.01, 0.15]) and result.located_points == 6
    # The second view: the hand moved locate_baseline (0.04 m) along the finger axis (world -y
    # for this config's hand) at the approach height.
    assert min(c.position[1] for c in world.commands) == pytest.approx(-0.04)
    assert max(c.position[0] for c in world.commands) == pytest.approx(0.52)


@pytest.mark.parametrize("camera_x", [0.03, -0.03])
def test_the_located_point_is_moved_away_from_the_camera_side_along_the_pads(tmp_path, camera_x):
    # The test config's hand has its fingers along world y and its x axis along world x, so a
    # camera offset along the hand's x sits beside the fingers on the pads' axis (world x). The
    # object is seen exactly; the configured bias moves it 9 mm away from that side.
    world = FakeWorld()
    world.object_points = ring([0.52, -0.01], 0.015, 0.15)
    world.camera_in_hand[0, 3] = camera_x
    task, _ = make_task(
        world,
        tmp_path,
        center_on_object=True,
        center_axes="both",
        locate_camera_side_bias=0.002,  # the default; the goal's object has its own
        locate_camera_side_biases={"lettuce": 0.009},
    )
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    expected_x = 0.52 - 0.009 * np.sign(camera_x)
    assert np.allclose(result.located_point, [expected_x, -0.01, 0.15])
    grasp = min(world.commands, key=lambda c: c.position[2])
    assert grasp.position[:2].tolist() == pytest.approx([expected_x, -0.01], abs=1e-6)


@pytest.mark.parametrize(("yaw", "expected_xy"), [(0.0, [0.5, -0.01]), (np.pi / 2, [0.52, 0.0])])
def test_hand_is_centred_only_along_the_finger_axis_by_default(tmp_path, yaw, expected_xy):
    # The test config's hand (180 deg about x) has its fingers along world y; turned a quarter
    # turn by the pick pose, along world x. The offset along the pads is left alone.
    world = FakeWorld()
    world.object_points = ring([0.52, -0.01], 0.015, 0.15)
    task, _ = make_task(world, tmp_path, center_on_object=True)
    pick = Pose(PICK["position"], [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    result = task.run(Goal("lettuce", pick_pose=pick))
    assert result.success, result.reason
    grasp = min(world.commands, key=lambda c: c.position[2])
    assert grasp.position[:2].tolist() == pytest.approx(expected_xy, abs=1e-6)
    assert np.allclose(result.located_point, [0.52, -0.01, 0.15])


def test_object_far_from_pick_pose_is_refused(tmp_path):
    world = FakeWorld()
    world.object_points = ring([0.551, 0.0], 0.01, 0.04)
    task, _ = make_task(world, tmp_path, center_on_object=True)
    result = task.run(Goal("lettuce"))
    assert not result.success
    assert result.reason.startswith("object_not_detected: object seen 51 mm"), result.reason
    assert not world.tracking
    assert min(c.position[2] for c in world.commands) == pytest.approx(HAND_Z + 0.1)


def test_points_without_parallax_are_not_triangulated(tmp_path):
    world = FakeWorld()  # the default points stay put in the image whatever the hand does
    task, _ = make_task(world, tmp_path, center_on_object=True)
    result = task.run(Goal("lettuce"))
    assert not result.success
    assert "only 0 tracked points triangulated" in result.reason, result.reason
    assert not world.tracking


def test_tracking_restarted_between_views_is_refused(tmp_path):
    class RestartingWorld(FakeWorld):
        def command_pose(self, pose):
            if self.tracking and np.linalg.norm(pose.position[:2] - self.hand.position[:2]) > 1e-9:
                self.epoch = 2  # perception re-detected while the hand moved
            super().command_pose(pose)

    world = RestartingWorld()
    world.object_points = ring([0.5, 0.0], 0.015, 0.05)
    task, _ = make_task(world, tmp_path, center_on_object=True)
    result = task.run(Goal("lettuce"))
    assert not result.success and "tracking restarted" in result.reason, result.reason


def test_unknown_camera_refuses_to_guess(tmp_path):
    world = FakeWorld()
    world.camera_known = False
    world.object_points = ring([0.5, 0.0], 0.015, 0.05)
    task, _ = make_task(world, tmp_path, center_on_object=True)
    result = task.run(Goal("lettuce"))
    assert not result.success and "no camera model" in result.reason
    assert not world.tracking


def test_centring_off_grasps_at_the_pick_pose(tmp_path):
    world = FakeWorld()
    world.object_points = ring([0.52, -0.01], 0.015, 0.05)
    world.camera_known = False
    task, _ = make_task(world, tmp_path)  # TaskConfig's default: off (task.yaml turns it on)
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    grasp = min(world.commands, key=lambda c: c.position[2])
    assert grasp.position[0] == pytest.approx(PICK["position"][0])
    assert grasp.position[1] == pytest.approx(PICK["position"][1])


def test_empty_prompt_is_rejected(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("   "))
    assert not result.success and result.reason.startswith("invalid_goal")
    assert world.commands == []


def test_controller_fault_releases(tmp_path):
    world = FakeWorld()
    world.converge_after = None
    world.fault_after = 10
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("controller_fault") and "diverged" in result.reason
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


def test_a_short_gap_in_the_hands_state_is_waited_out_a_long_one_is_a_fault(tmp_path):
    world = FakeWorld()
    world.gripper_stale_frames = range(5, 15)  # 1/3 s: the controller held its width
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    world = FakeWorld()
    world.converge_after = None
    world.gripper_stale_frames = range(5, 10_000)
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("controller_fault") and "no finger width" in result.reason
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


def test_tracks_lost(tmp_path):
    world = FakeWorld()
    world.converge_after = None
    world.lose_points_after = 5
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("tracks_lost") and result.regrasps == 1
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


@pytest.mark.parametrize("mode", [MODE_DEFORMABLE, MODE_RIGID])
def test_tracks_lost_in_the_slow_lift_are_grasped_again(tmp_path, mode):
    world = FakeWorld()
    world.lose_points_after, world.lose_points_grasps = 5, 1  # the second grasp keeps them
    world.blocked_width = 0.05 if mode == MODE_RIGID else None
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce", mode_override=mode))
    assert result.success and result.regrasps == 1, result.reason
    assert "grasped again after: tracks_lost" in result.reason_detail
    phases = [p for p, _ in result.phases]
    assert phases[phases.index("regrasp") - 1 : phases.index("regrasp") + 3] == [
        "grasp",
        "regrasp",
        "detect",
        "grasp",
    ]
    # Opened, back down, and a new grasp from open with the firmer D_min.
    starts = [call[3] for call in world.controller_calls if call[0] == "start"]
    assert starts == pytest.approx([10.0, 15.0])


def test_tracks_lost_in_the_slow_lift_end_the_goal_without_after_tracks_lost(tmp_path):
    world = FakeWorld()
    world.lose_points_after, world.lose_points_grasps = 5, 1
    task, _ = make_task(world, tmp_path, regrasp={"after_tracks_lost": False})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("tracks_lost") and result.regrasps == 0
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


def test_tracks_lost_after_the_slow_lift_are_no_reason_to_grasp_again(tmp_path):
    world = FakeWorld()
    world.points_lost_in_phase = "transport"
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("tracks_lost") and result.regrasps == 0
    assert world.controller_calls[-1] == ("stop",) and len(world.gripper_calls) == 1


@pytest.mark.parametrize("after_slow_lift_top", [True, False])
def test_a_slow_lift_that_reaches_its_top_unconverged_is_grasped_again(
    tmp_path, after_slow_lift_top
):
    # Converges only after the slow lift's full 5 cm at 1 cm/s: with the arm still at the top.
    world = FakeWorld()
    world.converge_after = 400
    regrasp = {"attempts": 2, "after_slow_lift_top": after_slow_lift_top}
    timeouts = {"total": 120.0, "converge": 20.0}
    task, _ = make_task(world, tmp_path, regrasp=regrasp, timeouts=timeouts)
    result = task.run(Goal("lettuce"))
    if not after_slow_lift_top:  # converged at the top, as before
        assert result.success and result.regrasps == 0, result.reason
        return
    # Twice grasped again; the last attempt waits for convergence at the top.
    assert result.success and result.regrasps == 2, result.reason
    assert "grasped again after: slip_detected: not converged in 50 mm of slow lift" in (
        result.reason_detail
    )
    assert result.reason_detail.count("grasped again after") == 2  # the first one's kept
    rigid = FakeWorld()
    rigid.converge_after, rigid.blocked_width = 400, 0.05
    task, _ = make_task(rigid, tmp_path, regrasp=regrasp, timeouts=timeouts)
    assert task.run(Goal("bottle", mode_override=MODE_RIGID)).regrasps == 0  # deformable only


def test_single_bad_frames_are_tolerated(tmp_path):
    world = FakeWorld()
    world.bad_frames = {5, 9, 14}
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason


def test_never_converges_times_out(tmp_path):
    world = FakeWorld()
    world.converge_after = None
    task, _ = make_task(world, tmp_path, timeouts={"converge": 2.0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("grasp_timeout")
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


def test_no_controller_states(tmp_path):
    world = FakeWorld()
    world.publish_states = False
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("controller_timeout")


def test_slip_after_lift_holds_the_object(tmp_path):
    world = FakeWorld()
    world.slip_after_z = 0.17  # after convergence, during the lift
    task, _ = make_task(world, tmp_path, regrasp={"attempts": 0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected") and result.regrasps == 0
    assert world.controller_calls[-1] == ("stop",)  # width held, not opened in the air
    assert world.gripper_calls[-1][0] == pytest.approx(0.08) and len(world.gripper_calls) == 1


PLACING_FAULTS = {  # FakeWorld fault -> (reason when carried, reason_detail when placing)
    "slip": ("slip_detected", "slipped while placing (scaling factor of the held object fell to"),
    # a paper towel roll held still lost 2 of its 4 points in the place descent
    "points_lost": ("tracks_lost", "tracks lost while placing (held object's points not tracked"),
}


@pytest.mark.parametrize("fault", sorted(PLACING_FAULTS))
@pytest.mark.parametrize("phase", ["transport", "place"])
def test_a_slip_or_lost_tracks_while_placing_finishes_the_place(tmp_path, fault, phase):
    world = FakeWorld()
    setattr(world, f"{fault}_in_phase", phase)
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    carried_reason, placing_note = PLACING_FAULTS[fault]
    if phase == "transport":  # carried: stopped and held, as before
        assert result.reason.startswith(carried_reason), result.reason
        assert world.controller_calls[-1] == ("stop",) and len(world.gripper_calls) == 1
        return
    # In the place descent the object is put down and let go, and the result says why.
    assert result.success, result.reason
    assert placing_note in result.reason_detail
    phases = [p for p, _ in result.phases]
    assert phases[-4:] == ["place", "release", "retreat", "done"]
    assert world.gripper_calls[-1][0] == pytest.approx(0.08) and len(world.gripper_calls) == 2


def test_slip_in_the_lift_is_grasped_again_firmer(tmp_path):
    world = FakeWorld()
    world.slip_after_z = 0.17
    world.holds_from_d_min = 14.0  # D_min 10 slips, 15 holds
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    assert result.regrasps == 1 and result.d_min == pytest.approx(15.0)
    starts = [call[3] for call in world.controller_calls if call[0] == "start"]
    assert starts == pytest.approx([10.0, 15.0])
    phases = [p for p, _ in result.phases]
    assert phases[phases.index("lift") :].count("grasp") == 1
    assert phases.count("regrasp") == 1 and phases.count("detect") == 2
    # Opened where the slip was seen (above the grasp pose), back down, grasped again from open.
    regrasp = phases.index("regrasp")
    assert phases[regrasp - 1 : regrasp + 3] == ["lift", "regrasp", "detect", "grasp"]
    assert [round(c[0], 3) for c in world.gripper_calls] == [0.08, 0.08, 0.08]
    assert world.gripper_move_heights[1] > 0.17
    assert "grasped again after: slip_detected" in result.reason_detail
    second = [c for c in world.controller_calls if c[0] == "start"][1]
    assert second[3] == pytest.approx(15.0)
    assert min(c.position[2] for c in world.commands) == pytest.approx(HAND_Z)
    # No regrasp squeeze bound configured: the controller's max_squeeze is left alone.
    assert not [c for c in world.controller_calls if c[0] == "set_max_squeeze"]


@pytest.mark.parametrize("lift_hold", [1.0, 0.0])
def test_a_slip_at_the_top_of_the_lift_is_seen_in_its_hold_and_grasped_again(tmp_path, lift_hold):
    # The s_f drop starts as the hand reaches lift_height (default 0.10 m above the grasp).
    world = FakeWorld()
    world.slip_after_z = HAND_Z + 0.0999
    world.holds_from_d_min = 14.0
    task, _ = make_task(world, tmp_path, lift_hold=lift_hold)
    result = task.run(Goal("lettuce"))
    phases = [p for p, _ in result.phases]
    if lift_hold == 0:  # seen only in the transport: stopped and held there
        assert result.reason.startswith("slip_detected") and result.regrasps == 0
        assert phases[-2:] == ["transport", "failed"], phases
        return
    assert result.success and result.regrasps == 1, result.reason
    regrasp = phases.index("regrasp")
    assert phases[regrasp - 1 : regrasp + 3] == ["lift", "regrasp", "detect", "grasp"]
    # Opened at the top of the lift, held still there until the slip was seen.
    assert world.gripper_move_heights[1] == pytest.approx(HAND_Z + 0.1, abs=1e-3)


@pytest.mark.parametrize("phase", ["lift", "transport"])
@pytest.mark.parametrize(
    "motion, detail", [("swing", "swung in the grip"), ("slide", "across the image")]
)
def test_a_swing_or_slide_in_the_lift_is_grasped_again_and_in_the_transport_carried(
    tmp_path, motion, detail, phase
):
    # Until the grasp's D_min is raised, the held points close up to 0.6 along one image axis
    # (swing: a pivot about the pads) or run 30 px, 1.06 x their spread, down the image (slide).
    # The transport's accelerations swing and turn held objects (shift 0.50-0.53, stop 30-31).
    world = FakeWorld()
    setattr(world, f"{motion}_in_phase", phase)
    world.holds_from_d_min = 14.0
    task, _ = make_task(world, tmp_path, slip={"max_swing": 0.3})
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    phases = [p for p, _ in result.phases]
    if phase == "transport":
        assert result.regrasps == 0 and "regrasp" not in phases
        return
    assert result.regrasps == 1 and detail in result.reason_detail
    regrasp = phases.index("regrasp")
    assert phases[regrasp - 1 : regrasp + 3] == ["lift", "regrasp", "detect", "grasp"]


def test_a_swing_in_the_lift_is_carried_with_the_swing_rule_off(tmp_path):
    world = FakeWorld()
    world.swing_in_phase = "lift"
    world.holds_from_d_min = 14.0
    task, _ = make_task(world, tmp_path, slip={"max_swing": 0.0})
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 0, result.reason


def test_lift_hold_must_be_a_short_nonnegative_time():
    for bad in (-0.1, float("nan"), 11.0):
        with pytest.raises(ConfigError, match="lift_hold"):
            config_from_dict({"lift_hold": bad})


def regrasp_with_controller_bound(tmp_path, configured, mode=None, **regrasp):
    """A lettuce that slips at the first grasp, the controller's max_squeeze at `configured`."""
    world = FakeWorld()
    world.slip_after_z = 0.17
    world.holds_from_d_min = 14.0
    world.params["max_squeeze"] = configured
    regrasp = {"attempts": 1, "max_squeeze": 0.35, **regrasp}
    task, _ = make_task(world, tmp_path, regrasp=regrasp)
    goal = Goal("lettuce") if mode is None else Goal("lettuce", mode_override=mode)
    return world, task.run(goal)


def test_regrasp_squeeze_bound_is_set_for_the_second_grasp_and_restored(tmp_path):
    world, result = regrasp_with_controller_bound(tmp_path, 0.25)  # the shipped bound
    assert result.success and result.regrasps == 1, result.reason
    calls = [c[0] for c in world.controller_calls]
    starts = [i for i, name in enumerate(calls) if name == "start"]
    bounds = [i for i, name in enumerate(calls) if name == "set_max_squeeze"]
    assert len(bounds) == 2 and starts[0] < bounds[0] < starts[1] < bounds[1]
    assert world.controller_calls[bounds[0]] == ("set_max_squeeze", 0.35)
    assert calls[bounds[0] - 1] == "reset"  # set while the law is stopped
    assert world.controller_calls[bounds[1]] == ("set_max_squeeze", None)  # restored at the end
    # A task that never grasps again leaves the controller's max_squeeze alone.
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, regrasp={"attempts": 1, "max_squeeze": 0.35})
    assert task.run(Goal("lettuce")).success
    assert not [c for c in world.controller_calls if c[0] == "set_max_squeeze"]


def test_regrasp_closes_at_most_max_extra_squeeze_beyond_the_first_grasp(tmp_path):
    world, result = regrasp_with_controller_bound(tmp_path, 0.25, max_extra_squeeze=0.15)
    assert result.success and result.regrasps == 1, result.reason
    calls = [c[0] for c in world.controller_calls]
    floors = [c for c in world.controller_calls if c[0] == "set_w_min"]
    held = 0.08 - 0.001 * 19  # the fake closes 1 mm per frame until it converges (frame 20)
    assert floors[0][1] == pytest.approx(0.85 * held)
    assert floors[1] == ("set_w_min", None)  # restored at the end
    starts = [i for i, name in enumerate(calls) if name == "start"]
    assert starts[0] < calls.index("set_w_min") < starts[1]
    # No floor in rigid mode (w_min is part of its law), nor one below the configured w_min.
    world, result = regrasp_with_controller_bound(
        tmp_path, 0.25, mode=MODE_RIGID, max_extra_squeeze=0.15
    )
    assert result.regrasps == 1 and not [c for c in world.controller_calls if c[0] == "set_w_min"]
    world, result = regrasp_with_controller_bound(tmp_path, 0.25, max_extra_squeeze=0.9)
    assert result.regrasps == 1 and not [c for c in world.controller_calls if c[0] == "set_w_min"]
    # A grasp that slipped before it converged (left behind in the slow lift, the fingers then
    # opened to 80 mm) gives the floor from the narrowest width it squeezed to, once.
    world = FakeWorld()
    world.converge_after = None
    world.squeeze_limited = True
    world.slip_after_z = HAND_Z + 0.006  # just past min_converge_lift: never held
    task, _ = make_task(world, tmp_path, regrasp={"attempts": 2, "max_extra_squeeze": 0.15})
    result = task.run(Goal("lettuce"))
    assert result.regrasps == 2 and "stayed behind" in result.reason, result.reason
    floors = [c for c in world.controller_calls if c[0] == "set_w_min"]
    assert len(floors) == 2 and floors[1] == ("set_w_min", None)
    assert floors[0][1] == pytest.approx(0.85 * world.narrowest_per_grasp[0])
    assert world.narrowest_per_grasp[0] < 0.07  # it closed on the object before it slipped
    with pytest.raises(ConfigError, match="max_extra_squeeze"):
        config_from_dict({"regrasp": {"max_extra_squeeze": 1.0}})
    assert not [c for c in world.controller_calls if c[0] == "set_max_contact_width"]


def test_regrasp_holds_at_least_min_extra_squeeze_tighter_than_the_first_grasp(tmp_path):
    world, result = regrasp_with_controller_bound(
        tmp_path, 0.25, max_extra_squeeze=0.15, min_extra_squeeze=0.08
    )
    assert result.success and result.regrasps == 1, result.reason
    calls = [c[0] for c in world.controller_calls]
    caps = [c for c in world.controller_calls if c[0] == "set_max_contact_width"]
    held = world.narrowest_per_grasp[0]
    assert caps == [
        ("set_max_contact_width", pytest.approx(0.92 * held)),
        ("set_max_contact_width", None),
    ]  # set for the second grasp, then restored
    starts = [i for i, name in enumerate(calls) if name == "start"]
    assert starts[0] < calls.index("set_max_contact_width") < starts[1]
    assert world.params["max_contact_width"] == 0.0
    # Not in rigid mode, and never looser than a cap the controller was configured with.
    world, result = regrasp_with_controller_bound(
        tmp_path, 0.25, mode=MODE_RIGID, min_extra_squeeze=0.08
    )
    assert result.regrasps == 1
    assert not [c for c in world.controller_calls if c[0] == "set_max_contact_width"]
    world = FakeWorld()
    world.slip_after_z = 0.17
    world.holds_from_d_min = 14.0
    world.params["max_contact_width"] = 0.03
    task, _ = make_task(world, tmp_path, regrasp={"attempts": 1, "min_extra_squeeze": 0.08})
    assert task.run(Goal("lettuce")).regrasps == 1
    assert not [c for c in world.controller_calls if c[0] == "set_max_contact_width"]


@pytest.mark.parametrize(
    ("closed", "moved"), [([0.05, 0.044, 0.04], True), ([0.05, 0.055, 0.04], False)]
)
def test_a_third_grasp_moves_the_width_window_on_only_tighter(tmp_path, closed, moved):
    """A croissant held by its second grasp at the first window's cap stayed behind again: the
    third grasp's window comes from the second grasp's narrowest width, never a looser one."""
    world = FakeWorld()
    world.converge_after = None
    world.squeeze_limited = True
    world.slip_after_z = HAND_Z + 0.006  # just past min_converge_lift: never held
    world.closed_width_per_grasp = closed
    regrasp = {"attempts": 2, "max_extra_squeeze": 0.15, "min_extra_squeeze": 0.08}
    task, _ = make_task(world, tmp_path, regrasp=regrasp)
    result = task.run(Goal("lettuce"))
    assert result.regrasps == 2 and "stayed behind" in result.reason, result.reason
    first, second = world.narrowest_per_grasp[:2]
    assert (first, second) == pytest.approx(closed[:2])
    for name, share in (("w_min", 0.85), ("max_contact_width", 0.92)):
        sets = [c[1] for c in world.controller_calls if c[0] == f"set_{name}"]
        expected = [share * first] + ([share * second] if moved else [])
        assert sets == [*map(pytest.approx, expected), None]  # restored at the end
    starts = [i for i, c in enumerate(world.controller_calls) if c[0] == "start"]
    floors = [i for i, c in enumerate(world.controller_calls) if c[0] == "set_w_min"]
    assert starts[0] < floors[0] < starts[1] and (not moved or starts[1] < floors[1] < starts[2])


@pytest.mark.parametrize(
    "regrasp",
    [
        {"min_extra_squeeze": -0.1},
        {"min_extra_squeeze": 0.95},
        {"min_extra_squeeze": 0.15, "max_extra_squeeze": 0.15},
    ],
)
def test_regrasp_width_window_must_be_consistent(regrasp):
    with pytest.raises(ConfigError, match="min_extra_squeeze"):
        config_from_dict({"regrasp": regrasp})


@pytest.mark.parametrize("configured", [0.0, 0.35, 0.5])
def test_regrasp_never_tightens_the_controllers_squeeze_bound(tmp_path, configured):
    # Off (0) or at least as loose as regrasp.max_squeeze: the second grasp keeps it.
    world, result = regrasp_with_controller_bound(tmp_path, configured)
    assert result.success and result.regrasps == 1, result.reason
    assert not [c for c in world.controller_calls if c[0] == "set_max_squeeze"]


def test_regrasp_fails_cleanly_when_the_squeeze_bound_cannot_be_read(tmp_path):
    world, result = regrasp_with_controller_bound(tmp_path, None)
    assert not result.success and result.reason.startswith("controller_error"), result.reason
    assert "max_squeeze" in result.reason
    assert world.controller_phase == PHASE_IDLE
    assert len([c for c in world.controller_calls if c[0] == "start"]) == 1


@pytest.mark.parametrize(
    ("dwell", "blocked", "grasped_after", "expected_pause"),
    [(4.0, 0.05, 30, 1.0), (1.5, 0.05, None, 1.5), (0.0, 0.05, 30, 0.0), (4.0, None, 30, 0.0)],
)
def test_rigid_lift_pauses_from_gripper_contact_until_grasped(
    tmp_path, dwell, blocked, grasped_after, expected_pause
):
    world = FakeWorld()
    world.converge_after = 60  # the rigid law closes 1 mm per frame from 80 mm
    world.blocked_width = blocked  # the fingers stop on the object there: gripper contact
    world.grasped_after = grasped_after  # frames until the grasp goal succeeded; None: never
    task, _ = make_task(world, tmp_path, rigid_contact_dwell=dwell)
    arm = []
    command = world.command_pose

    def logged(pose):
        arm.append((world.time, pose.position[2]))
        command(pose)

    world.command_pose = logged
    result = task.run(Goal("bottle", mode_override=MODE_RIGID))
    assert result.success, result.reason
    phases = dict(result.phases)
    grasp = [(t, z) for t, z in arm if phases["grasp"] <= t <= phases["lift"]]
    pairs = list(zip(grasp, grasp[1:], strict=False))
    before, after = max(pairs, key=lambda p: p[1][0] - p[0][0])
    if expected_pause:
        assert after[0] - before[0] == pytest.approx(expected_pause, abs=0.1)
        assert grasp[-1][1] > after[1] >= before[1]  # lifting again after it
    else:
        assert after[0] - before[0] < 0.1


def test_a_failed_parameter_restore_is_retried_before_the_next_goal_moves(tmp_path):
    world = FakeWorld()
    world.slip_after_z = 0.17
    world.holds_from_d_min = 14.0
    task, _ = make_task(world, tmp_path, regrasp={"attempts": 1, "max_squeeze": 0.35})
    world.param_restores_fail = True
    assert task.run(Goal("lettuce")).success
    assert world.params["max_squeeze"] == 0.35  # left loosened by the lost restore
    # Still failing: the next goal ends before the arm or the gripper moves.
    commands, gripper_calls = len(world.commands), len(world.gripper_calls)
    result = task.run(Goal("lettuce"))
    assert not result.success and result.reason.startswith("controller_error"), result.reason
    assert "max_squeeze" in result.reason
    assert (len(world.commands), len(world.gripper_calls)) == (commands, gripper_calls)
    # Once the controller answers again, the goal restores it first and runs.
    world.param_restores_fail = False
    world.slip_after_z = None
    calls = len(world.controller_calls)
    assert task.run(Goal("lettuce")).success
    assert world.params["max_squeeze"] == 0.25
    assert world.controller_calls[calls + 1] == ("set_max_squeeze", None)  # after the reset


def left_behind_world(dissimilarity):
    # Not converged yet when the hand has risen 6 mm: the object recedes (s_f 0.8).
    world = FakeWorld()
    world.converge_after = 400
    world.slip_after_z = HAND_Z + 0.006
    world.dissimilarity = dissimilarity
    return world


def test_object_left_behind_in_the_slow_lift_is_grasped_again(tmp_path):
    # D (view change) far above D_ref 75 while s_f falls: the law opens, a slip.
    timeouts = {"total": 120.0, "converge": 20.0}
    world = left_behind_world(200.0)
    world.holds_from_d_min = 14.0
    task, _ = make_task(world, tmp_path, timeouts=timeouts)
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 1, result.reason
    phases = [p for p, _ in result.phases]
    assert phases[phases.index("regrasp") - 1] == "grasp"
    world = left_behind_world(200.0)
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp={"attempts": 0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected: the object stayed behind in the slow lift")
    assert world.controller_calls[-1] == ("stop",)
    # D near D_ref: the law is still tightening on the receding object, no verdict (it then
    # converges at the slow lift's top, which without after_slow_lift_top is no slip either).
    world = left_behind_world(80.0)
    regrasp = {"after_slow_lift_top": False}
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp=regrasp)
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 0, result.reason
    # The same, but the law is held at its squeeze floor: it can tighten no more, a slip.
    world = left_behind_world(80.0)
    world.squeeze_limited = True
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp={"attempts": 0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected: the object stayed behind in the slow lift")
    assert "at the squeeze limit" in result.reason
    # Rigid mode: a falling s_f is how the law closes the fingers, not a slip.
    world = left_behind_world(200.0)
    task, _ = make_task(world, tmp_path, timeouts=timeouts)
    result = task.run(Goal("bottle", mode_override=MODE_RIGID))
    assert result.success and result.regrasps == 0, result.reason


def test_at_the_squeeze_floor_only_a_deeper_fall_is_left_behind(tmp_path):
    """Balls rising with the hand but slid a few mm into the pads read s_f 0.84-0.88 of the lift's
    start at the squeeze floor (stop 34-35 bags: 13 of 14 such regrasp calls): 0.85 is no verdict
    there, but is one where D is far above D_ref; 0.80 is one at the floor too."""
    timeouts = {"total": 120.0, "converge": 20.0}
    regrasp = {"attempts": 0, "after_slow_lift_top": False}
    world = left_behind_world(80.0)
    world.squeeze_limited, world.behind_scaling = True, 0.85
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp=regrasp)
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 0, result.reason
    world = left_behind_world(200.0)
    world.behind_scaling = 0.85
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp=regrasp)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected: the object stayed behind in the slow lift")
    assert "at the squeeze limit" not in result.reason
    with pytest.raises(ConfigError, match="behind_limited_drop"):
        config_from_dict({"slip": {"drop": 0.2}})  # the floor's fall shallower than the rule's


def test_the_squeeze_before_the_slow_lift_is_no_receding(tmp_path):
    """A squeezed mozzarella's points close up across the fingers before the lift (s_f 0.86
    here, below the slip rule's 0.88) and the law sits at its squeeze floor: held, not left
    behind, since s_f does not fall in the lift (benchmark seed 17, stop 30: such false slips
    grasped a held ball twice more, each time tighter, and crushed it)."""
    timeouts = {"total": 120.0, "converge": 20.0}
    world = left_behind_world(200.0)
    world.slip_after_z = None
    world.squeeze_scaling, world.squeeze_limited = 0.86, True
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp={"attempts": 0})
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 0, result.reason
    # Left behind after such a squeeze: s_f 0.86 x 0.8, 0.8 of its value when the lift began.
    world = left_behind_world(80.0)
    world.squeeze_scaling, world.squeeze_limited = 0.86, True
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp={"attempts": 0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected: the object stayed behind in the slow lift")
    assert "0.800 of its value when the lift began" in result.reason, result.reason
    # s_f above 1 when the lift began (the filter's lag, noise) counts from 1: receding to
    # 0.90, within the rule's 12 %, is no slip (from 1.05 it would be 0.857).
    world = left_behind_world(80.0)
    world.squeeze_scaling, world.squeeze_limited = 1.05, True
    world.behind_scaling = 0.9 / 1.05
    regrasp = {"attempts": 0, "after_slow_lift_top": False}
    task, _ = make_task(world, tmp_path, timeouts=timeouts, regrasp=regrasp)
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 0, result.reason


def reopening_world(dissimilarity, reopened_width):
    # The law closes to 20 mm, then opens to reopened_width once the slow lift has risen 4 mm.
    world = FakeWorld()
    world.converge_after = 150
    world.dissimilarity = dissimilarity
    world.reopen_above_z = (HAND_Z + 0.004, reopened_width)
    return world


def test_a_law_opened_by_the_slow_lift_closes_back_before_the_lift(tmp_path):
    """D far above D_ref at convergence (the slow lift dragged a croissant's surface with the
    pads; stop 30's that fell later were held 2.7-2.8 mm wider than their narrowest): the
    fingers go back to the slow lift's narrowest width before the fast lift."""
    reclose = {"d_ratio": 1.5, "min_gap": 0.001, "speed": 0.02}
    world = reopening_world(200.0, 0.0235)
    task, _ = make_task(world, tmp_path, reclose=reclose)
    result = task.run(Goal("croissant"))
    assert result.success and result.regrasps == 0, result.reason
    closes = [i for i, call in enumerate(world.gripper_calls) if call == (0.02, 0.02)]
    assert len(closes) == 1, world.gripper_calls
    # At the slow lift's height, before the fast lift, the law stopped (the fake asserts it).
    assert HAND_Z < world.gripper_move_heights[closes[0]] < HAND_Z + 0.05
    assert result.final_width == pytest.approx(0.02)
    assert "closed from 23.5 to 20.0 mm before the lift" in result.reason_detail
    # D near D_ref: the law settled at its reference, the opening was its own; held as it is.
    world = reopening_world(62.0, 0.0235)
    task, _ = make_task(world, tmp_path, reclose=reclose)
    result = task.run(Goal("croissant"))
    assert result.success and result.final_width == pytest.approx(0.0235), result.reason
    assert all(call[1] != 0.02 for call in world.gripper_calls), world.gripper_calls
    # Within min_gap of the narrowest, or reclose off (d_ratio 0): no move either.
    for width, params in ((0.0205, reclose), (0.0235, {"d_ratio": 0.0})):
        world = reopening_world(200.0, width)
        task, _ = make_task(world, tmp_path, reclose=params)
        result = task.run(Goal("croissant"))
        assert result.success and result.final_width == pytest.approx(width), result.reason
        assert all(call[1] != 0.02 for call in world.gripper_calls), world.gripper_calls
    # Rigid mode never recloses (its law is the width itself).
    world = reopening_world(200.0, 0.0235)
    task, _ = make_task(world, tmp_path, reclose=reclose)
    result = task.run(Goal("bottle", mode_override=MODE_RIGID))
    assert all(call[1:] != (0.02,) for call in world.gripper_calls), world.gripper_calls


def test_a_failed_reclose_keeps_the_grip_it_had(tmp_path):
    world = reopening_world(200.0, 0.0235)
    task, _ = make_task(world, tmp_path, reclose={"d_ratio": 1.5})
    fails = {"n": 0}
    move = world.gripper_move

    def move_failing_when_closing(width, speed, timeout):
        if width < 0.03:
            fails["n"] += 1
            world.gripper_calls.append((width, speed))
            return False, "move stalled"
        return move(width, speed, timeout)

    world.gripper_move = move_failing_when_closing
    result = task.run(Goal("croissant"))
    assert fails["n"] == 1 and result.success, result.reason
    assert "failed (move stalled), held as it was" in result.reason_detail
    assert result.final_width == pytest.approx(0.0235)


@pytest.mark.parametrize(
    "reclose", [{"d_ratio": 0.5}, {"d_ratio": float("nan")}, {"min_gap": -0.001}, {"speed": 0.0}]
)
def test_bad_reclose_parameters_are_refused(reclose):
    with pytest.raises(ConfigError, match="reclose"):
        config_from_dict({"reclose": reclose})


def test_regrasp_gives_up_after_its_attempts(tmp_path):
    world = FakeWorld()
    world.slip_after_z = 0.17  # slips however firm
    task, _ = make_task(world, tmp_path, regrasp={"attempts": 2, "d_min_factor": 2.0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected") and result.regrasps == 2
    starts = [call[3] for call in world.controller_calls if call[0] == "start"]
    assert starts == pytest.approx([10.0, 20.0, 40.0])
    # Opened before each new grasp; the last one held, not opened in the air.
    assert len(world.gripper_calls) == 3
    assert world.controller_calls[-1] == ("stop",)


def test_slip_with_the_law_running(tmp_path):
    world = FakeWorld()
    world.slip_after_z = 0.17
    task, _ = make_task(world, tmp_path, hold_after_converged=False, regrasp={"attempts": 0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("slip_detected") and "0.800" in result.reason
    assert world.controller_calls[-1] == ("stop",)


def test_law_stopped_after_convergence(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path)
    assert task.run(Goal("lettuce")).success
    # start, then stop (hold) at convergence, then reset before opening at the place.
    assert [c[0] for c in world.controller_calls[1:]] == ["start", "stop", "reset"]


def test_gripper_error_on_open(tmp_path):
    world = FakeWorld()
    world.gripper_fails = True
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("gripper_error") and "hardware error" in result.reason
    assert world.commands == []


def test_the_hand_is_homed_once_before_the_first_goal_when_configured(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, gripper={"home_before_first_goal": True})
    assert task.run(Goal("lettuce")).success
    assert world.gripper_calls[0] == ("homing",) and world.homing_calls == 1
    assert task.run(Goal("lettuce")).success
    assert world.homing_calls == 1  # not again while the server runs


def test_no_homing_unless_configured(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path)
    assert task.run(Goal("lettuce")).success
    assert world.homing_calls == 0


def test_failed_homing_ends_the_goal_before_any_motion_and_is_tried_again(tmp_path):
    world = FakeWorld()
    world.homing_fails = True
    task, _ = make_task(world, tmp_path, gripper={"home_before_first_goal": True})
    result = task.run(Goal("lettuce"))
    assert result.reason == "gripper_error: homing failed: fingers blocked", result.reason
    assert world.commands == [] and world.gripper_calls == [("homing",)]
    world.homing_fails = False
    assert task.run(Goal("lettuce")).success
    assert world.homing_calls == 2


def test_arm_not_following_times_out(tmp_path):
    world = FakeWorld()
    world.hand_follows = False
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("motion_timeout")


@pytest.mark.parametrize("phase", ["lift", "transport", "place"])
def test_failure_while_carrying_holds_the_object(tmp_path, phase):
    world = FakeWorld()
    world.stall_in_phase = phase  # the arm stops following: motion_timeout
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith(f"motion_timeout: {phase}"), result.reason
    assert len(world.gripper_calls) == 1  # only the opening before the approach
    assert world.commands[-1].position == pytest.approx(world.hand.position)


def test_failure_before_the_lift_releases_and_retreats(tmp_path):
    world = FakeWorld()
    world.stall_in_phase = "descend"
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("motion_timeout: descend"), result.reason
    assert len(world.gripper_calls) == 2 and world.gripper_calls[-1][0] == pytest.approx(0.08)


def test_preempt_stops(tmp_path):
    world = FakeWorld()
    world.preempt_at = 3.0
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("preempted")


def test_total_timeout(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, timeouts={"total": 4.0})
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("task_timeout")


def test_calibration_stores_and_is_used(tmp_path):
    world = FakeWorld()
    world.dissimilarity = 14.0
    task, store = make_task(world, tmp_path)
    result = task.run(Goal("Mozzarella", calibrate=True))
    assert result.success, result.reason
    assert result.d_min_source == "calibration"
    assert result.d_min == pytest.approx(14.0, abs=0.2)
    # The trial runs the deformable law with the configured D_min ramped up, then restored.
    start = next(c for c in world.controller_calls if c[0] == "start")
    assert start[1] == MODE_DEFORMABLE and start[3] == 0.0
    ramp = [c[1] for c in world.controller_calls if c[0] == "set_d_min"]
    assert ramp[0] == pytest.approx(0.5) and ramp[-1] is None
    assert len(ramp) > 3 and all(b > a for a, b in zip(ramp[:-2], ramp[1:-1], strict=True))
    # Survives a restart: a new store reads the file.
    reloaded = CalibrationStore(store.path)
    assert reloaded.get("mozzarella") == pytest.approx(result.d_min)
    # The object went back where it was picked.
    assert world.hand.position[1] == pytest.approx(0.0)
    # The next grasp of this object uses the calibrated D_min.
    task2, _ = make_task(world, tmp_path)
    result2 = task2.run(Goal("mozzarella"))
    assert result2.success and result2.d_min_source == "calibration"
    starts = [c for c in world.controller_calls if c[0] == "start"]
    assert starts[-1][3] == pytest.approx(result.d_min)


def test_calibration_fails_when_the_object_is_not_lifted(tmp_path):
    world = FakeWorld()
    world.scaling_wobble = 0.02  # s_f never steady: the object does not follow the hand
    task, store = make_task(world, tmp_path, calibration={"timeout": 1.0})
    result = task.run(Goal("lettuce", calibrate=True))
    assert result.reason.startswith("calibration_failed") and "not lifted" in result.reason
    assert store.get("lettuce") is None
    assert [c for c in world.controller_calls if c[0] == "set_d_min"][-1] == ("set_d_min", None)


def test_calibration_ramp_rejects_bad_parameters():
    with pytest.raises(ConfigError, match="d_min_rate"):
        config_from_dict({"calibration": {"d_min_rate": 0.0}})
    for bad in (-0.001, 0.05, float("nan")):  # grasp_lift_max is 0.05
        with pytest.raises(ConfigError, match="calibration.min_lift"):
            config_from_dict({"calibration": {"min_lift": bad}})
        with pytest.raises(ConfigError, match="min_converge_lift"):
            config_from_dict({"min_converge_lift": bad})


@pytest.mark.parametrize("min_lift", [0.005, 0.03])
def test_calibration_window_starts_after_its_own_min_lift(tmp_path, min_lift):
    """The trial's window counts after calibration.min_lift of lift, whatever
    min_converge_lift (grasping) is."""
    world = FakeWorld()
    world.dissimilarity = 14.0
    task, _ = make_task(
        world, tmp_path, min_converge_lift=0.045, calibration={"min_lift": min_lift}
    )
    ramp_heights = []  # hand z at each D_min ramp step (None = the restore after the trial)
    set_param = world.controller_set_param

    def recording_set_param(name, value):
        if name == "d_min" and value is not None:
            ramp_heights.append(world.hand.position[2])
        return set_param(name, value)

    world.controller_set_param = recording_set_param
    result = task.run(Goal("mozzarella", calibrate=True))
    assert result.success, result.reason
    # The ramp stops when the window is found: its last step (every ramp_period, 0.2 s) is
    # within a step of min_lift above the grasp pose.
    risen = max(ramp_heights) - HAND_Z
    assert min_lift - 0.003 <= risen < min_lift + 0.003, risen


def test_calibration_fails_when_d_does_not_settle(tmp_path):
    world = FakeWorld()
    task, store = make_task(world, tmp_path, calibration={"max_relative_spread": 1e-6})
    result = task.run(Goal("lettuce", calibrate=True))
    assert result.reason.startswith("calibration_failed")
    assert store.get("lettuce") is None


def test_empty_grasp_is_a_failure(tmp_path):
    world = FakeWorld()
    world.closed_width = 0.01  # fingers close fully: the object escaped
    world.converge_after = 80
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("empty_grasp")
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


def test_calibration_refuses_implausible_d(tmp_path):
    world = FakeWorld()
    world.dissimilarity = 3000.0
    task, store = make_task(world, tmp_path)
    result = task.run(Goal("lettuce", calibrate=True))
    assert result.reason.startswith("calibration_failed") and "max_d_min" in result.reason
    assert store.get("lettuce") is None


@pytest.mark.parametrize(
    "dissimilarity, squeeze_limited, reaches_reference",
    [(30.0, False, False), (62.0, False, True), (30.0, True, True)],
)
def test_dwell_lasts_until_d_nears_its_reference_or_the_squeeze_floor(
    tmp_path, dissimilarity, squeeze_limited, reaches_reference
):
    world = FakeWorld()
    world.converge_after = 70  # frames: the fake fingers close 1 mm per frame until then
    world.dissimilarity = dissimilarity  # reference 75: 30 is fingers only touching
    world.squeeze_limited = squeeze_limited  # the law at its max_squeeze floor: no closer
    task, _ = make_task(world, tmp_path, grasp_dwell_max=4.0)
    assert task.run(Goal("lettuce")).success
    phases = dict(task._result.phases)
    # The arm stays still for the dwell, then lifts 5 mm slowly (0.5 s): below the reference
    # for the whole dwell limit, else until the width has settled (closing takes < 2 s here).
    dwell = phases["lift"] - phases["grasp"] - 0.5
    if reaches_reference:
        assert dwell < 3.0
    else:
        assert dwell == pytest.approx(4.0, abs=0.2)


def test_stiffness_prior_used_for_uncalibrated(tmp_path):
    world = FakeWorld()
    prior = StiffnessPrior(1.0, 0.0, 5.0, 50.0, 1e-5, 1.0)
    task, _ = make_task(world, tmp_path, prior=prior)
    result = task.run(Goal("lettuce"))
    assert result.success
    assert result.d_min_source == "stiffness_prior" and result.d_min == pytest.approx(10.0)


def test_place_pose_from_goal(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce", place_pose=Pose([0.4, -0.2, 0.0], [0, 0, 0, 1])))
    assert result.success
    assert world.hand.position[:2].tolist() == pytest.approx([0.4, -0.2])


def test_pick_pose_from_goal_turns_the_hand(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path)
    turned = Pose([0.45, 0.05, 0.0], [0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    result = task.run(Goal("croissant", pick_pose=turned))
    assert result.success, result.reason
    at_pick = [c for c in world.commands if np.allclose(c.position[:2], [0.45, 0.05])]
    grasp = min(at_pick, key=lambda c: c.position[2])
    assert grasp.position[2] == pytest.approx(HAND_Z)
    # The configured hand (x along world x, z down) turned a quarter turn about the vertical.
    axes = quaternion_to_matrix(grasp.orientation)
    assert axes[:, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-6)
    assert axes[:, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-6)


@pytest.mark.parametrize(
    ("pick", "place", "expected"),
    [
        (None, Pose([1.5, 0.0, 0.0], [0, 0, 0, 1]), "place_pose outside the workspace (x 1.500 >"),
        (Pose([0.5, -0.6, -0.3], [0, 0, 0, 1]), None, "pick_pose outside the workspace (y -0.600"),
    ],
)
def test_goal_pose_outside_the_workspace_is_refused_before_any_motion(
    tmp_path, pick, place, expected
):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path)
    result = task.run(Goal("lettuce", place_pose=place, pick_pose=pick))
    assert result.reason.startswith(f"invalid_goal: {expected}"), result.reason
    assert world.commands == [] and world.gripper_calls == []


def test_hand_target_outside_the_workspace_holds_and_stops(tmp_path):
    # Approach at 0.04 + 0.08 m fits the box (top 0.13 m), the lift to 0.04 + 0.10 m does not.
    world = FakeWorld()
    box = {"lower": [0.25, -0.35, -0.02], "upper": [0.75, 0.35, 0.13]}
    task, _ = make_task(world, tmp_path, workspace=box, approach_height=0.08)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("outside_workspace: lift: hand target"), result.reason
    # From the start pose (above the box) down into it, and never out of it again.
    tcp_heights = [c.position[2] - 0.105 for c in world.commands]
    entered = next(i for i, z in enumerate(tcp_heights) if z <= 0.13)
    assert max(tcp_heights[entered:]) <= 0.13 + 1e-9
    # Held: the only gripper command was the opening before the approach.
    assert len(world.gripper_calls) == 1
    assert world.controller_calls[-1][0] == "stop"


def test_config_errors():
    with pytest.raises(ConfigError):
        config_from_dict({"speeds": {"lift": -1.0}})
    with pytest.raises(ConfigError):
        config_from_dict({"no_such_key": 1})
    with pytest.raises(ConfigError):
        config_from_dict({"gripper": {"open_width": 0.5}})
    with pytest.raises(ConfigError):
        config_from_dict({"pick_pose": {"position": [0.1, float("nan"), 0.2]}})
    with pytest.raises(ConfigError):
        config_from_dict({"min_points": 2})
    with pytest.raises(ConfigError, match="center_axes"):
        config_from_dict({"center_axes": "pads"})
    for bias in (-0.001, 0.05, float("nan"), "9 mm"):
        with pytest.raises(ConfigError, match="locate_camera_side_bias"):
            config_from_dict({"locate_camera_side_bias": bias})
        with pytest.raises(ConfigError, match="locate_camera_side_biases.lettuce"):
            config_from_dict({"locate_camera_side_biases": {"lettuce": bias}})
    with pytest.raises(ConfigError, match="regrasp.after_tracks_lost must be true or false"):
        config_from_dict({"regrasp": {"after_tracks_lost": "false"}})  # bool("false") is True
    with pytest.raises(ConfigError, match="behind_d_ratio"):
        config_from_dict({"slip": {"behind_d_ratio": 0.5}})
    for acceleration in (0.0, float("inf")):
        with pytest.raises(ConfigError, match="acceleration"):
            config_from_dict({"acceleration": acceleration})
    with pytest.raises(ConfigError, match="regrasp.attempts"):
        config_from_dict({"regrasp": {"attempts": -1}})
    with pytest.raises(ConfigError, match="regrasp.d_min_factor"):
        config_from_dict({"regrasp": {"d_min_factor": 0.5}})
    for bound in (-0.1, 0.95, float("nan")):
        with pytest.raises(ConfigError, match="regrasp.max_squeeze"):
            config_from_dict({"regrasp": {"max_squeeze": bound}})
    with pytest.raises(ConfigError, match="below upper"):
        config_from_dict({"workspace": {"lower": [0.2, 0.0, 0.0], "upper": [0.8, 0.0, 0.5]}})
    with pytest.raises(ConfigError, match="three finite"):
        config_from_dict({"workspace": {"upper": [0.8, 0.5]}})
    with pytest.raises(ConfigError, match="pick_pose outside the workspace"):
        config_from_dict({"pick_pose": {"position": [0.1, 0.0, 0.0]}})
    for orientation in ([0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0], ["a", 0, 0, 1]):
        with pytest.raises(ConfigError, match="hand_orientation"):
            config_from_dict({"hand_orientation": orientation})
    with pytest.raises(ConfigError, match="gripper width range"):
        config_from_dict({"gripper": {"max_width": 0.1}})  # past the Franka Hand's 80 mm
    for force in (0.0, 200.0, float("nan")):
        with pytest.raises(ConfigError, match="baseline force"):
            config_from_dict({"baseline": {"force": force}})


def test_corrupt_store_is_reported_and_replaced(tmp_path):
    path = tmp_path / "calib.json"
    path.write_text("{not json")
    store = CalibrationStore(str(path))
    assert "unreadable" in store.load_error and store.get("x") is None
    store.store("x", 3.0)
    assert json.loads(path.read_text())["objects"]["x"]["d_min"] == 3.0


def test_grasp_height_per_object(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, grasp_heights={"Glass  Bottle": 0.07})
    assert task.run(Goal("glass bottle", mode_override=MODE_RIGID)).success
    lowest = min(c.position[2] for c in world.commands)
    assert lowest == pytest.approx(0.07 + 0.105)


@pytest.mark.parametrize("method", ["fixed_width", "force"])
def test_baselines_skip_perception(tmp_path, method):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, grasp_method=method)
    result = task.run(Goal("lettuce"))
    assert result.success, result.reason
    assert result.mode == method
    assert [c for c in world.controller_calls if c[0] == "start"] == []
    assert not world.tracking
    close = world.gripper_calls[1]
    assert close[0] == pytest.approx(0.045 if method == "fixed_width" else 0.0)
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)


@pytest.mark.parametrize("method", ["visual", "fixed_width"])
def test_every_method_holds_still_at_the_lift_height_before_the_transport(tmp_path, method):
    lift_times = []
    for hold in (0.0, 1.5):
        world = FakeWorld()
        task, _ = make_task(world, tmp_path, grasp_method=method, lift_hold=hold)
        result = task.run(Goal("lettuce"))
        assert result.success, result.reason
        times = dict((phase, t) for phase, t in result.phases)
        lift_times.append(times["transport"] - times["lift"])
    assert lift_times[1] - lift_times[0] == pytest.approx(1.5, abs=0.05)


def test_baseline_cannot_calibrate(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, grasp_method="force")
    assert task.run(Goal("lettuce", calibrate=True)).reason.startswith("invalid_goal")


def test_slip_watch_skips_frames_with_another_point_count():
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    square = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])
    watch.update(TrackedFrame(1, 1, square, np.ones(4, dtype=bool)))
    watch.update(TrackedFrame(2, 1, square[:3] * 0.5, np.ones(3, dtype=bool)))  # malformed
    assert np.isnan(watch.last_scaling)
    watch.update(TrackedFrame(3, 1, square * 0.95, np.ones(4, dtype=bool)))
    assert watch.last_scaling == pytest.approx(0.95)


def test_slip_watch_reports_a_held_object_it_can_no_longer_see():
    now = [0.0]
    watch = HeldObjectWatch(config_from_dict({}), lambda: now[0])  # tracks_lost after 0.5 s
    visible = np.ones(4, dtype=bool)
    square = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])
    for seq in range(1, 30):  # one second of good frames
        now[0] = seq / 30
        watch.update(TrackedFrame(seq, 1, square, visible))
    # Two points left in place (a held croissant's end sagged off the image): still watched.
    two = np.array([True, True, False, False])
    for seq in range(30, 60):
        now[0] = seq / 30
        watch.update(TrackedFrame(seq, 1, square, two))
    one = np.array([True, False, False, False])
    with pytest.raises(TaskFailure, match="not tracked for 0.5"):
        for seq in range(60, 90):  # points carried out of the image
            now[0] = seq / 30
            watch.update(TrackedFrame(seq, 1, square, one))
    assert now[0] - 59 / 30 == pytest.approx(0.5, abs=0.04)
    # No new frame at all (perception stopped publishing): after timeouts.state_stale (1 s).
    watch = HeldObjectWatch(config_from_dict({}), lambda: now[0])
    watch.update(TrackedFrame(1, 1, square, visible))
    now[0] += 0.9  # a gap longer than tracks_lost is not yet a loss
    watch.update(TrackedFrame(1, 1, square, visible))
    watch.update(TrackedFrame(2, 1, square, visible))
    now[0] += 1.1
    with pytest.raises(PerceptionStalled, match="no tracked frame of the held object for 1.10"):
        watch.update(TrackedFrame(2, 1, square, visible))


@pytest.mark.parametrize("loss", ["in_the_lift", "at_the_end_of_the_hold"])
def test_points_lost_in_the_lift_are_grasped_again(tmp_path, loss):
    # At the end of the hold: the object slides out 0.15 s before the 2 s hold ends; the
    # transport waits for its points and the loss is called in the lift, not 0.35 s into the
    # transport (where it ended the goal).
    world = FakeWorld()
    world.lose_points_grasps = 1  # the first grasp only
    if loss == "in_the_lift":
        world.points_lost_above_z = 0.17
    else:
        world.points_lost_in_hold_after = 1.85
    task, _ = make_task(world, tmp_path, lift_hold=2.0)
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 1, result.reason
    assert "grasped again after: tracks_lost: held object's points" in result.reason_detail
    phases = [p for p, _ in result.phases]
    regrasp = phases.index("regrasp")
    assert phases[regrasp - 1 : regrasp + 3] == ["lift", "regrasp", "detect", "grasp"]
    assert phases.count("transport") == 1


def test_a_held_object_in_view_at_the_end_of_the_hold_is_carried_on_time(tmp_path):
    world = FakeWorld()
    task, _ = make_task(world, tmp_path, lift_hold=2.0)
    result = task.run(Goal("lettuce"))
    assert result.success and result.regrasps == 0
    lifting = zip(world.command_times, world.command_phases, strict=True)
    lift_top = max(t for t, phase in lifting if phase == "lift")
    # (the hold starts one 50 Hz tick after the last lift command and ends on a tick)
    assert dict(result.phases)["transport"] - lift_top == pytest.approx(2.04, abs=0.005)


@pytest.mark.parametrize("case", ["rigid", "perception_stalled"])
def test_a_rigid_object_or_a_stalled_perception_in_the_lift_ends_the_goal_held(tmp_path, case):
    world = FakeWorld()
    if case == "rigid":
        world.points_lost_above_z, world.lose_points_grasps = 0.17, 1
        world.blocked_width = 0.05
        goal = Goal("bottle", mode_override=MODE_RIGID)
    else:
        world.points_stall_above_z = 0.17
        goal = Goal("lettuce")
    task, _ = make_task(world, tmp_path)
    result = task.run(goal)
    assert result.reason.startswith("tracks_lost"), result.reason
    if case == "perception_stalled":
        assert "no tracked frame of the held object" in result.reason
    assert result.regrasps == 0 and len(world.gripper_calls) == 1  # held, not opened
    assert world.controller_calls[-1] == ("stop",)


@pytest.mark.parametrize("after_tracks_lost", [True, False])
def test_points_lost_in_the_last_lift_end_the_goal_holding_the_object(tmp_path, after_tracks_lost):
    world = FakeWorld()
    world.points_lost_above_z = 0.17  # after convergence, during every lift
    regrasp = {"attempts": 2, "after_tracks_lost": after_tracks_lost}
    task, _ = make_task(world, tmp_path, regrasp=regrasp)
    result = task.run(Goal("lettuce"))
    assert result.reason.startswith("tracks_lost: held object's points"), result.reason
    assert result.regrasps == (2 if after_tracks_lost else 0)
    assert world.gripper_calls[-1][0] == pytest.approx(0.08)
    assert len(world.gripper_calls) == 1 + result.regrasps  # the last lift: not opened
    assert world.controller_calls[-1] == ("stop",)  # width held, not opened in the air


def test_slip_watch_needs_the_object_to_shrink_along_both_image_axes():
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    visible = np.ones(4, dtype=bool)
    square = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])
    watch.update(TrackedFrame(1, 1, square, visible))
    # Swinging in the grip: the rows close up by 20 %, the columns keep their extent.
    for seq in range(2, 12):
        watch.update(TrackedFrame(seq, 1, square * [1.0, 0.8], visible))
        assert watch.last_scaling == pytest.approx(1.0)
    # Receding: both axes shrink; the less shrunk one (0.85) is the verdict, a slip in 4 frames.
    with pytest.raises(TaskFailure, match="fell to 0.850"):
        for seq in range(12, 20):
            watch.update(TrackedFrame(seq, 1, square * [0.85, 0.8], visible))
    # Points nearly on a line: the thin axis is left out, the long one decides.
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    line = np.array([[0.0, 0.0], [40.0, 1.0], [80.0, 0.0], [120.0, 1.0]])
    watch.update(TrackedFrame(1, 1, line, visible))
    watch.update(TrackedFrame(2, 1, line * [0.9, 3.0], visible))
    assert watch.last_scaling == pytest.approx(0.9)
    watch.update(TrackedFrame(3, 1, np.full((4, 2), np.nan), visible))
    assert watch.last_scaling == pytest.approx(0.9)  # non-finite frame: no verdict
    with pytest.raises(ConfigError, match="axis_min_share"):
        config_from_dict({"slip": {"axis_min_share": 0.0}})


def test_slip_watch_catches_a_held_object_swinging_in_the_grip():
    # A croissant pivoting about the pads in the lift hold: its points closed up to 0.62 of
    # their extent along one image axis and it fell in the transport; held ones kept >= 0.74.
    watch = HeldObjectWatch(config_from_dict({"slip": {"max_swing": 0.3}}), lambda: 0.0)
    visible = np.ones(4, dtype=bool)
    square = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])
    watch.update(TrackedFrame(1, 1, square, visible))
    for seq in range(2, 12):  # 0.75 along the rows: held
        watch.update(TrackedFrame(seq, 1, square * [1.0, 0.75], visible))
    with pytest.raises(TaskFailure, match="swung in the grip") as caught:
        for seq in range(12, 20):
            watch.update(TrackedFrame(seq, 1, square * [1.0, 0.65], visible))
    assert caught.value.reason == "slip_detected" and seq == 15
    grown = HeldObjectWatch(config_from_dict({"slip": {"max_swing": 0.3}}), lambda: 0.0)
    grown.update(TrackedFrame(1, 1, square, visible))
    with pytest.raises(TaskFailure, match="1.54x smaller or larger"):  # tilted towards the camera
        for seq in range(2, 10):
            grown.update(TrackedFrame(seq, 1, square * [1.0, 1.54], visible))
    off = HeldObjectWatch(config_from_dict({"slip": {"max_swing": 0.0}}), lambda: 0.0)
    off.update(TrackedFrame(1, 1, square, visible))
    for seq in range(2, 12):  # off: only a shrink along both axes or a slide is a slip
        off.update(TrackedFrame(seq, 1, square * [1.0, 0.5], visible))
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ConfigError, match="max_swing"):
            config_from_dict({"slip": {"max_swing": bad}})


def test_slip_watch_catches_a_held_object_sliding_across_the_image():
    # Sliding out along the pads the points run down the image at their size (a croissant in
    # the lift: 50 rows in 1.2 s); held ones moved at most 0.33 x their RMS spread here.
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    visible = np.ones(4, dtype=bool)
    square = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])  # RMS spread 28.3
    watch.update(TrackedFrame(1, 1, square, visible))
    for seq in range(2, 12):  # 0.35 x: held
        watch.update(TrackedFrame(seq, 1, square + [0.0, 10.0], visible))
    assert watch.last_scaling == pytest.approx(1.0)
    with pytest.raises(TaskFailure, match="moved 0.71 x their spread") as caught:
        for seq in range(12, 20):
            watch.update(TrackedFrame(seq, 1, square + [0.0, 20.0], visible))
    assert caught.value.reason == "slip_detected" and seq == 15  # the 4th frame beyond 0.5
    with pytest.raises(ConfigError, match="max_shift"):
        config_from_dict({"slip": {"max_shift": 0.0}})


def test_slip_watch_catches_a_slide_that_carries_points_off_the_image():
    # A croissant sliding out in the lift: two of its four points leave the image first, the
    # two left run on down it. That is a slip (grasp again), not tracks_lost.
    now = [0.0]
    watch = HeldObjectWatch(config_from_dict({}), lambda: now[0])
    square = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]])  # RMS spread 28.3
    watch.update(TrackedFrame(1, 1, square, np.ones(4, dtype=bool)))
    left = np.array([False, True, True, False])
    with pytest.raises(TaskFailure, match=r"moved 0\.[5-9]\d x .*\(2 of 4 points still") as caught:
        for seq in range(2, 30):
            now[0] = seq / 30
            watch.update(TrackedFrame(seq, 1, square + [0.0, 1.5 * seq], left))
    assert caught.value.reason == "slip_detected" and now[0] < 0.5  # before tracks_lost
    # One point left is no evidence: tracks_lost; with the check off, two are not either.
    for config, visible in (
        ({}, [True, False, False, False]),
        ({"slip": {"shift_min_points": 0}}, left),
    ):
        now[0] = 0.0
        watch = HeldObjectWatch(config_from_dict(config), lambda: now[0])
        watch.update(TrackedFrame(1, 1, square, np.ones(4, dtype=bool)))
        with pytest.raises(TaskFailure) as caught:
            for seq in range(2, 30):
                now[0] = seq / 30
                watch.update(TrackedFrame(seq, 1, square + [0.0, 1.5 * seq], np.array(visible)))
        assert caught.value.reason == "tracks_lost", caught.value
    # Two points left that close up: the object recedes (a slip), they are not left unjudged.
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    watch.update(TrackedFrame(1, 1, square, np.ones(4, dtype=bool)))
    with pytest.raises(TaskFailure, match=r"fell to 0\.800 \(2 of 4 points still tracked\)"):
        for seq in range(2, 12):
            watch.update(TrackedFrame(seq, 1, (square - 20.0) * 0.8 + 20.0, left))
    # ... unless they are too close together to give a scale: then their shift alone judges.
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    close = square.copy()
    close[2] = close[1] + [0.0, 5.0]
    watch.update(TrackedFrame(1, 1, close, np.ones(4, dtype=bool)))
    for seq in range(2, 12):
        watch.update(TrackedFrame(seq, 1, (close - 20.0) * 0.8 + 20.0, left))
    # A still frame with points missing does not break a streak of shrinking full frames.
    watch = HeldObjectWatch(config_from_dict({}), lambda: 0.0)
    watch.update(TrackedFrame(1, 1, square, np.ones(4, dtype=bool)))
    with pytest.raises(TaskFailure, match="fell to 0.800"):
        for seq in range(2, 12):
            full = seq % 2 == 0
            visible = np.ones(4, dtype=bool) if full else left
            watch.update(TrackedFrame(seq, 1, square * 0.8 if full else square, visible))
    assert seq == 8  # the 4th shrunk full frame
    with pytest.raises(ConfigError, match="shift_min_points"):
        config_from_dict({"slip": {"shift_min_points": -1}})


def test_shipped_task_yaml_is_a_valid_config():
    path = os.path.join(os.path.dirname(__file__), "..", "config", "task.yaml")
    with open(path) as handle:
        params = yaml.safe_load(handle)
    config = config_from_node_params(params)
    assert config.locate_baseline == pytest.approx(params["locate_baseline"])
    assert config.center_on_object is True and config.center_axes == "fingers"
    params["locate_min_parallax"] = 0.0
    with pytest.raises(ConfigError, match="locate_min_parallax"):
        config_from_node_params(params)
