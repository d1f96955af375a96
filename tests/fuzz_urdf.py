"""Mutated URDF files for the fuzz tests (tests/test_fuzz_urdf.py).

A base arm (two revolute joints, a continuous one, a fixed tool body, rpy and a skew axis) is parsed
once; a case applies one to three mutations to a copy: a number of an attribute replaced (NaN, inf,
huge, tiny, zero, negative, text, empty, an integer too long for a float), an element removed or
given twice, an attribute removed.
"""

import copy
import xml.etree.ElementTree as ET

from hypothesis import strategies as st

BASE = """<?xml version="1.0"?>
<robot name="fuzz_arm">
  <link name="base"><inertial><mass value="2.0"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="link1"><inertial><origin xyz="0.05 -0.02 0.1" rpy="0.3 -0.4 0.7"/><mass value="1.0"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.025" iyz="0.0014" izz="0.03"/></inertial></link>
  <link name="link2"><inertial><origin xyz="0.1 0.02 -0.03" rpy="-0.2 0.5 0.1"/><mass value="0.8"/>
    <inertia ixx="0.01" ixy="0.0005" ixz="-0.001" iyy="0.012" iyz="0.0007" izz="0.015"/></inertial></link>
  <link name="link3"><inertial><origin xyz="0 0.03 0.05" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0.04" rpy="0.1 0.2 0.3"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0015"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0.01 0.02 0.3" rpy="0.1 -0.2 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/><dynamics damping="0.1" friction="0.2"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.2 -0.05 0.1" rpy="1.2 0.1 -0.4"/><axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-7" upper="7" effort="10" velocity="2"/></joint>
  <joint name="j3" type="continuous"><parent link="link2"/><child link="link3"/>
    <origin xyz="0.25 0 0" rpy="0 0.5 0"/><axis xyz="0 1 0"/></joint>
  <joint name="tool_fixed" type="fixed"><parent link="link3"/><child link="tool"/>
    <origin xyz="0.3 0.01 -0.02" rpy="0.4 0.3 -0.2"/></joint>
</robot>
"""

ROOT = ET.fromstring(BASE)
#: (index path from the root, attribute) of every number of the base file
NUMBERS = []
#: index paths of every element below the root
ELEMENTS = []


def _collect(el, at):
    for i, sub in enumerate(el):
        here = at + (i,)
        ELEMENTS.append(here)
        for attr, text in sub.attrib.items():
            try:
                [float(v) for v in text.split()]
            except ValueError:
                continue
            NUMBERS.append((here, attr))
        _collect(sub, here)


_collect(ROOT, ())

ODD = ["nan", "NaN", "inf", "-inf", "1e400", "1e300", "-1e300", "1e30", "1e-30", "1e-300", "0", "-0", "-1",
       "1e5", "-1e5", "13", "-13", "abc", "", " ", "1,5", "0x10", "9" * 400, "1e-9", "3.5"]
VALUES = st.one_of(st.sampled_from(ODD), st.floats(allow_nan=True, allow_infinity=True).map(repr))


def _find(root, at):
    el = root
    for i in at:
        el = el[i]
    return el


def _parent(root, at):
    return _find(root, at[:-1])


def _apply(root, mutation):
    kind = mutation[0]
    if kind == "number":
        _, (at, attr), position, value = mutation
        el = _find(root, at)
        if el is None or attr not in el.attrib:
            return
        parts = el.get(attr).split()
        if position is None or not parts:
            el.set(attr, value)
        else:
            parts[position % len(parts)] = value
            el.set(attr, " ".join(parts))
    elif kind == "drop-attribute":
        _, (at, attr) = mutation
        el = _find(root, at)
        if el is not None:
            el.attrib.pop(attr, None)
    else:
        _, at = mutation
        try:
            parent, el = _parent(root, at), _find(root, at)
        except IndexError:   # an earlier mutation removed it
            return
        if kind == "remove":
            parent.remove(el)
        else:
            parent.insert(list(parent).index(el) + 1, copy.deepcopy(el))


MUTATION = st.one_of(
    st.tuples(st.just("number"), st.sampled_from(NUMBERS), st.one_of(st.none(), st.integers(0, 2)), VALUES),
    st.tuples(st.just("drop-attribute"), st.sampled_from(NUMBERS)),
    st.tuples(st.sampled_from(["remove", "duplicate"]), st.sampled_from(ELEMENTS)),
)


@st.composite
def urdf_texts(draw, max_mutations: int = 3):
    """The base arm with one to ``max_mutations`` mutations, as URDF text."""
    root = copy.deepcopy(ROOT)
    for mutation in draw(st.lists(MUTATION, min_size=1, max_size=max_mutations)):
        try:
            _apply(root, mutation)
        except IndexError:   # a path shifted by an earlier removal or duplicate
            continue
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode")
