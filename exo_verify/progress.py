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
