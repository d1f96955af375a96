"""Ctrl-C within a bounded time, whatever the process is doing.

Python turns SIGINT into KeyboardInterrupt only between bytecodes: a long call into compiled code
(CasADi, an LP solver, numpy) would keep the user waiting for seconds, and pool workers killed by
the same signal would print their own tracebacks.  :func:`watch` therefore also has the signal
written to a socket (``signal.set_wakeup_fd``, done by the C-level handler at once) that a daemon
thread reads: when the main thread has not finished within :data:`GRACE` seconds of the signal, the
thread terminates the child processes, prints the one line and ends the process with status 130.
The main thread's own path (KeyboardInterrupt -> one line, 130) is the usual one; :func:`say`
prints the line once whoever comes first.  From the signal on, whatever else reaches stderr (a
library's warning, a failure the interruption caused) is discarded: the interruption line is the
only one, and any exception raised after the signal counts as the interruption (:func:`interrupted`).
"""

from __future__ import annotations

import os
import signal
import sys
import threading

#: seconds the main thread gets to stop by itself after Ctrl-C
GRACE = 1.0
STATUS = 130
MESSAGE = "exo-verify: interrupted"

_lock = threading.Lock()
_state = {"said": False, "watching": False}


def reset() -> None:
    """A new run in this process (tests call :func:`~exo_verify.cli.main.main` many times)."""
    _state["said"] = False


def interrupted() -> bool:
    """True once Ctrl-C was received in a command-line run."""
    return bool(_state.get("interrupted"))


def _silence_stderr() -> None:
    """Later writes to stderr (file descriptor 2, C libraries included) go to /dev/null; the
    interruption line goes to a saved copy of the real stderr."""
    try:
        _state["fd"] = os.dup(2)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)
    except OSError:
        pass


def say() -> None:
    """Print the interruption line once (the main thread's or the watcher's, whichever comes first)."""
    with _lock:
        if _state["said"]:
            return
        _state["said"] = True
    try:
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    try:
        os.write(_state.get("fd", 2), (MESSAGE + "\n").encode())
    except OSError:
        pass


def _terminate_children() -> None:
    import multiprocessing

    for proc in multiprocessing.active_children():
        try:
            proc.terminate()
        except Exception:  # noqa: BLE001, S110 -- a child already gone
            pass


def _watcher(sock) -> None:
    import time

    while True:
        try:
            data = sock.recv(64)
        except OSError:
            return
        if not data:
            return
        if signal.SIGINT in data:
            break
    with _lock:
        _state["interrupted"] = True
        if not _state["said"]:
            _silence_stderr()
    time.sleep(GRACE)
    _terminate_children()
    say()
    os._exit(STATUS)


def watch() -> None:
    """Install the watcher (once, from the main thread of a command-line run)."""
    if _state["watching"] or threading.current_thread() is not threading.main_thread():
        return
    import socket

    reader, writer = socket.socketpair()
    writer.setblocking(False)
    try:
        signal.set_wakeup_fd(writer.fileno(), warn_on_full_buffer=False)
    except (ValueError, OSError):
        return
    _state["watching"] = True
    threading.Thread(target=_watcher, args=(reader,), daemon=True, name="exo-verify-interrupt").start()
    _state["sockets"] = (reader, writer)   # kept open for the life of the process
