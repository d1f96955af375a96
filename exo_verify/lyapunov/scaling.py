"""Exact homogeneity scaling laws of the per-joint error systems.

Substitute e = L z (all three errors, L > 0).  For DIC (23) the z-system has the same form
with gains (k1 L^(-2/3), k2 L^(-1/2), k3 / L) and disturbance bound Delta / L.  For 3-STA,
psi_e = L psi_z needs k2 -> k2 L^(-1/3) (eq. 11: L z2 + k2 L^(2/3) [z1]^(2/3)), then eq. (14)
needs k1 -> k1 L^(-1/2) (k1 [L psi_z]^(1/2) / L) and k3 -> k3 / L.  Hence a gain set
certified at Delta, scaled by

* DIC:   (L^(2/3) k1, L^(1/2) k2, L k3)
* 3-STA: (L^(1/2) k1, L^(1/3) k2, L k3)

is certified at L * Delta, with the Lyapunov function V(e / L), i.e. coefficient of term T
multiplied by L^(-(p1 + p2 + p3)) (the powers of the term).  The verifier works at Delta = 1.
"""

from __future__ import annotations

from typing import Mapping

EXPONENTS = {"dic": (2.0 / 3.0, 0.5, 1.0), "3sta": (0.5, 1.0 / 3.0, 1.0)}


def scale_gains(controller: str, gains: Mapping[str, float], L: float) -> dict:
    """Gains for L * Delta from gains for Delta (L > 0)."""
    a = EXPONENTS[controller]
    return {name: float(gains[name]) * L ** a[i] for i, name in enumerate(("k1", "k2", "k3"))}


def normalise(controller: str, gains: Mapping[str, float], delta: float) -> dict:
    """Gains that are to Delta = 1 what ``gains`` are to ``delta``."""
    return scale_gains(controller, gains, 1.0 / float(delta))


def coefficient_factor(term, L: float) -> float:
    """Factor mapping the coefficient of ``term`` in V(z) to V(e / L) written in e."""
    return L ** (-float(sum(term.powers)))
