"""``exo-verify report``: one Markdown report comparing synthesised and paper gains.

    exo-verify report --controller dic --delta auto --out report_dir
"""

from __future__ import annotations

import sys


def add_arguments(parser):
    parser.add_argument("--controller", required=True, help="dic or 3sta")
    parser.add_argument("--delta", default="auto", help="a number, a comma list, or auto (default)")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory for report.md, figures, gains")
    from .search import add_synthesis_options

    add_synthesis_options(parser)


def run(args) -> int:
    import shutil
    import tempfile
    from pathlib import Path

    from ..errors import InputError
    from ..progress import ProgressBar
    from ..symbolic_model import build_model
    from ..synthesis.gain_search import OBJECTIVES, SynthesisFailed
    from ..synthesis.report import build_report, write_markdown
    from .search import check_common, parse_deltas

    check_common(args)
    if args.objective not in OBJECTIVES:
        raise InputError(f"--objective {args.objective}: choose torque, rmse or margin")
    from ..simulate.loop import n_steps_for

    n_steps_for(args.duration, 1e-3)  # the same limits as `exo-verify simulate`
    from ..validation import check_output_dir

    out = Path(args.out)
    check_output_dir(out, "--out")
    model = build_model(args.robot)
    quiet = args.no_progress

    def say(msg):
        if not quiet:
            print(f"exo-verify report: {msg}", file=sys.stderr, flush=True)

    deltas, basis = parse_deltas(args.delta, model.n, model=model, say=say)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{out.name}.", dir=out.parent) as tmp:
        try:
            rep = build_report(args.controller, deltas, basis, tmp, args.objective, args.family, args.require,
                               model, args.duration, say=say,
                               progress_factory=lambda label, total: ProgressBar(total, label, not quiet))
        except SynthesisFailed as exc:
            print(f"exo-verify report: no certified gains: {exc}", file=sys.stderr)
            return 1
        write_markdown(rep, tmp)
        out.mkdir(exist_ok=True)
        for item in Path(tmp).iterdir():  # everything was built: move it into place
            target = out / item.name
            if target.is_dir():
                shutil.rmtree(target)
            shutil.move(str(item), str(target))
    print(f"wrote {out / 'report.md'}")
    return 0
