"""GripperServer state machine with the kinematic fingers, both timing models."""

import math

import pytest

from visgrasp_sim import gripper as gl


def make(model, object_width=0.0, **kw):
    cfg = gl.GripperConfig(timing_model=model, **kw)
    fingers = gl.KinematicFingers(cfg.max_width, object_width)
    return gl.GripperServer(cfg, fingers), fingers


def run(server, fingers, t0, t1, dt=0.005):
    events = []
    t = t0
    while t < t1 - 1e-12:
        t += dt
        fingers.advance(dt)
        events += [(round(t, 4), e) for e in server.update(t)]
    return events


def terminal(events, goal_id):
    found = [(t, e) for t, e in events if e.goal_id == goal_id and e.status != gl.ACCEPTED]
    assert len(found) == 1, found
    return found[0]


@pytest.mark.parametrize("model", gl.TIMING_MODELS)
def test_move_reaches_width(model):
    server, fingers = make(model, command_latency=0.5)
    server.submit("a", "move", gl.MoveGoal(0.04, 0.1), 0.0)
    t, ev = terminal(run(server, fingers, 0.0, 3.0), "a")
    assert ev.status == gl.SUCCEEDED and ev.success and ev.error == ""
    assert fingers.width() == pytest.approx(0.04, abs=1e-6)
    expected = 0.4 + (0.5 if model == "franka" else 0.0)  # 0.04 m at 0.1 m/s (+ latency)
    assert expected < t < expected + 0.2


@pytest.mark.parametrize("model", gl.TIMING_MODELS)
def test_injected_move_failure_aborts_moves_only(model):
    server, fingers = make(model, command_latency=0.5)
    server.move_failure = "simulated hardware failure"
    server.submit("a", "move", gl.MoveGoal(0.04, 0.1), 0.0)
    _, ev = terminal(run(server, fingers, 0.0, 3.0), "a")
    assert ev.status == gl.ABORTED and not ev.success and ev.error == "simulated hardware failure"
    assert fingers.width() == pytest.approx(0.04, abs=1e-6)  # it moved, then reported failure
    server.submit("h", "homing", None, 3.0)
    _, ev = terminal(run(server, fingers, 3.0, 6.0), "h")
    assert ev.status == gl.SUCCEEDED and ev.success


@pytest.mark.parametrize("model", gl.TIMING_MODELS)
@pytest.mark.parametrize(
    "width,speed",
    [(0.09, 0.1), (-0.01, 0.1), (math.nan, 0.1), (0.04, 0.0), (0.04, 0.5), (0.04, math.inf)],
)
def test_move_limits_abort_with_error(model, width, speed):
    server, fingers = make(model, command_latency=0.1)
    server.submit("a", "move", gl.MoveGoal(width, speed), 0.0)
    _, ev = terminal(run(server, fingers, 0.0, 0.5), "a")
    assert ev.status == gl.ABORTED and not ev.success
    assert "rejected" in ev.error
    assert fingers.width() == pytest.approx(0.08)


@pytest.mark.parametrize("model", gl.TIMING_MODELS)
def test_grasp_epsilon_window(model):
    # Object of 0.05 m: grasp at 0.05 +- 0.005 succeeds, at 0.03 +- 0.005 fails.
    server, fingers = make(model, object_width=0.05, command_latency=0.2)
    server.submit("ok", "grasp", gl.GraspGoal(0.05, 0.1, 20.0, 0.005, 0.005), 0.0)
    _, ev = terminal(run(server, fingers, 0.0, 2.0), "ok")
    assert ev.status == gl.SUCCEEDED and ev.success
    assert server.last_grasp_force == (30.0 if model == "franka" else 20.0)  # min force
    server.submit("bad", "grasp", gl.GraspGoal(0.03, 0.1, 20.0, 0.005, 0.005), 2.0)
    _, ev = terminal(run(server, fingers, 2.0, 4.0), "bad")
    assert ev.status == gl.SUCCEEDED and not ev.success and "outside" in ev.error


def test_grasp_without_object_closes_and_fails():
    server, fingers = make("ideal")
    server.submit("g", "grasp", gl.GraspGoal(0.04, 0.1, 40.0, 0.005, 0.005), 0.0)
    _, ev = terminal(run(server, fingers, 0.0, 2.0), "g")
    assert not ev.success and fingers.width() == pytest.approx(0.0)


def test_grasp_force_limit_rejected():
    server, fingers = make("ideal")
    server.submit("g", "grasp", gl.GraspGoal(0.04, 0.1, 500.0, 0.005, 0.005), 0.0)
    _, ev = terminal(run(server, fingers, 0.0, 0.5), "g")
    assert ev.status == gl.ABORTED and "force" in ev.error


def test_ideal_new_goal_preempts():
    server, fingers = make("ideal")
    server.submit("a", "move", gl.MoveGoal(0.0, 0.05), 0.0)
    events = run(server, fingers, 0.0, 0.2)
    server.submit("b", "move", gl.MoveGoal(0.07, 0.05), 0.2)
    events += run(server, fingers, 0.2, 1.0)
    t, ev = terminal(events, "a")
    assert ev.status == gl.PREEMPTED and t == pytest.approx(0.2, abs=0.006)
    _, ev = terminal(events, "b")
    assert ev.success and fingers.width() == pytest.approx(0.07)


