"""The CLI imports only what the chosen command needs: building the parser, `--version`, `--help`,
`COMMAND --help` and `examples` import none of the plant, numba, numpy, scipy, networkx, matplotlib,
skfuzzy, optuna or dask; `check` of a YAML file imports none of them but numpy (it evaluates each
output at a few points with skfuzzy's arithmetic repeated, fuzzy.skfuzzy_shapes and
fuzzy.probes.outputs_of, not with skfuzzy itself). Each command runs in a fresh interpreter through the CLI's own `main`, which then
lists the heavy modules in sys.modules: a property of the imports, not a timing."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("fuzzycloth.plant", "numba", "numpy", "scipy", "networkx", "matplotlib", "skfuzzy", "optuna", "dask")
#: what `check` of a YAML file may import: the smoke points' arithmetic is numpy's
CHECK_NEEDS = {"numpy"}

PROBE = r"""
import json, sys
from fuzzycloth.cli import main
try:
    status = main(sys.argv[2:])
except SystemExit as e:          # --version and --help exit from argparse
    status = e.code
heavy = json.loads(sys.argv[1])
seen = sorted(h for h in heavy if any(m == h or m.startswith(h + ".") for m in sys.modules))
print("\n" + json.dumps({"status": status, "imported": seen}))
"""


def imported_by(*args) -> set:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    p = subprocess.run([sys.executable, "-c", PROBE, json.dumps(HEAVY), *args], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["status"] in (0, None), (args, out, p.stderr)
    return set(out["imported"])


@pytest.mark.parametrize("args", [
    ["--version"], ["--help"], ["run", "--help"], ["compare", "--help"], ["study", "--help"], ["tune", "--help"],
    ["paper", "--help"], ["rules", "show", "--help"], ["rules", "convert", "--help"], ["examples"],
], ids=" ".join)
def test_the_parser_and_its_help_import_nothing_heavy(args):
    assert imported_by(*args) == set()


@pytest.mark.parametrize("path", ["rules/paper.yaml", "configs/paper_flag.yaml", "configs/tuning/sanity.yaml",
                                  "configs/studies/stability.yaml"])
def test_check_of_a_yaml_file_imports_only_what_validation_needs(path):
    seen = imported_by("check", path)
    assert seen <= CHECK_NEEDS, seen - CHECK_NEEDS
    if path.startswith("rules/"):
        assert "numpy" in seen        # the probe sees what a command does import (the smoke points)


def test_a_warm_rules_show_builds_nothing_and_imports_no_skfuzzy(tmp_path, monkeypatch):
    """A cached evaluator is read, not rebuilt: the second `rules show` of a file says its table
    was loaded from the cache and imports none of skfuzzy, scipy, networkx, matplotlib or the plant
    (its key reads skfuzzy's version from the package metadata)."""
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path / "cache"))
    first = imported_by("rules", "show", "rules/tri5.yaml", "--quiet")
    assert "skfuzzy" in first          # the cold build does use skfuzzy: the probe would see it
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    shown = subprocess.run([sys.executable, "-m", "fuzzycloth", "rules", "show", "rules/tri5.yaml", "--quiet"],
                           cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert shown.returncode == 0 and "loaded from the cache" in shown.stdout, shown.stdout[-600:]
    seen = imported_by("rules", "show", "rules/tri5.yaml", "--quiet")
    assert not seen & {"skfuzzy", "scipy", "networkx", "matplotlib", "fuzzycloth.plant", "numba"}, seen
