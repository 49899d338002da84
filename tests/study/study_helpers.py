import os
import subprocess
import sys
from pathlib import Path


DATA = Path(__file__).parent / "data"
REPO = Path(__file__).resolve().parents[2]


def cli(*args, cwd=None, timeout=600):
    """Run the real CLI: (exit code, stdout, stderr)."""
    p = subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                       cwd=cwd, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def write_study(folder: Path, body: str, name: str = "s.yaml") -> Path:
    """A study file in `folder` whose scene is tests/study/data/tiny.yaml (by absolute path)."""
    path = folder / name
    path.write_text(f"format: fuzzycloth/study\nversion: 1\nscene: {DATA / 'tiny.yaml'}\n" + body)
    return path


