"""Generated C, compiled once and cached on disk.

* :func:`c_source` writes the C source and header of any list of CasADi Functions
  (CasADi CodeGenerator conventions; C99, warning-free under ``-Wall -Wextra -Werror``).
* :func:`compile_functions` generates, compiles (``gcc -O2 -shared``) and loads them back,
  cached by a hash of the generated source in ``$EXO_VERIFY_CACHE`` (default
  ``~/.cache/exo-verify``), so a rollout, a batch evaluator or a refutation kernel is built
  once per machine and model.
* :func:`call_numpy` evaluates any dense Function on NumPy arrays through CasADi's buffers
  (no conversion to DM).

Every part that runs compiled code (``symbolic_model``, ``simulate``, ``lyapunov``) uses
this module; it depends on nothing else in the package.
"""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import tempfile
from pathlib import Path
from typing import Iterable, Optional

import casadi as ca

from .files import replacing

_CG_OPTS = {"with_header": True, "casadi_real": "double", "casadi_int": "long long int"}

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


def c_source(functions: Iterable[ca.Function], name: str, directory: Path, extra_source: str = "") -> tuple:
    """Write ``{name}.c`` and ``{name}.h`` of ``functions`` into ``directory``; returns both paths.

    ``extra_source``: C text appended to ``{name}.c`` (e.g. a hand-written driver calling the
    generated functions by name).
    """
    cg = ca.CodeGenerator(f"{name}.c", _CG_OPTS)
    for f in functions:
        cg.add(f)
    cg.generate(str(directory) + os.sep)
    c_file = directory / f"{name}.c"
    c_file.write_text(_mark_parameters_used(c_file.read_text()) + extra_source)
    return c_file, directory / f"{name}.h"


def cache_dir() -> Path:
    """Directory of compiled libraries: ``$EXO_VERIFY_CACHE`` or ``~/.cache/exo-verify``."""
    root = os.environ.get("EXO_VERIFY_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "exo-verify")
    return Path(root)


def compile_shared(c_file: Path, lib: Path, flags) -> None:
    """``gcc {flags} -fPIC -shared c_file -o lib -lm``, written atomically (RuntimeError with gcc's
    message on failure)."""
    with replacing(lib) as tmp_lib:   # atomic: concurrent builders never see a half-written library
        cmd = ["gcc", *flags, "-fPIC", "-shared", str(c_file), "-o", str(tmp_lib), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"gcc failed on {c_file}: {proc.stderr.strip()[:2000]}")


def compile_library(functions, name: str = "exo_functions", cache: Optional[Path] = None,
                    flags=("-O2",), extra_source: str = "") -> Path:
    """Generate C for ``functions`` (+ ``extra_source``, see :func:`c_source`), compile it to a shared
    library (cached) and return its path."""
    functions = list(functions)
    with tempfile.TemporaryDirectory() as tmp:
        c_file, _ = c_source(functions, name, Path(tmp), extra_source)
        return cached_library(c_file, name, flags, cache, ca.__version__)


def cached_library(c_file, name: str, flags, cache: Optional[Path] = None, salt: str = "") -> Path:
    """The shared library of the C file ``c_file``, compiled once (``compile_shared``) into the cache
    as ``{name}_{hash}.so``, the hash taken over the source, the flags and ``salt``."""
    root = Path(cache) if cache is not None else cache_dir()
    root.mkdir(parents=True, exist_ok=True)
    source = Path(c_file).read_bytes()
    digest = hashlib.sha256(source + " ".join(flags).encode() + salt.encode()).hexdigest()[:16]
    lib = root / f"{name}_{digest}.so"
    if not lib.exists():
        compile_shared(c_file, lib, list(flags))
    return lib


def compile_functions(functions, name: str = "exo_functions", cache: Optional[Path] = None,
                      flags=("-O2",), extra_source: str = "", extra_names=()) -> dict:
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
    extra_source : str
        C appended to the generated source (:func:`c_source`), part of the cache key.
    extra_names : sequence of str
        Functions defined in ``extra_source`` (CasADi's external calling convention) to load too.

    Returns
    -------
    dict of str -> casadi.Function
        The compiled functions (``casadi.external``), keyed by name.
    """
    functions = list(functions)
    lib = compile_library(functions, name, cache, flags, extra_source)
    return {fname: ca.external(fname, str(lib)) for fname in [f.name() for f in functions] + list(extra_names)}


def call_numpy(f: ca.Function, *args) -> list:
    """Evaluate ``f`` on NumPy arrays through CasADi's buffer interface: no conversion to DM.

    ``args[i]`` is anything ``np.asarray`` takes with f's i-th input shape (dense inputs only;
    None = zeros, passed as a null pointer).  Returns one float64 array per output, shape
    (size1, size2) of that output.  Converting a 10 x 10,000 input to and from DM costs
    milliseconds, more than a third of a 10 s rollout; this path copies nothing but what
    column-major order requires.
    """
    import numpy as np

    buf, trigger = f.buffer()
    keep = []
    for i, a in enumerate(args):
        if a is None:
            continue
        v = np.asarray(a, dtype=float)
        shape = (f.size1_in(i), f.size2_in(i))
        if v.size != f.nnz_in(i) or f.nnz_in(i) != f.numel_in(i) or (v.ndim == 2 and v.shape != shape):
            raise ValueError(f"{f.name()}: input {f.name_in(i)} needs {f.size1_in(i)} x {f.size2_in(i)} "
                             f"dense values, got shape {v.shape}")
        v = np.ascontiguousarray(v.reshape(shape).ravel(order="F"))
        keep.append(v)
        buf.set_arg(i, memoryview(v))
    outs = [np.empty((f.size2_out(i), f.size1_out(i))) for i in range(f.n_out())]
    for i, o in enumerate(outs):
        buf.set_res(i, memoryview(o.reshape(-1)))
    trigger()
    return [o.T for o in outs]
