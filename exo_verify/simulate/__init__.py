"""Closed-loop simulation of a robot: the paper's section 4 on the shipped exoskeleton, or any robot file.

    from exo_verify.simulate import simulate_gains, estimate_delta, monte_carlo
    res = simulate_gains(load_gains("examples/gains/table1_3sta.yaml"), scenario="tracking")
    print(res.format_table())

Modules: :mod:`.scenarios` (initial state, desired trajectories), :mod:`.disturbance`
(eq. 31), :mod:`.loop` (the sampled-data loop as one compiled CasADi Function; its sample
:mod:`.step`, run by the C loop of :mod:`.rollout_c`),
:mod:`.metrics` (RMSE of eq. 32, max torque, settling time, chattering, energy),
:mod:`.delta` (the Delta this robot produces), :mod:`.experiments` (runs, Tables 3-4,
Monte Carlo), :mod:`.plots` (Figs. 2-6).
"""

from .delta import estimate_delta
from .experiments import SimulationResult, format_comparison, monte_carlo, simulate_gains
from .loop import LoopOptions, simulate
from .scenarios import SCENARIOS, get_scenario

__all__ = ["LoopOptions", "SCENARIOS", "SimulationResult", "estimate_delta", "format_comparison", "get_scenario",
           "monte_carlo", "simulate", "simulate_gains"]
