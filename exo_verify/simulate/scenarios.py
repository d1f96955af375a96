"""Scenarios: initial state and desired trajectories of the paper's experiments.

Every scenario holds the plant's initial state ``q0``, ``dq0`` (rad, rad/s; shape (n,)) and
the desired trajectory as a :class:`casadi.Function` ``desired(t) -> (q_d, dq_d, ddq_d)``
(rad, rad/s, rad/s^2; each shape (n, 1)), written with CasADi operations so that it can be
evaluated numerically and embedded in symbolic rollouts.

Joint order (the paper's): 1 shoulder flexion/extension, 2 shoulder abduction/adduction,
3 shoulder internal/external rotation, 4 elbow flexion/extension, 5 wrist flexion/extension.

* ``tracking`` (section 4.1, eq. 30): q_d_j(t) = sin(t + (j-1) pi/5),
  q(0) = [-pi/4, -pi/5, pi/6, pi/4, pi/5], dq(0) = 0.  These sinusoids have amplitude
  1 rad (57.3 deg) and therefore leave Table 5's ranges (shoulder abduction below 0 deg,
  elbow below 0 deg): the scenario is the paper's test signal, not an exercise.
* ``shoulder-rotation`` (section 4.3, Fig. 5): repetitive shoulder internal/external
  rotation between -60 and +60 deg with the elbow held at 90 deg; it starts on its
  trajectory, q(0) = q_d(0) = [0, 10, -60, 90, 0] deg, dq(0) = dq_d(0) = 0.
* ``reaching`` (section 4.3, Fig. 6): simultaneous repetitive shoulder flexion (10 to 60
  deg) and elbow extension (90 to 30 deg), as when sliding the hand over a table; it
  starts on its trajectory with the elbow at 90 deg, q(0) = q_d(0) = [10, 10, 0, 90, 0] deg,
  dq(0) = dq_d(0) = 0.

The two rehabilitation exercises are built from cubic-polynomial segments
q(s) = a + (b - a)(3 s^2 - 2 s^3), s = (t - t0)/T, with zero velocity at the knots,
alternating a -> b -> a.  Because consecutive segments are mirror images, the
acceleration is continuous at the knots too, so the trajectories are twice
continuously differentiable (the jerk jumps at the knots; it stays bounded).  They
stay inside Table 5's ranges, and so do their initial states: each exercise starts on its
own trajectory (initial error zero, with the integral state at L = 0).  The section 4.1
initial state is not used for them:
its shoulder abduction (-36 deg) lies outside Table 5.  The paper does not print its exercise
amplitudes, periods or initial states; the values here are this tool's choice.
:meth:`Scenario.initial_text` states the initial state and error in every report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..defaults import DURATION
from ..errors import InputError

#: Default simulated time (s): covers more than twice the slowest settling time the
#: paper reports (4.2 s, Table 3) and more than 1.5 periods of eq. 30 (2 pi s).
DEFAULT_DURATION = DURATION

#: Table 5 of the paper, in our joint order, degrees (low, high).
TABLE5_DEG = np.array([
    [-45.0, 90.0],   # 1 shoulder flexion/extension
    [0.0, 90.0],     # 2 shoulder abduction/adduction
    [-90.0, 90.0],   # 3 shoulder internal/external rotation
    [0.0, 125.0],    # 4 elbow flexion/extension
    [-75.0, 75.0],   # 5 wrist flexion/extension
])
TABLE5_RAD = np.deg2rad(TABLE5_DEG)

#: Initial state of section 4.1 (rad), the ``tracking`` scenario's.
Q0_PAPER = np.array([-math.pi / 4, -math.pi / 5, math.pi / 6, math.pi / 4, math.pi / 5])

SCENARIOS = ("tracking", "shoulder-rotation", "reaching")


@dataclass(frozen=True)
class Scenario:
    """An experiment: initial state and desired trajectory.

    Attributes
    ----------
    name : str
    q0, dq0 : ndarray, shape (n,)
        Initial joint positions (rad) and velocities (rad/s) of the plant.
    desired : casadi.Function
        ``desired(t) -> (q_d, dq_d, ddq_d)``, each (n, 1), rad, rad/s, rad/s^2.
    jerk : casadi.Function
        ``jerk(t) -> dddq_d`` (n, 1), rad/s^3 (piecewise, from the exact derivative).
    description : str
        One line for reports.
    inside_table5 : bool
        Whether the desired trajectory stays inside Table 5's ranges.
    moving : tuple of int
        0-based indices of the joints the exercise moves (for plots).
    period : float
        The desired trajectory repeats with this period (s): q_d(t + period) = q_d(t) for all t >= 0.
    initial_source : str
        Where ``q0``, ``dq0`` come from, for reports (e.g. "section 4.1"; "" = on the trajectory).
    """

    name: str
    q0: np.ndarray
    dq0: np.ndarray
    desired: ca.Function
    jerk: ca.Function
    description: str
    inside_table5: bool
    moving: tuple = field(default=())
    period: float = 2 * math.pi
    initial_source: str = ""

    @property
    def n(self) -> int:
        return len(self.q0)

    def on(self, robot) -> "Scenario":
        """This scenario as reported on ``robot`` (a RobotDescription): the paper's source of the
        initial state (e.g. "section 4.1") is named on the shipped exoskeleton only; on any other
        robot the initial state is "of scenario 'tracking'"."""
        if robot is None or robot.is_shipped or not self.initial_source:
            return self
        return replace(self, initial_source=f"scenario '{self.name}'")

    def initial_error(self) -> tuple:
        """(q(0) - q_d(0) rad, dq(0) - dq_d(0) rad/s), each shape (n,)."""
        q_d, dq_d, _ = (np.asarray(v, dtype=float).ravel() for v in self.desired(0.0))
        return self.q0 - q_d, self.dq0 - dq_d

    def initial_text(self) -> str:
        """The plant's initial state and its error from the trajectory, in degrees, for reports."""
        e, de = self.initial_error()
        q, dq = _deg(self.q0), _deg(self.dq0)
        if not np.any(e) and not np.any(de):
            return f"initial state on the trajectory: q(0) = q_d(0) = {q} deg, dq(0) = dq_d(0) = {dq} deg/s"
        src = f" ({self.initial_source})" if self.initial_source else ""
        return (f"initial state{src}: q(0) = {q} deg, dq(0) = {dq} deg/s; initial error "
                f"q(0) - q_d(0) = {_deg(e)} deg, dq(0) - dq_d(0) = {_deg(de)} deg/s")

    def initial_json(self) -> dict:
        """The initial state and error (rad, rad/s) with :meth:`initial_text`, for JSON reports."""
        e, de = self.initial_error()
        return {"q": self.q0.tolist(), "dq": self.dq0.tolist(), "error_q": e.tolist(), "error_dq": de.tolist(),
                "text": self.initial_text()}

    def evaluate(self, t) -> tuple:
        """Desired (q_d, dq_d, ddq_d) on the time grid ``t`` (shape (N,)): three ndarrays (N, n)."""
        t = np.asarray(t, dtype=float).reshape(1, -1)
        f = self.desired.map(t.shape[1])
        return tuple(np.asarray(v).T for v in f(t))


