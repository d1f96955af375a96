"""The compiled rk4 rollouts: the one-sample step generated to C, driven by a C loop.

:func:`compiled_driver` generates C for a step Function (CasADi's CodeGenerator) and appends a
driver written here, compiled once by :mod:`exo_verify.compile_cache` and loaded back with
``casadi.external``, so the result is an ordinary :class:`casadi.Function` (callable, and
mappable with ``Function.map(..., "thread")`` for the Monte Carlo).  The driver calls the step
N times in a plain C loop:

* the constant inputs (p, gains, cfg, and band for ``metrics``) are passed to every step by
  pointer, once: no copies of the parameters per sample (the ``mapaccum`` rollout of
  :func:`.loop.rollout_function` stacks N copies of them);
* the state of sample k is read where sample k-1 wrote it (``series``: the output column;
  ``metrics``: two buffers of the work vector swapped), t and the noise column k by offset;
* no allocation: the work vector the caller (CasADi) provides holds two state buffers (used when
  the states are not stored) and the step's own work.

Two kinds, with the signatures of :func:`.loop.rollout_function` and
:func:`.loop.metrics_rollout_function`:

``series``: step(x, t, p, gains, cfg, noise) -> (x_next, tau), x of 3n values; the rollout
    (x0[3n], t[1xN], p, gains, cfg, noise[2n x N]) -> (x[3n x N], tau[n x N]) stores every column.
``metrics``: step(xa, t, p, gains, cfg, noise, band) -> xa_next, xa = [x; sum e^2; max |tau|;
    t_out] (6n); the rollout (x0[3n], t, p, gains, cfg, noise, band) -> (x_N[3n], sum_e2[n],
    max_tau[n], t_out[n]) starts from xa = [x0; 0; 0; -1] and returns the final xa in four parts.

A null input pointer means zeros (CasADi's convention); a null output pointer, not wanted.
"""

from __future__ import annotations

import casadi as ca

from ..compile_cache import compile_functions

KINDS = ("series", "metrics")

#: gcc flags of the rollout libraries.  CasADi's generated helpers (casadi_sq, casadi_sign, casadi_fmin,
#: ...) are non-static functions; in a ``-fPIC`` shared library gcc may neither inline them nor call
#: them directly unless told that they are not interposed (about 6 % of a rollout).  The flag
#: changes no floating-point result (no -ffast-math; the same -O2 code generation as every other
#: compiled Function of the package).
FLAGS = ("-O2", "-fno-semantic-interposition")


def _sparsity_c(rows: int, cols: int) -> str:
    """A dense rows x cols sparsity in CasADi's compact C form {rows, cols, 1}."""
    return f"{{{int(rows)}, {int(cols)}, 1}}"


def _switch(values, ret_type: str, name: str, fmt) -> str:
    """C function ``name(i)`` returning ``fmt(values[i])`` (0 out of range): CasADi's metadata form."""
    cases = "\n".join(f"    case {i}: return {fmt(v)};" for i, v in enumerate(values))
    return (f"CASADI_SYMBOL_EXPORT {ret_type} {name}(casadi_int i) {{\n  switch (i) {{\n{cases}\n"
            f"    default: return 0;\n  }}\n}}\n")


