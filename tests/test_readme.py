"""The README's example rule file is valid, and .ci/run finds its test command."""
import re
import subprocess
import sys
from pathlib import Path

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
