"""Delta per joint: where it comes from (a number, a list, ``auto``) and the ranges it may take.

:func:`resolve_deltas` is the one place where a Delta specification becomes numbers: the
command line's ``--delta``, a gains file's ``delta`` entry, or ``auto`` (the Delta this robot
produces along the tracking scenario, :func:`exo_verify.simulate.delta.estimate_delta`, an
estimate from samples and said so).  :func:`check_range` refuses Deltas and gains outside the
numerically supported scales before any work is done.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..defaults import DELTA_RANGE, SUPPORTED_GAIN_RANGE
from ..errors import InputError
from ..gains import parse_delta
from . import scaling


@dataclass(frozen=True)
class Deltas:
    """Delta per joint (rad/s^3, shape (n,)) and a line saying where it comes from."""

    values: np.ndarray
    basis: str
    estimated_on: Optional[dict] = None   # ``auto``: the robot and scenario (simulate.delta.estimated_on)


def _from_text(text: str, where: str, n: int):
    if text.strip().lower() == "auto":
        return "auto"
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{where}: expected a number, a comma list of numbers or 'auto', got {text!r}") from None
    return parse_delta(values if len(values) > 1 else values[0], where, n)


def resolve_deltas(spec, n: int, file_value=None, source: str = "", model=None,
                   say: Optional[Callable[[str], None]] = None) -> Deltas:
    """Delta for ``n`` joints from ``spec`` (text of ``--delta``, or None to use ``file_value``).

    ``file_value`` is a gains file's parsed ``delta`` (array or "auto", or None); ``source`` names
    that file.  ``auto`` estimates Delta on ``model`` (default: the shipped robot) along the
    tracking scenario, after checking that ``model`` has ``n`` joints (before any work).
    """
    if spec is not None:
        raw, basis, where = _from_text(str(spec), "--delta", n), "--delta", "--delta"
    elif file_value is not None:
        raw, basis, where = file_value, f"{source}: delta", f"{source}: delta"
    else:
        raise InputError(f"{source}: no delta: give --delta or put 'delta' in the gains file")
    if isinstance(raw, str):
        from ..simulate.delta import estimate_delta, estimated_on
        from ..symbolic_model import build_model

        model = build_model() if model is None else model
        if model.n != n:
            raise InputError(f"{source or where}: {n} joints in the gains file, but {model.robot.label} has "
                             f"{model.n} (needed by {where} auto)")
        if say:
            say(f"estimating Delta on {model.robot.label} along the tracking scenario over sampled plants")
        values, how = estimate_delta(model, "tracking")
        return Deltas(np.asarray(values, float), f"estimated: {how}", estimated_on(model, "tracking"))
    values = np.asarray(raw, float)
    for d in values:
        check_delta(float(d), where)
    return Deltas(values, basis)


def check_delta(delta: float, where: str = "delta") -> None:
    """InputError when Delta is outside :data:`~exo_verify.defaults.DELTA_RANGE`."""
    lo, hi = DELTA_RANGE
    if not lo <= delta <= hi:
        raise InputError(f"{where} {delta:g}: outside the supported range [{lo:g}, {hi:g}] rad/s^3; "
                         f"rescale time or units (the verdict is scale-invariant by the homogeneity law)")


def check_range(controller: str, gains: dict, delta: float, joint: int = 1) -> None:
    """InputError when Delta or the gains normalised to Delta = 1 are outside the supported ranges."""
    check_delta(delta, f"joint {joint}: Delta")
    kn = scaling.normalise(controller, gains, delta)
    lo, hi = SUPPORTED_GAIN_RANGE
    bad = {k: v for k, v in kn.items() if not lo <= v <= hi}
    if bad:
        desc = ", ".join(f"{k} {v:.3g}" for k, v in bad.items())
        raise InputError(f"joint {joint}: gains normalised to Delta = 1 ({desc}) are outside the supported range "
                         f"[{lo:g}, {hi:g}]; check the units of the gains and of delta")
