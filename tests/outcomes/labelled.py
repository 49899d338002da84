"""Load and run a case of the labelled set (cases.py)."""
from __future__ import annotations

import tempfile
from pathlib import Path

from .cases import PLUCK

ROOT = Path(__file__).resolve().parents[2]
BASES = {"hang": ROOT / "configs" / "hanging_cloth.yaml", "flag": ROOT / "configs" / "paper_flag.yaml"}


def scene_of(case):
    from fuzzycloth.scene.config import load_scene
    base, sets = case["scene"]
    if base == "pluck":
        folder = Path(tempfile.mkdtemp(prefix="fuzzycloth-pluck-"))
        path = folder / "pluck.yaml"
        path.write_text(PLUCK, encoding="utf-8")
        return load_scene(path, list(sets))
    return load_scene(BASES[base], list(sets))


def run(case):
    from fuzzycloth.scene.run import run_record
    return run_record(scene_of(case))
