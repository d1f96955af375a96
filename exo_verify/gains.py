"""Gains files: loading and validation.

A gains file is YAML::

    controller: dic            # dic | 3sta | ntsmc
    delta: 1.0                 # one number, one per joint, or "auto" (optional)
    gains:                     # one list entry per joint, any number of joints
      k1: [25.5, 23.2, 28.5, 37.3, 23.6]
      k2: [3.2, 3.2, 20.2, 16.2, 3.2]
      k3: [2.02, 24.8, 25.3, 28.2, 14.7]
    robot:                     # optional: the robot the gains belong to (written by `search`)
      name: exo5-upper-limb
      file: null               # null: the shipped robot
      sha256: 7cb3...          # of the robot file; uncertainty_sha256: of a URDF's uncertainty file
      uncertainty_sha256: null
    bracket:                   # optional, written by `search`: per joint, the Delta bracket of the gains
      proven: [1.485, 5.941]   # largest Delta with an interval proof (null: none)
      refuted: [1.5, 6.0]      # smallest Delta refuted (null: none)
      refuted_by: [necessary condition, witness]

Gains of 3-STA and DIC: ``k1, k2, k3``; of NTSMC: ``rho, k1, k2, omega1, omega2``.
A gain given as a single number applies to every joint; a one-value list only when every list has
one value (next to longer lists it is refused as a likely typo).  ``delta`` is the bound on
|d f_j/dt| of the lumped perturbation (rad/s^3).  ``robot`` is the record of
:mod:`exo_verify.robot_identity`; the commands that use gains on a robot compare it with theirs.
``bracket`` is a statement about the gains, checked for its form and otherwise not used (its
evidence is the certificate beside the file, which ``exo-verify check`` replays).
Every problem is reported as an :class:`~exo_verify.errors.InputError` naming the file and the field.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import yaml

from .controllers import LAWS
from .errors import InputError
from .files import atomic_write
from .robot_identity import read_record
from .validation import number, read_yaml, unknown_keys

ALLOWED_TOP = ("controller", "delta", "gains", "robot", "bracket")
REFUTED_BY = ("necessary condition", "witness")


@dataclass
class GainSet:
    """Validated gains.

    Attributes
    ----------
    controller : str
        ``3sta``, ``dic`` or ``ntsmc``.
    gains : dict of str -> ndarray, shape (n_joints,)
        Per-joint gains, in the order of :attr:`Law.gain_names`.
    delta : ndarray of shape (n_joints,), the string "auto", or None
        Bound on |d f/dt| per joint (rad/s^3), when the file gives one.
    source : str
        Where the gains came from (file path), for messages.
    robot : dict or None
        The robot the gains belong to (:mod:`exo_verify.robot_identity`), None when the file does
        not say.
    """

    controller: str
    gains: dict
    delta: object = None
    source: str = "<memory>"
    robot: Optional[dict] = None

    @property
    def n_joints(self) -> int:
        return len(next(iter(self.gains.values())))

    def joint(self, j: int) -> dict:
        """Scalar gains of joint ``j`` (0-based)."""
        return {k: float(v[j]) for k, v in self.gains.items()}

    def to_yaml_dict(self) -> dict:
        out = {"controller": self.controller}
        if self.delta is not None:
            out["delta"] = self.delta if isinstance(self.delta, str) else [float(x) for x in self.delta]
        out["gains"] = {k: [float(x) for x in v] for k, v in self.gains.items()}
        if self.robot is not None:
            out["robot"] = dict(self.robot)
        return out


def _number(value, where: str, positive: bool = True) -> float:
    x = number(value, where)
    if positive and x <= 0:
        raise InputError(f"{where}: must be positive, got {value!r}")
    return x


def _vector(value, where: str) -> list:
    if isinstance(value, (list, tuple)):
        if len(value) == 0:
            raise InputError(f"{where}: empty list")
        return [_number(v, f"{where}[{i}]") for i, v in enumerate(value)]
    return [_number(value, where)]


def _broadcast(values: dict, where: str, scalars=()) -> int:
    """The number of joints: the common length of the lists; a number (``scalars``) applies to every
    joint, a list of one value only when every list has one (a short list is a likely typo)."""
    lengths = {k: len(v) for k, v in values.items() if k not in scalars}
    if len(set(lengths.values())) > 1:
        desc = ", ".join(f"{k} has {n}" for k, n in lengths.items())
        raise InputError(f"{where}: lists of different lengths ({desc}); give a number, not a list, "
                         f"for a value that applies to every joint")
    return next(iter(lengths.values()), 1)


def parse_delta(value, where: str, n: Optional[int] = None):
    """Validate a delta value: a positive number, a list of them, or ``"auto"``."""
    if isinstance(value, str):
        if value.strip().lower() == "auto":
            return "auto"
        try:
            value = float(value)
        except ValueError:
            raise InputError(f"{where}: expected a number, a list of numbers or 'auto', got {value!r}") from None
    vec = _vector(value, where)
    scalar = not isinstance(value, (list, tuple))
    if n is not None and not (scalar or len(vec) == n):
        plural = "" if len(vec) == 1 else "s"
        raise InputError(f"{where}: {len(vec)} value{plural} for {n} joints (a number, not a list, applies to "
                         f"every joint)")
    return np.array(vec if n is None or len(vec) == n else vec * n, dtype=float)


def gains_from_dict(data, source: str = "<memory>", controller: Optional[str] = None) -> GainSet:
    """Validate a parsed gains mapping; ``controller`` (from the command line) must agree."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping with keys controller, gains (and optionally delta)")
    extra = unknown_keys(data, ALLOWED_TOP)
    if extra:
        raise InputError(f"{source}: unknown key(s) {', '.join(extra)}; allowed: {', '.join(ALLOWED_TOP)}")
    for key in ("controller", "gains"):
        if key not in data:
            raise InputError(f"{source}: missing key '{key}'")
    name = data["controller"]
    if not isinstance(name, str) or name.lower() not in LAWS:
        raise InputError(f"{source}: controller: unknown controller {name!r}; choose one of {', '.join(LAWS)}")
    name = name.lower()
    if controller is not None and controller.lower() != name:
        raise InputError(f"{source}: the file is for controller '{name}' but --controller {controller} was given")
    law = LAWS[name]
    raw = data["gains"]
    if not isinstance(raw, dict):
        raise InputError(f"{source}: gains: expected a mapping of gain name to list, got {type(raw).__name__}")
    missing = [g for g in law.gain_names if g not in raw]
    if missing:
        raise InputError(f"{source}: gains: missing {', '.join(missing)} for controller '{name}'")
    unknown = [str(g) for g in raw if g not in law.gain_names]
    if unknown:
        raise InputError(f"{source}: gains: unknown gain(s) {', '.join(unknown)} for controller '{name}' "
                         f"(expected {', '.join(law.gain_names)})")
    values = {g: _vector(raw[g], f"{source}: gains.{g}") for g in law.gain_names}
    n = _broadcast(values, f"{source}: gains", [g for g in law.gain_names if not isinstance(raw[g], (list, tuple))])
    gains = {g: np.array(v * n if len(v) == 1 else v, dtype=float) for g, v in values.items()}
    delta = None
    if "delta" in data and data["delta"] is not None:
        delta = parse_delta(data["delta"], f"{source}: delta", n)
    robot = None if data.get("robot") is None else read_record(data["robot"], f"{source}: robot")
    if data.get("bracket") is not None:
        _check_bracket(data["bracket"], f"{source}: bracket", n)
    gs = GainSet(name, gains, delta, source, robot)
    if name == "ntsmc":
        _check_ntsmc(gs)
    return gs


