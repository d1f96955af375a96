"""PUMA 560 (Corke and Armstrong-Helouvry 1994, as shipped by roboticstoolbox-python) against rtb's rne.

The published data are refused as they stand, for two reasons the loader names:

* link 1: mass 0 with the inertia diag(0, 0.35, 0) (Armstrong gives only the moment about joint 1's
  axis, y1; the note in rtb's Puma560 says so): not positive definite (and a massless body with
  a nonzero inertia would be refused next);
* link 3: principal moments (0.066, 0.086, 0.0125) violate the triangle inequality
  0.066 + 0.0125 >= 0.086 by 0.0075 kg m^2: not the inertia of any body.

Corrected data (our choice): link 1 gets mass 1 kg at the frame-1 origin (a point on joint 1's
axis, which never moves) and the inertia diag(0.175, 0.35, 0.175): neither changes any joint torque
(link 1 turns about y1 only), so it is compared with rtb's *unmodified* link 1; link 3's Izz is
raised to 0.02 kg m^2, the smallest value that satisfies the inequality, and the same correction is
applied to rtb's model before comparing.  Motor inertia (armature Jm G^2) and friction (viscous
B G^2, asymmetric Coulomb |G| Tc, referred to the joint) are included, as in rtb's rne.
"""

import warnings

import numpy as np
import pytest
from robot_compare import batch, rel_err

from exo_verify.errors import InputError
from exo_verify.symbolic_model import build_model
from exo_verify.symbolic_model.robot import robot_from_dict

LINK3_IZZ = 0.02


@pytest.fixture(scope="module")
def puma():
    rtb = pytest.importorskip("roboticstoolbox", reason="roboticstoolbox-python is not installed (test extra)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rtb.models.DH.Puma560()


def puma_dict(robot) -> dict:
    """Our robot file of rtb's Puma 560 table, as published (joint-side friction)."""
    links = []
    for i, L in enumerate(robot.links):
        G = float(L.G)
        links.append({
            "name": f"joint{i + 1}", "dh": {"a": float(L.a), "alpha": float(L.alpha), "d": float(L.d),
                                           "offset": float(L.offset)},
            "mass": float(L.m), "com": [float(x) for x in L.r], "inertia": np.asarray(L.I, float).tolist(),
            "limits": [float(x) for x in L.qlim], "uncertainty": {"mass": 0.1, "com": 0.05, "inertia": 0.1},
            "drive": {"motor_inertia": float(L.Jm), "gear_ratio": G},
            "friction": {"viscous": float(L.B) * G * G, "coulomb": [abs(G) * float(L.Tc[0]), abs(G) * float(L.Tc[1])]}})
    return {"name": "puma560", "gravity": [float(x) for x in robot.gravity], "convention": "dh", "links": links}


def corrected(data: dict) -> dict:
    data["links"][0].update(mass=1.0, inertia=[[0.175, 0, 0], [0, 0.35, 0], [0, 0, 0.175]])
    data["links"][2]["inertia"][2][2] = LINK3_IZZ
    return data


def test_published_puma_data_are_refused_with_the_reason(puma):
    data = puma_dict(puma)
    not_pd = r"links\[0\].inertia \(link 'joint1'\): inertia matrix is not positive definite"
    with pytest.raises(InputError, match=not_pd):
        robot_from_dict(data, "puma560.yaml")
    data["links"][0].update(mass=1.0, inertia=[[0.175, 0, 0], [0, 0.35, 0], [0, 0, 0.175]])
    with pytest.raises(InputError) as err:
        robot_from_dict(data, "puma560.yaml")
    msg = str(err.value)
    assert "links[2].inertia" in msg and "0.0125 + 0.066 < 0.086 by 0.0075" in msg and "not physical" in msg


def corrected_pair(puma):
    """(our model of the corrected table, rtb's Puma 560 with the same link-3 correction)."""
    model = build_model(robot_from_dict(corrected(puma_dict(puma)), "puma560 (corrected)"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        I3 = np.asarray(puma.links[2].I, float).copy()
        I3[2, 2] = LINK3_IZZ
        puma.links[2].I = I3
    return model, puma


@pytest.fixture(scope="module")
def puma_pair(puma):
    return corrected_pair(puma)


def puma_errors(model, puma, n_states: int = 1000, seed: int = 51) -> dict:
    """Max relative errors against rtb's rne, inertia, coriolis, gravload and accel at ``n_states`` random states."""
    rng = np.random.default_rng(seed)
    lim = model.robot.limits
    qs = rng.uniform(lim[:, 0], lim[:, 1], (n_states, 6))
    dqs, ddqs, taus = (rng.uniform(-2, 2, (n_states, 6)) for _ in range(3))
    dqs[:5] = 0.0                    # at rest: no Coulomb torque either way
    ours = {"inverse_dynamics": batch(model.inverse_dynamics, qs, dqs, ddqs).T,
            "M": batch(model.M, qs).T.reshape(n_states, 6, 6), "G": batch(model.G, qs).T,
            "C": batch(model.C, qs, dqs).T.reshape(n_states, 6, 6).transpose(0, 2, 1),   # column-major
            "forward_dynamics": batch(model.forward_dynamics, qs, dqs, taus).T}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = {"inverse_dynamics": puma.rne(qs, dqs, ddqs), "M": puma.inertia(qs), "G": puma.gravload(qs),
               "C": puma.coriolis(qs, dqs),
               "forward_dynamics": puma.accel(qs, dqs, taus)}
    return {k: max(rel_err(ours[k][i], np.asarray(ref[k])[i]) for i in range(n_states)) for k in ours}


def test_puma_against_roboticstoolbox_at_1000_states(puma_pair):
    worst = puma_errors(*puma_pair)
    print("puma560: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    assert max(worst.values()) < 1e-9, worst
