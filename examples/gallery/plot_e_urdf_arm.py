"""
A small URDF arm end to end
===========================

A two-link planar arm written as URDF: its dynamics are derived symbolically, the perturbation bound
Delta of each joint is estimated along the tracking scenario over sampled plants, and DIC gains are
verified at that Delta.  ``exo-verify model --robot arm.urdf`` and ``exo-verify --delta D ...`` do the
same from the command line.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from exo_verify.gains import GainSet
from exo_verify.lyapunov import verify_gains
from exo_verify.lyapunov.scaling import scale_gains
from exo_verify.simulate import estimate_delta
from exo_verify.symbolic_model import build_model

LINK = """
  <link name="{name}">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>"""
JOINT = """
  <joint name="{name}" type="revolute">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{x} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="50" velocity="3"/>
  </joint>"""
urdf = ('<?xml version="1.0"?>\n<robot name="arm2">\n  <link name="base"/>'
        + LINK.format(name="upper", mass=1.0) + LINK.format(name="fore", mass=0.6)
        + JOINT.format(name="shoulder", parent="base", child="upper", x=0.0)
        + JOINT.format(name="elbow", parent="upper", child="fore", x=0.3) + "\n</robot>\n")
path = Path(tempfile.mkdtemp()) / "arm2.urdf"
path.write_text(urdf)

model = build_model(str(path))
print(model.n, "joints:", model.robot.joint_names if hasattr(model.robot, "joint_names") else "")

deltas, info = estimate_delta(model, n_plants=4, duration=3.0)
deltas = np.asarray(deltas, float)
print("estimated Delta per joint:", np.round(deltas, 3))

# %%
# DIC gains scaled to each joint's Delta, then verified
#
# Table 1 joint 3's gains are proven at Delta = 1 by family gf5; the exact homogeneity law of the DIC
# error system (``exo_verify.lyapunov.scaling``) carries them to each joint's Delta.

base = {"k1": 28.5, "k2": 20.2, "k3": 25.3}
per_joint = [scale_gains("dic", base, d) for d in deltas]
gains = {k: np.array([g[k] for g in per_joint]) for k in base}
report = verify_gains(GainSet("dic", gains, None, "scaled"), deltas, family="gf5", bisect=False, refute_sim=False)
for j in report.joints:
    print(f"joint {j.joint}: {j.verdict} ({j.family}) at Delta = {j.delta:.3g}")

fig, ax = plt.subplots(figsize=(5, 3))
ax.bar([f"joint {j.joint}" for j in report.joints], deltas,
       color=["tab:green" if j.verdict == "proven" else "tab:red" for j in report.joints])
ax.set_ylabel("estimated Delta (rad/s^3)")
ax.set_title("two-link URDF arm: DIC verdicts at the estimated Delta")
fig.tight_layout()
