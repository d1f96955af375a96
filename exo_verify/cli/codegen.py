"""``exo-verify codegen --out DIR``: C code of M, C, G, inverse and forward dynamics.

    exo-verify codegen --out gen
    exo-verify codegen --out gen --controller dic --gains examples/gains/table1_dic.yaml

With ``--gains`` the controller step is written too (:mod:`exo_verify.simulate.controller_c`):
``exo_controller.c``/``.h`` (``--controller-name``) with the file's gains fixed in the code, and the
example loop ``controller_main.c``.  ``--controller`` may be omitted (the file names its controller);
given, it must agree with the file.  A gains file that records another robot than ``--robot`` (the
shipped robot without it) is refused unless ``--accept-other-robot``.  Every file is written, or none.
"""

from __future__ import annotations

from . import options

CONTROLLER_ONLY = ("compensation", "torque_limit", "sample_period", "controller_name", "accept_other_robot")


def add_arguments(parser):
    parser.add_argument("--out", required=True, metavar="DIR", help="directory for the C source, header and main.c")
    options.add_robot(parser)
    parser.add_argument("--name", default="exo_model", help="base name of the model's C files (default exo_model)")
    options.add_controller(parser, meaning="also write the controller step (needs --gains; must agree with the "
                                           "gains file)")
    parser.add_argument("--gains", metavar="FILE",
                        help="gains file of the controller step (fixed in the generated code)")
    parser.add_argument("--controller-name", default=None,
                        help="base name of the controller's C files and function (default exo_controller)")
    options.add_compensation(parser)
    options.add_torque_limit(parser)
    parser.add_argument("--sample-period", type=float, metavar="S",
                        help="sample period h of the integral update L += h dL/dt (default 0.001 s, the simulator's)")
    options.add_accept_other_robot(parser)


def _controller_options(args):
    from ..errors import InputError
    from ..simulate.controller_c import ControllerCOptions

    given = [f"--{k.replace('_', '-')}" for k in CONTROLLER_ONLY
             if getattr(args, k) not in (None, False)]
    if args.gains is None:
        if args.controller is not None:
            raise InputError(f"--controller {args.controller} needs --gains FILE (the gains to put in the code)")
        if given:
            raise InputError(f"{', '.join(given)}: only with --gains FILE (the controller step)")
        return None
    defaults = ControllerCOptions()
    opts = ControllerCOptions(name=args.controller_name or defaults.name,
                              h=defaults.h if args.sample_period is None else args.sample_period,
                              compensation=args.compensation, torque_limit=args.torque_limit)
    opts.check(args.name)
    return opts


def run(args) -> int:
    from ..errors import InputError
    from ..symbolic_model import build_model
    from ..symbolic_model.codegen import write_model_c
    from ..validation import check_output_dir

    if not args.name.isidentifier():
        raise InputError(f"--name {args.name!r}: must be a C identifier")
    step = _controller_options(args)
    check_output_dir(args.out, "--out")
    gainset = None
    if step is not None:
        from ..gains import load_gains

        gainset = load_gains(args.gains, args.controller)
        options.check_robot_record(args, gainset.robot, gainset.source)
    model = build_model(args.robot)
    if gainset is None:
        result = write_model_c(model, args.out, args.name)
        builds = [result["build"]]
    else:
        from ..simulate.controller_c import write_firmware_c
        from ..simulate.experiments import check_joint_count

        check_joint_count(gainset, model)
        result = write_firmware_c(model, gainset, args.out, step, args.name)
        builds = result["build"]
    for path in result["files"].values():
        print(f"wrote {path}")
    print("functions: M(q), C(q,dq), G(q), inverse_dynamics(q,dq,ddq), forward_dynamics(q,dq,tau)"
          f" for {model.robot.name} ({model.n} joints, nominal parameters)")
    print(model.robot.joints_line())
    if gainset is not None:
        print(f"controller: {step.name}(q, dq, q_d, dq_d, ddq_d, L, tau, L_next), the {gainset.controller} "
              f"step of the simulator with the gains of {gainset.source}, h = {step.h:g} s")
    print("compile the example" + ("s" if len(builds) > 1 else "") + " with:\n" + "\n".join(f"  {b}" for b in builds))
    return 0