def test_franka_no_preemption_latest_wins():
    server, fingers = make("franka", command_latency=0.5)
    server.submit("a", "move", gl.MoveGoal(0.06, 0.1), 0.0)  # runs 0.5..0.7 s
    events = run(server, fingers, 0.0, 0.1)
    server.submit("b", "move", gl.MoveGoal(0.02, 0.1), 0.1)
    events += run(server, fingers, 0.1, 0.2)
    server.submit("c", "move", gl.MoveGoal(0.05, 0.1), 0.2)
    events += run(server, fingers, 0.2, 3.0)
    ta, a = terminal(events, "a")
    tb, b = terminal(events, "b")
    tc, c = terminal(events, "c")
    assert a.success and 0.7 <= ta < 0.9
    assert b.status == gl.PREEMPTED and tb == pytest.approx(0.2, abs=0.006)
    # c waits for a, then its own latency, then 0.01 m of motion.
    assert c.success and ta + 0.5 + 0.1 <= tc < ta + 0.5 + 0.3
    assert fingers.width() == pytest.approx(0.05)


def test_franka_cancel_ignored_while_running():
    server, fingers = make("franka", command_latency=0.1)
    server.submit("a", "move", gl.MoveGoal(0.02, 0.1), 0.0)
    events = run(server, fingers, 0.0, 0.2)
    server.cancel("a", 0.2)
    events += run(server, fingers, 0.2, 2.0)
    _, ev = terminal(events, "a")
    assert ev.status == gl.SUCCEEDED and ev.success


def test_ideal_cancel_stops():
    server, fingers = make("ideal")
    server.submit("a", "move", gl.MoveGoal(0.0, 0.05), 0.0)
    events = run(server, fingers, 0.0, 0.2)
    server.cancel("a", 0.2)
    events += run(server, fingers, 0.2, 1.0)
    _, ev = terminal(events, "a")
    assert ev.status == gl.CANCELED
    assert fingers.width() == pytest.approx(0.07, abs=0.001)


@pytest.mark.parametrize("model", gl.TIMING_MODELS)
def test_blocked_move(model):
    # ideal: the move ends as soon as the fingers rest on the object; franka: it stalls.
    server, fingers = make(model, object_width=0.05, command_latency=0.2, stall_timeout=2.0)
    server.submit("a", "move", gl.MoveGoal(0.02, 0.1), 0.0)
    t, ev = terminal(run(server, fingers, 0.0, 4.0), "a")
    assert ev.status == gl.SUCCEEDED and not ev.success and "stalled" in ev.error
    assert fingers.width() == pytest.approx(0.05)
    if model == "ideal":
        assert t < 0.6
    else:
        assert 2.2 <= t < 2.4


def test_stop_and_homing():
    server, fingers = make("ideal")
    server.submit("m", "move", gl.MoveGoal(0.0, 0.1), 0.0)
    events = run(server, fingers, 0.0, 0.3)
    server.submit("s", "stop", None, 0.3)
    events += run(server, fingers, 0.3, 0.5)
    assert terminal(events, "m")[1].status == gl.PREEMPTED
    assert terminal(events, "s")[1].success
    held = fingers.width()
    assert held == pytest.approx(0.05, abs=0.001)
    server.submit("h", "homing", None, 0.5)
    events = run(server, fingers, 0.5, 2.0)
    assert terminal(events, "h")[1].success and fingers.width() == pytest.approx(0.08)


def test_state_rate_sampling():
    server, fingers = make("franka")
    stamps = {server.finger_state(0.001 * i).stamp for i in range(1000)}
    assert len(stamps) == 10  # 10 Hz over 1 s
    server, fingers = make("ideal")
    assert len({server.finger_state(0.001 * i).stamp for i in range(1000)}) == 30


def test_bad_config_rejected():
    with pytest.raises(ValueError):
        gl.GripperConfig(timing_model="fast").validate()
    with pytest.raises(ValueError):
        gl.GripperConfig(command_latency=-1).validate()
    with pytest.raises(ValueError):
        gl.GripperServer(gl.GripperConfig(max_width=math.nan), gl.KinematicFingers())


def franka_move_into_object(deformable):
    """A franka-timed move to 0.02 m against a 0.05 m object: (end time, event, fingers)."""
    cfg = gl.GripperConfig(timing_model="franka", command_latency=0.2, stall_timeout=2.0)
    fingers = gl.KinematicFingers(cfg.max_width, object_width=0.05, object_deformable=deformable)
    server = gl.GripperServer(cfg, fingers)
    server.submit("a", "move", gl.MoveGoal(0.02, 0.1), 0.0)
    t, ev = terminal(run(server, fingers, 0.0, 4.0), "a")
    return t, ev, fingers


def test_franka_move_against_deformable_object_ends_when_fingers_rest():
    # A soft object the fingers rest against: the real hand compresses it to the target, the
    # model ends the move as reached once the fingers rest (no stall timeout).
    t, ev, fingers = franka_move_into_object(deformable=True)
    assert ev.status == gl.SUCCEEDED and ev.success and ev.error == ""
    assert fingers.width() == pytest.approx(0.05)
    assert 0.5 <= t < 1.0  # 0.2 s latency + 0.3 s closing + resting, far below the 2 s stall


def test_franka_move_against_rigid_object_still_stalls():
    t, ev, _ = franka_move_into_object(deformable=False)
    assert not ev.success and "stalled" in ev.error
    assert 2.2 <= t < 2.4