def driver_source(step: ca.Function, kind: str, name: str, n: int, n_steps: int) -> str:
    """C source of the driver ``name`` (CasADi's external calling convention) around ``step``.

    ``step`` is the Function generated into the same file (called by its name); n the joint count,
    n_steps = N the number of samples.  The text is appended to CasADi's generated source.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown rollout kind {kind!r}")
    N, sn = int(n_steps), step.name()
    ns = 3 * n if kind == "series" else 6 * n          # the state the loop carries
    consts = [2, 3, 4] if kind == "series" else [2, 3, 4, 6]   # p, gains, cfg (, band): passed unchanged
    in_names = ["x0", "t", "p", "gains", "cfg", "noise"] + ([] if kind == "series" else ["band"])
    in_shapes = [(3 * n, 1), (1, N), step.size_in(2), step.size_in(3), step.size_in(4), (2 * n, N)]
    if kind == "series":
        out_shapes, out_names = [(3 * n, N), (n, N)], ["x", "tau"]
    else:
        in_shapes.append((1, 1))
        out_shapes, out_names = [(3 * n, 1), (n, 1), (n, 1), (n, 1)], ["x_N", "sum_e2", "max_tau", "t_out"]
    n_in, n_out = len(in_shapes), len(out_shapes)
    sz_arg, sz_res = n_in + step.sz_arg(), n_out + step.sz_res()
    sz_w = 2 * ns + step.sz_w()
    sp = "\n".join(f"static const casadi_int {name}_sp{i}[3] = {_sparsity_c(*s)};"
                   for i, s in enumerate(in_shapes + out_shapes))
    const_args = " ".join(f"sarg[{i}] = arg[{i}];" for i in consts)
    other = "(s == buf0 ? buf1 : buf0)"
    if kind == "series":
        init = (f"  for (i = 0; i < {ns}; ++i) buf0[i] = 0;\n"
                f"  s = arg[0] ? arg[0] : buf0;")
        outputs = (f"    sres[0] = res[0] ? res[0] + {ns} * k : {other};\n"
                   f"    sres[1] = res[1] ? res[1] + {n} * k : 0;")
        finish = ""
    else:
        init = (f"  for (i = 0; i < {3 * n}; ++i) buf0[i] = arg[0] ? arg[0][i] : 0;\n"
                f"  for (i = {3 * n}; i < {5 * n}; ++i) buf0[i] = 0;\n"
                f"  for (i = {5 * n}; i < {6 * n}; ++i) buf0[i] = -1;\n"
                f"  s = buf0;")
        outputs = f"    sres[0] = {other};"
        parts = ((0, 0, 3 * n), (1, 3 * n, n), (2, 4 * n, n), (3, 5 * n, n))
        finish = "\n".join(f"  if (res[{o}]) for (i = 0; i < {m}; ++i) res[{o}][i] = s[{a} + i];"
                           for o, a, m in parts)
    return f"""
/* {name}: the {kind} rollout of {N} samples, a C loop over the step {sn} (exo_verify.simulate.rollout_c). */
{sp}

CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {{
  const casadi_real** sarg = arg + {n_in};
  casadi_real** sres = res + {n_out};
  casadi_real *buf0 = w, *buf1 = w + {ns}, *sw = w + {2 * ns};
  const casadi_real* s;
  casadi_int i, k;
  (void)mem;
{init}
  {const_args}
  for (k = 0; k < {N}; ++k) {{
    sarg[0] = s;
    sarg[1] = arg[1] ? arg[1] + k : 0;
    sarg[5] = arg[5] ? arg[5] + {2 * n} * k : 0;
{outputs}
    if ({sn}(sarg, sres, iw, sw, 0)) return 1;
    s = sres[0];
  }}
{finish}
  return 0;
}}

CASADI_SYMBOL_EXPORT casadi_int {name}_n_in(void) {{ return {n_in}; }}
CASADI_SYMBOL_EXPORT casadi_int {name}_n_out(void) {{ return {n_out}; }}
{_switch(in_names, "const char*", f"{name}_name_in", lambda v: f'"{v}"')}
{_switch(out_names, "const char*", f"{name}_name_out", lambda v: f'"{v}"')}
{_switch(range(n_in), "const casadi_int*", f"{name}_sparsity_in", lambda i: f"{name}_sp{i}")}
{_switch(range(n_out), "const casadi_int*", f"{name}_sparsity_out", lambda i: f"{name}_sp{n_in + i}")}
CASADI_SYMBOL_EXPORT int {name}_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w) {{
  if (sz_arg) *sz_arg = {sz_arg};
  if (sz_res) *sz_res = {sz_res};
  if (sz_iw) *sz_iw = {max(step.sz_iw(), 0)};
  if (sz_w) *sz_w = {sz_w};
  return 0;
}}
"""


def compiled_driver(step: ca.Function, kind: str, name: str, n: int, n_steps: int) -> ca.Function:
    """The rollout ``name`` of ``n_steps`` samples (signature in the module docstring), compiled.

    The library holds ``step`` (generated by CasADi) and the driver (:func:`driver_source`); it is
    cached on disk by a hash of the whole source (:func:`exo_verify.compile_cache.compile_functions`).
    """
    src = driver_source(step, kind, name, n, n_steps)
    return compile_functions([step], name=name, flags=FLAGS, extra_source=src, extra_names=[name])[name]
