import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
ROOT = HERE.parents[1]


def fuzzylite_examples() -> Path | None:
    """pyfuzzylite's examples folder (.fll systems and the .fld outputs its engine published)."""
    try:
        import fuzzylite
    except ImportError:
        return None
    p = Path(fuzzylite.__file__).parent / "examples"
    return p if p.is_dir() else None


def canonical(spec):
    """A spec without its source, hash and the spelling of negations (not (x is T) == x is not T);
    numbers below the loaders' number_tiny (1e-15, e.g. -8.7e-19 from a family's arithmetic) are 0,
    as every file format writes them."""
    from fuzzycloth.fuzzy.formats._write import push_not
    rules = tuple(dataclasses.replace(r, antecedent=push_not(r.antecedent, False, r, spec)) for r in spec.rules)

    def var(v):
        terms = tuple(dataclasses.replace(t, params=tuple(0.0 if abs(p) < 1e-15 else p for p in t.params))
                      for t in v.terms)
        return dataclasses.replace(v, terms=terms)
    return dataclasses.replace(spec, source="", sha256="", rules=rules, inputs=tuple(map(var, spec.inputs)),
                               outputs=tuple(map(var, spec.outputs)))


def run_cli(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
               MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=600)


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    if "FUZZYCLOTH_CACHE" not in os.environ:
        monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))
