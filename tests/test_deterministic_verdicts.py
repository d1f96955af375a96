"""Verdicts rest on work done, not on time: the same input gives the same verdict on an idle machine
and with both cores busy (the proof budget is a number of boxes)."""

import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

from exo_verify.lyapunov import read_certificate, verify_joint
from exo_verify.lyapunov.proof import ProofBudget, prove

FIXTURE = Path(__file__).parent / "fixtures" / "sta_gf5_certificate.json"


@contextmanager
def both_cores_busy():
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def _outcome(res):
    return res.proven, res.v_min, res.vdot_max, res.n_boxes, res.reason, res.failing_box


def test_proof_and_budget_stop_are_the_same_under_load():
    c = read_certificate(FIXTURE)[0]
    args = (c["controller"], c["gains"], c["delta"], c["terms"], c["coefficients"])
    short = ProofBudget(max_boxes=3_000)            # stops this proof part-way (it needs 7,956 boxes)
    idle = [_outcome(prove(*args)), _outcome(prove(*args, short))]
    with both_cores_busy():
        busy = [_outcome(prove(*args)), _outcome(prove(*args, short))]
    assert idle == busy
    assert idle[0][0] and not idle[1][0] and "budget exhausted" in idle[1][4]


def test_joint_verdict_is_the_same_under_load():
    g = {"k1": 37.3, "k2": 16.2, "k3": 28.2}

    def run():
        r = verify_joint("dic", g, 1.0, 4, "gf5", bisect=False, paper=False)
        return r.verdict, [str(c) for c in r.coefficients], r.proof.n_boxes, r.proof.margin, r.rests_on

    idle = run()
    with both_cores_busy():
        busy = run()
    assert idle == busy and idle[0] == "proven"
