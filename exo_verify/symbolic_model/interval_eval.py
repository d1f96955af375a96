"""Interval evaluation of SX ``casadi.Function`` s, instruction by instruction, on N boxes at once.

:class:`IntervalFunction` walks the algorithm of an SX Function (``f.n_instructions()``,
``instruction_id``, ``instruction_input``, ``instruction_output``, ``instruction_constant``) and
applies to every work variable the interval operation of its op code; a work variable is a pair of
float arrays ``(lo, hi)``, one entry per box.

What the result rests on: every operation returns an interval containing the exact real result
for all real operands inside its input intervals (outward rounding, :mod:`exo_verify.intervals`);
by induction each output contains the exact real value of the Function's algorithm (with its
float constants) at every point of the input box.  The operations are inclusion-isotone.

Ops: + - * / neg sq twice sqrt fabs fmin fmax inv floor ceil sign and integer powers
(:mod:`exo_verify.intervals`); sin, cos (Arb, any width: :func:`sin`); fmod (:func:`fmod`);
comparisons, not, and, or: {0} or {1} where decided on the whole box, else [0, 1];
if_else_zero(c, x): x, 0, or the hull of x and 0 where c is undecided.  Where a comparison or an
fmod jump is undecided on a box, the box is evaluated once per side with that instruction forced
(every point of the box lies on one side) and the hull is kept, so a piecewise trajectory stays
tight across its knots.  Any other op raises :class:`UnsupportedOperation`; a NaN end (inf - inf,
0 * inf on unbounded intermediates) is returned as an infinite end.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .. import intervals as iv

_OP_NAMES = {getattr(ca, name): name for name in dir(ca) if name.startswith("OP_")}


class UnsupportedOperation(ValueError):
    """The Function uses an operation that has no interval enclosure here."""


# --- sin and cos: rigorous with Arb (python-flint) ----------------------------------------------

_TWO_PI = 2.0 * math.pi
_ARB_PREC = 80


def sin(a):
    """Rigorous enclosure of sin over the intervals a.

    Range on [lo, hi]: the hull of sin(lo), sin(hi), plus 1 if the interval contains a maximum
    pi/2 + 2 k pi and -1 if it contains a minimum -pi/2 + 2 k pi (sin is monotone in between).
    End values: Arb (python-flint, 80 bits) encloses sin of the exact float in a ball; its exact
    lower/upper end is converted to a float (faithfully: one of the two floats around it) and moved
    one float outward.  Critical points: k = (x - c) / (2 pi) in float for x = lo, hi, c the phase;
    with |fl(c) - c| <= 1.3e-16, fl(2 pi) within 2^-53 relative and two correctly rounded
    operations, |k~ - k| <= 4e-16 (1 + |k|); containment is declared when
    floor(k~(hi) + eps) >= ceil(k~(lo) - eps), eps = 1e-12 (1 + |k~|): never a false 'no'.
    Width >= 2 pi or an infinite end gives [-1, 1].
    """
    return _trig(a, sine=True)


def cos(a):
    """Rigorous enclosure of cos (as :func:`sin`, critical points 2 k pi and pi + 2 k pi)."""
    return _trig(a, sine=False)


def _trig(a, sine: bool):
    lo, hi = np.broadcast_arrays(np.asarray(a[0], dtype=float), np.asarray(a[1], dtype=float))
    shape, lo, hi = lo.shape, lo.ravel(), hi.ravel()
    with np.errstate(invalid="ignore"):
        wide = ~(np.isfinite(lo) & np.isfinite(hi)) | ~(hi - lo < _TWO_PI)
    e_lo, e_hi = _arb_end_bounds(np.where(wide, 0.0, lo), sine)
    point = lo == hi
    f_lo, f_hi = _arb_end_bounds(np.where(wide | point, 0.0, hi), sine)
    r_lo, r_hi = np.minimum(e_lo, f_lo), np.maximum(e_hi, f_hi)
    top, bottom = (math.pi / 2, -math.pi / 2) if sine else (0.0, math.pi)
    r_hi = np.where(~point & _contains_phase(lo, hi, top), 1.0, r_hi)
    r_lo = np.where(~point & _contains_phase(lo, hi, bottom), -1.0, r_lo)
    r_lo, r_hi = np.where(point, e_lo, np.maximum(r_lo, -1.0)), np.where(point, e_hi, np.minimum(r_hi, 1.0))
    r_lo, r_hi = np.where(wide, -1.0, r_lo), np.where(wide, 1.0, r_hi)
    return r_lo.reshape(shape), r_hi.reshape(shape)


def _contains_phase(lo, hi, phase: float):
    """Whether [lo, hi] may contain phase + 2 k pi for an integer k (never a false 'no')."""
    with np.errstate(invalid="ignore", over="ignore"):
        k_lo, k_hi = (lo - phase) / _TWO_PI, (hi - phase) / _TWO_PI
        first, last = np.ceil(k_lo - 1e-12 * (1.0 + np.abs(k_lo))), np.floor(k_hi + 1e-12 * (1.0 + np.abs(k_hi)))
    return last >= first


def _arb_end_bounds(x, sine: bool):
    """Float bounds (lo, hi) of sin(x) (or cos(x)) for every float of the array x, from Arb."""
    from flint import arb, ctx

    lo, hi = np.empty(x.shape), np.empty(x.shape)
    with ctx.workprec(_ARB_PREC):
        for i, v in enumerate(x.tolist()):
            y = arb(v).sin() if sine else arb(v).cos()
            lo[i], hi[i] = float(y.lower()), float(y.upper())
    return np.maximum(iv.down(lo), -1.0), np.minimum(iv.up(hi), 1.0)


def fmod(a, b):
    """C ``fmod(x, y)`` = x - trunc(x / y) y (sign of x, |result| < |y|), for a point divisor y != 0.

    For x >= 0 in [lo, hi]: if one integer n has n |y| <= lo and hi < (n + 1) |y| (checked by
    comparing with outward-rounded products, so the check is rigorous), fmod(x, y) = x - n |y| on
    the whole interval, enclosed by outward-rounded differences.  Otherwise the interval crosses a
    multiple of y (a jump of fmod) and the result is enclosed by [0, |y|].  For x <= 0,
    fmod(x, y) = -fmod(-x, y); an interval containing 0 gets the hull of both halves.  A divisor
    that is not a point, or contains 0, gives the general enclosure |fmod(x, y)| <= max |y|
    with the sign of x (or (-inf, inf) where y may be 0).
    """
    lo, hi = np.broadcast_arrays(np.asarray(a[0], dtype=float), np.asarray(a[1], dtype=float))
    ylo, yhi = np.broadcast_arrays(np.asarray(b[0], dtype=float), np.asarray(b[1], dtype=float))
    yabs = np.maximum(np.abs(ylo), np.abs(yhi))
    point = (ylo == yhi) & (yabs > 0) & np.isfinite(yabs)
    pos_lo, pos_hi = _fmod_nonneg(np.maximum(lo, 0.0), np.maximum(hi, 0.0), yabs)
    neg_lo, neg_hi = _fmod_nonneg(np.maximum(-hi, 0.0), np.maximum(-lo, 0.0), yabs)
    rlo = np.where(lo >= 0, pos_lo, np.where(hi <= 0, -neg_hi, np.minimum(-neg_hi, pos_lo)))
    rhi = np.where(lo >= 0, pos_hi, np.where(hi <= 0, -neg_lo, np.maximum(-neg_lo, pos_hi)))
    glo, ghi = np.where(lo >= 0, 0.0, -yabs), np.where(hi <= 0, 0.0, yabs)
    zero_y = ~((ylo > 0) | (yhi < 0))
    return np.where(point, rlo, np.where(zero_y, -np.inf, glo)), np.where(point, rhi, np.where(zero_y, np.inf, ghi))


def _fmod_nonneg(lo, hi, y):
    """fmod on [lo, hi] subset of [0, inf) for y > 0 (see :func:`fmod`)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        n = np.floor(lo / y)
        ny_lo, ny_hi = _product(n, y)
        n1y_lo = _product(n + 1.0, y)[0]
        same = (lo >= ny_hi) & (hi < n1y_lo) & (np.abs(n) < 2.0 ** 52)
        rlo = np.maximum(iv.down_cheap(lo - ny_hi), 0.0)
        rhi = np.minimum(iv.up_cheap(hi - ny_lo), y)
    return np.where(same, rlo, 0.0), np.where(same, rhi, y)


