"""Options shared by several subcommands, defined once (names, defaults, help, validation).

Defaults come from :mod:`exo_verify.defaults`; every validation failure is an
:class:`~exo_verify.errors.InputError` (one line, exit status 2).
"""

from __future__ import annotations

import argparse
import math

from ..defaults import (
    DURATION,
    FAMILIES_EXTRA,
    FAMILY_ORDER,
    PROOF_MAX_BOXES,
    PROOF_MIN_WIDTH,
    PROOF_TIME_LIMIT,
    SAMPLE_PERIOD,
)
from ..errors import InputError

FAMILY_CHOICES = (*FAMILY_ORDER, *FAMILIES_EXTRA, "auto")
REQUIRE_CHOICES = ("proof", "numeric")


def add_delta(parser, required: bool = False, default=None) -> None:
    parser.add_argument("--delta", required=required, default=default,
                        help="bound on |d f/dt| in rad/s^3: a number, a comma list (one per joint) or 'auto' "
                             "(estimated along the tracking scenario over sampled plants)")


def add_family(parser) -> None:
    parser.add_argument("--family", default="auto",
                        help=f"Lyapunov candidate family: {', '.join(FAMILY_CHOICES[:-1])} or auto "
                             f"({', '.join(FAMILY_ORDER)} in turn)")


def add_require(parser) -> None:
    parser.add_argument("--require", default="proof", help="exit 0 only if every joint is 'proof' (proven) "
                                                           "or 'numeric' (numerically verified or proven)")


def add_proof_budget(parser) -> None:
    parser.add_argument("--proof-boxes", type=int, default=PROOF_MAX_BOXES, metavar="N",
                        help=f"interval proof budget per joint, in boxes (default {PROOF_MAX_BOXES}); "
                             f"deterministic: the same verdict on any machine")
    parser.add_argument("--proof-time", type=float, default=PROOF_TIME_LIMIT, metavar="S",
                        help="optional wall-time safety net per proof in s (default off); a verdict it stops "
                             "says so, and may differ between machines")


def controllers(lyapunov: bool = False) -> tuple:
    """The controllers ``--controller`` names: every control law (:data:`exo_verify.controllers.LAWS`), or
    with ``lyapunov`` those with a Lyapunov analysis (:data:`exo_verify.lyapunov.closed_loop.CONTROLLERS`)."""
    from ..controllers import LAWS
    from ..lyapunov.closed_loop import CONTROLLERS

    return CONTROLLERS if lyapunov else tuple(LAWS)


#: what ``--controller`` means where it names the controller of a gains file
OF_THE_GAINS_FILE = "controller of the gains file (must agree with the file)"


def add_controller(parser, lyapunov: bool = False, required: bool = False, also: tuple = (),
                   meaning: str = OF_THE_GAINS_FILE, checked_at_parse: bool = True) -> None:
    """``--controller``: one of :func:`controllers` (``lyapunov``: dic or 3sta) or of ``also``.

    ``checked_at_parse=False``: argparse takes any name and the command refuses the others itself,
    with its own message (the choices are only named in the help)."""
    names = (*controllers(lyapunov), *also)
    if checked_at_parse:
        parser.add_argument("--controller", required=required, choices=names, help=meaning)
    else:
        parser.add_argument("--controller", required=required, help=f"{meaning}: {' or '.join(names)}")


def _only_with(option: str) -> str:
    return f"with {option}: " if option else ""


def add_scenario(parser, only_with: str = "", checked_at_parse: bool = True) -> None:
    """``--scenario``: one of :data:`exo_verify.simulate.scenarios.SCENARIOS` (``only_with``: the option
    it needs; ``checked_at_parse=False``: the command refuses an unknown name itself)."""
    from ..simulate.scenarios import SCENARIOS

    named = "" if checked_at_parse else f": {', '.join(SCENARIOS)}"   # argparse lists its choices itself
    parser.add_argument("--scenario", default="tracking", choices=SCENARIOS if checked_at_parse else None,
                        help=f"{_only_with(only_with)}desired trajectory{named} "
                             f"(default tracking: section 4.1, eq. 30)")


def add_compensation(parser, only_with: str = "") -> None:
    parser.add_argument("--compensation", action="store_true",
                        help=_only_with(only_with) + "3-STA/DIC: torque M_nom u + C_nom dq + G_nom instead of "
                                                     "M_nom u (eq. 7; default off)")


def add_no_disturbance(parser, only_with: str = "") -> None:
    parser.add_argument("--no-disturbance", action="store_true",
                        help=_only_with(only_with) + "switch off the disturbance of eq. 31")


def add_torque_limit(parser) -> None:
    parser.add_argument("--torque-limit", type=float, metavar="NM",
                        help="actuator saturation |tau| <= NM (default none)")


#: the option that freezes joints of a URDF robot (on top of its side file's ``freeze``)
FREEZE_OPTION = "--freeze-joints"


