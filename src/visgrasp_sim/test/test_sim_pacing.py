import threading
import time

import pytest
from visgrasp_sim.pacing import FrameGate


def ack_later(gate, stamp, delay):
    timer = threading.Timer(delay, gate.done, args=(stamp,))
    timer.start()
    return timer


def test_wait_returns_when_the_frame_is_done():
    gate = FrameGate(timeout=5.0)
    t0 = time.monotonic()
    ack_later(gate, 1.0, 0.2).join()
    assert gate.wait(1.0)
    assert time.monotonic() - t0 >= 0.2
    assert gate.acknowledged == 1 and gate.missed == 0


def test_wait_blocks_until_the_ack_arrives():
    gate = FrameGate(timeout=5.0)
    timer = ack_later(gate, 2.0, 0.3)
    t0 = time.monotonic()
    assert gate.wait(2.0)
    assert 0.25 <= time.monotonic() - t0 < 4.0
    timer.join()


def test_an_older_ack_does_not_release_a_newer_frame():
    gate = FrameGate(timeout=0.3)
    gate.done(1.0)
    t0 = time.monotonic()
    assert not gate.wait(1.1)
    assert time.monotonic() - t0 >= 0.29
    assert gate.missed == 1


def test_ack_stamp_rounding_is_tolerated():
    gate = FrameGate(timeout=0.5)
    gate.done(1.0333333)  # ROS time carries ns: 1/30 s steps round
    assert gate.wait(1.03333334)


def test_a_missed_frame_disengages_until_the_next_ack():
    gate = FrameGate(timeout=0.2)
    assert not gate.wait(1.0)
    assert not gate.engaged
    t0 = time.monotonic()
    assert not gate.wait(1.1)  # disengaged: no second timeout
    assert time.monotonic() - t0 < 0.1
    assert gate.missed == 1
    gate.done(1.1)
    assert gate.engaged
    assert gate.wait(1.1)


def test_non_finite_acks_are_ignored():
    gate = FrameGate(timeout=0.2)
    gate.done(float("nan"))
    gate.done(float("inf"))
    assert not gate.wait(0.5)


@pytest.mark.parametrize("timeout", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_timeout_is_refused(timeout):
    with pytest.raises(ValueError, match="timeout"):
        FrameGate(timeout)