def _product(n, y) -> tuple:
    """Float bounds of the exact product n y (exact 0 where n is 0)."""
    p = n * y
    return np.where(n == 0, 0.0, iv.down_cheap(p)), np.where(n == 0, 0.0, iv.up_cheap(p))


def _fmod_pieces(a, b) -> tuple:
    """Where fmod(x, y) may jump once on the box (x >= 0, y a point > 0, (m - 1) y <= lo and
    hi < (m + 1) y for m = floor(hi / y) >= 1, checked with outward-rounded products): the mask and
    enclosures of fmod on the low piece [lo, m y) (x - (m - 1) y in [lo - (m - 1) y, y]) and on the
    high piece [m y, hi] (x - m y in [0, hi - m y]); the two pieces cover the box (one may be
    empty, its enclosure is then merely superfluous)."""
    (lo, hi), y = a, b[0]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        m = np.floor(hi / y)
        my_lo, my_hi = _product(m, y)
        below_hi = _product(m - 1.0, y)[1]
        mask = ((b[0] == b[1]) & (y > 0) & (lo >= 0) & np.isfinite(hi) & (m >= 1) & (m < 2.0 ** 52)
                & (lo < my_hi) & (my_lo <= hi) & (below_hi <= lo) & (hi < _product(m + 1.0, y)[0]))
        low = np.maximum(iv.down_cheap(lo - below_hi), 0.0), y
        high = np.zeros_like(lo), np.clip(iv.up_cheap(hi - my_lo), 0.0, y)
    return mask, low, high


