"""``exo-verify map``: the certified region in the (k1, k2) plane at a fixed k3 and Delta, as a PNG.

    exo-verify map --controller dic --delta 1 --k3 2 --family paper,gf4,gf6 --out map.png
"""

from __future__ import annotations

import json
import math
import sys

from . import options


def add_arguments(parser):
    options.add_controller(parser, lyapunov=True, required=True, meaning="controller of the map",
                           checked_at_parse=False)
    parser.add_argument("--delta", type=float, default=1.0, help="bound on |d f/dt|, rad/s^3 (default 1)")
    parser.add_argument("--k3", type=float, required=True, help="the fixed k3 of the map (must exceed Delta)")
    parser.add_argument("--family", default="paper,gf4,gf6",
                        help="comma list of families, smallest first (default paper,gf4,gf6)")
    parser.add_argument("--k1-range", default=None, help="lo,hi of k1 (default 0.5..40 times Delta^(2/3) or ^(1/2))")
    parser.add_argument("--k2-range", default=None, help="lo,hi of k2 (default 0.3..15 times Delta^(1/2) or ^(1/3))")
    parser.add_argument("--n", type=int, default=40, help="grid points per axis (default 40)")
    parser.add_argument("--no-proof", action="store_true", help="stop at 'numerically verified' (faster, not proofs)")
    parser.add_argument("--no-blocks", action="store_true",
                        help="verify every grid point on its own (default: a certificate proven at a block's corners "
                             "proves the block, docs/map.md)")
    parser.add_argument("--refute", action="store_true",
                        help="search a divergence witness (confirmed with error control) on uncertified points")
    parser.add_argument("--out", default="certified_region.png", help="PNG file (default certified_region.png)")
    parser.add_argument("--json", metavar="FILE", help="also write the verdict grid as JSON")
    options.add_progress(parser)
    options.add_dask(parser, "the grid points")


def _range(text, default, name):
    from ..errors import InputError

    if text is None:
        return default
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--{name}-range {text!r}: expected lo,hi") from None
    if not (0 < lo < hi and math.isfinite(hi)):
        raise InputError(f"--{name}-range {text!r}: need 0 < lo < hi")
    return lo, hi


def run(args) -> int:
    from contextlib import nullcontext
    from pathlib import Path

    from ..defaults import FAMILY_ORDER
    from ..errors import InputError
    from ..files import replacing
    from ..lyapunov import check_delta
    from ..lyapunov.scaling import EXPONENTS
    from ..progress import ProgressBar
    from ..synthesis.region_map import plot_map, region_map

    if args.controller not in options.controllers(lyapunov=True):
        raise InputError(f"--controller {args.controller}: maps need a Lyapunov analysis (dic or 3sta)")
    for name in ("delta", "k3"):
        v = getattr(args, name)
        if not (v > 0 and math.isfinite(v)):
            raise InputError(f"--{name} {v}: must be a positive number")
    check_delta(args.delta, "--delta")
    if args.k3 <= args.delta:
        raise InputError(f"--k3 {args.k3} <= --delta {args.delta}: k3 > Delta is necessary; the map would be empty")
    families = [f.strip() for f in args.family.split(",") if f.strip()]
    bad = [f for f in families if f not in FAMILY_ORDER]
    if not families or bad:
        raise InputError(f"--family {args.family!r}: use a comma list of {', '.join(FAMILY_ORDER)}")
    if not 2 <= args.n <= 200:
        raise InputError(f"--n {args.n}: must be between 2 and 200")
    from ..validation import check_output_file

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise InputError(f"--out {args.out}: expected a .png file name")
    check_output_file(out, "--out")
    if args.json:
        check_output_file(args.json, "--json")
    options.check_dask(args)
    a1, a2, _ = EXPONENTS[args.controller]
    k1r = _range(args.k1_range, (0.5 * args.delta ** a1, 40 * args.delta ** a1), "k1")
    k2r = _range(args.k2_range, (0.3 * args.delta ** a2, 15 * args.delta ** a2), "k2")
    from ..paper import TABLE1

    bar = ProgressBar(args.n * args.n + len(TABLE1[args.controller]["k1"]), "map", not args.no_progress)
    with options.dask_pool(args) as pool:
        rmap = region_map(args.controller, args.delta, args.k3, k1r, k2r, args.n, args.n, families,
                          use_proof=not args.no_proof, refute=args.refute, executor=pool and pool.executor,
                          progress=bar, blocks=not args.no_blocks)
    # the JSON grid is moved into place only once the figure is written too
    with replacing(args.json) if args.json else nullcontext() as tmp_json:
        if tmp_json is not None:
            tmp_json.write_text(json.dumps(rmap.to_json(), indent=1))
        plot_map(rmap, out)
    counts = ", ".join(f"{k}: {v}" for k, v in sorted(rmap.counts().items()))
    print(f"{args.n}x{args.n} map of {args.controller} at k3 = {args.k3:g}, Delta = {args.delta:g} "
          f"({rmap.seconds:.1f} s): {counts}")
    if rmap.blocks and rmap.blocks["points_proven_by_blocks"]:
        print(f"  {rmap.blocks['points_proven_by_blocks']} points proven by blocks: a certificate proven at the "
              f"corners of their rectangle (V-dot affine in the gains, docs/map.md)")
    for p in rmap.paper_points:
        inside = k1r[0] <= p["k1"] <= k1r[1] and k2r[0] <= p["k2"] <= k2r[1]
        fam = f" ({p['family']})" if p.get("family") else ""
        print(f"  paper joint {p['joint']} {tuple(round(v, 4) for v in p['paper_gains'].values())} at Delta = "
              f"{p['delta_equivalent']:.4g} (same k3/Delta, marked at k1 = {p['k1']:.4g}, k2 = {p['k2']:.4g}"
              f"{'' if inside else ', outside the map'}): {p['verdict']}{fam}")
    print(f"wrote {out}" + (f" and {args.json}" if args.json else ""), file=sys.stderr)
    return 0
