"""Scene configs: every malformed file in bad_configs/ is refused by the real command line,
`check` and `run` alike, with exit status 2, one `path:line:col: message` line (the file's
`# expect:` and `# at:` headers, worked out by hand) and no traceback; `run` writes nothing.

Each corpus file holds one mistake, so it must give exactly one message.
"""
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CORPUS = sorted((HERE / "bad_configs").glob("*.yaml"))
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


def _cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def _headers(path: Path):
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# expect: ") and lines[1].startswith("# at: "), path
    expect = lines[0][len("# expect: "):]
    line, col = (int(n) for n in lines[1][len("# at: "):].split(":"))
    return expect, line, col


@pytest.fixture(scope="module")
def corpus_results(tmp_path_factory):
    """Run `check F` and `run F -o DIR --quiet` for every corpus file, a few at a time."""
    out_root = tmp_path_factory.mktemp("bad_runs")
    jobs = []
    for f in CORPUS:
        rel = f.relative_to(ROOT)
        out = out_root / f.stem
        out.mkdir()
        jobs.append((f.name, "check", rel, None, ("check", rel)))
        jobs.append((f.name, "run", rel, out, ("run", rel, "-o", out, "--quiet")))
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        done = list(pool.map(lambda j: _cli(*j[4]), jobs))
    return {(name, cmd): (rel, out, proc) for (name, cmd, rel, out, _), proc in zip(jobs, done)}


NOTED = sorted((HERE / "noted_configs").glob("*.yaml"))


@pytest.mark.parametrize("path", NOTED, ids=lambda p: p.stem)
def test_ignored_controller_keys_are_noted_not_refused(path, tmp_path):
    """A controller section (or key) the method does not use is ignored with one located
    note on stderr, from `check` and from `run` alike; the scene is valid."""
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# note: ") and lines[1].startswith("# at: "), path
    expect = lines[0][len("# note: "):]
    line, col = (int(n) for n in lines[1][len("# at: "):].split(":"))
    rel = path.relative_to(ROOT)
    for args in (("check", rel), ("run", rel, "-o", tmp_path / "out", "--quiet")):
        proc = _cli(*args)
        assert proc.returncode == 0, proc.stderr
        messages = proc.stderr.strip().splitlines()
        assert messages == [m for m in messages if m.startswith(f"{rel}:{line}:{col}: warning: ")], messages
        assert len(messages) == 1 and expect in messages[0], messages
    assert (tmp_path / "out" / "summary.json").is_file()


def test_corpus_is_big_enough():
    assert len(CORPUS) >= 18


@pytest.mark.parametrize("command", ["check", "run"])
@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
def test_bad_config_is_refused_with_location(corpus_results, path, command):
    expect, line, col = _headers(path)
    rel, out, proc = corpus_results[(path.name, command)]
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    messages = proc.stderr.strip().splitlines()
    assert len(messages) == 1, messages                     # one mistake, one message
    prefix = f"{rel}:{line}:{col}: "
    assert messages[0].startswith(prefix), (prefix, messages)
    assert expect in messages[0][len(prefix):], (expect, messages)
    if command == "check":
        assert f"{rel}: ok" not in proc.stdout
    else:
        assert list(out.iterdir()) == []                     # run wrote nothing
        assert proc.stdout == ""


def test_every_shipped_config_checks_ok():
    assert CONFIGS, "no configs/*.yaml"
    proc = _cli("check", *[c.relative_to(ROOT) for c in CONFIGS])
    assert proc.returncode == 0, proc.stderr
    for c in CONFIGS:
        assert f"{c.relative_to(ROOT)}: ok (scene:" in proc.stdout


# ---------------------------------------------------------------------------
# --set
# ---------------------------------------------------------------------------

SMALL = """\
format: fuzzycloth/scene
version: 1
cloth: {grid: [4, 3], spacing: 0.1, mass: 0.3}
springs: {structural: {stiffness: 180}}
forces: {gravity: [0, -9.81, 0]}
pins: [{corner: top_left}]
stepper: {method: symplectic_euler, dt: 0.01, steps: 5}
"""


@pytest.fixture
def small_config(tmp_path):
    p = tmp_path / "small.yaml"
    p.write_text(SMALL, encoding="utf-8")
    return p


