"""``exo-verify --controller dic --gains gains.yaml``: the default action (Lyapunov verification).

Exit status: 0 when every joint reaches the level asked by ``--require`` (``proof``, the
default: every joint "proven"; ``numeric``: "proven" or "numerically verified"), 1 when any
joint does not, 2 for unusable input (one line on stderr).  NTSMC gains have no Lyapunov
analysis (the paper gives none): that request is unusable input (exit 2, use
``exo-verify simulate``).  This layer holds no CasADi symbols.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from ..errors import InputError
from ..gains import load_gains, parse_delta

FAMILY_CHOICES = ("paper", "gf4", "gf5", "gf6", "auto")


def add_arguments(parser) -> None:
    parser.add_argument("--controller", choices=("dic", "3sta", "ntsmc"),
                        help="controller of the gains file (must agree with the file)")
    parser.add_argument("--gains", required=True, help="gains file (YAML)")
    parser.add_argument("--delta", help="bound on |d f/dt| in rad/s^3: a number, a comma list (one per joint) "
                                        "or 'auto' (estimated by simulation); overrides the file")
    parser.add_argument("--family", default="auto",
                        help="Lyapunov candidate family: paper, gf4, gf5, gf6 or auto (paper first, then larger)")
    parser.add_argument("--require", default="proof", help="exit 0 only if every joint is 'proof' (proven) "
                                                           "or 'numeric' (numerically verified or proven)")
    parser.add_argument("--json", action="store_true", help="machine-readable report on stdout")
    parser.add_argument("--certificate", metavar="OUT.json", help="write the coefficients and evidence of "
                                                                   "every certified joint")
    parser.add_argument("--simulate", action="store_true", help="also simulate the exoskeleton with these gains")
    parser.add_argument("--no-largest-delta", action="store_true",
                        help="skip the bisection for the largest certifiable Delta")
    parser.add_argument("--proof-time", type=float, default=30.0, help="time limit of each interval proof (s)")


def _progress(quiet: bool):
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if not quiet:
            print(f"exo-verify [{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)
    return say


def _deltas(args, gs):
    raw = args.delta if args.delta is not None else gs.delta
    if raw is None:
        raise InputError(f"{gs.source}: no delta: give --delta or put 'delta' in the gains file")
    if isinstance(raw, str):
        if "," in raw:
            raw = [_float(v, "--delta") for v in raw.split(",")]
        elif raw.strip().lower() != "auto":
            raw = _float(raw, "--delta")
        d = parse_delta(raw, "--delta", gs.n_joints)
    else:
        d = raw
    if isinstance(d, str):  # auto
        try:
            from ..simulate.delta import estimate_delta
        except ImportError as exc:
            raise InputError(f"--delta auto needs exo_verify.simulate.delta ({exc})") from None
        deltas, basis = estimate_delta()
        deltas = np.asarray(deltas, float)
        if deltas.shape[0] != gs.n_joints:
            raise InputError(f"--delta auto: the model has {deltas.shape[0]} joints, the gains file {gs.n_joints}")
        return deltas, f"estimated: {basis}"
    return np.asarray(d, float), ("--delta" if args.delta is not None else f"{gs.source}: delta")


def _float(text, where):
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{where}: expected a number, got {text!r}") from None


def _check_options(args):
    if args.family not in FAMILY_CHOICES:
        raise InputError(f"--family: unknown family {args.family!r}; choose one of {', '.join(FAMILY_CHOICES)}")
    if args.require not in ("proof", "numeric"):
        raise InputError(f"--require: expected 'proof' or 'numeric', got {args.require!r}")
    if not (args.proof_time > 0 and np.isfinite(args.proof_time)):
        raise InputError(f"--proof-time: must be positive, got {args.proof_time}")
    if args.certificate:
        from ..validation import check_output_file

        check_output_file(args.certificate, "--certificate")


def proof_available() -> tuple:
    """(available, note) for helper C's interval proof module."""
    try:
        from ..lyapunov import interval_proof  # noqa: F401
        return True, "interval proof available"
    except Exception as exc:  # noqa: BLE001
        return False, f"interval proof unavailable ({type(exc).__name__}); verdicts stop at 'numerically verified'"


def _certificate_entries(reports):
    entries = []
    for r in reports:
        if not r.certified:
            continue
        entries.append({"joint": r.joint, "controller": r.controller, "gains": r.gains, "delta": r.delta,
                        "family": r.family, "terms": r.terms, "coefficients": r.coefficients,
                        "proof": r.proof if (r.proof is not None and getattr(r.proof, "proven", False)) else None,
                        "evidence": {"verdict": r.verdict, "rests_on": r.rests_on, "search": r.search,
                                     "dense_recheck": r.dense, "largest_delta": r.largest_delta,
                                     "largest_delta_basis": r.largest_delta_basis}})
    return entries


def run(args) -> int:
    _check_options(args)
    gs = load_gains(args.gains, args.controller)
    if gs.controller == "ntsmc":
        raise InputError(f"{gs.source}: no Lyapunov analysis for NTSMC (the paper gives none); "
                         f"use 'exo-verify simulate' for these gains")
    deltas, delta_basis = _deltas(args, gs)
    from ..lyapunov.verify import check_range, format_table, verify_gainset

    for j in range(gs.n_joints):
        check_range(gs.controller, gs.joint(j), float(deltas[j]), j + 1)
    if args.simulate:
        from ..simulate.experiments import check_joint_count
        from ..symbolic_model import build_model

        check_joint_count(gs, build_model())

    say = _progress(False)
    available, note = proof_available()
    say(f"{gs.n_joints} joint(s), controller {gs.controller}, family {args.family}, Delta from {delta_basis}")
    if not available:
        say(note)
    reports = verify_gainset(gs, deltas, family=args.family, use_proof=available,
                             bisect=not args.no_largest_delta, progress=say, proof_time=args.proof_time)
    levels = ("proven",) if args.require == "proof" else ("proven", "numerically verified")
    status = 0 if all(r.verdict in levels for r in reports) else 1
    sim = None
    if args.simulate:
        try:
            from ..simulate.experiments import simulate_gains
        except ImportError as exc:
            raise InputError(f"--simulate needs exo_verify.simulate.experiments ({exc})") from None
        say("simulating the exoskeleton with these gains")
        sim = simulate_gains(gs)
    if args.certificate:
        from ..lyapunov.certificate import write_certificate
        entries = _certificate_entries(reports)
        if entries:
            write_certificate(args.certificate, entries)
            say(f"certificate of joint(s) {', '.join(str(e['joint']) for e in entries)} of {len(reports)} "
                f"written to {args.certificate}")
        else:
            say(f"no joint certified: no certificate written to {args.certificate}")
    if args.json:
        out = {"format": "exo-verify-report/1", "controller": gs.controller, "gains_file": gs.source,
               "delta_source": delta_basis, "family": args.family, "require": args.require,
               "proof": note, "exit_status": status, "joints": [r.to_json() for r in reports]}
        if sim is not None:
            out["simulation"] = sim.metrics
        print(json.dumps(out, indent=2, default=str))
    else:
        print(f"exo-verify: {gs.controller} gains from {gs.source}; Delta from {delta_basis}; {note}")
        print("verdicts: proven = interval proof; numerically verified = LP + exchange + dense re-check "
              "(NOT a proof); not certified = family too small (says nothing about stability); "
              "refuted = necessary condition or adversarial simulation")
        print(format_table(reports))
        print(f"required level: {args.require} -> exit {status}")
        if sim is not None:
            print()
            print(sim.format_table())
    return status
