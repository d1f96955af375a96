"""The robot file: bad input gets one clear line naming file, field and problem; exit 2."""

import copy

import pytest
import yaml

from exo_verify.cli.main import main
from exo_verify.errors import InputError
from exo_verify.symbolic_model import build_model, load_robot
from exo_verify.symbolic_model.robot import default_robot_path

BASE = yaml.safe_load(default_robot_path().read_text())


def _mutate(fn):
    data = copy.deepcopy(BASE)
    fn(data)
    return data


CASES = {
    "missing field": (lambda d: d["links"][1].pop("mass"), "links[1]: missing field 'mass'"),
    "non-symmetric inertia": (lambda d: d["links"][2]["inertia"][0].__setitem__(1, 0.01), "not symmetric"),
    "non-positive-definite inertia": (
        lambda d: d["links"][0].__setitem__("inertia", [[1, 0, 0], [0, -1, 0], [0, 0, 1]]), "not positive definite"),
    "negative mass": (lambda d: d["links"][3].__setitem__("mass", -2.0),
                      "links[3].mass (link 'elbow_flexion_extension'): must be positive"),
    "wrong vector length": (lambda d: d["links"][4].__setitem__("com", [0.1, 0.2]),
                            "links[4].com (link 'wrist_flexion_extension'): expected 3 numbers"),
    "limits reversed": (lambda d: d["links"][0].__setitem__("limits", [1.0, -1.0]), "links[0].limits"),
    "unknown convention": (lambda d: d.__setitem__("convention", "mdh2"), "unknown convention"),
    "gravity length": (lambda d: d.__setitem__("gravity", [0, 0]), "gravity: expected 3 numbers"),
    "non-numeric": (lambda d: d["links"][0]["dh"].__setitem__("a", "x"), "links[0].dh.a: expected a number"),
    "unknown field": (lambda d: d["links"][0].__setitem__("colour", "red"), "unknown field(s) colour"),
    "uncertainty out of range": (lambda d: d["links"][0]["uncertainty"].__setitem__("mass", 1.5), "uncertainty.mass"),
    "triangle inequality": (
        lambda d: d["links"][0].__setitem__("inertia", [[1, 0, 0], [0, 1, 0], [0, 0, 3]]), "triangle inequality"),
    "implausible mass": (lambda d: d["links"][3].__setitem__("mass", 1e30),
                         "links[3].mass (link 'elbow_flexion_extension'): 1e+30 kg exceeds the plausible 10000 kg"),
    "implausible inertia": (lambda d: d["links"][0].__setitem__("inertia", [[1e30, 0, 0], [0, 1e30, 0], [0, 0, 1e30]]),
                            "links[0].inertia (link 'shoulder_flexion_extension'): principal moment 1e+30"),
    "tiny inertia": (lambda d: d["links"][0].__setitem__("inertia", [[1e-30, 0, 0], [0, 1e-30, 0], [0, 0, 1e-30]]),
                     "principal moment 1e-30 kg m^2 is below mass * (1 um)^2"),
    "flat inertia": (lambda d: d["links"][0].__setitem__("inertia", [[1, 0, 0], [0, 1, 0], [0, 0, 1e-12]]),
                     "is below 1e-09 times the largest"),
    "implausible DH length": (lambda d: d["links"][1]["dh"].__setitem__("a", 1e30),
                              "links[1].dh.a (link 'shoulder_abduction_adduction'): 1e+30 m exceeds"),
    "implausible COM": (lambda d: d["links"][1].__setitem__("com", [0, 500, 0]),
                        "links[1].com[1] (link 'shoulder_abduction_adduction'): 500 m exceeds"),
    "implausible gravity": (lambda d: d.__setitem__("gravity", [0, 0, -9.81e30]), "gravity: |g| = 9.81e+30 m/s^2"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_robot_file_is_one_clear_line(case, tmp_path, capsys):
    mutate, expected = CASES[case]
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(_mutate(mutate)))
    with pytest.raises(InputError) as err:
        build_model(str(path))
    assert expected in str(err.value)
    assert str(path) in str(err.value)
    assert main(["model", "--robot", str(path)]) == 2
    out, errout = capsys.readouterr()
    assert out == ""
    assert len(errout.strip().splitlines()) == 1 and expected in errout
    assert "Traceback" not in errout


def test_yaml_syntax_error_and_missing_file(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\nlinks: [\n")
    assert main(["model", "--robot", str(path)]) == 2
    assert "YAML syntax error" in capsys.readouterr().err
    assert main(["codegen", "--out", str(tmp_path / "c"), "--robot", str(tmp_path / "none.yaml")]) == 2
    assert "not found" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()  # nothing half-written


def test_default_robot_is_the_documented_exoskeleton():
    robot = load_robot()
    assert robot.n == 5
    assert robot.joint_names == ["shoulder_flexion_extension", "shoulder_abduction_adduction",
                                 "shoulder_internal_external_rotation", "elbow_flexion_extension",
                                 "wrist_flexion_extension"]
    deg = robot.limits * 180 / 3.141592653589793
    expected = [(-45, 90), (0, 90), (-90, 90), (0, 125), (-75, 75)]  # the paper's Table 5
    for (lo, hi), (elo, ehi) in zip(deg, expected):
        assert abs(lo - elo) < 1e-6 and abs(hi - ehi) < 1e-6


def test_limits_in_degrees_are_refused(tmp_path):
    data = copy.deepcopy(BASE)
    data["links"][0]["limits"] = [-45, 90]
    path = tmp_path / "deg.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError, match="radians"):
        load_robot(str(path))
