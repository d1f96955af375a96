"""PNG figures like the paper's Figs. 2-6 (matplotlib, Agg backend).

Every file is named after the scenario it shows (``<scenario>`` = ``tracking``,
``shoulder-rotation`` or ``reaching``; :func:`figure_names`):

* ``<scenario>_q.png`` (Fig. 2): q_j and q_d_j per joint, every controller overlaid;
* ``<scenario>_errors.png`` (Fig. 3): e_j = q_j - q_d_j;
* ``<scenario>_torques.png`` (Fig. 4): tau_j;
* for the rehabilitation scenarios, ``<scenario>.png`` (Figs. 5-6): tracking, error and
  torque (rows) of the joints the exercise moves (columns).

Each panel is titled with the joint's number and its name in the robot description
(:meth:`~exo_verify.symbolic_model.robot.RobotDescription.joint_title`: the paper's wording on the
shipped exoskeleton).  Every file is written to a temporary name and renamed into place.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..files import replacing  # noqa: E402
from .experiments import CONTROLLER_LABEL  # noqa: E402
from .scenarios import get_scenario  # noqa: E402


def _label(results, j: int) -> str:
    """The title of joint ``j``: its name in the robot description (:meth:`RobotDescription.joint_title`)."""
    robot = results[0].robot
    return f"joint {j + 1}" if robot is None else robot.joint_title(j)


def _save(fig, path: Path) -> None:
    with replacing(path, suffix=".png") as tmp:   # the format follows the suffix
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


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
        ax.set_title(_label(results, j), fontsize=9)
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
        axes[0, c].set_title(_label(results, j), fontsize=9)
        for row, yl in enumerate(("q (deg)", "e (deg)", "tau (N m)")):
            axes[row, c].set_ylabel(yl)
            axes[row, c].grid(alpha=0.3)
        axes[2, c].set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


PER_JOINT = (("q", "tracking", "q (rad)"), ("errors", "errors", "e (rad)"), ("torques", "torques", "tau (N m)"))


def figure_names(scenario: str) -> list:
    """The file names :func:`write_plots` writes for ``scenario``, in order."""
    names = [f"{scenario}_{suffix}.png" for suffix, _, _ in PER_JOINT]
    return names + ([f"{scenario}.png"] if scenario != "tracking" else [])


def write_plots(results: list, out_dir) -> list:
    """Write the figures of ``results`` (same scenario) into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = figure_names(results[0].scenario)
    paths = [out / name for name in names]
    for (_, what, ylabel), p in zip(PER_JOINT, paths):
        _per_joint(results, what, p, ylabel)
    if len(paths) > len(PER_JOINT):
        _exercise(results, paths[-1])
    return paths
