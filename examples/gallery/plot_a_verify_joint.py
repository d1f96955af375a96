"""
Verify one joint of Table 1
===========================

``verify_joint`` runs the whole per-joint pipeline: the certificate search (LP + exchange), the
interval proof, the necessary condition.  Here joint 4 of the paper's Table 1 DIC gains at Delta = 1.
"""

import matplotlib.pyplot as plt

from exo_verify.lyapunov import verify_joint
from exo_verify.paper import TABLE1

gains = {k: TABLE1["dic"][k][3] for k in ("k1", "k2", "k3")}
report = verify_joint("dic", gains, delta=1.0, joint=4, bisect=False, paper=False, refute_sim=False)
print(report.verdict, report.family)
print(report.rests_on, report.proof_note, f"{report.seconds:.1f} s")

# %%
# The gains against the necessary condition k3 > Delta

fig, ax = plt.subplots(figsize=(5, 3))
ax.bar(["k1", "k2", "k3"], [gains["k1"], gains["k2"], gains["k3"]], color="tab:blue")
ax.axhline(1.0, color="tab:red", ls="--", label="Delta = 1 (k3 must exceed it)")
ax.set_title(f"DIC joint 4: {report.verdict} ({report.family})")
ax.legend()
fig.tight_layout()
