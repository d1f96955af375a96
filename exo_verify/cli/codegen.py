"""``exo-verify codegen --out DIR``: C code of M, C, G, inverse and forward dynamics."""

from __future__ import annotations


def add_arguments(parser):
    parser.add_argument("--out", required=True, metavar="DIR", help="directory for the C source, header and main.c")
    parser.add_argument("--robot", metavar="FILE", help="robot YAML file (default: the shipped 5-DOF exoskeleton)")
    parser.add_argument("--name", default="exo_model", help="base name of the C files (default exo_model)")


def run(args) -> int:
    from ..errors import InputError
    from ..symbolic_model import build_model
    from ..symbolic_model.codegen import write_model_c

    if not args.name.isidentifier():
        raise InputError(f"--name {args.name!r}: must be a C identifier")
    from ..validation import check_output_dir

    check_output_dir(args.out, "--out")
    model = build_model(args.robot)
    result = write_model_c(model, args.out, args.name)
    for path in result["files"].values():
        print(f"wrote {path}")
    print("functions: M(q), C(q,dq), G(q), inverse_dynamics(q,dq,ddq), forward_dynamics(q,dq,tau)"
          f" for {model.robot.name} ({model.n} joints, nominal parameters)")
    print(f"compile the example with:\n  {result['build']}")
    return 0
