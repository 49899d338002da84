"""Why a fuzzy system gave the output it gave: rule firing strengths, cut levels, the
aggregated output set and the crisp value, all read from skfuzzy's own computation."""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from skfuzzy.control.controlsystem import CrispValueCalculator

from .compile import SkfuzzySystem
from .inference import Prepared


@dataclass
class Explanation:
    inputs: dict                 # name -> clipped value used
    strengths: list[float]       # per rule, before weight (skfuzzy's aggregate_firing)
    rules: list[str]
    cuts: dict                   # output -> {term: cut level}
    aggregated: dict             # output -> (universe, membership) as skfuzzy built it
    crisp: dict                  # output -> value (no_fire where no rule fires)
    fired: dict                  # output -> bool
    weights: list = None         # per rule
    given: dict = None           # input values as given, before clipping

    def table(self) -> str:
        shown = []
        for k, v in self.inputs.items():
            given = self.given.get(k, v)
            shown.append(f"{k} = {v:g}" + (f" (clipped from {given:g})" if given != v else ""))
        lines = ["inputs: " + ", ".join(shown), "",
                 "rule firing strengths (before weight) x weight = activation:"]
        width = max(len(r) for r in self.rules)
        for i, (r, s, w) in enumerate(zip(self.rules, self.strengths, self.weights), 1):
            bar = "#" * int(round(20 * s * w))
            lines.append(f"  {i:>3}. {r:<{width}}  {s:8.4f} x {w:g} = {s * w:8.4f}  {bar}")
        for o, cuts in self.cuts.items():
            lines.append("")
            lines.append(f"output '{o}': term cut levels " + ", ".join(f"{t}={c:.4f}" for t, c in cuts.items()))
            if self.fired[o]:
                lines.append(f"  crisp output = {self.crisp[o]:.10g}")
            else:
                lines.append(f"  no rule fires: output = no_fire = {self.crisp[o]}")
        return "\n".join(lines)


def explain(system: SkfuzzySystem, inputs: dict) -> Explanation:
    spec = system.spec
    clipped = {}
    for v in spec.inputs:
        value = float(inputs[v.name])
        if np.isnan(value):
            raise ValueError(f"input '{v.name}' is NaN")
        clipped[v.name] = float(np.clip(value, *v.universe))
    # cache=True: with cache=False skfuzzy clears every intermediate value (firing strengths,
    # term cuts) at the end of compute(), so they could not be read back; reset() below
    # frees them once they have been read.
    sim = system.simulation(cache=True, lenient=True)
    for name, value in clipped.items():
        sim.input[name] = value
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sim.compute()
        except Exception:  # noqa: BLE001 - skfuzzy raises several kinds when nothing fires
            pass
    strengths = [float(np.nan_to_num(r.aggregate_firing[sim] if r.aggregate_firing[sim] is not None else 0.0))
                 for r in system.rules]
    prep = Prepared(spec)
    act = prep.activations({k: np.array(v) for k, v in clipped.items()})
    cuts, aggregated, crisp, fired = {}, {}, {}, {}
    for o in spec.outputs:
        cuts[o.name] = {t.label: float(act[(o.name, t.label)]) if (o.name, t.label) in act else 0.0 for t in o.terms}
        fired[o.name] = any(c > 0 for c in cuts[o.name].values())
        if fired[o.name]:
            universe, mf, _ = CrispValueCalculator(system.consequents[o.name], sim).find_memberships()
            aggregated[o.name] = (np.asarray(universe), np.asarray(mf))
            crisp[o.name] = float(sim.output[o.name])
        else:
            aggregated[o.name] = (o.grid, np.zeros(o.points))
            crisp[o.name] = o.no_fire
    sim.reset()
    return Explanation(clipped, strengths, [str(r) for r in spec.rules], cuts, aggregated, crisp, fired,
                       weights=[r.weight for r in spec.rules], given={k: float(v) for k, v in inputs.items()})
