"""C code of the model for embedded controllers.

:func:`write_model_c` writes the model functions ``M``, ``C``, ``G``,
``inverse_dynamics``, ``forward_dynamics`` (nominal parameters) as one C source and header
(CasADi CodeGenerator conventions) plus an example ``main.c``; the header and ``main.c`` open with
a comment naming the robot and its joints in the order of the arrays (:func:`robot_comment`).  The
code is C99 and compiles warning-free with ``gcc -std=c99 -Wall -Wextra -Werror -O2``.  Compiling
generated code for use from Python (with its disk cache) is :mod:`exo_verify.compile_cache`.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from ..compile_cache import c_source
from ..errors import InputError

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"]

MAIN_C = r"""/* Example: evaluate the forward dynamics of {robot} from generated code.
{joints}
 * Build:  gcc -std=c99 -O2 main.c {name}.c -o example -lm                    */
#include <stdio.h>
#include "{name}.h"

int main(void) {{
    double q[{n}], dq[{n}], tau[{n}], ddq[{n}];
    const double *arg[3];
    double *res[1];
    casadi_int iw[{iw}];
    double w[{w}];
    int i;
    for (i = 0; i < {n}; ++i) {{ q[i] = 0.2 * (i + 1); dq[i] = 0.0; tau[i] = 0.0; }}
    arg[0] = q; arg[1] = dq; arg[2] = tau; res[0] = ddq;
    if (forward_dynamics(arg, res, iw, w, 0)) return 1;
    printf("ddq (rad/s^2) at q = 0.2*(1..n) rad, dq = 0, tau = 0:");
    for (i = 0; i < {n}; ++i) printf(" %.6f", ddq[i]);
    printf("\n");
    return 0;
}}
"""


def comment_text(text) -> str:
    """``text`` made safe inside a C block comment (a ``*/`` in a robot name or path would end it)."""
    return str(text).replace("*/", "* /")


def robot_comment(robot) -> str:
    """Lines of a C block comment naming ``robot`` and its joints in the order of q, dq, ddq and tau.

    Parameters
    ----------
    robot : RobotDescription

    Returns
    -------
    str
        Lines starting with `` * `` (no opening or closing of the comment), e.g.
        `` * joints of robot 'ur5' (ur5.urdf), index in q, dq, ddq, tau:`` then `` *   [0] shoulder_pan_joint``.
    """
    lines = [f" * joints of {comment_text(robot.label)}, index in q, dq, ddq, tau:"]
    return "\n".join(lines + [f" *   [{j}] {comment_text(name)}" for j, name in enumerate(robot.joint_names)])


def model_c_files(model, directory, name: str = "exo_model") -> list:
    """Generate ``{name}.c``, ``{name}.h`` and ``main.c`` of the nominal model into ``directory``."""
    directory = Path(directory)
    functions = model.functions()
    c_file, h_file = c_source(functions, name, directory)
    joints = robot_comment(model.robot)
    h_file.write_text(f"/* {name}: M, C, G, inverse and forward dynamics (nominal parameters) of "
                      f"{comment_text(model.robot.label)}.\n{joints} */\n" + h_file.read_text())
    f = next(f for f in functions if f.name() == "forward_dynamics")
    main = MAIN_C.format(name=name, n=model.n, iw=max(1, f.sz_iw()), w=max(1, f.sz_w()),
                         robot=comment_text(model.robot.label), joints=joints)
    (directory / "main.c").write_text(main)
    return [c_file, h_file, directory / "main.c"]


def install_files(files, out_dir) -> dict:
    """Move generated ``files`` into ``out_dir`` (created if needed); returns name -> destination.

    If a move fails, the files already moved and a directory created here are removed again, so
    the output directory never holds part of a generation.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    try:
        for src in files:
            dst = out / Path(src).name
            shutil.move(str(src), str(dst))
            paths[dst.name] = dst
    except BaseException:
        for dst in paths.values():
            dst.unlink(missing_ok=True)
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise
    return paths


def write_model_c(model, out_dir, name: str = "exo_model") -> dict:
    """Write ``{name}.c``, ``{name}.h`` and ``main.c`` for the nominal model into ``out_dir``.

    Returns a dict with the written paths and the command that builds the example.
    Files are generated in a temporary directory and moved into place only when all
    of them were written, so a failure leaves nothing half-written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    with tempfile.TemporaryDirectory() as tmp:
        paths = install_files(model_c_files(model, tmp, name), out)
    return {"files": paths, "build": model_build_command(out, name)}


def model_build_command(out, name: str = "exo_model") -> str:
    """The gcc command line that builds the model's example ``main.c`` in ``out``."""
    return f"gcc {' '.join(STRICT_FLAGS)} {out}/main.c {out}/{name}.c -o {out}/example -lm"
