"""Progress shown to the user on stderr: a one-line bar for many jobs, timed stage messages.

Both are plain callables, so library functions take them as optional arguments
(``progress(done, total)``, ``say(message)``) and never print by themselves.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Optional


class ProgressBar:
    """A one-line text progress bar on stderr (``enabled=False``: silent).

    Call it as ``bar(done)`` or ``bar(done, total)`` as jobs finish.
    """

    def __init__(self, total: int, label: str = "", enabled: bool = True, stream=None):
        self.total, self.label, self.enabled = total, label, enabled
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()

    def __call__(self, done: int, total: Optional[int] = None) -> None:
        if not self.enabled:
            return
        total = total or self.total
        frac = done / total if total else 1.0
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        self.stream.write(f"\r{self.label} [{bar}] {done}/{total} {time.perf_counter() - self.t0:5.1f} s")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


def stage_printer(prefix: str, quiet: bool = False, timed: bool = False) -> Callable[[str], None]:
    """``say(message)`` writing ``prefix: message`` (or ``prefix [  t s] message``) lines to stderr."""
    t0 = time.perf_counter()

    def say(message: str) -> None:
        if quiet:
            return
        head = f"{prefix} [{time.perf_counter() - t0:6.1f} s]" if timed else f"{prefix}:"
        print(f"{head} {message}", file=sys.stderr, flush=True)
    return say


def bar_factory(quiet: bool = False) -> Callable[[str, int], ProgressBar]:
    """``factory(label, total)`` making progress bars, silent when ``quiet``."""
    return lambda label, total: ProgressBar(total, label, not quiet)


class CountedStages:
    """Progress of several named jobs of known sizes as timed stage lines: ``counted(name, done, total)``.

    ``say`` is a :func:`stage_printer`; ``totals`` maps each job's name to its size (their sum is the
    count of the whole run).  A line when a job starts (``done`` 0) and when it completes (``done`` equal
    to its total), and between them at most one per ``every`` seconds; each names the job's count and
    the run's: ``joint 2: 5012 of 19215 boxes replayed (14268 of 46799 in all)``.
    """

    def __init__(self, say: Callable[[str], None], totals: dict, unit: str, every: float = 2.0):
        self.say, self.totals, self.unit, self.every = say, dict(totals), unit, every
        self.grand = sum(self.totals.values())
        self.done = dict.fromkeys(self.totals, 0)
        self.last = -float("inf")

    def __call__(self, name: str, done: int, total: int) -> None:
        self.done[name] = done
        now = time.perf_counter()
        if 0 < done < total and now - self.last < self.every:
            return
        self.last = now
        self.say(f"{name}: {done} of {total} {self.unit} ({sum(self.done.values())} of {self.grand} in all)")