def _deg(v) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in np.degrees(v) + 0.0) + "]"


def _function(name: str, t: ca.SX, q: ca.SX) -> tuple:
    dq = ca.jacobian(q, t)
    ddq = ca.jacobian(dq, t)
    dddq = ca.jacobian(ddq, t)
    desired = ca.Function(name, [t], [q, dq, ddq], ["t"], ["q_d", "dq_d", "ddq_d"])
    jerk = ca.Function(name + "_jerk", [t], [dddq], ["t"], ["dddq_d"])
    return desired, jerk


def cubic_oscillation(t, a: float, b: float, T: float):
    """a -> b -> a -> ... in cubic segments of duration ``T`` s, zero velocity at the knots.

    ``t`` is a CasADi symbol or number; returns the position (same unit as a, b).
    The result is C^2 in t (see the module docstring).
    """
    phase = ca.fmod(t, 2 * T)
    fwd = phase < T
    s = ca.if_else(fwd, phase, phase - T) / T
    h = 3 * s ** 2 - 2 * s ** 3
    return ca.if_else(fwd, a + (b - a) * h, b + (a - b) * h)


def tracking(n: int = 5) -> Scenario:
    """Section 4.1, eq. 30: q_d_j = sin(t + (j-1) pi/5)."""
    t = ca.SX.sym("t")
    q = ca.vertcat(*[ca.sin(t + j * math.pi / 5) for j in range(n)])
    desired, jerk = _function("tracking", t, q)
    q0 = _initial(n)
    return Scenario("tracking", q0, np.zeros(n), desired, jerk,
                    "eq. 30: q_d_j = sin(t + (j-1) pi/5), q(0) of section 4.1 (leaves Table 5's ranges)",
                    False, tuple(range(n)), 2 * math.pi, "section 4.1")


