"""``exo-verify simulate``: closed-loop simulation of the paper's experiments.

    exo-verify simulate --controller 3sta --gains examples/gains/table1_3sta.yaml --scenario tracking
    exo-verify simulate --controller all --scenario tracking            # the paper's gains (Tables 1, 2)
    exo-verify simulate --controller all --gains a.yaml --gains b.yaml  # several files side by side

With ``--controller all`` the ``--gains`` option may be omitted (the paper's own gains of
Tables 1 and 2 are used: the numbers of examples/gains/table1_3sta.yaml, table1_dic.yaml and
table2_ntsmc.yaml, held in :mod:`exo_verify.paper`) or given several times (each file names its
controller; the files are simulated side by side in the order given).  With one controller exactly one
``--gains`` file is needed and its controller must match.

    exo-verify simulate --controller dic --gains examples/gains/table1_dic.yaml --accuracy --plant nominal

A gains file that records another robot than ``--robot`` (the shipped robot without it) is refused
unless ``--accept-other-robot`` (exo_verify.robot_identity).

``--accuracy`` measures the sampled-data accuracy instead (:mod:`exo_verify.simulate.accuracy`): the
steady |e1|, |e2| at each sample period of ``--sample-periods`` and their fitted exponents in h.
"""

from __future__ import annotations

import math
from pathlib import Path

from . import options


def add_arguments(parser):
    options.add_controller(parser, required=True, also=("all",),
                           meaning="controller to simulate, or all three side by side")
    parser.add_argument("--gains", metavar="FILE", action="append",
                        help="gains file (repeatable with --controller all; default there: the paper's Tables 1 and 2)")
    options.add_scenario(parser)
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="simulated time in s (default 10: more than twice the paper's slowest settling time)")
    options.add_robot(parser)
    parser.add_argument("--plot", metavar="DIR",
                        help="write PNG figures like the paper's Figs. 2-6 into DIR, named after the scenario "
                             "(<scenario>_q.png, _errors.png, _torques.png; <scenario>.png for the exercises)")
    parser.add_argument("--csv", metavar="FILE", help="write the full time series as CSV")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON instead of tables")
    parser.add_argument("--plant", default="sampled", choices=["sampled", "nominal"],
                        help="true plant: one drawn from the uncertainty set (default) or the exact model")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampled plant(s) and noise (default 0)")
    parser.add_argument("--integrator", default="rk4", choices=["rk4", "cvodes", "idas"],
                        help="plant integrator between samples (default rk4, compiled; cvodes/idas: reference)")
    parser.add_argument("--substeps", type=int, default=None,
                        help="RK4 steps per sample (default 1; 4 with --accuracy)")
    options.add_compensation(parser)
    options.add_no_disturbance(parser)
    options.add_torque_limit(parser)
    parser.add_argument("--quantisation", type=float, default=0.0, metavar="RAD",
                        help="encoder step in rad (default 0: exact positions)")
    parser.add_argument("--noise", type=float, nargs=2, default=(0.0, 0.0), metavar=("SQ", "SDQ"),
                        help="measurement noise std of q (rad) and dq (rad/s) (default 0 0)")
    parser.add_argument("--band", type=float, default=None, metavar="RAD",
                        help="settling band: settling time = last time |e| > RAD (default 0.01 rad)")
    parser.add_argument("--delta", action="store_true",
                        help="also estimate the Delta the robot produces along the scenario (rad/s^3 per joint)")
    parser.add_argument("--monte-carlo", type=int, metavar="N",
                        help="also run N plants sampled from the uncertainty set (RMSE and max torque distributions)")
    parser.add_argument("--accuracy", action="store_true",
                        help="3-STA/DIC: measure the steady |e1|, |e2| at several sample periods and fit their "
                             "exponents in h (theory: h^3, h^2); default duration 4 periods of the scenario")
    parser.add_argument("--sample-periods", type=float, nargs="+", metavar="S", default=None,
                        help="with --accuracy: the sample periods in s (default 0.001 0.0005 0.00025)")
    options.add_accept_other_robot(parser)
    options.add_progress(parser)
    options.add_dask(parser, "the Monte Carlo plants (with --monte-carlo)")


