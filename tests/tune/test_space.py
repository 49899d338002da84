"""The search space: the starting design is reproduced at z = 0, any point keeps each shape's
order (and the order across terms), and its rule file passes the same validation as a user's."""
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from fuzzycloth.fuzzy.rulefile import load_rules
from fuzzycloth.tune.space import Space
from fuzzycloth.tune.spec import load_tuning

ROOT = Path(__file__).resolve().parents[2]


def _tuning(tmp_path, rules="paper.yaml", free=None):
    free = free or """
  scales:
    - {variable: effective_force, with: displacement, range: [0.5, 8]}
  terms:
    - {variable: effective_force, range: [0.5, 2]}
    - {variable: displacement, symmetric: true, range: [0.5, 2], points: 241}
  consequents: true"""
    p = tmp_path / "t.yaml"
    p.write_text(f"""format: fuzzycloth/tune
version: 1
name: t
rules: {ROOT}/rules/{rules}
free:{free}
training:
  scene: {ROOT}/configs/paper_flag.yaml
  set: {{stepper.dt: 0.01, stepper.duration: 0.5}}
objective: {{metric: error_rms}}
non_ok: {{penalty: 10.0}}
""")
    return load_tuning(p)


def _spec(space, params, tmp_path, name="x.yaml"):
    path = tmp_path / name
    path.write_text(space.rule_text(params, name="x", description="d", header="a header\nof two lines"))
    return load_rules(path)


def test_starting_design_is_reproduced(tmp_path):
    t = _tuning(tmp_path, free="""
  terms:
    - {variable: effective_force}
    - {variable: displacement}""")
    space = Space(t)
    spec = _spec(space, space.params_of_base(), tmp_path)
    for v in t.base.inputs + t.base.outputs:
        got = spec.variable(v.name)
        assert got.universe == pytest.approx(v.universe)
        for a, b in zip(v.terms, got.terms):
            assert a.label == b.label and a.shape == b.shape
            assert b.params == pytest.approx(a.params, abs=1e-12)
    assert [str(r) for r in spec.rules] == [str(r) for r in t.base.rules]


@pytest.mark.parametrize("rules", ["paper.yaml", "gauss7.yaml", "trap7.yaml", "bell7.yaml"])
def test_any_point_keeps_the_order_and_validates(tmp_path, rules):
    t = _tuning(tmp_path, rules=rules, free="""
  scales:
    - {variable: effective_force, range: [0.5, 8]}
  terms:
    - {variable: effective_force, range: [0.3, 3]}
    - {variable: displacement, range: [0.3, 3]}
  consequents: true""")
    space = Space(t)
    inp = t.base.input_names[0]
    out = t.base.output_names[0]

    @settings(max_examples=15, deadline=None, suppress_health_check=list(HealthCheck),
              phases=(Phase.explicit, Phase.reuse, Phase.generate))
    @given(st.data())
    def check(data):
        params = {}
        for p in space.params:
            params[p.name] = (data.draw(st.floats(p.low, p.high)) if p.kind == "log"
                              else data.draw(st.sampled_from(p.choices)))
        spec = _spec(space, params, tmp_path)      # passes the rule file's own validation (coverage included)
        for name in (inp, out):
            base_v, new_v = t.base.variable(name), spec.variable(name)
            from fuzzycloth.tune.space import ROLES
            old = [(float(tb.params[i]), float(tn.params[i])) for tb, tn in zip(base_v.terms, new_v.terms)
                   for i in ROLES[tb.shape][0]]
            tol = 1e-9 * (base_v.universe[1] - base_v.universe[0])
            for (a0, a1) in old:                   # every pair ordered before is ordered (or equal) after
                for (b0, b1) in old:
                    if a0 < b0 - tol:
                        assert a1 < b1
                    if abs(a0 - b0) <= tol:
                        assert a1 == b1
        assert [r.consequents[0].term for r in spec.rules] == [params[f"rule{i + 1}.then"]
                                                               for i in range(len(spec.rules))]
    check()


def test_the_line_dt2_over_m_is_in_the_sanity_space(tmp_path):
    """The paper's centres lie on dt^2/m * F at dt 0.01, m 0.3; the common scale keeps them there."""
    t = load_tuning(ROOT / "configs" / "tuning" / "sanity.yaml")
    space = Space(t)
    params = space.params_of_base()
    params["scale.effective_force+displacement"] = np.log(4.0)
    spec = _spec(space, params, tmp_path)
    fi = [tm.params[1] for tm in spec.variable("effective_force").terms]
    dx = [tm.params[1] for tm in spec.variable("displacement").terms]
    slope = 0.01 ** 2 / 0.3
    assert np.allclose(dx, np.asarray(fi) * slope, rtol=2e-3, atol=1e-9)
    assert spec.variable("effective_force").universe[1] == pytest.approx(144.0)
