"""The plant depends on numpy, scipy and networkx only."""

import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))


def _fresh_python(code: str) -> str:
    """What `code` prints in a fresh interpreter (sys.modules holds only what it imported)."""
    return subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
        env={**os.environ, "PYTHONPATH": ROOT},
    ).stdout


def test_plant_imports_no_fuzzy_or_plotting():
    code = (
        "import sys; import fuzzycloth.plant as P; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('skfuzzy', 'matplotlib') "
        "or m.startswith('fuzzycloth.fuzzy')]; print(','.join(bad))"
    )
    assert _fresh_python(code).strip() == ""


def test_networkx_is_imported_for_a_spring_graph_only():
    """A run never builds a graph (the model is frozen from arrays): the plant's import leaves
    networkx out, and building a graph brings it in (the positive control)."""
    code = (
        "import sys; import fuzzycloth.plant as P; from fuzzycloth.plant.topology import grid_graph; "
        "before = 'networkx' in sys.modules; g = grid_graph(3, 4, {'structural': 1.0}); "
        "print(before, 'networkx' in sys.modules, g.number_of_edges())"
    )
    assert _fresh_python(code).split() == ["False", "True", "17"]


def test_public_api_is_exported():
    import fuzzycloth.plant as P

    for name in P.__all__:
        assert hasattr(P, name), name
    for name in ("forward_euler", "symplectic_euler", "implicit_euler"):
        assert P.STEPPERS[name] is getattr(P, name)
