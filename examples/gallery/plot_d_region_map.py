"""
A small certified-region map
============================

``region_map`` certifies a grid of (k1, k2) at fixed k3 and Delta and reports the family that proved
each point.  A 4 x 4 grid of DIC at k3 = 2, Delta = 1 (``exo-verify map --controller dic --k3 2 --n 4``
draws the same map).
"""

import matplotlib.pyplot as plt
import numpy as np

from exo_verify.synthesis import region_map

rmap = region_map("dic", 1.0, 2.0, (0.5, 40.0), (0.3, 15.0), n1=4, n2=4)
v = np.asarray(rmap.verdicts, dtype=object)
print(f"{rmap.seconds:.1f} s;", {s: int((v == s).sum()) for s in set(v.ravel())})

# %%
# Proven points in the (k1, k2) plane

k1, k2 = np.meshgrid(rmap.k1, rmap.k2, indexing="ij")
proven = v.reshape(k1.shape) == "proven"
fig, ax = plt.subplots(figsize=(5, 4))
ax.scatter(k1[proven], k2[proven], c="tab:green", s=80, label="proven")
ax.scatter(k1[~proven], k2[~proven], c="lightgrey", s=80, label="not proven")
ax.set_xlabel("k1")
ax.set_ylabel("k2")
ax.set_title("DIC, k3 = 2, Delta = 1")
ax.legend()
fig.tight_layout()
