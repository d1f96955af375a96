"""Ctrl-C: a command stops within seconds with exit status 130 and one line, no traceback, no warning.

Each command runs as its own process (``python -m exo_verify.cli.main``) and gets SIGINT ~3 s in,
once sent to its process group (what a terminal's Ctrl-C does: the pool workers get it too) and once
to the process alone (the workers must then be stopped by their parent).
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {
    "verify": ["--controller", "dic", "--gains", "examples/gains/table1_dic.yaml"],
    "report": ["report", "--controller", "dic", "--out", "{tmp}/report", "--no-progress"],
    "check": ["check", "tests/fixtures/regression/dic_nold_cert.json"],
}
PROGRESS = ("exo-verify [", "exo-verify report [", "exo-verify check [")


def _as_from_a_terminal():
    """In the child before exec: SIGINT at its default action, as a terminal's foreground command has
    it.  A test run started in the background by a non-interactive shell inherits SIGINT ignored
    (POSIX), and Python then leaves it ignored, so the command could not be interrupted at all."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(argv):
    return subprocess.Popen([sys.executable, "-m", "exo_verify.cli.main", *argv], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_as_from_a_terminal)


def _interrupt(argv, group: bool, delay: float = 3.0):
    """(exit status, seconds from the signal to the exit, stderr) of ``exo-verify argv`` interrupted."""
    proc = _start(argv)
    time.sleep(delay)
    assert proc.poll() is None, "the command finished before the signal"
    (os.killpg if group else os.kill)(proc.pid, signal.SIGINT)
    sent = time.monotonic()
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"exo-verify {' '.join(argv)} still running 30 s after SIGINT")
    return proc.returncode, time.monotonic() - sent, err


@pytest.mark.slow
@pytest.mark.parametrize("group", [True, False], ids=["process-group", "process"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_ctrl_c_stops_with_130_and_one_line(tmp_path, command, group):
    argv = [a.format(tmp=tmp_path) for a in COMMANDS[command]]
    status, seconds, err = _interrupt(argv, group)
    lines = [line for line in err.splitlines() if not line.startswith(PROGRESS)]   # progress before the signal
    assert status == 130, err
    assert seconds < 5, f"{seconds:.1f} s to stop"
    assert lines == ["exo-verify: interrupted"], err
    assert "Traceback" not in err and "arning" not in err, err


def test_check_stops_within_2_s_of_ctrl_c_during_the_replay():
    """`check` interrupted while it replays the recorded boxes (its first progress line seen): exit 130
    within 2 s, the one line, no traceback (the progress lines before the signal aside)."""
    proc = _start(COMMANDS["check"])
    try:
        seen = []
        while not any("boxes replayed" in line for line in seen):
            seen.append(proc.stderr.readline())
            assert seen[-1], f"stderr closed before any progress: {seen}"
        time.sleep(0.2)
        assert proc.poll() is None, "the check finished before the signal"
        os.killpg(proc.pid, signal.SIGINT)
        sent = time.monotonic()
        _, err = proc.communicate(timeout=10)
        seconds = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    lines = [line for line in err.splitlines() if not line.startswith(PROGRESS)]
    assert proc.returncode == 130, err
    assert seconds < 2, f"{seconds:.1f} s to stop"
    assert lines == ["exo-verify: interrupted"], err
    assert "Traceback" not in err and "arning" not in err, err


def test_stop_pool_terminates_running_workers():
    """An interrupted or failed parallel run does not wait for the jobs still running."""
    from exo_verify.parallel import local_pool, stop_pool

    pool = local_pool(2)
    for _ in range(2):
        pool.submit(time.sleep, 30)
    time.sleep(0.5)
    workers = list(pool.workers)
    start = time.monotonic()
    stop_pool(pool, terminate=True)
    assert time.monotonic() - start < 5
    assert workers and not any(p.is_alive() for p in workers)
