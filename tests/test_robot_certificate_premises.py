"""Robot certificates record every premise of their claims, and `exo-verify check` re-derives each claim.

On the two-joint robot of tests/test_robot_level.py (elbow and wrist of the shipped exoskeleton) at
uncertainty scale 0: a certificate for each of eq. 31 on/off x compensation on/off checks (exit 0,
every claim confirmed); a changed premise or claim is refused (exit 1 naming the claim and both
values, or exit 2 naming the field), never accepted silently.
"""

import copy
import hashlib
import json
from pathlib import Path

import pytest

from exo_verify.cli.main import main
from exo_verify.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "exo_verify" / "data" / "exo5.yaml"
pytestmark = pytest.mark.xdist_group("robot_certificate_premises")

COMBINATIONS = [(True, False), (True, True), (False, False), (False, True)]   # (disturbance, compensation)
NEW_PREMISES = ("robot_name", "robot_sha256", "disturbance", "initial_integral_state", "families")


@pytest.fixture(scope="module")
def certificates(two_joint):
    """certificate(disturbance, compensation) -> path, each written once by `exo-verify robot` at scale 0."""
    robot, gains, d = two_joint
    made = {}

    def certificate(disturbance: bool, compensation: bool) -> Path:
        key = (disturbance, compensation)
        if key not in made:
            path = d / f"cert_d{int(disturbance)}_c{int(compensation)}.json"
            argv = ["robot", "--gains", gains, "--robot", robot, "--uncertainty-scale", "0", "--no-witness",
                    "--no-progress", "--certificate", path] + (["--compensation"] if compensation else []) + \
                   ([] if disturbance else ["--no-disturbance"])
            assert main([str(a) for a in argv]) == 0
            made[key] = path
        return made[key]

    return certificate


def _check(path, capsys):
    status = main(["check", str(path)])
    out = capsys.readouterr()
    return status, out.out, out.err


def _variant(path: Path, change, name: str) -> Path:
    obj = json.loads(path.read_text())
    change(obj)
    out = path.parent / name
    out.write_text(json.dumps(obj))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("disturbance,compensation", COMBINATIONS)
def test_each_loop_writes_every_premise_and_its_certificate_checks(two_joint, certificates, capsys, disturbance,
                                                                  compensation):
    robot, _, _ = two_joint
    path = certificates(disturbance, compensation)
    capsys.readouterr()
    rb = json.loads(path.read_text())["robot"]
    assert rb["disturbance"] is disturbance and rb["compensation"] is compensation
    assert rb["uncertainty_scale"] == 0.0 and rb["scenario"] == "tracking"
    assert rb["robot_file"] == str(robot) and rb["robot_name"] == "elbow-wrist"
    assert rb["robot_sha256"] == hashlib.sha256(Path(robot).read_bytes()).hexdigest()
    assert "B L(0) + a - ddq_d(0)" in rb["initial_integral_state"]
    assert rb["families"]["option"] == "auto" and rb["families"]["used"] in rb["families"]["candidates"]
    assert set(rb["recorded"]) == {"region", "kappa", "settling_time_bound"}
    status, out, err = _check(path, capsys)
    assert status == 0, out + err
    assert f"premise eq. 31 disturbance: {'on' if disturbance else 'off'}" in out
    assert f"premise compensation: {'on' if compensation else 'off'}" in out
    assert "premise uncertainty scale: 0.0" in out and "premise scenario: tracking" in out
    assert f"sha256 {rb['robot_sha256']}" in out and "premise initial integral state:" in out
    claims = [line for line in out.splitlines() if line.startswith("claim ")]
    assert len(claims) == 2 * 3 + 1 + 2 + 1 + 1        # region (3 per joint), level, 2 rates, kappa, T
    assert all("CONFIRMED" in line for line in claims), "\n".join(claims)
    for name in ("level c", "settling time bound T", "rate kappa_1", "rate kappa_2", "region joint 2 e3_max"):
        assert any(line.startswith(f"claim {name}") for line in claims), name
    assert "11 confirmed, 0 accepted as conservative" in out


def _scale(obj, key, factor):
    obj["robot"]["recorded"][key] = obj["robot"]["recorded"][key] * factor


