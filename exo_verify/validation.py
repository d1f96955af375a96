"""Reading and validating user files: the helpers every loader shares.

Each helper raises :class:`~exo_verify.errors.InputError` with one line naming the file or
field and the problem.
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

from .errors import InputError


def number(value, where: str) -> float:
    """A finite real number from a parsed YAML/JSON value.

    YAML 1.1 (PyYAML) reads exponent forms such as ``1e3`` or ``1.0e7`` as strings; numeric
    strings are therefore accepted, anything else that is not an int or float is refused.
    """
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise InputError(f"{where}: expected a number, got {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}: expected a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:
        raise InputError(f"{where}: an integer of {value.bit_length()} bits is too large for a "
                         f"floating-point number") from None
    if not math.isfinite(x):
        raise InputError(f"{where}: must be finite, got {value!r}")
    return x


#: Physical plausibility of robot descriptions (YAML and URDF alike): beyond these a value is a typo or
#: a unit slip (mm for m, g for kg, degrees for radians), not a robot.
MAX_MASS = 1e4            # kg, a link's mass
MAX_LENGTH = 100.0        # m, a DH a or d, an origin's xyz, a COM offset
MAX_GRAVITY = 100.0       # m/s^2, the norm of the gravity vector
MAX_LIMIT = 4 * math.pi   # rad, a joint limit (two turns each way)
MIN_PRINCIPAL_RATIO = 1e-9   # a principal moment below this fraction of the link's largest is refused
MIN_GYRATION = 1e-6       # m: a principal moment below m (1 um)^2 is refused (a point mass has inertia 0)
MAX_FILE_BYTES = 10 * 2**20  # a description (robot, gains) file larger than this is refused unread


def bounded(value, where: str, limit: float, unit: str) -> float:
    """:func:`number`, refused when its magnitude exceeds ``limit`` (``unit`` names the unit in the message)."""
    x = number(value, where)
    if abs(x) > limit:
        raise InputError(f"{where}: {x:g} {unit} exceeds the plausible magnitude {limit:g} {unit}")
    return x


def check_mass(mass: float, where: str) -> None:
    """A link mass: 0 (a massless link) or in (0, MAX_MASS] kg."""
    if mass < 0:
        raise InputError(f"{where}: must be positive (or 0 for a massless link), got {mass:g}")
    if mass > MAX_MASS:
        raise InputError(f"{where}: {mass:g} kg exceeds the plausible {MAX_MASS:g} kg (grams given?)")


def check_gravity(g, where: str) -> None:
    norm = math.sqrt(sum(x * x for x in g))
    if norm > MAX_GRAVITY:
        raise InputError(f"{where}: |g| = {norm:g} m/s^2 exceeds the plausible {MAX_GRAVITY:g} m/s^2")


def check_limits(lower: float, upper: float, where: str) -> None:
    """A joint range: lower below upper, both within two turns."""
    if lower >= upper:
        raise InputError(f"{where}: lower {lower:g} must be below upper {upper:g} (reversed?)")
    if max(abs(lower), abs(upper)) > MAX_LIMIT:
        raise InputError(f"{where}: [{lower:g}, {upper:g}] exceeds two turns (|limit| <= 4 pi = {MAX_LIMIT:.4g} rad); "
                         f"angles are in radians (degrees given?)")


def check_inertia_scale(eig, mass: float, where: str) -> None:
    """Principal moments (ascending) of a nonzero inertia of a link of ``mass``: none above m (100 m)^2,
    none below m (1 um)^2 nor below MIN_PRINCIPAL_RATIO times the largest (a value lost in rounding or a
    unit slip, not a body)."""
    top = float(max(abs(eig[0]), abs(eig[-1])))
    cap = mass * MAX_LENGTH ** 2
    if top > cap:
        raise InputError(f"{where}: principal moment {top:g} kg m^2 exceeds mass * (100 m)^2 = {cap:g} kg m^2")
    floor = mass * MIN_GYRATION ** 2
    if eig[0] < floor:
        raise InputError(f"{where}: principal moment {eig[0]:g} kg m^2 is below mass * (1 um)^2 = {floor:g} kg m^2 "
                         f"(give inertia 0 for a point mass)")
    if eig[0] < MIN_PRINCIPAL_RATIO * eig[-1]:
        raise InputError(f"{where}: principal moment {eig[0]:g} kg m^2 is below {MIN_PRINCIPAL_RATIO:g} times the "
                         f"largest ({eig[-1]:g} kg m^2)")


def read_text(path, kind: str) -> str:
    """The UTF-8 text of a file of at most MAX_FILE_BYTES (InputError otherwise, naming the file)."""
    p = Path(path)
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise InputError(f"{path}: {size} bytes, larger than the {MAX_FILE_BYTES // 2**20} MB accepted for a {kind}")
    data = p.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})") from None


def unknown_keys(mapping: dict, allowed) -> list:
    """The keys of ``mapping`` not in ``allowed``, as sorted text.

    YAML keys may be numbers, null or booleans next to strings (``1: x``, ``~: y``): they are
    compared by their text, never by ``<`` across types.
    """
    return sorted(str(k) for k in mapping if k not in allowed)


class _DuplicateKey(yaml.YAMLError):
    def __init__(self, key, first, second):
        super().__init__(f"key '{key}' given twice (lines {first + 1} and {second + 1})")


class _LoneSurrogate(yaml.YAMLError):
    def __init__(self, line):
        super().__init__(f"line {line + 1}: a \\u escape of a lone surrogate (U+D800-U+DFFF) is not text; "
                         f"write the character itself or a \\U escape")


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last) and text
    that is not Unicode (a ``"\\ud800"`` escape: it could not be printed or written)."""

    def construct_scalar(self, node):
        value = super().construct_scalar(node)
        if isinstance(value, str) and any("\ud800" <= c <= "\udfff" for c in value):
            try:   # a UTF-16 pair written as two escapes (as JSON writers do) is one character
                value = value.encode("utf-16", "surrogatepass").decode("utf-16")
            except UnicodeDecodeError:
                raise _LoneSurrogate(node.start_mark.line) from None
        return value

    def construct_mapping(self, node, deep=False):
        # keys written in this mapping must be unique; merge keys (<<: *anchor) are left to PyYAML,
        # whose merge semantics let a written key override a merged one
        seen = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                if key in seen:
                    raise _DuplicateKey(key, seen[key], key_node.start_mark.line)
                seen[key] = key_node.start_mark.line
            except TypeError:   # an unhashable key: PyYAML's own error names it below
                continue
        return super().construct_mapping(node, deep)


