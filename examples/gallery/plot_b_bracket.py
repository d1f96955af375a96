"""
The Delta bracket of one joint
==============================

How large may the perturbation bound Delta be for a joint's gains?  ``bracket_joint`` returns the
largest Delta with an interval proof (it holds for every smaller Delta) and the smallest Delta refuted
(by the necessary condition k3 > Delta, exact, or a divergence witness).  Joint 4 of Table 1 (DIC).
"""

import matplotlib.pyplot as plt

from exo_verify.lyapunov.bracket import bracket_joint
from exo_verify.paper import TABLE1

gains = {k: TABLE1["dic"][k][3] for k in ("k1", "k2", "k3")}
b = bracket_joint("dic", gains, families=("gf5", "gf6"))
print(b.summary())

# %%
# The bracket on the Delta axis

fig, ax = plt.subplots(figsize=(6, 2.2))
ax.axvspan(0, b.proven.delta, color="tab:green", alpha=0.4,
           label=f"proven (<= {b.proven.delta:.4g}, {b.proven.family})")
ax.axvspan(b.refuted, 1.2 * b.refuted, color="tab:red", alpha=0.4,
           label=f"refuted (>= {b.refuted:.4g}, {b.refuted_by})")
ax.axvline(1.0, color="k", ls=":", label="Delta = 1 (Table 1)")
ax.set_xlim(0, 1.2 * b.refuted)
ax.set_yticks([])
ax.set_xlabel("Delta (rad/s^3)")
ax.legend(loc="upper left", fontsize=8)
fig.tight_layout()