def _load(args, path, controller=None):
    """A gains file whose robot record was compared with --robot (exo_verify.robot_identity)."""
    from ..gains import load_gains

    gs = load_gains(path, controller)
    options.check_robot_record(args, gs.robot, gs.source)
    return gs


def _gainsets(args):
    from ..errors import InputError

    files = args.gains or []
    if args.controller != "all":
        if len(files) != 1:
            raise InputError(f"--controller {args.controller} needs exactly one --gains FILE (got {len(files)})")
        return [_load(args, files[0], args.controller)]
    if not files:  # the paper's own gains (Tables 1 and 2), the numbers of the shipped example files
        from ..paper import paper_gainset

        return [paper_gainset(c) for c in ("3sta", "dic", "ntsmc")]
    return [_load(args, f) for f in files]


def _options(args, substeps: int = 1):
    """LoopOptions from the command line; ``substeps`` when --substeps is not given."""
    from ..errors import InputError
    from ..simulate.loop import LoopOptions

    for name in ("duration", "band", "torque_limit"):
        v = getattr(args, name)
        if v is not None and not (v > 0 and math.isfinite(v)):
            raise InputError(f"--{name.replace('_', '-')} must be a positive number, got {v}")
    if args.monte_carlo is not None and args.monte_carlo < 1:
        raise InputError(f"--monte-carlo must be a positive number of plants, got {args.monte_carlo}")
    substeps = substeps if args.substeps is None else args.substeps
    opts = LoopOptions(integrator=args.integrator, substeps=substeps, compensation=args.compensation,
                       disturbance=not args.no_disturbance, torque_limit=args.torque_limit,
                       quantisation=args.quantisation, noise_std=tuple(args.noise), seed=args.seed)
    opts.check()
    return opts


def _check_outputs(args):
    from ..errors import InputError

    if args.plot and Path(args.plot).exists() and not Path(args.plot).is_dir():
        raise InputError(f"--plot {args.plot}: exists and is not a directory")
    if args.csv:
        from ..validation import check_output_file

        check_output_file(args.csv, "--csv")


def _accuracy_gainsets(args) -> tuple:
    """(3-STA/DIC gain sets, notes): with --controller all, NTSMC is skipped with a note."""
    from ..errors import InputError

    gainsets, notes = [], []
    for gs in _gainsets(args):
        if args.controller == "all" and gs.controller == "ntsmc":
            notes.append(f"{gs.source}: NTSMC skipped: it is not a third-order sliding mode (no h^3, h^2 prediction)")
        else:
            gainsets.append(gs)
    if not gainsets:
        raise InputError("--accuracy: no 3-STA or DIC gains to measure (NTSMC is not a third-order sliding mode)")
    return gainsets, notes


def _run_accuracy(args) -> int:
    """``--accuracy``: a table (or JSON under ``accuracy``) per 3-STA/DIC gains set; --controller all skips NTSMC."""
    import json

    from ..errors import InputError
    from ..progress import ProgressBar
    from ..simulate.accuracy import DEFAULT_PERIODS, DEFAULT_SUBSTEPS, sampled_accuracy
    from ..simulate.experiments import CONTROLLER_LABEL, check_joint_count
    from ..symbolic_model import build_model

    clash = [o for o, v in (("--plot", args.plot), ("--csv", args.csv), ("--delta", args.delta),
                            ("--monte-carlo", args.monte_carlo), ("--band", args.band), ("--dask", args.dask)) if v]
    if clash:
        raise InputError(f"--accuracy cannot be combined with {', '.join(clash)}")
    opts = _options(args, DEFAULT_SUBSTEPS)
    gainsets, notes = _accuracy_gainsets(args)
    model = build_model(args.robot)
    for gs in gainsets:
        check_joint_count(gs, model)
    periods = args.sample_periods or DEFAULT_PERIODS
    quiet = args.no_progress or args.json
    results = [sampled_accuracy(gs, args.scenario, model, periods, args.duration, None, opts, args.plant, args.seed,
                                progress=ProgressBar(0, f"accuracy {CONTROLLER_LABEL[gs.controller]}", not quiet))
               for gs in gainsets]
    if args.json:
        print(json.dumps({"accuracy": [r.to_json() for r in results], "notes": notes}, indent=2, allow_nan=False))
    else:
        print("\n\n".join([r.format_table() for r in results] + (["\n".join(notes)] if notes else [])))
    return 0