def _nonzero(a):
    return (a[0] > 0) | (a[1] < 0)          # every value of the interval is nonzero


def _zero(a):
    return (a[0] == 0) & (a[1] == 0)        # the interval is {0}


def _truth(certain_true, possibly_true):
    """Interval {0}, {1} or [0, 1] from two boolean arrays."""
    return np.where(certain_true, 1.0, 0.0), np.where(possibly_true, 1.0, 0.0)


def _eq(a, b):
    return _truth((a[0] == a[1]) & (b[0] == b[1]) & (a[0] == b[0]), ~((a[1] < b[0]) | (b[1] < a[0])))


def _if_else_zero(c, x):
    take, drop = _nonzero(c), _zero(c)
    lo = np.where(take, x[0], np.where(drop, 0.0, np.minimum(x[0], 0.0)))
    hi = np.where(take, x[1], np.where(drop, 0.0, np.maximum(x[1], 0.0)))
    return lo, hi


def _monotone(fn):
    """Enclosure of a non-decreasing function applied to both ends (exact for floor, ceil, sign)."""
    return lambda a, _=None: (fn(a[0]), fn(a[1]))


_BINARY = {
    ca.OP_LT: lambda a, b: _truth(a[1] < b[0], ~(a[0] >= b[1])),
    ca.OP_LE: lambda a, b: _truth(a[1] <= b[0], ~(a[0] > b[1])),
    ca.OP_AND: lambda a, b: _truth(_nonzero(a) & _nonzero(b), ~(_zero(a) | _zero(b))),
    ca.OP_OR: lambda a, b: _truth(_nonzero(a) | _nonzero(b), ~(_zero(a) & _zero(b))),
    ca.OP_ADD: iv.add_cheap, ca.OP_SUB: iv.sub, ca.OP_MUL: iv.mul_cheap, ca.OP_DIV: iv.div,
    ca.OP_FMIN: iv.fmin, ca.OP_FMAX: iv.fmax, ca.OP_FMOD: fmod,
    ca.OP_EQ: _eq, ca.OP_NE: lambda a, b: tuple(1.0 - x for x in _eq(a, b)[::-1]),
    ca.OP_IF_ELSE_ZERO: _if_else_zero,
}
_UNARY = {
    ca.OP_ASSIGN: lambda a: a, ca.OP_NEG: iv.neg, ca.OP_SQ: iv.sqr, ca.OP_TWICE: iv.twice,
    ca.OP_SQRT: iv.sqrt, ca.OP_FABS: iv.fabs, ca.OP_SIN: sin, ca.OP_COS: cos,
    ca.OP_INV: lambda a: iv.div((1.0, 1.0), a), ca.OP_NOT: lambda a: _truth(_zero(a), ~_nonzero(a)),
    ca.OP_FLOOR: _monotone(np.floor), ca.OP_CEIL: _monotone(np.ceil), ca.OP_SIGN: _monotone(np.sign),
}
_POWERS = (ca.OP_CONSTPOW, ca.OP_POW)
_SPLITTABLE = (ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_FMOD)
#: Nested case splits on undecided comparisons / fmod jumps per box (2^depth evaluations at most).
SPLIT_DEPTH = 4
#: Boxes evaluated together (bounds the memory of the work arrays: instructions x boxes floats).
CHUNK = 64