@pytest.mark.parametrize("option, expect", [
    ("stepper.dt=-1", "stepper/dt must be > 0, got -1"),
    ("stepper.dt=0", "stepper/dt must be > 0, got 0"),
    ("stepper.dt=nan", "stepper/dt must be a number, got string 'nan'"),   # YAML's NaN is .nan
    ("stepper.dt=.nan", "nan is not allowed here; numbers must be finite"),
    ("stepper.dt=.inf", "inf is not allowed here; numbers must be finite"),
    ("nonsense", "an override must read KEY.PATH=VALUE"),
    ("=0.01", "an override must read KEY.PATH=VALUE"),
    ("stepper.dt=[1,", "cannot read the value '[1,'"),
    ("cloth.grid.9=5", "cloth.grid is a list of 2; index it with 0..1"),
    ("stepper.methd=fuzzy", "unknown key 'methd' (did you mean 'method'?)"),
    ("stepper.method=fuzzy", "method 'fuzzy' needs stepper.controller.rules"),
    ("forces.wind.gust.amplitude=0.5", "missing required key 'force' in forces/wind"),
    ("nosuch.key=1", "unknown key 'nosuch'"),
    ("probes.nodes=[[4, 0]]", "probe node [4, 0] is outside the 4 x 3 grid"),
])
def test_bad_set_option_is_named(small_config, tmp_path, option, expect):
    out = tmp_path / "out"
    out.mkdir()
    proc = _cli("run", small_config, "-o", out, "--quiet", "--set", option)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert any(line.startswith(f"--set {option}: ") and expect in line for line in lines), lines
    assert list(out.iterdir()) == []


def test_good_set_options_are_applied(small_config, tmp_path):
    out = tmp_path / "out"
    proc = _cli("run", small_config, "-o", out, "--quiet", "--set", "stepper.dt=0.005",
                "--set", "stepper.steps=7", "--set", "cloth.axis_j=[0, 0, 1]")
    assert proc.returncode == 0, proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["dt"] == 0.005 and s["steps"] == 7
    assert s["overrides"] == ["stepper.dt=0.005", "stepper.steps=7", "cloth.axis_j=[0, 0, 1]"]


def test_failed_validation_leaves_existing_summary_alone(small_config, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    old = json.dumps({"stepper": "earlier run", "steps": 42}) + "\n"
    (out / "summary.json").write_text(old)
    (out / "probes.csv").write_text("step,time\n0,0\n")
    before = sorted(p.name for p in out.iterdir())
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL.replace("dt: 0.01", "dt: -0.01"))
    for args in (("run", bad, "-o", out, "--quiet"),
                 ("run", small_config, "-o", out, "--quiet", "--set", "stepper.dt=nan")):
        proc = _cli(*args)
        assert proc.returncode == 2, proc.stderr
        assert (out / "summary.json").read_text() == old
        assert (out / "probes.csv").read_text() == "step,time\n0,0\n"
        assert sorted(p.name for p in out.iterdir()) == before     # no temp files either


def test_missing_config_file(tmp_path):
    for command in ("check", "run"):
        proc = _cli(command, tmp_path / "nope.yaml")
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
        assert f"{tmp_path / 'nope.yaml'}: file not found" in proc.stderr


def test_problems_in_a_referenced_rule_file_are_located_in_that_file(tmp_path):
    rules = tmp_path / "broken_rules.yaml"
    rules.write_text((ROOT / "rules" / "paper.yaml").read_text().replace(
        "      ZE: {shape: trimf, params: [-9, 0, 9]}", "      ZE: {shape: trimf, params: [-9, 0]}"))
    cfg = tmp_path / "scene.yaml"
    cfg.write_text(SMALL.replace("method: symplectic_euler", "method: fuzzy")
                   .replace("steps: 5}", "steps: 5, controller: {rules: broken_rules.yaml}}"))
    for command in ("check", "run"):
        proc = _cli(command, cfg, *(("-o", tmp_path / "out", "--quiet") if command == "run" else ()))
        assert proc.returncode == 2, proc.stderr
        assert "Traceback" not in proc.stderr
        line = next(n for n, text in enumerate(rules.read_text().splitlines(), 1) if "ZE: {shape" in text
                    and "[-9, 0]" in text)
        assert f"{rules}:{line}:" in proc.stderr, proc.stderr
        # ... and the message says which line of the scene named that file
        cfg_line = next(n for n, text in enumerate(cfg.read_text().splitlines(), 1) if "broken_rules.yaml" in text)
        cfg_col = cfg.read_text().splitlines()[cfg_line - 1].index("broken_rules.yaml") + 1
        assert proc.stderr.strip().endswith(f"(in the rule file named at {cfg}:{cfg_line}:{cfg_col})"), proc.stderr
    assert not (tmp_path / "out").exists()
    # named with --set instead (or by a study's axis, which is an override too): the user typed the
    # path, so the rule file's own place is the whole message
    proc = _cli("run", cfg, "-o", tmp_path / "out", "--quiet", "--set", f"stepper.controller.rules={rules}")
    assert proc.returncode == 2 and f"{rules}:{line}:" in proc.stderr
    assert "named at" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
    assert not (tmp_path / "out").exists()
