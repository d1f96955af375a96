"""C code generation and compilation of CasADi functions.

* :func:`write_model_c` writes the model functions ``M``, ``C``, ``G``,
  ``inverse_dynamics``, ``forward_dynamics`` (nominal parameters) as one C source and
  header (CasADi CodeGenerator conventions) plus an example ``main.c``, for embedded
  controllers.  The code is C99 and compiles warning-free with
  ``gcc -std=c99 -Wall -Wextra -Werror -O2``.
* :func:`compile_functions` generates, compiles (``gcc -O2 -shared``) and loads any list
  of Functions, cached on disk by a hash of the generated source (directory
  ``$EXO_VERIFY_CACHE`` or ``~/.cache/exo-verify``), so a rollout is built once per
  machine and model.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Iterable, Optional

import casadi as ca

from ..errors import InputError

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"]
_CG_OPTS = {"with_header": True, "casadi_real": "double", "casadi_int": "long long int"}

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


_SIGNATURE = re.compile(r"^((?:static |CASADI_SYMBOL_EXPORT )?\w+ \w+\(([^)]*)\)) \{$", re.M)


def _mark_parameters_used(source: str) -> str:
    """Add ``(void)param;`` to generated function bodies.

    CasADi's generated functions share one signature whether or not they use every
    argument (work arrays, memory index); the casts make ``-Wextra -Werror`` builds pass
    without disabling any warning.
    """
    def repl(match):
        params = [p.strip().split()[-1].lstrip("*") for p in match.group(2).split(",")
                  if p.strip() and p.strip() != "void"]
        casts = " ".join(f"(void){p};" for p in params)
        return f"{match.group(1)} {{\n  {casts}" if casts else match.group(0)
    return _SIGNATURE.sub(repl, source)


def _c_source(functions: Iterable[ca.Function], name: str, directory: Path) -> tuple:
    cg = ca.CodeGenerator(f"{name}.c", _CG_OPTS)
    for f in functions:
        cg.add(f)
    cg.generate(str(directory) + os.sep)
    c_file = directory / f"{name}.c"
    c_file.write_text(_mark_parameters_used(c_file.read_text()))
    return c_file, directory / f"{name}.h"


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
        c_file, h_file = _c_source(functions, name, tmpdir)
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


def cache_dir() -> Path:
    """Directory of compiled libraries: ``$EXO_VERIFY_CACHE`` or ``~/.cache/exo-verify``."""
    root = os.environ.get("EXO_VERIFY_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "exo-verify")
    return Path(root)


def _compile_shared(c_file: Path, lib: Path, flags) -> None:
    tmp_lib = lib.with_name(f".{lib.name}.{os.getpid()}.tmp")
    cmd = ["gcc", *flags, "-fPIC", "-shared", str(c_file), "-o", str(tmp_lib), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"gcc failed on generated code: {proc.stderr.strip()[:2000]}")
    tmp_lib.replace(lib)  # atomic: concurrent builders never see a half-written library


def compile_library(functions, name: str = "exo_functions", cache: Optional[Path] = None,
                    flags=("-O2",)) -> Path:
    """Generate C for ``functions``, compile it to a shared library (cached) and return its path."""
    functions = list(functions)
    root = Path(cache) if cache is not None else cache_dir()
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        c_file, _ = _c_source(functions, name, Path(tmp))
        source = c_file.read_bytes()
        digest = hashlib.sha256(source + " ".join(flags).encode() + ca.__version__.encode()).hexdigest()[:16]
        lib = root / f"{name}_{digest}.so"
        if not lib.exists():
            _compile_shared(c_file, lib, list(flags))
    return lib


def compile_functions(functions, name: str = "exo_functions", cache: Optional[Path] = None,
                      flags=("-O2",)) -> dict:
    """Compile CasADi Functions to a shared library and load them back.

    Parameters
    ----------
    functions : list of casadi.Function
    name : str
        Base name of the generated C file.
    cache : Path, optional
        Cache directory (default :func:`cache_dir`).
    flags : sequence of str
        gcc flags (``-fPIC -shared`` are added).

    Returns
    -------
    dict of str -> casadi.Function
        The compiled functions (``casadi.external``), keyed by name.
    """
    functions = list(functions)
    lib = compile_library(functions, name, cache, flags)
    return {f.name(): ca.external(f.name(), str(lib)) for f in functions}