def add_robot(parser) -> None:
    """``--robot FILE`` and ``--freeze-joints NAME=VALUE,...`` (:func:`resolve_robot` applies it)."""
    parser.add_argument("--robot", metavar="FILE",
                        help="robot file: YAML (dh or mdh) or URDF (*.urdf) (default: the shipped 5-DOF exoskeleton)")
    parser.add_argument(FREEZE_OPTION, metavar="NAME=VALUE,...",
                        help="with a URDF --robot: joints frozen at a value (rad, or m for prismatic joints), on top "
                             "of the freeze key of its side file; a joint that mimics a frozen one is frozen with it "
                             "(docs/howto-own-robot.md)")


def parse_freeze(text: str) -> dict:
    """{name: value} of ``NAME=VALUE,...`` (InputError naming the option and the item)."""
    out = {}
    for item in text.split(","):
        name, sep, value = (part.strip() for part in item.partition("="))
        if not sep or not name or not value:
            raise InputError(f"{FREEZE_OPTION}: expected NAME=VALUE items separated by commas, got {item.strip()!r}")
        if name in out:
            raise InputError(f"{FREEZE_OPTION}: joint {name!r} given twice")
        try:
            out[name] = float(value)
        except ValueError:
            raise InputError(f"{FREEZE_OPTION}: {name}: expected a number, got {value!r}") from None
    return out


def resolve_robot(args) -> None:
    """With ``--freeze-joints``: ``args.robot`` becomes the loaded description of ``--robot`` with those
    joints frozen (every command takes a description where it takes a robot file; records, worker jobs
    and robot certificates carry its frozen joints)."""
    text = getattr(args, "freeze_joints", None)
    if text is None:
        return
    freeze = parse_freeze(text)
    if args.robot is None:
        raise InputError(f"{FREEZE_OPTION}: needs --robot FILE (a URDF); the shipped exoskeleton has no joint "
                         f"to freeze")
    from ..symbolic_model import load_robot

    args.robot = load_robot(args.robot, freeze=freeze, origin=FREEZE_OPTION)


def add_accept_other_robot(parser) -> None:
    """``--accept-other-robot``: use a file whose robot record names another robot (a note says so)."""
    from ..robot_identity import ACCEPT_OPTION

    parser.add_argument(ACCEPT_OPTION, action="store_true",
                        help="use a gains file or certificate that records another robot than the one used here "
                             "(default: refused, exit 2); a note on stderr names both robots")


#: the attribute of the parsed options holding the notes printed on stderr after a completed run
NOTES = "notes_after_run"


def check_robot_record(args, recorded, source: str) -> None:
    """Compare the robot record of the file ``source`` with ``--robot`` (the shipped robot without
    it): InputError (exit 2, one line naming both) on a mismatch unless ``--accept-other-robot``;
    a note when it is accepted or the file has no record, printed on stderr once the command has
    completed (:func:`notes_after_run`: an exit 2 stays one line)."""
    from ..lyapunov.robot_record import check_record

    note = check_record(recorded, getattr(args, "robot", None), source, args.accept_other_robot)
    if note:
        setattr(args, NOTES, [*getattr(args, NOTES, []), note])


def notes_after_run(args) -> list:
    """The notes :func:`check_robot_record` kept for the end of the run."""
    return list(getattr(args, NOTES, []))


def robot_model(args, gainset, simulates: bool = False):
    """The model of ``--robot`` for a command that reads a gains file (with ``simulates``, the shipped
    robot's without it), or None when nothing uses a robot (``--delta auto`` then builds the shipped one).

    A gains file whose joint count is neither 1 nor the robot's is refused here, before any work."""
    if args.robot is None and not simulates:
        return None
    from ..simulate.experiments import check_joint_count
    from ..symbolic_model import build_model

    model = build_model(args.robot)
    check_joint_count(gainset, model)
    return model


def named_robot(args, n: int, model=None):
    """The robot whose joint names label a per-joint output: ``model``'s, else ``--robot``'s (the
    shipped robot without it), when it has ``n`` joints; None otherwise (a gains file of another
    joint count is listed by joint number only).

    Parameters
    ----------
    args : argparse.Namespace with ``robot``
    n : int or None, the number of joints listed (None: any)
    model : Model, optional (already built: its robot is used)

    Returns
    -------
    RobotDescription or None
    """
    from ..symbolic_model.robot_file import load_robot

    robot = model.robot if model is not None else load_robot(getattr(args, "robot", None))
    return robot if n is None or robot.n == n else None


def with_name(entry: dict, robot) -> dict:
    """``entry`` (a JSON dict with a 1-based ``joint``) with the joint's ``name`` in ``robot`` right after
    it; unchanged when ``robot`` is None."""
    if robot is None:
        return entry
    out = {}
    for key, value in entry.items():
        out[key] = value
        if key == "joint":
            out["name"] = robot.joint_names[value - 1]
    return out


