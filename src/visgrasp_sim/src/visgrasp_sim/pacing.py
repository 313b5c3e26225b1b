"""Frame pacing: the sim waits after each camera frame until its consumer reports it done.

Without it the sim runs on while perception works on a frame, so a slow frame (GrabCut on the
first one, a loaded CPU) costs sim time and a closed-loop run depends on the machine's speed.
ROS-free: the sim node feeds acknowledgements in from a subscriber thread.
"""

from __future__ import annotations

import math
import threading
import time

STAMP_TOLERANCE = 1e-6  # [s] ack stamps travel as ROS time (ns): allow for the rounding


class FrameGate:
    """Blocks the sim loop in wait(stamp) until done(s) reported a frame with s >= stamp.

    A frame not acknowledged within `timeout` wall seconds disengages the gate (a consumer that
    hung or died must not slow every later frame to the timeout): wait() then returns at once
    until the next acknowledgement re-engages it.
    """

    def __init__(self, timeout: float):
        timeout = float(timeout)
        if not (math.isfinite(timeout) and timeout > 0.0):
            raise ValueError(f"frame ack timeout must be positive seconds, got {timeout}")
        self.timeout = timeout
        self._cond = threading.Condition()
        self._latest = -math.inf
        self.engaged = True
        self.acknowledged = 0
        self.missed = 0

    def done(self, stamp: float) -> None:
        stamp = float(stamp)
        if not math.isfinite(stamp):
            return
        with self._cond:
            self._latest = max(self._latest, stamp)
            self.engaged = True
            self._cond.notify_all()

    def wait(self, stamp: float) -> bool:
        """True once the frame at `stamp` is acknowledged; False when disengaged or timed out."""
        deadline = time.monotonic() + self.timeout
        with self._cond:
            while self._latest < stamp - STAMP_TOLERANCE:
                remaining = deadline - time.monotonic()
                if not self.engaged or remaining <= 0.0:
                    if self.engaged:
                        self.engaged = False
                        self.missed += 1
                    return False
                self._cond.wait(remaining)
            self.acknowledged += 1
            return True