def shoulder_rotation(n: int = 5) -> Scenario:
    """Section 4.3, Fig. 5: shoulder rotation -60 <-> +60 deg (2 s per stroke), elbow at 90 deg."""
    _need5(n, "shoulder-rotation")
    t = ca.SX.sym("t")
    d = math.radians
    q = ca.vertcat(d(0.0), d(10.0), cubic_oscillation(t, d(-60.0), d(60.0), 2.0), d(90.0), d(0.0))
    desired, jerk = _function("shoulder_rotation", t, q)
    q0, dq0 = _on_trajectory(desired)
    return Scenario("shoulder-rotation", q0, dq0, desired, jerk,
                    "shoulder internal/external rotation -60 <-> +60 deg, cubic segments of 2 s; "
                    "elbow held at 90 deg, shoulder flexion 0 deg, abduction 10 deg, wrist 0 deg",
                    True, (2, 3), 4.0)


def reaching(n: int = 5) -> Scenario:
    """Section 4.3, Fig. 6: shoulder flexion 10 <-> 60 deg with elbow 90 <-> 30 deg (2.5 s per stroke)."""
    _need5(n, "reaching")
    t = ca.SX.sym("t")
    d = math.radians
    q = ca.vertcat(cubic_oscillation(t, d(10.0), d(60.0), 2.5), d(10.0), d(0.0),
                   cubic_oscillation(t, d(90.0), d(30.0), 2.5), d(0.0))
    desired, jerk = _function("reaching", t, q)
    q0, dq0 = _on_trajectory(desired)
    return Scenario("reaching", q0, dq0, desired, jerk,
                    "reaching: shoulder flexion 10 <-> 60 deg with elbow 90 <-> 30 deg (starts at 90), "
                    "cubic segments of 2.5 s; abduction 10 deg, rotation 0 deg, wrist 0 deg",
                    True, (0, 3), 5.0)


def _initial(n: int) -> np.ndarray:
    if n <= len(Q0_PAPER):
        return Q0_PAPER[:n].copy()
    return np.resize(Q0_PAPER, n)


def _on_trajectory(desired: ca.Function) -> tuple:
    """(q_d(0), dq_d(0)): the initial state of an exercise that starts on its trajectory."""
    q_d, dq_d, _ = desired(0.0)
    return np.asarray(q_d, dtype=float).ravel(), np.asarray(dq_d, dtype=float).ravel()


def _need5(n: int, name: str) -> None:
    if n != 5:
        raise InputError(f"scenario '{name}' is defined for the paper's 5 joints; the robot has {n}")


def get_scenario(name: str, n: int = 5) -> Scenario:
    """The scenario called ``name`` for a robot with ``n`` joints (InputError if unknown)."""
    makers = {"tracking": tracking, "shoulder-rotation": shoulder_rotation, "reaching": reaching}
    if name not in makers:
        raise InputError(f"unknown scenario '{name}': choose one of {', '.join(SCENARIOS)}")
    return makers[name](n)