def refuse_special_file(path, kind: str) -> None:
    """InputError for an empty path (``Path("")`` is the current directory), or one that exists but is
    neither a regular file nor a directory: reading a FIFO (or ``/dev/stdin``) would wait for a writer
    that never comes."""
    if str(path) == "":
        raise InputError(f"empty file name given for the {kind}")
    p = Path(path)
    if p.exists() and not p.is_file() and not p.is_dir():
        raise InputError(f"{path}: not a regular file (a FIFO, device or socket), expected a {kind}")


def read_yaml(path, kind: str):
    """Parsed content of a YAML file; ``kind`` names the file in messages ("gains file", ...)."""
    refuse_special_file(path, kind)
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{path}: is a directory, expected a {kind}")
    if not p.is_file():
        raise InputError(f"{path}: {kind} not found")
    try:
        text = read_text(p, kind)
        if text.lstrip().startswith("<"):
            hint = ("a URDF is read when its name ends in .urdf" if kind == "robot file"
                    else "a URDF is given as --robot")
            raise InputError(f"{path}: XML (a URDF robot description?), not a YAML {kind}; {hint}")
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 -- a SafeLoader subclass
    except InputError:
        raise
    except (_DuplicateKey, _LoneSurrogate) as exc:
        raise InputError(f"{path}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"{path}: YAML syntax error{where}: {getattr(exc, 'problem', exc)}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the file ({exc})") from None
    except RecursionError:
        raise InputError(f"{path}: nested too deeply to read") from None
    except ValueError as exc:  # e.g. an integer literal longer than Python converts (4300 digits)
        raise InputError(f"{path}: unreadable value ({str(exc).splitlines()[0]})") from None


def _can_create_in(directory: Path) -> bool:
    """True when a file can really be created in ``directory`` (a probe file, removed again)."""
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=directory, prefix=".exo-verify-probe-"):
            return True
    except OSError:
        return False


def check_output_file(path, option: str) -> None:
    """InputError unless ``path`` can be written as a file (checked before any long computation)."""
    p = Path(path)
    if str(path) == "":
        raise InputError(f"{option}: empty file name")
    if p.is_dir():
        raise InputError(f"{option} {path}: is a directory, expected a file path")
    if p.is_symlink():
        raise InputError(f"{option} {path}: is a symbolic link; give the path of the file itself")
    if p.exists() and not p.is_file():
        raise InputError(f"{option} {path}: exists and is not a regular file (device, FIFO or socket)")
    parent = p.resolve().parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: directory {parent} does not exist")
    if not _can_create_in(parent):
        raise InputError(f"{option} {path}: cannot write in {parent}")


def check_output_dir(path, option: str) -> None:
    """InputError unless ``path`` is a writable directory or can be created as one."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{option} {path}: exists and is not a directory")
    existing = p if p.exists() else next((a for a in p.resolve().parents if a.exists()), None)
    if existing is None or not existing.is_dir() or not _can_create_in(existing):
        raise InputError(f"{option} {path}: cannot create or write this directory")


def json_unique_keys(where: str):
    """An ``object_pairs_hook`` for :func:`json.loads` refusing a key given twice in one object
    (the json module keeps the last): InputError naming ``where`` and the key."""
    def hook(pairs):
        out = {}
        for key, value in pairs:
            if key in out:
                raise InputError(f"{where}: key {key!r} given twice in one JSON object")
            out[key] = value
        return out
    return hook
