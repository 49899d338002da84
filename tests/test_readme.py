"""The README's example rule file is valid, its Python blocks run as written, and .ci/run
finds its test command."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_readme_rule_example_validates(tmp_path):
    section = README.split("## Rule files", 1)[1]
    example = re.search(r"```yaml\n(.*?)```", section, re.S).group(1)
    f = tmp_path / "example.yaml"
    f.write_text(example)
    r = subprocess.run([sys.executable, "-m", "fuzzycloth", "check", str(f)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "2 input(s), 1 output(s), 3 rule(s)" in r.stdout


def test_readme_has_exactly_two_setup_commands_and_ci_uses_the_test_one():
    setup = README.split("## Set up", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```sh\n(.*?)\n```", setup, re.S)
    assert len(blocks) == 2
    assert all("\n" not in b for b in blocks)
    extracted = subprocess.run(
        ["awk", '/<!-- test-command -->/{found=1; next} found && /^```sh/{getline; print; exit}', "README.md"],
        cwd=ROOT, capture_output=True, text=True).stdout.strip()
    assert extracted == blocks[1]
    assert "pytest" in extracted


PYTHON_BLOCKS = re.findall(r"```python\n(.*?)```", README, re.S)


def test_readme_has_python_examples_for_rules_and_scenes():
    text = "\n".join(PYTHON_BLOCKS)
    assert len(PYTHON_BLOCKS) >= 2
    assert "Evaluator(" in text and "load_scene(" in text and "run_scene(" in text and "simulate(" in text


@pytest.mark.parametrize("index", range(len(PYTHON_BLOCKS)))
def test_readme_python_block_runs_as_written(index, tmp_path):
    """Each ```python block runs on its own in an empty folder (the shipped examples found
    by name, from the checkout), as a user would paste it."""
    script = tmp_path / f"block{index}.py"
    script.write_text(PYTHON_BLOCKS[index])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
               MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, env=env,
                       timeout=600)
    assert r.returncode == 0, f"README python block {index} failed:\n{PYTHON_BLOCKS[index]}\n{r.stderr[-3000:]}"
    assert r.stdout.strip(), "a README example should show its results"
