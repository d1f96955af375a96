"""The paper's published gains (exo_verify.paper) and the shipped example files hold the same numbers."""

from pathlib import Path

import numpy as np
import pytest

from exo_verify.gains import load_gains
from exo_verify.paper import TABLE1, TABLE2_NTSMC, paper_gainset

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "gains"


@pytest.mark.parametrize("controller,file,table", [("3sta", "table1_3sta.yaml", TABLE1["3sta"]),
                                                    ("dic", "table1_dic.yaml", TABLE1["dic"]),
                                                    ("ntsmc", "table2_ntsmc.yaml", TABLE2_NTSMC)])
def test_example_files_hold_the_papers_numbers(controller, file, table):
    gs = load_gains(EXAMPLES / file)
    assert gs.controller == controller and set(gs.gains) == set(table)
    for name, values in table.items():
        np.testing.assert_array_equal(gs.gains[name], np.array(values, float))
        np.testing.assert_array_equal(paper_gainset(controller).gains[name], gs.gains[name])