def run(args) -> int:
    from ..errors import InputError
    from ..simulate.experiments import check_joint_count
    from ..symbolic_model import build_model

    if args.accuracy:
        return _run_accuracy(args)
    if args.sample_periods is not None:
        raise InputError("--sample-periods needs --accuracy")
    opts = _options(args)
    _check_outputs(args)
    options.check_dask(args)
    if args.dask is not None and not args.monte_carlo:
        raise InputError("--dask needs --monte-carlo N (the Monte Carlo plants are the jobs it distributes)")
    gainsets = _gainsets(args)
    model = build_model(args.robot)
    for gs in gainsets:
        check_joint_count(gs, model)
    with options.dask_pool(args) as pool:  # connect before any work: a bad address fails at once
        return _simulate(args, opts, gainsets, model, pool)


def _simulate(args, opts, gainsets, model, pool) -> int:
    from ..errors import InputError
    from ..simulate.experiments import format_comparison, monte_carlo, results_json, simulate_gains, write_csv
    from ..simulate.metrics import DEFAULT_BAND
    from ..simulate.scenarios import DEFAULT_DURATION

    duration = args.duration or DEFAULT_DURATION
    band = args.band or DEFAULT_BAND
    results = [simulate_gains(gs, args.scenario, model, duration, opts, args.plant, args.seed, band)
               for gs in gainsets]
    extra = {}
    text = [format_comparison(results)]
    if args.delta:
        import numpy as np

        from ..simulate.delta import estimate_delta, estimated_on

        deltas, basis = estimate_delta(model, args.scenario, duration=duration, seed=args.seed,
                                       compensation=args.compensation, disturbance=not args.no_disturbance)
        extra["delta"] = {"values": deltas.tolist(), "basis": basis, "estimated_on": estimated_on(model, args.scenario)}
        # a gain given as one number applies to every joint: broadcast it to the joints of the model
        k3 = {gs.controller: np.broadcast_to(np.asarray(gs.gains["k3"], float), deltas.shape)
              for gs in gainsets if "k3" in gs.gains}
        lines = ["", f"Estimated Delta (rad/s^3): {basis}",
                 f"{'joint':>5} {'Delta':>10}" + "".join(f" {'k3 ' + c:>10}" for c in k3) + "  name"]
        for j, (d, name) in enumerate(zip(deltas, model.robot.joint_names)):
            lines.append(f"{j + 1:>5} {d:>10.3f}" + "".join(f" {v[j]:>10.3f}" for v in k3.values()) + f"  {name}")
        if k3:
            lines.append("(the paper's design rule is k3 > Delta; a verdict needs `exo-verify ... --delta auto`)")
        text.append("\n".join(lines))
    if args.monte_carlo:
        # on Dask: about two chunks per worker thread (the local default is chunks of 50 plants)
        chunk = 50 if pool is None else max(1, min(50, math.ceil(args.monte_carlo / (2 * pool.slots))))
        mcs = [monte_carlo(gs, args.monte_carlo, args.scenario, model, duration, opts, args.seed, band, chunk=chunk,
                           progress=not args.no_progress and not args.json, executor=pool and pool.executor)
               for gs in gainsets]
        extra["monte_carlo"] = [m.to_json() for m in mcs]
        text += ["", *[m.format_table() for m in mcs]]
    if args.plot:
        from ..simulate.plots import write_plots

        try:
            paths = write_plots(results, args.plot)
        except OSError as exc:
            raise InputError(f"--plot {args.plot}: cannot write the figures ({exc.strerror or exc})") from None
        text.append("\nfigures: " + ", ".join(str(p) for p in paths))
    if args.csv:
        try:
            write_csv(results, args.csv)
        except OSError as exc:
            raise InputError(f"--csv {args.csv}: cannot write ({exc.strerror or exc})") from None
        text.append(f"time series: {args.csv}")
    if args.json:
        print(results_json(results, extra))
    else:
        print("\n".join(text))
    return 0
