"""Random YAML text for the fuzz tests (tests/test_fuzz_inputs.py), written as source so that anything
YAML allows can appear: keys given twice, numbers PyYAML reads in odd ways, tags, anchors, deep nesting.

A node is a scalar token (YAML source text) or ``("seq", [nodes])`` / ``("map", [(key token, node)])``;
:func:`document` writes a node as a file (block style at the top, one key a line, flow style below).
"""

import json
import math

import yaml
from hypothesis import strategies as st


def seq(items):
    return ("seq", list(items))


def mapping(items):
    return ("map", list(items))


def float_token(x: float) -> str:
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    return repr(x)   # '1e-05' is a string in YAML 1.1: the loaders read numeric strings as numbers


def token(x) -> str:
    """YAML source of a parsed scalar (for the example files)."""
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return float_token(x)
    if isinstance(x, int):
        return str(x)
    return json.dumps(str(x))


def node_of(obj):
    if isinstance(obj, dict):
        return mapping([(token(k), node_of(v)) for k, v in obj.items()])
    if isinstance(obj, list):
        return seq([node_of(v) for v in obj])
    return token(obj)


def emit(node) -> str:
    if isinstance(node, str):
        return node
    kind, items = node
    if kind == "seq":
        return "[" + ", ".join(emit(c) for c in items) + "]"
    return "{" + ", ".join(f"{emit(k)}: {emit(v)}" for k, v in items) + "}"


def document(node) -> str:
    """Block style at the top (one key a line, so duplicates are on different lines), flow below."""
    if isinstance(node, tuple) and node[0] == "map" and node[1]:
        return "".join(f"{k}: {emit(v)}\n" for k, v in node[1])
    return emit(node) + "\n"


FIELD_NAMES = ["controller", "delta", "gains", "k1", "k2", "k3", "rho", "omega1", "omega2", "name", "gravity",
               "convention", "links", "dh", "a", "alpha", "d", "offset", "mass", "com", "inertia", "limits",
               "uncertainty", "notes", "description", "sources", "assumptions", "drive", "friction", "armature",
               "motor_inertia", "gear_ratio", "viscous", "coulomb", "base", "tool", "xyz", "rpy", "mdh"]
SPECIAL_NUMBERS = st.sampled_from([
    ".nan", ".NaN", ".inf", "-.inf", "+.inf", "-0.0", "0.0", "0", "-0", "5e-324", "4.9e-324", "1e-310",
    "2.2250738585072014e-308", "1.7976931348623157e+308", "1e309", "1.0e+309", "-1e309", "1e-400", "0x1F",
    "0o17", "017", "0b101", "1_000", "1:30", "190:20:30.15", "'1e3'", '"1e3"', "'nan'", "'inf'", "'-inf'",
    "'1e400'", "' 3 '", "'0x10'", "'1_0'", "'infinity'", "1e3", "-1.5"])
#: 400 digits overflow a float; past 4300 digits Python refuses to convert an integer at all
LONG_NUMBERS = st.sampled_from([("1", "0", 400, ""), ("-", "9", 320, ""), ("0.", "0", 400, "1"), ("", "7", 4400, ""),
                                ("1", "0", 400, ".5")]).map(lambda p: p[0] + p[1] * p[2] + p[3])
WORDS = st.sampled_from([
    "true", "false", "yes", "no", "on", "off", "~", "null", "", "2001-12-14", "2001-12-14t21:59:43.10-05:00",
    "auto", "AUTO", "' auto '", "dic", "3sta", "ntsmc", "DIC", "dh", "DH", "[]", "{}", "!!binary aGVsbG8=",
    "!!str 1", "!!float 1", "!!int '12'", "!!set {a, b}", "!!omap [{a: 1}]", "!!python/tuple [1, 2]",
    "!!python/object:os.system x", "&x 1", "*x", "!local 1", "'\\u2028'", '"\\ud800"', '"a\\nb"', '"\\x00"'])
STRINGS = st.text(max_size=12).map(json.dumps)   # ASCII-escaped double-quoted YAML strings
PLAUSIBLE = st.floats(1e-3, 1e3).map(repr)
NUMBERS = st.one_of(PLAUSIBLE, SPECIAL_NUMBERS, LONG_NUMBERS,
                    # unbounded floats() include NaN, the infinities and subnormals by default (on every
                    # Hypothesis 6; the allow_subnormal keyword itself only exists from 6.30)
                    st.floats(allow_nan=True, allow_infinity=True).map(float_token),
                    st.integers(-10, 10**6).map(str),   # and integers of 300 to 420 digits, either sign:
                    st.tuples(st.integers(-10**6, 10**6), st.integers(300, 420)).map(lambda t: str(t[0] * 10**t[1])))
SCALARS = st.one_of(NUMBERS, NUMBERS, WORDS, STRINGS)
KEYS = st.one_of(st.sampled_from(FIELD_NAMES), st.sampled_from(FIELD_NAMES),
                 st.sampled_from(["1", "0.5", "~", "true", "no", ".nan", "2001-12-14", "'k1'", '"gains"', "[1]",
                                  "{a: 1}", "!!binary aGk=", "<<", "*x"]), STRINGS)


