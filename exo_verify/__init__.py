"""exo-verify: symbolic model, Lyapunov gain verification and simulation of
third-order sliding-mode controllers (3-STA, DIC) for a 5-DOF upper-limb
rehabilitation exoskeleton.

Sub-packages
------------
symbolic_model : robot description (data) and the dynamics derived from it.
lyapunov       : Lyapunov candidates, the paper's gain conditions, certificates.
simulate       : closed-loop simulation, scenarios and metrics.
cli            : the ``exo-verify`` command line.
"""

__version__ = "0.1.0"
