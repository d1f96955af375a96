"""C code of the model for embedded controllers.

:func:`write_model_c` writes the model functions ``M``, ``C``, ``G``,
``inverse_dynamics``, ``forward_dynamics`` (nominal parameters) as one C source and header
(CasADi CodeGenerator conventions) plus an example ``main.c``.  The code is C99 and compiles
warning-free with ``gcc -std=c99 -Wall -Wextra -Werror -O2``.  Compiling generated code for
use from Python (with its disk cache) is :mod:`exo_verify.compile_cache`.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from ..compile_cache import c_source
from ..errors import InputError

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"]

MAIN_C = r"""/* Example: evaluate the exoskeleton's forward dynamics from generated code.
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


def write_model_c(model, out_dir, name: str = "exo_model") -> dict:
    """Write ``{name}.c``, ``{name}.h`` and ``main.c`` for the nominal model into ``out_dir``.

    Returns a dict with the written paths and the command that builds the example.
    Files are generated in a temporary directory and moved into place only when all
    of them were written, so a failure leaves nothing half-written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    functions = model.functions()
    with tempfile.TemporaryDirectory() as tmp:
        tmpdir = Path(tmp)
        c_file, h_file = c_source(functions, name, tmpdir)
        f = next(f for f in functions if f.name() == "forward_dynamics")
        main = MAIN_C.format(name=name, n=model.n, iw=max(1, f.sz_iw()), w=max(1, f.sz_w()))
        (tmpdir / "main.c").write_text(main)
        out.mkdir(parents=True, exist_ok=True)
        paths = {}
        for src in (c_file, h_file, tmpdir / "main.c"):
            dst = out / src.name
            shutil.move(str(src), str(dst))
            paths[src.name] = dst
    build = f"gcc {' '.join(STRICT_FLAGS)} {out}/main.c {out}/{name}.c -o {out}/example -lm"
    return {"files": paths, "build": build}


