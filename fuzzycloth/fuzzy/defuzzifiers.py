"""The one registry of defuzzifiers: what an output's `defuzzify:` may name, and what the
evaluator and its tables need to know of each. Read by the rule file schema's enum, the compiled
defuzzification (`code`: its number in fuzzy.defuzz_numba), the table's refinement test
(`table_test`: fuzzy.probes.table_tolerance) and the cache's check of a table's values
(`universe_points`). A new defuzzifier is one row here and its case in the defuzzification.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Defuzzifier:
    name: str                  # as skfuzzy.defuzz names it
    code: int                  # its number in the compiled defuzzification (defuzz_numba)
    table_test: str            # "smooth": the tolerance asked for; "bisector"; "stair": a staircase (mom, som, lom)
    universe_points: bool      # its values are points of the output universe (centroid's may lie between 0 and it)


DEFUZZIFIERS: dict[str, Defuzzifier] = {d.name: d for d in (
    Defuzzifier("centroid", 0, "smooth", universe_points=False),
    Defuzzifier("bisector", 1, "bisector", universe_points=True),
    Defuzzifier("mom", 2, "stair", universe_points=True),
    Defuzzifier("som", 3, "stair", universe_points=True),
    Defuzzifier("lom", 4, "stair", universe_points=True),
)}
