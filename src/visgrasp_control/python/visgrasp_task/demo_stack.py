"""Starts and stops `roslaunch visgrasp_sim demo.launch` on its own master (tests, benchmarks)."""

from __future__ import annotations

import os
import signal
import subprocess


def launch_demo_stack(port: int, launch_args: list[str], log, env: dict) -> subprocess.Popen:
    """The demo stack on master port `port`, in its own process group, output into `log`."""
    command = ["roslaunch", "-p", str(port), "visgrasp_sim", "demo.launch", *launch_args]
    return subprocess.Popen(
        command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )


def stop_process_group(process: subprocess.Popen, timeout: float) -> None:
    """SIGINT to the whole group (roslaunch stops its nodes); SIGKILL if it outlives timeout."""
    for sig in (signal.SIGINT, signal.SIGKILL):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            return  # already gone
        try:
            process.wait(timeout)
            return
        except subprocess.TimeoutExpired:
            continue