def add_progress(parser) -> None:
    parser.add_argument("--no-progress", action="store_true", help="no progress display on stderr")


class _Removed(argparse.Action):
    """A removed option: passing it is unusable input, one line saying what to use instead."""

    def __init__(self, option_strings, dest, instead: str, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=argparse.SUPPRESS,
                         **kwargs)
        self.instead = instead

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string}: this option was removed; {self.instead}")


def add_removed(parser, flag: str, instead: str) -> None:
    """``flag`` is no longer an option: passing it exits 2 with one line, ``instead`` (not in --help)."""
    parser.add_argument(flag, action=_Removed, instead=instead)


def check_family(family: str) -> None:
    if family not in FAMILY_CHOICES:
        raise InputError(f"--family: unknown family {family!r}; choose one of {', '.join(FAMILY_CHOICES)}")


def check_require(require: str) -> None:
    if require not in REQUIRE_CHOICES:
        raise InputError(f"--require: expected 'proof' or 'numeric', got {require!r}")


def proof_budget(args):
    """The :class:`~exo_verify.lyapunov.ProofBudget` of ``--proof-boxes`` / ``--proof-time``."""
    from ..lyapunov.proof import ProofBudget

    if args.proof_boxes < 1:
        raise InputError(f"--proof-boxes: must be a positive number of boxes, got {args.proof_boxes}")
    t = args.proof_time
    if t is not None and not (t > 0 and math.isfinite(t)):
        raise InputError(f"--proof-time: must be a positive number of seconds, got {t}")
    return ProofBudget(max_boxes=args.proof_boxes, min_width=PROOF_MIN_WIDTH, time_limit=t)


def add_bracket(parser, help: str) -> None:
    """``--bracket``: also compute the Delta bracket (off by default, on every command that has it)."""
    parser.add_argument("--bracket", action="store_true", help=help)


def add_synthesis_options(parser) -> None:
    """Options shared by ``search`` and ``report``."""
    add_family(parser)
    parser.add_argument("--objective", default="torque", help="torque | rmse | margin (default torque)")
    add_require(parser)
    parser.add_argument("--duration", type=float, default=DURATION, help="tracking-scenario length, s (default 10)")
    add_bracket(parser, "also bracket the Delta of the synthesised gains (per joint: the largest Delta proven and "
                        "the smallest refuted, how much perturbation the gains tolerate); its proofs can take "
                        "many times the search itself (docs/synthesis-guide.md)")
    add_robot(parser)
    add_progress(parser)


def check_synthesis_options(args) -> None:
    """Validate the options of :func:`add_synthesis_options` and ``--controller``."""
    from ..simulate.loop import n_steps_for
    from ..synthesis.gain_search import OBJECTIVES

    if args.controller not in controllers(lyapunov=True):
        raise InputError(f"--controller {args.controller}: gain synthesis needs a Lyapunov analysis (dic or 3sta)")
    check_family(args.family)
    check_require(args.require)
    if args.objective not in OBJECTIVES:
        raise InputError(f"--objective {args.objective}: choose torque, rmse or margin")
    n_steps_for(args.duration, SAMPLE_PERIOD)  # the same limits as `exo-verify simulate`


def add_dask(parser, what: str = "the jobs") -> None:
    """``--dask ADDRESS|local`` and ``--dask-timeout S`` (:mod:`exo_verify.distributed`)."""
    from ..distributed import DEFAULT_TIMEOUT

    parser.add_argument("--dask", metavar="ADDRESS",
                        help=f"run {what} on a Dask cluster: a scheduler address (tcp://host:8786) or 'local' "
                             f"(a LocalCluster of worker processes on this machine); needs exo-verify[dask]. "
                             f"Same results as the local pool; a lost worker costs its jobs a retry")
    parser.add_argument("--dask-timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help=f"with --dask: seconds to wait for the scheduler (and a first worker) to answer "
                             f"(default {DEFAULT_TIMEOUT:g}); then exit 2")


def check_dask(args) -> None:
    """Validate ``--dask-timeout`` (the address is checked when connecting)."""
    from ..distributed import check_timeout

    check_timeout(args.dask_timeout)
    if args.dask is not None and not args.dask.strip():
        raise InputError("--dask: expected a scheduler address (tcp://host:port) or 'local'")


def dask_pool(args):
    """Context manager: the :class:`~exo_verify.distributed.DaskPool` of ``--dask``, or None without it.

    Connects (or starts the local cluster) on entry -- call it after every other option and
    output file has been checked -- and closes the client on exit.
    """
    from contextlib import nullcontext

    from ..distributed import dask_pool as connect

    check_dask(args)
    if args.dask is None:
        return nullcontext(None)
    return connect(args.dask, args.dask_timeout)
