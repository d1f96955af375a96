"""An independent closed loop of the robot-level verdict's question (test oracle; shares no code with the
verifier): the plant in Pinocchio with inertial parameters perturbed inside the uncertainty block, eq. 31's
disturbance, the DIC law held over each sample of a 10 kHz loop, and the integral state started by the rule
a robot certificate states.  Only the desired trajectory (the question's input) comes from the package."""

from dataclasses import replace

import numpy as np
from pinocchio_reference import PinocchioReference

#: eq. 31's time-dependent part per joint: (amplitude, sin or cos, frequency)
_TIME_PART = ((0.2, np.sin, 3.0), (0.1, np.cos, 4.0), (0.1, np.sin, 3.0), (0.1, np.cos, 4.0), (0.15, np.sin, 4.0))


def disturbance(t, q, dq):
    """tau_dis of eq. 31 (N m), applied as F_ext of eq. 1."""
    return 0.15 * np.asarray(dq) + 0.1 * np.asarray(q) + np.array([a * f(w * t) for a, f, w in _TIME_PART[:len(q)]])


def perturbed_robot(robot, u, scale):
    """The robot with per link mass (1 + r_m s u_m), com (1 + r_c s u_c), inertia (1 + r_I s u_I), u in [-1, 1]^(3n)."""
    links = []
    for link, (um, uc, ui) in zip(robot.links, np.asarray(u, float).reshape(-1, 3)):
        rm, rc, ri = (scale * r for r in link.uncertainty)
        links.append(replace(link, mass=link.mass * (1 + rm * um), com=tuple(c * (1 + rc * uc) for c in link.com),
                             inertia=tuple(tuple(v * (1 + ri * ui) for v in row) for row in link.inertia)))
    return replace(robot, links=tuple(links))


class Loop:
    """DIC on a plant: tau = M_nom(q) (u0 + L), u0 = -k1 [e1]^(1/3) - k2 [e2]^(1/2), L' = -k3 sign(e1)."""

    def __init__(self, robot, gains, scenario, u, scale, rate=10_000):
        self.nominal, self.plant = PinocchioReference(robot), PinocchioReference(perturbed_robot(robot, u, scale))
        self.k = [np.asarray(gains[k], float) for k in ("k1", "k2", "k3")]
        self.scenario, self.h = scenario, 1.0 / rate

    def _accel(self, t, q, dq, tau):
        return self.plant.forward_dynamics(q, dq, tau - disturbance(t, q, dq))

    def initial_integral_state(self, q, dq, e3):
        """L(0) with e3(0) = B L(0) + a - ddq_d(0) on this plant (B = M^-1 M_nom, a = -M^-1 (h + F))."""
        ddq_d = np.asarray(self.scenario.evaluate(0.0)[2], float).ravel()
        h = self.plant.inverse_dynamics(q, dq, np.zeros_like(q)) + disturbance(0.0, q, dq)
        return np.linalg.solve(self.nominal.M(q), self.plant.M(q) @ (e3 + ddq_d) + h)

    def run(self, e1, e2, e3, duration):
        """Times (N,) and position errors (N, n) of the loop from the initial errors (e1, e2, e3)."""
        k1, k2, k3 = self.k
        q_d, dq_d, _ = (np.asarray(v, float).ravel() for v in self.scenario.evaluate(0.0))
        q, dq = q_d + e1, dq_d + e2
        L = self.initial_integral_state(q, dq, e3)
        steps = int(round(duration / self.h))
        times, errors = np.arange(steps + 1) * self.h, np.empty((steps + 1, len(q)))
        for k in range(steps + 1):
            t = times[k]
            q_d, dq_d, _ = (np.asarray(v, float).ravel() for v in self.scenario.evaluate(t))
            a1, a2 = q - q_d, dq - dq_d
            errors[k] = a1
            if k == steps:
                break
            tau = self.nominal.M(q) @ (-k1 * np.cbrt(a1) - k2 * np.sign(a2) * np.sqrt(np.abs(a2)) + L)
            q, dq = self._rk4(t, q, dq, tau)
            L = L - self.h * k3 * np.sign(a1)
        return times, errors

    def _rk4(self, t, q, dq, tau):
        h = self.h
        a1 = self._accel(t, q, dq, tau)
        q2, v2 = q + h / 2 * dq, dq + h / 2 * a1
        a2 = self._accel(t + h / 2, q2, v2, tau)
        q3, v3 = q + h / 2 * v2, dq + h / 2 * a2
        a3 = self._accel(t + h / 2, q3, v3, tau)
        q4, v4 = q + h * v3, dq + h * a3
        a4 = self._accel(t + h, q4, v4, tau)
        return q + h / 6 * (dq + 2 * v2 + 2 * v3 + v4), dq + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
