"""A rule glob of a study file is bounded before it is walked: a `**` over a large tree is one
located message at the glob (exit 2), while an ordinary glob over a small folder still works."""
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _study(tmp_path, glob, extra_files=0):
    (tmp_path / "rules").mkdir()
    (tmp_path / "rules" / "paper.yaml").write_text((ROOT / "rules" / "paper.yaml").read_text())
    for i in range(extra_files):
        (tmp_path / "rules" / f"junk{i}.txt").write_text("")
    (tmp_path / "paper_flag.yaml").write_text((ROOT / "configs" / "paper_flag.yaml").read_text()
                                              .replace("../rules/", "rules/"))
    s = tmp_path / "s.yaml"
    s.write_text(textwrap.dedent(f"""\
        format: fuzzycloth/study
        version: 1
        name: globbed
        scene: paper_flag.yaml
        set:
          stepper.method: fuzzy
        axes:
          - rules: '{glob}'
        """))
    return s


def _check(path, env=None):
    import os
    return subprocess.run([sys.executable, "-m", "fuzzycloth", "check", str(path)], capture_output=True, text=True,
                          timeout=120, cwd=path.parent, env={**os.environ, **(env or {})})


def test_a_recursive_glob_over_a_large_tree_is_refused_at_the_glob(tmp_path):
    s = _study(tmp_path, "rules/**/*.yaml", extra_files=30)
    r = _check(s, {"FUZZYCLOTH_LIMIT_GLOB_ENTRIES": "20"})
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "glob_entries" in ln]
    assert len(lines) == 1 and lines[0].startswith(f"{s}:8:12: "), r.stderr   # at the glob's value


def test_the_same_glob_under_the_limit_is_taken(tmp_path):
    s = _study(tmp_path, "rules/**/*.yaml", extra_files=3)
    r = _check(s, {"FUZZYCLOTH_LIMIT_GLOB_ENTRIES": "20"})
    assert r.returncode == 0, r.stderr
    assert "1 case" in r.stdout
