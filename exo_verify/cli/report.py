"""``exo-verify report``: one Markdown report comparing synthesised and paper gains.

    exo-verify report --controller dic --delta auto --out report_dir
"""

from __future__ import annotations

import sys

from . import options


def add_arguments(parser):
    options.add_controller(parser, lyapunov=True, required=True, meaning="controller of the gains to synthesise",
                           checked_at_parse=False)
    options.add_delta(parser, default="auto")
    parser.add_argument("--out", required=True, metavar="DIR", help="directory for report.md, figures, gains")
    options.add_synthesis_options(parser)


def run(args) -> int:
    import shutil
    import tempfile
    from pathlib import Path

    from ..lyapunov import resolve_deltas
    from ..progress import bar_factory, stage_printer
    from ..symbolic_model import build_model
    from ..synthesis.gain_search import SynthesisFailed
    from ..synthesis.report import build_report, check_report, write_markdown
    from ..validation import check_output_dir

    options.check_synthesis_options(args)
    out = Path(args.out)
    check_output_dir(out, "--out")
    model = build_model(args.robot)
    check_report(args.controller, model)   # before any work: what build_report would refuse late
    say = stage_printer("exo-verify report", args.no_progress)
    deltas = resolve_deltas(args.delta, model.n, model=model, say=say)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{out.name}.", dir=out.parent) as tmp:
        try:
            rep = build_report(args.controller, deltas.values, deltas.basis, tmp, args.objective, args.family,
                               args.require, model, args.duration, say=say,
                               progress_factory=bar_factory(args.no_progress), bracket=args.bracket)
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
    print(f"Delta from {deltas.basis}")
    print(f"wrote {out / 'report.md'}")
    return 0
