"""
Robot-level verdict on a two-joint robot
========================================

The per-joint proofs assume each joint's perturbation stays below its Delta.  ``exo-verify robot``
proves that bound on the coupled robot.  This example builds the two-joint robot of the tests (the
shipped exoskeleton's elbow and wrist links), scales gains (8, 8, 2) to its perturbation bounds, and
asks for the robot-level verdict at uncertainty scale 0 (the nominal model).
"""

import contextlib
import io
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import yaml

import exo_verify
from exo_verify.cli.main import main
from exo_verify.lyapunov.robot.model_bounds import ModelRegion, model_bounds
from exo_verify.simulate.scenarios import get_scenario
from exo_verify.symbolic_model import build_model
from exo_verify.synthesis.robot_search import scaled_gains

work = Path(tempfile.mkdtemp())
data = yaml.safe_load((Path(exo_verify.__file__).parent / "data" / "exo5.yaml").read_text())
data["links"] = data["links"][3:5]
data["name"] = "elbow-wrist"
robot = work / "robot2.yaml"
robot.write_text(yaml.safe_dump(data))

model = build_model(str(robot))
z = np.zeros(2)
mb = model_bounds(model, get_scenario("tracking", 2), ModelRegion(z, z, z, z), uncertainty_scale=0.1)
g, _ = scaled_gains("dic", (8.0, 8.0, 2.0), mb.delta_rest, mb.coupling)
gains = work / "gains2.yaml"
gains.write_text(yaml.safe_dump({"controller": "dic", "gains": {k: [float(x) for x in v] for k, v in g.items()}}))

out = io.StringIO()
with contextlib.redirect_stdout(out):
    status = main(["robot", "--gains", str(gains), "--robot", str(robot), "--uncertainty-scale", "0",
                   "--json", "--no-witness"])
report = json.loads(out.getvalue())
print("exit status", status, "- verdict:", report["verdict"])
print(report["reason"])
print(f"settling-time bound {report['settling_time_bound']:.3g} s (continuous-time loop)")

# %%
# The gains the verdict is about, per joint

fig, ax = plt.subplots(figsize=(6, 3))
names = ["k1", "k2", "k3"]
for j in range(2):
    ax.bar(np.arange(3) + 0.35 * j, [g[k][j] for k in names], width=0.35, label=f"joint {j + 1}")
ax.set_xticks(np.arange(3) + 0.175, names)
ax.set_ylabel("gain")
ax.set_title(f"two-joint robot, scale 0: {report['verdict']}")
ax.legend()
fig.tight_layout()
