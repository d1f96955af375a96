"""Certificate files: exact round trip, atomic writing, strict validation naming the field."""

import copy
import json
import os
from fractions import Fraction as F
from pathlib import Path

import pytest

from exo_verify.errors import InputError
from exo_verify.lyapunov.certificate import FORMAT, read_certificate, write_certificate
from exo_verify.lyapunov.proof import ProofResult
from exo_verify.lyapunov.terms import Term

FIXTURE = Path(__file__).parent / "fixtures" / "dic_gf6_certificate.json"


def _entry():
    return {"joint": 2, "controller": "3sta", "gains": {"k1": 5.5, "k2": 0.1, "k3": 10.2}, "delta": 0.3,
            "family": "paper", "terms": [Term((F(4, 3), 0, 0), ("abs", "abs", "abs")),
                                         Term((F(2, 3), 1, 0), ("sgn", "sgn", "abs"))],
            "coefficients": [F(1, 3), F(-7, 11)],
            "proof": ProofResult(True, 0.5, -0.25, 0.25, 1234, 1.5, "proven by ..."),
            "evidence": {"lp_rounds": 3}}


def test_round_trip_is_exact(tmp_path):
    path = tmp_path / "c.json"
    write_certificate(path, [_entry()])
    (ent,) = read_certificate(path)
    ref = _entry()
    for key in ("joint", "controller", "gains", "delta", "family", "terms", "coefficients", "evidence"):
        assert ent[key] == ref[key], key
    assert ent["gains"]["k2"] == 0.1                      # the exact binary float comes back
    assert ent["proof"].proven and ent["proof"].n_boxes == 1234 and ent["proof"].margin == 0.25
    obj = json.loads(path.read_text())
    assert obj["format"] == FORMAT
    assert obj["joints"][0]["coefficients"] == ["1/3", "-7/11"]
    assert obj["joints"][0]["terms"][1] == {"e1": ["2/3", "sgn"], "psi": ["1", "sgn"], "e3": ["0", "abs"]}


def test_fixture_reads():
    (ent,) = read_certificate(FIXTURE)
    assert ent["controller"] == "dic" and len(ent["terms"]) == len(ent["coefficients"]) == 15


def test_write_is_atomic_and_validates(tmp_path):
    path = tmp_path / "c.json"
    path.write_text("old")
    bad = _entry()
    bad["controller"] = "ntsmc"
    with pytest.raises(InputError):
        write_certificate(path, [bad])
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["c.json"]               # no temp file left behind
    bad = _entry()
    bad["coefficients"] = bad["coefficients"][:1]
    with pytest.raises(InputError):
        write_certificate(path, [bad])
    assert path.read_text() == "old"


def _mutations():
    """(description, function mutating the JSON object, word the message must contain)."""
    def joint(f):
        return lambda o: f(o["joints"][0])
    return [
        ("format", lambda o: o.update(format="other/2"), "format"),
        ("top extra", lambda o: o.update(extra=1), "extra"),
        ("no joints", lambda o: o.update(joints=[]), "joints"),
        ("missing gains", joint(lambda j: j.pop("gains")), "gains"),
        ("unknown field", joint(lambda j: j.update(note="x")), "note"),
        ("joint zero", joint(lambda j: j.update(joint=0)), "joint"),
        ("controller", joint(lambda j: j.update(controller="pid")), "controller"),
        ("gain key", joint(lambda j: j["gains"].update(k4=1.0)), "gains"),
        ("gain negative", joint(lambda j: j["gains"].update(k1=-1.0)), "gains.k1"),
        ("gain string", joint(lambda j: j["gains"].update(k2="3")), "gains.k2"),
        ("delta zero", joint(lambda j: j.update(delta=0)), "delta"),
        ("delta bool", joint(lambda j: j.update(delta=True)), "delta"),
        ("family", joint(lambda j: j.update(family="")), "family"),
        ("coefficient decimal", joint(lambda j: j["coefficients"].__setitem__(0, "0.5")), "coefficients[0]"),
        ("coefficient zero den", joint(lambda j: j["coefficients"].__setitem__(1, "1/0")), "coefficients[1]"),
        ("coefficient number", joint(lambda j: j["coefficients"].__setitem__(1, 0.5)), "coefficients[1]"),
        ("coefficient count", joint(lambda j: j["coefficients"].pop()), "coefficients"),
        ("term kind", joint(lambda j: j["terms"][0].update(e1=["4/3", "odd"])), "terms[0]"),
        ("term power", joint(lambda j: j["terms"][0].update(e1=["-1", "abs"])), "terms[0]"),
        ("term keys", joint(lambda j: j["terms"][0].pop("e3")), "terms[0]"),
        ("duplicate term", joint(lambda j: j["terms"].__setitem__(1, j["terms"][0])), "twice"),
        ("coordinates", joint(lambda j: j.update(coordinates=["e1", "e2", "e3"])), "coordinates"),
        ("proof field", joint(lambda j: j["proof"].pop("margin")), "proof"),
        ("proof proven", joint(lambda j: j["proof"].update(proven="yes")), "proof.proven"),
        ("proof boxes", joint(lambda j: j["proof"].update(n_boxes=-3)), "proof.n_boxes"),
        ("duplicate joint", lambda o: o["joints"].append(copy.deepcopy(o["joints"][0])), "twice"),
    ]


@pytest.mark.parametrize("name,mutate,word", _mutations(), ids=[m[0] for m in _mutations()])
def test_malformed_files_name_the_field(tmp_path, name, mutate, word):
    path = tmp_path / "c.json"
    write_certificate(path, [_entry()])
    obj = json.loads(path.read_text())
    mutate(obj)
    path.write_text(json.dumps(obj))
    with pytest.raises(InputError) as err:
        read_certificate(path)
    assert word in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("text,word", [("{not json", "invalid JSON"), ("[1, 2]", "top level"),
                                       ('{"format": "exo-verify-certificate/1", "joints": [{"delta": NaN}]}',
                                        "non-finite")])
def test_unparsable_files(tmp_path, text, word):
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        read_certificate(path)
    assert word in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        read_certificate(tmp_path / "nope.json")


def test_evidence_with_numpy_and_non_finite_values_is_written(tmp_path):
    import numpy as np
    ent = _entry()
    ent["evidence"] = {"n": np.int64(3), "ok": np.bool_(True), "arr": np.array([1.0, np.inf]),
                       "nan": float("nan"), "frac": F(1, 3)}
    path = tmp_path / "c.json"
    write_certificate(path, [ent])
    (back,) = read_certificate(path)
    assert back["evidence"] == {"n": 3, "ok": True, "arr": [1.0, None], "nan": None, "frac": "1/3"}
