"""Gain synthesis, certified-region maps and the synthesis report.

    from exo_verify.synthesis import synthesise, region_map
    res = synthesise("dic", deltas=[70, 48, 312, 161, 235], objective="torque")
    rmap = region_map("dic", delta=1.0, k3=2.0, k1_range=(0.5, 40), k2_range=(0.3, 15), n1=40, n2=40)

Modules: :mod:`.gain_search` (search and its outputs), :mod:`.region_map` (maps and their
PNG), :mod:`.report` (the Markdown report); jobs run through :mod:`exo_verify.parallel` (local pool or any
``concurrent.futures.Executor``, e.g. Dask or Ray).
"""

from .gain_search import SynthesisFailed, SynthesisResult, synthesise, write_outputs
from .region_map import RegionMap, plot_map, region_map

__all__ = ["RegionMap", "SynthesisFailed", "SynthesisResult", "plot_map", "region_map", "synthesise",
           "write_outputs"]
