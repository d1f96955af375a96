"""
The paper's tracking experiment, against Tables 3 and 4
=======================================================

``simulate_gains`` runs the sampled closed loop (1 kHz, torque held) of section 4.1 with the Table 1
DIC gains on one plant drawn from the uncertainty set, and returns the metrics the paper tabulates.  The
paper publishes neither its inertial parameters nor its settling-time definition, so the figures are
compared in order of magnitude, not reproduced: on this plant most joints do not settle within the
0.01 rad band (``exo-verify simulate`` prints the same Table 3 and Table 4 with the paper's figures).
"""

import matplotlib.pyplot as plt
import numpy as np

from exo_verify.paper import paper_gainset
from exo_verify.simulate import simulate_gains
from exo_verify.simulate.experiments import PAPER

result = simulate_gains(paper_gainset("dic"), scenario="tracking", duration=10.0)
print("joint  RMSE ours (paper)  max|tau| ours (paper)")
for j, m in enumerate(result.metrics):
    rmse, tau = PAPER["rmse"]["dic"][j], PAPER["max_tau"]["dic"][j]
    print(f"{j + 1:>5} {m['rmse']:>10.4f} ({rmse:.4f}) {m['max_tau']:>10.3f} ({tau:.3f})")

# %%
# Tracking error of every joint

r = result.rollout
fig, ax = plt.subplots(figsize=(7, 3.5))
for j in range(r.q.shape[1]):
    ax.plot(r.t, np.degrees(r.q[:, j] - r.q_d[:, j]), label=f"joint {j + 1}")
ax.set_xlabel("t (s)")
ax.set_ylabel("q - q_d (deg)")
ax.set_title("DIC, Table 1 gains, tracking scenario (eq. 30)")
ax.legend(ncol=5, fontsize=8)
fig.tight_layout()
