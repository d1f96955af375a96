"""Numbers published in the paper (facts used by the tool; the paper's prose is not copied).

Tables 1 and 2: the hand-tuned gains of 3-STA, DIC and NTSMC.  The files
``examples/gains/table1_3sta.yaml``, ``table1_dic.yaml`` and ``table2_ntsmc.yaml`` hold the same
numbers for users (a test checks that they agree).
"""

from __future__ import annotations

import numpy as np

TABLE1 = {
    "3sta": {"k1": [5.5, 10.5, 20.5, 20.1, 10.5],
             "k2": [1.7, 1.7, 1.7, 5.5, 1.7],
             "k3": [10.2, 10.2, 20.2, 5.2, 10.2]},
    "dic": {"k1": [25.5, 23.2, 28.5, 37.3, 23.6],
            "k2": [3.2, 3.2, 20.2, 16.2, 3.2],
            "k3": [2.02, 24.8, 25.3, 28.2, 14.7]},
}
TABLE2_NTSMC = {"rho": [0.5] * 5, "k1": [1.0] * 5, "k2": [0.01] * 5, "omega1": [0.75] * 5, "omega2": [1.25] * 5}


def paper_gainset(controller: str):
    """The paper's gains for ``controller`` (Table 1 for 3sta/dic, Table 2 for ntsmc) as a GainSet."""
    from .gains import GainSet

    table = TABLE2_NTSMC if controller == "ntsmc" else TABLE1[controller]
    source = "paper Table 2" if controller == "ntsmc" else f"paper Table 1 ({controller})"
    return GainSet(controller, {k: np.array(v, float) for k, v in table.items()}, None, source)