CHANGES = {   # name: (change, exit status, what the refusal names)
    "scenario": (lambda o: o["robot"].__setitem__("scenario", "reaching"), 2, "robot.scenario"),
    "unknown scenario": (lambda o: o["robot"].__setitem__("scenario", "marathon"), 2, "robot.scenario"),
    "disturbance": (lambda o: o["robot"].__setitem__("disturbance", True), 1, "claim level c: REJECTED"),
    "compensation": (lambda o: o["robot"].__setitem__("compensation", False), 1, "claim level c: REJECTED"),
    "uncertainty scale": (lambda o: o["robot"].__setitem__("uncertainty_scale", 0.1), 1, "claim level c: REJECTED"),
    "robot sha256": (lambda o: o["robot"].__setitem__("robot_sha256", "0" * 64), 2, "robot.robot_sha256"),
    "robot name": (lambda o: o["robot"].__setitem__("robot_name", "other"), 2, "robot.robot_name"),
    "region x100": (lambda o: o["robot"]["recorded"].__setitem__(
        "region", {k: [100 * v for v in vs] for k, vs in o["robot"]["recorded"]["region"].items()}), 1,
        "claim region joint 1 e1_max: REJECTED"),
    "T / 100": (lambda o: _scale(o, "settling_time_bound", 0.01), 1, "claim settling time bound T (s): REJECTED"),
    "level x100": (lambda o: o["robot"].__setitem__("level", 100 * o["robot"]["level"]), 1,
                   "claim level c: REJECTED"),
    "level / 100": (lambda o: o["robot"].__setitem__("level", o["robot"]["level"] / 100), 1,
                    "claim region joint 1 e1_max: REJECTED"),
    "rate x2": (lambda o: o["joints"][0]["recorded"].__setitem__("kappa", 2 * o["joints"][0]["recorded"]["kappa"]),
                1, "claim rate kappa_1 of joint 1: REJECTED"),
    "initial-state rule": (lambda o: o["robot"].__setitem__("initial_integral_state", "L(0) = 0"), 2,
                           "robot.initial_integral_state"),
    "family": (lambda o: o["robot"]["families"].__setitem__("used", "gf4"), 2, "robot.families.used"),
    "joint order": (lambda o: o.__setitem__("joints", o["joints"][::-1]), 2, "joints[0].joint"),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CHANGES))
def test_a_changed_premise_or_claim_is_refused(certificates, capsys, name):
    change, expected, names = CHANGES[name]
    base = certificates(False, True)      # the loop every change above makes harder or leaves unproven
    path = _variant(base, change, "changed.json")
    capsys.readouterr()
    status, out, err = _check(path, capsys)
    assert status == expected, out + err
    if expected == 2:
        assert len(err.strip().splitlines()) == 1 and names in err and "Traceback" not in err
        if name == "robot sha256":     # names the file and both sha256
            sha = json.loads(base.read_text())["robot"]["robot_sha256"]
            assert "0" * 64 in err and sha in err and "robot2.yaml" in err
        return
    line = next(ln for ln in out.splitlines() if ln.startswith(names))
    assert "larger than the" in line or "shorter than the" in line
    assert "NOT PROVEN" in out.splitlines()[-1] and "0 rejected" not in out


@pytest.mark.slow
def test_a_certificate_without_the_new_premises_is_refused_naming_them(certificates, capsys):
    base = certificates(False, True)
    old = _variant(base, lambda o: [o["robot"].pop(k) for k in NEW_PREMISES], "old.json")
    capsys.readouterr()
    status, out, err = _check(old, capsys)
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert "missing premise field(s) robot_name, robot_sha256, disturbance, initial_integral_state, families" in err
    no_claim = _variant(base, lambda o: o["robot"]["recorded"].pop("kappa"), "no_claim.json")
    status, out, err = _check(no_claim, capsys)
    assert status == 2 and "robot.recorded: missing claim field(s) kappa" in err


@pytest.mark.slow
def test_a_milder_loop_is_accepted_only_with_its_premise_and_the_rederived_level_shown(certificates, capsys):
    """Compensation switched on in a certificate of the uncompensated loop: every claim still holds for the
    compensated loop (the model bounds on its region are smaller), so check proves it -- and prints the
    changed premise and the larger level the premises now give beside the recorded one."""
    base = certificates(True, False)
    path = _variant(base, lambda o: o["robot"].__setitem__("compensation", True), "milder.json")
    capsys.readouterr()
    status, out, err = _check(path, capsys)
    assert status == 0, out + err
    assert "premise compensation: on" in out
    level = next(ln for ln in out.splitlines() if ln.startswith("claim level c"))
    assert "ACCEPTED as conservative; the premises give" in level
    assert "1 accepted as conservative" in out


