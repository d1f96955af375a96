"""PNG figures like the paper's Figs. 2-6 (matplotlib, Agg backend).

* ``tracking.png`` (Fig. 2): q_j and q_d_j per joint, every controller overlaid;
* ``errors.png`` (Fig. 3): e_j = q_j - q_d_j;
* ``torques.png`` (Fig. 4): tau_j;
* for the rehabilitation scenarios, ``<scenario>.png`` (Figs. 5-6): tracking, error and
  torque (rows) of the joints the exercise moves (columns).

Every file is written to a temporary name and renamed into place.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .experiments import CONTROLLER_LABEL  # noqa: E402
from .scenarios import get_scenario  # noqa: E402

JOINT_LABELS = ("shoulder flex./ext.", "shoulder abd./add.", "shoulder int./ext. rot.", "elbow flex./ext.",
                "wrist flex./ext.")


def _label(j: int) -> str:
    return f"joint {j + 1}" + (f" ({JOINT_LABELS[j]})" if j < len(JOINT_LABELS) else "")


def _save(fig, path: Path) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)


def _per_joint(results, what: str, path: Path, ylabel: str) -> None:
    n = results[0].rollout.q.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n), sharex=True, squeeze=False)
    for j in range(n):
        ax = axes[j, 0]
        for r in results:
            ro = r.rollout
            if what == "tracking":
                ax.plot(ro.t, ro.q[:, j], label=CONTROLLER_LABEL[r.controller], lw=1)
            elif what == "errors":
                ax.plot(ro.t, ro.e[:, j], label=CONTROLLER_LABEL[r.controller], lw=1)
            else:
                ax.plot(ro.t[:-1], ro.tau[:, j], label=CONTROLLER_LABEL[r.controller], lw=1)
        if what == "tracking":
            ax.plot(results[0].rollout.t, results[0].rollout.q_d[:, j], "k--", lw=1, label="desired")
        ax.set_ylabel(ylabel)
        ax.set_title(_label(j), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    fig.tight_layout()
    _save(fig, path)


def _exercise(results, path: Path) -> None:
    sc = get_scenario(results[0].scenario, results[0].rollout.q.shape[1])
    cols = list(sc.moving)
    fig, axes = plt.subplots(3, len(cols), figsize=(5 * len(cols), 7), sharex=True, squeeze=False)
    for c, j in enumerate(cols):
        axes[0, c].plot(results[0].rollout.t, np.degrees(results[0].rollout.q_d[:, j]), "k-", lw=1, label="desired",
                        zorder=1)
        for r in results:
            ro, lab = r.rollout, CONTROLLER_LABEL[r.controller]
            axes[0, c].plot(ro.t, np.degrees(ro.q[:, j]), ":", lw=2, label=lab, zorder=2)
            axes[1, c].plot(ro.t, np.degrees(ro.e[:, j]), lw=1, label=lab)
            axes[2, c].plot(ro.t[:-1], ro.tau[:, j], lw=1, label=lab)
        axes[0, c].set_title(_label(j), fontsize=9)
        for row, yl in enumerate(("q (deg)", "e (deg)", "tau (N m)")):
            axes[row, c].set_ylabel(yl)
            axes[row, c].grid(alpha=0.3)
        axes[2, c].set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def write_plots(results: list, out_dir) -> list:
    """Write the figures of ``results`` (same scenario) into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for what, ylabel in (("tracking", "q (rad)"), ("errors", "e (rad)"), ("torques", "tau (N m)")):
        p = out / f"{what}.png"
        _per_joint(results, what, p, ylabel)
        paths.append(p)
    if results[0].scenario != "tracking":
        p = out / f"{results[0].scenario}.png"
        _exercise(results, p)
        paths.append(p)
    return paths