def _check_bracket(block, where: str, n: int) -> None:
    """The ``bracket`` block: lists of ``n`` values, ends positive or null, proven below refuted."""
    keys = ("proven", "refuted", "refuted_by")
    if not isinstance(block, dict) or set(block) != set(keys):
        raise InputError(f"{where}: expected a mapping with exactly the keys {', '.join(keys)}")
    for k in keys:
        if not isinstance(block[k], list) or len(block[k]) != n:
            raise InputError(f"{where}.{k}: expected a list of {n} value(s), one per joint")
    ends = {k: [None if v is None else _number(v, f"{where}.{k}[{i}]") for i, v in enumerate(block[k])]
            for k in ("proven", "refuted")}
    for i, (p, r, by) in enumerate(zip(ends["proven"], ends["refuted"], block["refuted_by"])):
        if by is not None and by not in REFUTED_BY:
            raise InputError(f"{where}.refuted_by[{i}]: expected one of {', '.join(REFUTED_BY)} or null")
        if (by is None) != (r is None):
            raise InputError(f"{where}: joint {i + 1}: refuted and refuted_by must be both null or both given")
        if p is not None and r is not None and not p < r:
            raise InputError(f"{where}: joint {i + 1}: the proven end {p:g} is not below the refuted end {r:g}")


def _check_ntsmc(gs: GainSet) -> None:
    o1, o2 = gs.gains["omega1"], gs.gains["omega2"]
    if np.any(o2 <= 1) or np.any(o2 >= 2):
        raise InputError(f"{gs.source}: gains.omega2: NTSMC needs 1 < omega2 < 2, got {o2.tolist()}")
    if np.any(o1 >= 1):
        raise InputError(f"{gs.source}: gains.omega1: NTSMC needs 0 < omega1 < 1, got {o1.tolist()}")


def load_gains(path, controller: Optional[str] = None) -> GainSet:
    """Load and validate a gains file.

    Parameters
    ----------
    path : str or Path
        YAML file in the format of this module's docstring.
    controller : str, optional
        Controller named on the command line; it must agree with the file.

    Raises
    ------
    InputError
        With one line naming the file and the problem.
    """
    return gains_from_dict(read_yaml(path, "gains file"), str(path), controller)


def save_gains(gs: GainSet, path, header: Optional[str] = None, bracket: Optional[dict] = None) -> None:
    """Write a gains file (atomically: a temporary file renamed into place); ``header`` becomes comments;
    ``bracket``: the file's ``bracket`` block (validated like a file read)."""
    lines = "".join(f"# {line}\n" for line in (header or "").splitlines())
    data = gs.to_yaml_dict()
    if bracket is not None:
        _check_bracket(bracket, f"{path}: bracket", gs.n_joints)
        data["bracket"] = {k: [None if v is None else (v if isinstance(v, str) else float(v)) for v in vals]
                           for k, vals in bracket.items()}
    atomic_write(path, lines + yaml.safe_dump(data, sort_keys=False))
