"""`fuzzycloth paper` compares the rule files' gains in one unit system: a file stated in the
scene's units is converted to newtons and dt^2/m before its gain is read against dt^2/m."""
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def test_table1_gains_of_a_scene_unit_file_are_read_in_the_same_units_as_the_others():
    from fuzzycloth.paper import _table1_under_defuzzifiers
    f_eff = np.array([-0.0002413, -0.0011707, -0.0041378])     # the paper's own Table 1 forces
    slope = 0.01 ** 2 / 0.3
    got = {name: (lo, hi) for name, _, lo, hi in _table1_under_defuzzifiers(ROOT / "configs" / "paper_flag.yaml",
                                                                           f_eff, slope)}
    # paper_scaled.yaml is the paper's seven triangles in scene units: on the flag it is paper.yaml's
    # curve, so its gain near 0 is paper.yaml's (1.4975) within the two files' grid resolution
    for name in ("paper_scaled.yaml",):
        lo, hi = got[name]
        assert abs(lo / got["paper.yaml"][0] - 1) < 0.05 and abs(hi / got["paper.yaml"][1] - 1) < 0.05, got
