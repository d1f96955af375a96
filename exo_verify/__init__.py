"""exo-verify: symbolic model, Lyapunov gain verification and simulation of
third-order sliding-mode controllers (3-STA, DIC) for a 5-DOF upper-limb
rehabilitation exoskeleton.

Sub-packages
------------
symbolic_model : robot description (data) and the dynamics derived from it.
lyapunov       : Lyapunov verification: error systems, candidates, search, proof, certificates.
simulate       : closed-loop simulation, scenarios and metrics.
synthesis      : gains proven for a Delta, certified-region maps, the Markdown report.
cli            : the ``exo-verify`` command line.

Shared by all of them: :mod:`.controllers` (the control laws, written once), :mod:`.gains`
(gains files), :mod:`.defaults` (every default), :mod:`.compile_cache` (generated C, compiled
and cached), :mod:`.progress`, :mod:`.errors`, :mod:`.validation`, :mod:`.paper` (the paper's
published numbers).  Layers (imports only go down): the shared modules, then
``symbolic_model``, ``simulate``, ``lyapunov``, ``synthesis``, ``cli``
(see ``docs/architecture.md``).
"""

__version__ = "0.2.0"
