"""The plant depends on numpy, scipy and networkx only."""

import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))


def test_plant_imports_no_fuzzy_or_plotting():
    code = (
        "import sys; import fuzzycloth.plant as P; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('skfuzzy', 'matplotlib') "
        "or m.startswith('fuzzycloth.fuzzy')]; print(','.join(bad))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
        env={**os.environ, "PYTHONPATH": ROOT},
    )
    assert out.stdout.strip() == ""


def test_public_api_is_exported():
    import fuzzycloth.plant as P

    for name in P.__all__:
        assert hasattr(P, name), name
    for name in ("forward_euler", "symplectic_euler", "implicit_euler"):
        assert P.STEPPERS[name] is getattr(P, name)
