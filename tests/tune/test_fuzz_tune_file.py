"""Structure-aware fuzzing of the tuning-file loader: any mutation of a valid file is either loaded
or refused with located problems (InputError), never another exception."""
import copy
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzycloth.errors import InputError
from fuzzycloth.tune.spec import load_tuning

ROOT = Path(__file__).resolve().parents[2]
BASE = yaml.safe_load((ROOT / "configs" / "tuning" / "claim_dt003.yaml").read_text())
BASE["rules"] = str(ROOT / "rules" / "paper_scaled.yaml")
BASE["training"]["scene"] = str(ROOT / "configs" / "paper_flag.yaml")
BASE["validation"]["scene"] = [str(ROOT / "configs" / "hanging_cloth.yaml")]

scalars = st.one_of(st.none(), st.booleans(), st.integers(-3, 10 ** 6), st.floats(allow_nan=True),
                    st.text(max_size=12), st.sampled_from(["tpe", "cmaes", "nsga2", "gmean", "max_ok", "dt",
                                                           "effective_force", "displacement", "NB", "ok"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                       st.dictionaries(st.text(max_size=8), inner, max_size=3)),
                      max_leaves=6)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


@st.composite
def mutated(draw):
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(data) if p]
        path = draw(st.sampled_from(paths))
        parent = data
        for k in path[:-1]:
            parent = parent[k]
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = draw(values)
        elif action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
    return data


@settings(max_examples=80, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated())
def test_mutated_tuning_files_load_or_are_refused_with_a_location(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("fz") / "t.yaml"
    p.write_text(yaml.safe_dump(data, allow_unicode=True))
    try:
        load_tuning(p)
    except InputError as e:
        assert e.problems and all(str(q.location).startswith(str(p)) or q.location.path for q in e.problems)