def test_the_shipped_robot_is_named_by_its_sha256():
    from exo_verify.lyapunov.robot.premises import check_robot_files, robot_digests
    from exo_verify.symbolic_model import load_robot

    sha = hashlib.sha256(DEFAULT.read_bytes()).hexdigest()
    assert robot_digests(None) == {"robot_sha256": sha}
    name = load_robot(None).name
    check_robot_files({"robot_file": None, "robot_name": name, "robot_sha256": sha})   # no error
    with pytest.raises(InputError) as exc:
        check_robot_files({"robot_file": None, "robot_name": name, "robot_sha256": "a" * 64})
    msg = str(exc.value)
    assert "shipped default robot" in msg and "a" * 64 in msg and sha in msg and "exo5.yaml" in msg
    with pytest.raises(InputError, match="robot.robot_name"):
        check_robot_files({"robot_file": None, "robot_name": "not " + name, "robot_sha256": sha})


def test_the_comparison_rule():
    from exo_verify.lyapunov.robot.claims import REL_TOL, compare

    assert compare("T", 10.0, 10.0, False).status == "confirmed"
    assert compare("T", 10.0 * (1 + REL_TOL / 2), 10.0, False).status == "confirmed"
    assert compare("T", 11.0, 10.0, False).status == "conservative"
    assert compare("T", 10.0 * (1 - 1e-15), 10.0, False).status == "rejected"     # no tolerance on the unsafe side
    assert compare("region", 1.0, 1.0 + 1e-15, True).status == "confirmed"
    assert compare("region", 0.5, 1.0, True).status == "conservative"
    assert compare("region", 1.0 + 1e-15, 1.0, True).status == "rejected"
    text = compare("region joint 1 e1_max", 100.0, 1.0, True).text()
    assert "REJECTED" in text and "100.0" in text and "1.0" in text


def test_premises_are_validated_field_by_field():
    from exo_verify.lyapunov.robot.premises import INITIAL_STATE_RULE, read_premises

    good = {"robot_file": None, "robot_name": "x", "robot_sha256": "a" * 64, "scenario": "tracking",
            "disturbance": True, "compensation": False, "uncertainty_scale": 0.0,
            "initial_integral_state": INITIAL_STATE_RULE,
            "families": {"option": "gf5", "candidates": ["gf5"], "used": "gf5"}}
    assert read_premises(good, [])["families"]["used"] == "gf5"
    assert read_premises(good, [])["velocity_terms"] == "delta"         # absent: the only formulation there was
    for candidates in (["gf6", "gf5", "gf4", "gf7", "gf8"], ["gf6", "gf5", "gf4"]):   # auto now, and before gf7/gf8
        fam = {"option": "auto", "candidates": candidates, "used": "gf5"}
        assert read_premises(dict(good, families=fam), [])["families"]["candidates"] == candidates
    bad = [("disturbance", "yes", "robot.disturbance"), ("compensation", 1, "robot.compensation"),
           ("uncertainty_scale", 2.0, "robot.uncertainty_scale"), ("scenario", "marathon", "robot.scenario"),
           ("robot_sha256", "xyz", "robot.robot_sha256"), ("families", {"option": "auto", "candidates": ["gf5"],
                                                                        "used": "gf5"}, "robot.families.candidates"),
           ("velocity_terms", "e3", "robot.velocity_terms")]
    for key, value, field in bad:
        with pytest.raises(InputError, match=field.replace(".", r"\.")):
            read_premises(dict(copy.deepcopy(good), **{key: value}), [])
    for key in good:
        with pytest.raises(InputError, match=f"missing premise field\\(s\\) {key}"):
            read_premises({k: v for k, v in good.items() if k != key}, [])
    urdf = dict(good, robot_file="arm.urdf")
    with pytest.raises(InputError, match="robot_uncertainty_sha256"):
        read_premises(urdf, [])


def test_a_urdf_robot_is_pinned_with_its_uncertainty_file(tmp_path):
    from exo_verify.lyapunov.robot.premises import check_robot_files, robot_digests

    urdf = tmp_path / "arm.urdf"
    urdf.write_text("<robot name='arm'/>\n")
    sha = hashlib.sha256(urdf.read_bytes()).hexdigest()
    assert robot_digests(str(urdf)) == {"robot_sha256": sha, "robot_uncertainty_sha256": None}
    side = tmp_path / "arm.uncertainty.yaml"
    side.write_text("default: {mass: 0.1, com: 0.05, inertia: 0.1}\n")
    side_sha = hashlib.sha256(side.read_bytes()).hexdigest()
    assert robot_digests(str(urdf))["robot_uncertainty_sha256"] == side_sha
    with pytest.raises(InputError, match="robot.robot_uncertainty_sha256") as exc:   # written without the file
        check_robot_files({"robot_file": str(urdf), "robot_name": "arm", "robot_sha256": sha,
                           "robot_uncertainty_sha256": None})
    assert side_sha in str(exc.value) and "arm.uncertainty.yaml" in str(exc.value)