def mostly(common, other, percent: int):
    """``common`` ``percent`` % of the time (st.one_of flattens nested one_of: its weights are per leaf)."""
    return st.integers(0, 99).flatmap(lambda i: common if i < percent else other)


NUMBER_LISTS = st.lists(mostly(PLAUSIBLE, NUMBERS, 60), max_size=7).map(seq)


@st.composite
def deep(draw):
    """Nesting from a few levels to far past what the YAML reader recurses into."""
    depth = draw(st.one_of(st.integers(1, 30), st.integers(1, 30), st.integers(1, 30), st.integers(30, 1500)))
    opener, closer = draw(st.sampled_from([("[", "]"), ("{a: ", "}"), ("[{a: ", "}]")]))
    return opener * depth + draw(SCALARS) + closer * depth


NODES = st.recursive(SCALARS, lambda kids: st.one_of(st.lists(kids, max_size=5).map(seq),
                                                     st.lists(st.tuples(KEYS, kids), max_size=5).map(mapping)),
                     max_leaves=20)
VALUES = st.one_of(SCALARS, SCALARS, NUMBER_LISTS, NODES, deep())


def mutate(draw, node, values):
    """``node`` with one mutation at a random place: a value replaced or wrapped in lists, a key deleted,
    added (perhaps once more) or an entry appended, a mapping or list emptied."""
    if isinstance(node, tuple) and node[1] and draw(st.integers(0, 3)):   # descend 3 times out of 4
        kind, items = node[0], list(node[1])
        i = draw(st.integers(0, len(items) - 1))
        items[i] = (items[i][0], mutate(draw, items[i][1], values)) if kind == "map" else mutate(draw, items[i], values)
        return (kind, items)
    ops = ["replace", "wrap"] + (["delete", "add", "empty", "duplicate"] if isinstance(node, tuple) else [])
    op = draw(st.sampled_from(ops))
    if op == "replace":
        return draw(values)
    if op == "wrap":   # [v], [[v]] or [v, v]
        return [seq([node]), seq([seq([node])]), seq([node, node])][draw(st.integers(0, 2))]
    kind, items = node
    if op == "empty":
        return (kind, [])
    if op in ("delete", "duplicate") and items:
        i = draw(st.integers(0, len(items) - 1))
        if op == "delete":
            return (kind, items[:i] + items[i + 1:])
        if kind == "map":   # the same key again, with another value
            return (kind, items + [(items[i][0], draw(values))])
    new = (draw(KEYS), draw(values)) if kind == "map" else draw(values)
    return (kind, items + [new])


@st.composite
def mutated(draw, roots, values=VALUES, most=3, render=document):
    """One of ``roots`` with 1 to ``most`` mutations, as YAML text (``render=emit``: one line, JSON-like)."""
    node = draw(st.sampled_from(roots))
    for _ in range(draw(st.integers(1, most))):
        node = mutate(draw, node, values)
    return render(node)


def leaves(node, path=()):
    """Paths (indices) of the scalars and empty containers of ``node``."""
    if not isinstance(node, tuple) or not node[1]:
        yield path
        return
    kind, items = node
    for i, item in enumerate(items):
        yield from leaves(item[1] if kind == "map" else item, (*path, i))


def replace_at(node, path, new):
    if not path:
        return new
    kind, items = node[0], list(node[1])
    i = path[0]
    items[i] = (items[i][0], replace_at(items[i][1], path[1:], new)) if kind == "map" else replace_at(
        items[i], path[1:], new)
    return (kind, items)


#: the default replacements of :func:`gentle`: a plausible number 70 % of the time
GENTLE_VALUES = mostly(PLAUSIBLE, VALUES, 70)


@st.composite
def gentle(draw, roots, values=GENTLE_VALUES, keep=False, render=document):
    """One scalar of an example (any, equally likely) replaced, most often by a plausible number: many of
    these files are valid, so that the checks after loading run too; ``keep``: sometimes none replaced."""
    node = draw(st.sampled_from(roots))
    if not (keep and draw(st.booleans())):
        node = replace_at(node, draw(st.sampled_from(list(leaves(node)))), draw(values))
    return render(node)


def example_nodes(paths):
    """The YAML files ``paths`` as nodes (the roots of the mutations)."""
    return [node_of(yaml.safe_load(p.read_text())) for p in paths]


GAIN_NAMES = ["k1", "k2", "k3", "rho", "omega1", "omega2"]
GAINS_SHAPED = st.builds(
    lambda c, d, g: document(mapping([("controller", c), ("delta", d), ("gains", mapping(g))])),
    st.sampled_from(["dic", "3sta", "ntsmc", "DIC", "bogus", "[dic]"]), st.one_of(NUMBER_LISTS, VALUES),
    st.lists(st.tuples(st.sampled_from(GAIN_NAMES), st.one_of(PLAUSIBLE, NUMBER_LISTS, VALUES)), max_size=6,
             unique_by=lambda kv: kv[0]))


def documents(roots, shaped=None):
    """YAML text (or raw bytes): mutated examples most often, random structures, deep nesting."""
    wild, mild = mutated(roots), gentle(roots)
    parts = [wild, wild, mild, mild, NODES.map(document), st.binary(max_size=64)]
    return st.one_of(*parts, *([shaped] if shaped is not None else []))
