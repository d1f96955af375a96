"""``exo-verify``: the command line.

``exo-verify --controller dic --gains gains.yaml`` verifies a gains file (the default
action).  Other jobs are subcommands: ``model``, ``codegen``, ``simulate``, ``check``
and the ones registered in :data:`SUBCOMMANDS`.

Exit status: 0 success (every joint certified, for verification), 1 a negative
verdict, 2 unusable input (one line on stderr naming the problem, no traceback).

Each subcommand lives in its own module of this package and exposes
``add_arguments(parser)`` and ``run(args) -> int``.  This layer holds no CasADi
symbols: it parses options and calls the library.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import InputError
from . import options

#: subcommand name -> (module in exo_verify.cli, one-line help)
SUBCOMMANDS = {
    "verify": ("verify", "verify a gains file (the default action)"),
    "model": ("model", "print the symbolic model summary or its LaTeX"),
    "codegen": ("codegen", "write C code of the model functions (with --gains: the controller step too)"),
    "simulate": ("simulate", "closed-loop simulation of the robot (--robot; default: the shipped exoskeleton)"),
    "check": ("check", "check a certificate file: replay its recorded proof with the independent checker"),
    "bracket": ("bracket", "only the Delta bracket of every joint: largest proven and smallest refuted Delta"),
    "search": ("search", "synthesise gains certified for a Delta"),
    "map": ("region_map", "map the certified region in the (k1, k2) plane"),
    "report": ("report", "Delta, synthesised and paper gains, verdicts and metrics in one Markdown report"),
    "robot": ("robot", "robot-level verdict: region of attraction and settling-time bound on the uncertain robot"),
    "selftest": ("selftest", "IEEE 1788 (ITF1788) test vectors against both interval cores, and the float platform"),
}


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors become InputError (one line, exit 2)."""

    def error(self, message):
        # main() prefixes "exo-verify: error:"; only a subcommand's name is added here
        sub = self.prog[len("exo-verify"):].strip()
        raise InputError(f"{sub}: {message}" if sub else message)


def _module(name: str):
    return importlib.import_module(f"exo_verify.cli.{SUBCOMMANDS[name][0]}")


def build_parser(name: str) -> argparse.ArgumentParser:
    """The parser of subcommand ``name``."""
    prog = "exo-verify" if name == "verify" else f"exo-verify {name}"
    parser = _Parser(prog=prog, description=SUBCOMMANDS[name][1])
    _module(name).add_arguments(parser)
    return parser


def _top_help() -> str:
    lines = ["usage: exo-verify [--controller C --gains FILE ...] | exo-verify SUBCOMMAND ...", "",
             "subcommands:"]
    lines += [f"  {k:10s} {h}" for k, (_, h) in SUBCOMMANDS.items()]
    lines += ["", "exo-verify --help-verify (or exo-verify verify --help) lists the verification options;",
              "exo-verify SUBCOMMAND --help lists a subcommand's options."]
    return "\n".join(lines)


#: exit status of an unexpected failure (0 and 1 are verdicts, 2 unusable input)
INTERNAL_ERROR = 3


def _interrupted() -> int:
    from . import interrupt

    interrupt.say()
    return interrupt.STATUS


def main(argv=None) -> int:
    """Entry point of the ``exo-verify`` console script; returns the exit status."""
    from . import interrupt

    interrupt.reset()
    if argv is None:   # a command-line run (not a call from Python): Ctrl-C stops it within seconds
        interrupt.watch()
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] in ("-h", "--help") and len(argv) == 1:
            print(_top_help())
            return 0
        if argv and argv[0] == "--help-verify":
            argv = ["--help"]
        if argv and not argv[0].startswith("-") and argv[0] not in SUBCOMMANDS:
            raise InputError(f"unknown subcommand '{argv[0]}' (subcommands: {', '.join(SUBCOMMANDS)}; "
                             f"verification is the default: exo-verify --controller C --gains FILE)")
        name = argv[0] if argv and argv[0] in SUBCOMMANDS else "verify"
        rest = argv[1:] if argv and argv[0] == name else argv
        parser = build_parser(name)
        try:
            args = parser.parse_args(rest)
        except SystemExit as exc:  # --help
            return int(exc.code or 0)
        options.resolve_robot(args)
        status = _module(name).run(args)
        if interrupt.interrupted():   # a library that swallowed Ctrl-C: no verdict from an interrupted run
            return _interrupted()
        sys.stdout.flush()
        for note in options.notes_after_run(args):   # e.g. a gains file of another robot, accepted
            print(note, file=sys.stderr)
        return int(status)
    except InputError as exc:
        if interrupt.interrupted():   # a failure Ctrl-C caused (e.g. in a library) is the interruption
            return _interrupted()
        print(f"exo-verify: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (e.g. `| head`): the report was not delivered
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print("exo-verify: output pipe closed before the report was complete", file=sys.stderr)
        return 141  # never 0: a verdict that could not be written is not a success
    except OSError as exc:  # a file could not be read or written: unusable input, one line
        if interrupt.interrupted():
            return _interrupted()
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"exo-verify: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return _interrupted()
    except Exception as exc:  # noqa: BLE001 -- never 0 or 1: those are verdicts
        if interrupt.interrupted():
            return _interrupted()
        cause = str(exc).splitlines()[0] if str(exc) else ""
        print(f"exo-verify: internal error ({type(exc).__name__}{': ' + cause if cause else ''}); "
              f"exit status {INTERNAL_ERROR}, not a verdict -- please report it with the command line",
              file=sys.stderr)
        return INTERNAL_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