class IntervalFunction:
    """Interval version of an SX Function with dense inputs and outputs.

    ``IntervalFunction(f)(*inputs)``: each input is a pair ``(lo, hi)`` of arrays broadcastable to
    shape (N, numel) (entries in CasADi's column-major order; a scalar input may be (N,)); returns
    one ``(lo, hi)`` pair per output, arrays of shape (N, size1, size2).

    The instructions are put in single-assignment form and grouped by their depth in the
    expression graph and their op, so that one NumPy call evaluates every instruction of a group
    on every box (the same operations as one instruction at a time, in a dependency order).
    """

    def __init__(self, f: ca.Function):
        if not f.is_a("SXFunction"):
            raise UnsupportedOperation(f"{f.name()}: only SX Functions can be walked (got {f.class_name()})")
        for kind, count, sparsity in (("input", f.n_in(), f.sparsity_in), ("output", f.n_out(), f.sparsity_out)):
            for i in range(count):
                if not sparsity(i).is_dense():
                    raise UnsupportedOperation(f"{f.name()}: {kind} {i} is sparse; only dense ones are supported")
        self.function = f
        self.shapes_in = [(f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
        self.shapes_out = [(f.size1_out(i), f.size2_out(i)) for i in range(f.n_out())]
        self._compile(f)

    def _compile(self, f: ca.Function) -> None:
        slot, level, consts, inputs, outputs, groups, splits = {}, [], [], [], [], {}, []
        for k in range(f.n_instructions()):
            op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_OUTPUT:
                outputs.append((slot[ins[0]], outs[0], outs[1]))
                continue
            node = len(level)
            if op == ca.OP_CONST:
                consts.append((node, float(f.instruction_constant(k))))
            elif op == ca.OP_INPUT:
                inputs.append((node, ins[0], ins[1]))
            if op in (ca.OP_CONST, ca.OP_INPUT):
                level.append(0)
            else:
                args = [slot[i] for i in ins]
                key = self._group_key(f, op, args, consts)
                level.append(1 + max(level[a] for a in args))
                groups.setdefault((level[-1], key), []).append((node, args[0], args[-1]))
                if op in _SPLITTABLE:
                    splits.append(((level[-1], key), node, op == ca.OP_FMOD, args[0], args[-1]))
            slot[outs[0]] = node
        order = sorted(groups, key=lambda g: g[0])
        position = {key: i for i, key in enumerate(order)}
        splits = sorted((position[key], node, is_fmod, a, b) for key, node, is_fmod, a, b in splits)
        row = self._rows(len(level), [[c[0] for c in consts] + [i[0] for i in inputs]] +
                         [[g[0] for g in groups[gk]] for gk in order], [[g[1:] for g in groups[gk]] for gk in order],
                         [node for node, _, _ in outputs] + [x for sp in splits for x in (sp[1], sp[3], sp[4])])
        self.consts = (row[[c[0] for c in consts]].astype(np.intp), np.array([c[1] for c in consts]))
        self.inputs, self.outputs = ([(row[node], i, nz) for node, i, nz in x] for x in (inputs, outputs))
        self.schedule = [(key[1],) + tuple(row[np.array(col, np.intp)] for col in zip(*groups[key])) for key in order]
        self.splits = [(g, row[node], is_fmod, row[a], row[b]) for g, node, is_fmod, a, b in splits]

    def _rows(self, n_nodes: int, written: list, read: list, pinned: list) -> np.ndarray:
        """Work-array rows (written[0]: constants, inputs; written[g + 1], read[g]: group g's results and operands,
        gathered before it writes): a row is reused once no later group reads it; ``pinned`` nodes keep theirs."""
        free_at, row, free, self.n_nodes = np.zeros(n_nodes, dtype=np.intp), np.full(n_nodes, -1, np.intp), [], 0
        for g, pairs in enumerate(read):
            free_at[np.array(written[g + 1], dtype=np.intp)] = g + 1
            for a, b in pairs:
                free_at[a], free_at[b] = max(free_at[a], g), max(free_at[b], g)
        free_at[np.array(pinned, dtype=np.intp)] = len(read)
        for g, nodes in enumerate(written):
            free.extend(row[np.flatnonzero(free_at == g - 1)].tolist() if g else [])
            for node in nodes:
                row[node], self.n_nodes = (free.pop(), self.n_nodes) if free else (self.n_nodes, self.n_nodes + 1)
        return row

    @staticmethod
    def _group_key(f: ca.Function, op: int, args: list, consts: list) -> tuple:
        """(arity, interval function) of an op; integer powers become unary with their exponent."""
        if op in _POWERS:
            value = dict(consts).get(args[1])
            if value is None or not float(value).is_integer():
                raise UnsupportedOperation(f"{f.name()}: power with a non-integer or non-constant exponent")
            return 1, _integer_power(int(value))
        if op in _UNARY:
            return 1, _UNARY[op]
        if op in _BINARY:
            return 2, _BINARY[op]
        raise UnsupportedOperation(f"{f.name()}: operation {_OP_NAMES.get(op, op)} has no interval enclosure")

    def _inputs(self, inputs) -> tuple:
        if len(inputs) != len(self.shapes_in):
            raise ValueError(f"{self.function.name()}: expected {len(self.shapes_in)} inputs, got {len(inputs)}")
        arrays, n_boxes = [], 1
        for (lo, hi), (r, c) in zip(inputs, self.shapes_in):
            lo, hi = (np.asarray(v, dtype=float) for v in (lo, hi))
            lo, hi = (v.reshape(-1, 1) if v.ndim == 1 and r * c == 1 else np.atleast_2d(v) for v in (lo, hi))
            if lo.shape[-1] != r * c or hi.shape[-1] != r * c:
                raise ValueError(f"{self.function.name()}: an input of {r}x{c} needs {r * c} columns")
            if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
                raise ValueError(f"{self.function.name()}: input intervals must satisfy lo <= hi (no NaN)")
            n_boxes = max(n_boxes, lo.shape[0], hi.shape[0])
            arrays.append((lo, hi))
        arrays = [tuple(np.broadcast_to(v, (n_boxes, v.shape[-1])) for v in pair) for pair in arrays]
        return arrays, n_boxes

    def __call__(self, *inputs) -> list:
        arrays, n_boxes = self._inputs(inputs)
        out = [(np.empty((n_boxes, r * c)), np.empty((n_boxes, r * c))) for r, c in self.shapes_out]
        for start in range(0, n_boxes, CHUNK):
            part = slice(start, min(start + CHUNK, n_boxes))
            chunk = [(a[0][part], a[1][part]) for a in arrays]
            lo, hi = self._run(chunk, {})
            values = self._collect(lo, hi)
            pattern = np.array([self._undecided(lo, hi, sp) for sp in self.splits] or np.zeros((0, lo.shape[1])))
            for key in sorted({tuple(col) for col in pattern.T if col.any()}):
                rows = np.flatnonzero(np.all(pattern.T == np.array(key), axis=1))
                split = self._split([(a[0][rows], a[1][rows]) for a in chunk], {}, 0)
                for (v_lo, v_hi), (s_lo, s_hi) in zip(values, split):
                    v_lo[rows], v_hi[rows] = s_lo, s_hi
            for (o_lo, o_hi), (v_lo, v_hi) in zip(out, values):
                o_lo[part], o_hi[part] = v_lo, v_hi
        return [self._shaped(lo, hi, shape) for (lo, hi), shape in zip(out, self.shapes_out)]

    def _collect(self, lo, hi) -> list:
        values = [(np.empty((lo.shape[1], r * c)), np.empty((lo.shape[1], r * c))) for r, c in self.shapes_out]
        for node, o, nz in self.outputs:
            values[o][0][:, nz], values[o][1][:, nz] = lo[node], hi[node]
        return values

    def _split(self, arrays, choices: dict, depth: int) -> list:
        """Outputs on boxes where a comparison or an fmod is undecided: each side evaluated with
        that instruction forced to it (sound: every point of the box lies on one side), then the
        hull.  At most ``SPLIT_DEPTH`` nested splits; beyond, the plain hull stands."""
        lo, hi = self._run(arrays, choices)
        values = self._collect(lo, hi)
        pending = [sp for sp in self.splits if sp[1] not in choices and self._undecided(lo, hi, sp).any()]
        if not pending or depth >= SPLIT_DEPTH:
            return values
        node = pending[0][1]
        first, second = (self._split(arrays, {**choices, node: side}, depth + 1) for side in (0, 1))
        return [(np.minimum(a[0], b[0]), np.maximum(a[1], b[1])) for a, b in zip(first, second)]

    @staticmethod
    def _undecided(lo, hi, split) -> np.ndarray:
        _, node, is_fmod, a, b = split
        if is_fmod:
            return _fmod_pieces((lo[a], hi[a]), (lo[b], hi[b]))[0]
        return (lo[node] == 0) & (hi[node] == 1)

    def _run(self, arrays, choices: dict) -> tuple:
        n = arrays[0][0].shape[0] if arrays else 1
        lo, hi = np.empty((self.n_nodes, n)), np.empty((self.n_nodes, n))
        ids, values = self.consts
        lo[ids], hi[ids] = values[:, None], values[:, None]
        for node, i, nz in self.inputs:
            lo[node], hi[node] = arrays[i][0][:, nz], arrays[i][1][:, nz]
        forced = [sp for sp in self.splits if sp[1] in choices]
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            for g, ((arity, fn), out, a, b) in enumerate(self.schedule):
                if arity == 2:
                    lo[out], hi[out] = fn((lo[a], hi[a]), (lo[b], hi[b]))
                else:
                    lo[out], hi[out] = fn((lo[a], hi[a]))
                for sp in forced:
                    if sp[0] == g:
                        self._force(lo, hi, sp, choices[sp[1]])
        return lo, hi

    @staticmethod
    def _force(lo, hi, split, side: int) -> None:
        """Replace an undecided comparison by side (0 or 1), an fmod by its low (0) or high piece."""
        _, node, is_fmod, a, b = split
        if is_fmod:
            mask, low, high = _fmod_pieces((lo[a], hi[a]), (lo[b], hi[b]))
            piece = high if side else low
        else:
            mask = (lo[node] == 0) & (hi[node] == 1)
            piece = (float(side), float(side))
        lo[node], hi[node] = np.where(mask, piece[0], lo[node]), np.where(mask, piece[1], hi[node])

    @staticmethod
    def _shaped(lo, hi, shape):
        lo, hi, n, (r, c) = np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi), lo.shape[0], shape
        return lo.reshape(n, c, r).transpose(0, 2, 1), hi.reshape(n, c, r).transpose(0, 2, 1)


def _integer_power(k: int):
    return lambda a: iv.pown(a, k)
