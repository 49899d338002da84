"""The shipped examples are found by name from any folder, in a checkout and in an installed
package's layout; a file in the working folder wins; copying keeps a scene's rule path working;
the built package carries them."""
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from fuzzycloth import examples
from fuzzycloth.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def cli(*args, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env)


def _installed_layout(tmp_path) -> Path:
    """What setup.py's build step makes: fuzzycloth/shipped/{rules,configs} mirroring the repository."""
    shipped = tmp_path / "site" / "fuzzycloth" / "shipped"
    for folder in ("rules", "configs"):
        shutil.copytree(ROOT / folder, shipped / folder)
    return shipped


def test_every_shipped_file_is_listed_by_kind():
    found = examples.examples(ROOT)
    rel = {e.relpath for e in found}
    assert rel == {p.relative_to(ROOT).as_posix() for p in
                   list((ROOT / "rules").glob("*.yaml")) + list((ROOT / "configs").glob("*.yaml"))
                   + list((ROOT / "configs").glob("studies/*.yaml")) + list((ROOT / "configs").glob("tuning/*.yaml"))}
    kinds = {e.relpath: e.kind for e in found}
    assert kinds["rules/paper.yaml"] == "rules" and kinds["configs/paper_flag.yaml"] == "scene"
    assert kinds["configs/tuning/sanity.yaml"] == "tuning" and kinds["configs/studies/designs.yaml"] == "study"


@pytest.mark.parametrize("layout", ["checkout", "installed"])
def test_lookup_by_name_and_by_path_on_both_layouts(layout, tmp_path, monkeypatch):
    base = ROOT if layout == "checkout" else _installed_layout(tmp_path)
    monkeypatch.chdir(tmp_path)           # no rules/ or configs/ here
    assert examples.resolve("paper", "rules", base=base) == str(base / "rules" / "paper.yaml")
    assert examples.resolve("paper_flag", "scene", base=base) == str(base / "configs" / "paper_flag.yaml")
    assert examples.resolve("configs/paper_flag.yaml", base=base) == str(base / "configs" / "paper_flag.yaml")
    assert examples.resolve("tri5.yaml", "rules", base=base) == str(base / "rules" / "tri5.yaml")
    # the kind a command reads decides: there is no scene called paper
    with pytest.raises(InputError) as e:
        examples.resolve("paper", "scene", base=base)
    message = str(e.value.problems[0])
    assert "'paper' is a shipped rule file (rules/paper.yaml), not a scene" in message
    with pytest.raises(InputError) as e:
        examples.resolve("papr_flag", "scene", base=base)
    message = str(e.value.problems[0])
    assert "no shipped scene of that name (did you mean 'paper_flag'?); shipped scenes: " in message
    # a scene's relative rule path still points at the shipped rule file
    from fuzzycloth.scene.config import load_scene
    scene = load_scene(examples.resolve("paper_flag", "scene", base=base))
    assert Path(scene.rules_path).resolve() == (base / "rules" / "paper.yaml").resolve()


def test_the_default_root_is_the_installed_copy_when_there_is_one(tmp_path, monkeypatch):
    shipped = _installed_layout(tmp_path)
    monkeypatch.setattr(examples, "SHIPPED", shipped)
    assert examples.root() == shipped
    monkeypatch.setattr(examples, "SHIPPED", tmp_path / "nothing")
    assert examples.root() == ROOT


def test_a_file_in_the_working_folder_wins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper").write_text("mine")
    assert examples.resolve("paper", "rules", base=ROOT) == "paper"
    (tmp_path / "rules").mkdir()
    (tmp_path / "rules" / "paper.yaml").write_text("mine")
    assert examples.resolve("rules/paper.yaml", "rules", base=ROOT) == "rules/paper.yaml"


def test_copy_keeps_the_layout_brings_the_rule_file_and_never_overwrites(tmp_path):
    written = examples.copy(["paper_flag"], tmp_path / "mine", base=ROOT)
    assert sorted(p.relative_to(tmp_path / "mine").as_posix() for p in written) == \
        ["configs/paper_flag.yaml", "rules/paper.yaml"]
    assert (tmp_path / "mine" / "rules" / "paper.yaml").read_bytes() == (ROOT / "rules" / "paper.yaml").read_bytes()
    (tmp_path / "mine" / "rules" / "paper.yaml").write_text("edited")
    with pytest.raises(InputError):
        examples.copy(["paper_flag"], tmp_path / "mine", base=ROOT)
    assert (tmp_path / "mine" / "rules" / "paper.yaml").read_text() == "edited"
    with pytest.raises(InputError) as e:
        examples.copy(["nosuch"], tmp_path / "other", base=ROOT)
    assert "shipped:" in str(e.value.problems[0]) and not (tmp_path / "other").exists()


def test_cli_from_another_folder(tmp_path):
    r = cli("examples", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "paper_flag" in r.stdout and "configs/paper_flag.yaml" in r.stdout and "rules/tri5.yaml" in r.stdout
    r = cli("examples", "--json", cwd=tmp_path)
    assert {e["name"] for e in json.loads(r.stdout)} >= {"paper", "paper_flag", "tri5"}
    r = cli("check", "paper", "paper_flag", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "paper (" in r.stdout and "rules: 1 input(s), 1 output(s), 7 rule(s)" in r.stdout
    r = cli("run", "nosuch", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "nosuch:" in r.stderr and "shipped scenes: " in r.stderr and "paper_flag" in r.stderr


def test_cli_run_by_name_from_another_folder(tmp_path):
    r = cli("run", "paper_flag", "-o", "out", "--quiet", "--set", "stepper.duration=0.05",
            "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=null", "--set", "reference.method=none", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["steps"] == 5 and summary["scene"] == "paper_flag"
    assert Path(summary["config"]).resolve() == (ROOT / "configs" / "paper_flag.yaml").resolve()


def test_cli_copy_then_the_copy_is_what_runs(tmp_path):
    r = cli("examples", "copy", "paper_flag", "--to", ".", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "wrote configs/paper_flag.yaml" in r.stdout and "wrote rules/paper.yaml" in r.stdout
    r = cli("examples", "copy", "paper_flag", "--to", ".", cwd=tmp_path)
    assert r.returncode == 2 and "already exist" in r.stderr
    cfg = tmp_path / "configs" / "paper_flag.yaml"
    cfg.write_text(cfg.read_text().replace("name: paper_flag", "name: my_flag"))
    r = cli("run", "configs/paper_flag.yaml", "--quiet", "--set", "stepper.duration=0.03",
            "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=null", "--set", "reference.method=none", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "runs" / "my_flag" / "summary.json").exists()   # the working folder's file won


def test_the_build_step_puts_the_examples_in_the_package(tmp_path):
    """setup.py's build_py copies rules/ and configs/ into fuzzycloth/shipped/ (what a wheel holds)."""
    r = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path / "lib")],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    shipped = tmp_path / "lib" / "fuzzycloth" / "shipped"
    for folder in ("rules", "configs"):
        want = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / folder).rglob("*.yaml"))
        got = sorted(p.relative_to(shipped).as_posix() for p in (shipped / folder).rglob("*.yaml"))
        assert got == want
    assert (shipped / "rules" / "paper.yaml").read_bytes() == (ROOT / "rules" / "paper.yaml").read_bytes()
    assert (tmp_path / "lib" / "fuzzycloth" / "schemas" / "scene-1.yaml").exists()
    assert not (ROOT / "fuzzycloth" / "shipped").exists()    # the source tree keeps one copy


def _can_build_wheels() -> bool:
    try:
        from setuptools.command import bdist_wheel  # noqa: F401  (setuptools >= 70.1)
        return True
    except ImportError:
        try:
            import wheel  # noqa: F401
            return True
        except ImportError:
            return False


@pytest.mark.skipif(not _can_build_wheels(), reason="neither wheel nor setuptools>=70.1 here (build_py tested above)")
def test_the_wheel_contains_the_shipped_files(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    names = zipfile.ZipFile(next(tmp_path.glob("*.whl"))).namelist()
    assert "fuzzycloth/shipped/configs/paper_flag.yaml" in names
    assert "fuzzycloth/shipped/rules/paper.yaml" in names


def test_tuning_files_are_examples_too(tmp_path):
    """A new user found the README's `fuzzycloth tune configs/tuning/sanity.yaml` failing outside the
    checkout ("file not found"): tuning files are shipped examples like scenes and studies, found by
    name or path from any folder, listed, copied with what they name, and checked by `check`."""
    r = cli("check", "sanity", "configs/tuning/across_dt.yaml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "sanity (" in r.stdout and "tuning: 3 free group(s) on paper.yaml" in r.stdout
    assert r.stdout.count(": ok (tuning: ") == 2
    r = cli("examples", cwd=tmp_path)
    assert "tuning files (fuzzycloth tune NAME):" in r.stdout and "configs/tuning/claim_dt003.yaml" in r.stdout
    r = cli("examples", "copy", "sanity", "--to", "tw", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert sorted(p.relative_to(tmp_path / "tw").as_posix() for p in (tmp_path / "tw").rglob("*.yaml")) == \
        ["configs/hanging_cloth.yaml", "configs/paper_flag.yaml", "configs/tuning/sanity.yaml", "rules/paper.yaml"]
    assert "try: fuzzycloth tune tw/configs/tuning/sanity.yaml" in r.stdout
    r = cli("check", "configs/tuning/sanity.yaml", cwd=tmp_path / "tw")     # the copy, and it says so
    assert r.returncode == 0 and "configs/tuning/sanity.yaml: ok (tuning:" in r.stdout, r.stderr
    r = cli("tune", "nosuch", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "no shipped tuning file of that name; shipped tuning files: across_dt, claim_dt003, neighbour_dt003, sanity" in r.stderr
    assert not (tmp_path / "runs").exists()


def test_copy_follows_references_through_a_study(tmp_path):
    """A study naming a scene brings the scene, and the scene its rule file."""
    base = _installed_layout(tmp_path)
    (base / "configs" / "studies").mkdir(exist_ok=True)
    (base / "configs" / "studies" / "s_test.yaml").write_text("format: fuzzycloth/study\nscene: [../paper_flag.yaml]\n")
    written = examples.copy(["s_test"], tmp_path / "out", base=base)
    assert sorted(p.relative_to(tmp_path / "out").as_posix() for p in written) == \
        ["configs/paper_flag.yaml", "configs/studies/s_test.yaml", "rules/paper.yaml"]
    (base / "configs" / "studies" / "t_test.yaml").write_text("format: fuzzycloth/study\nscene: ../paper_flag.yaml\n"
                                                         "axes:\n  - {name: design, rules: ../../rules/tri*.yaml}\n")
    written = examples.copy(["t_test"], tmp_path / "out2", base=base)
    assert sorted(p.relative_to(tmp_path / "out2").as_posix() for p in written) == \
        ["configs/paper_flag.yaml", "configs/studies/t_test.yaml", "rules/paper.yaml", "rules/tri5.yaml", "rules/tri9.yaml"]
    assert examples.find("s_test", base=base).kind == "study"


def test_paper_finds_its_scene_from_any_folder(tmp_path, monkeypatch):
    from fuzzycloth import paper
    monkeypatch.chdir(tmp_path)
    got = examples.resolve(str(paper.DEFAULT_CONFIG), "scene")
    assert Path(got).resolve() == (examples.root() / "configs" / "paper_flag.yaml").resolve()
    r = cli("paper", "--config", "nosuch", "-o", "p", cwd=tmp_path)
    assert r.returncode == 2 and "shipped scenes: " in r.stderr and "paper_flag" in r.stderr
    assert not (tmp_path / "p").exists()


def test_an_edited_copy_wins_by_name_and_by_path_and_the_command_says_so(tmp_path):
    """In a folder made by `examples copy`, after an edit, `paper_flag`,
    `configs/paper_flag.yaml`, `paper` and `rules/paper.yaml` all read the edited copies (the
    scene's `rules: ../rules/paper.yaml` the copied rule file), and each command names the file."""
    r = cli("examples", "copy", "paper_flag", "--to", "myflag", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    here = tmp_path / "myflag"
    cfg, rules = here / "configs" / "paper_flag.yaml", here / "rules" / "paper.yaml"
    cfg.write_text(cfg.read_text().replace("name: paper_flag", "name: my_flag")
                   .replace("duration: 5.0", "duration: 0.03").replace("cloth_times: [0.5, 2.0, 5.0]", "cloth_times: [0.03]"))
    rules.write_text(rules.read_text().replace("name: paper\n", "name: my_rules\n"))
    for typed in ("paper_flag", "configs/paper_flag.yaml"):
        r = cli("check", typed, cwd=here)
        assert r.returncode == 0, r.stderr
        assert "3 steps" in r.stdout, r.stdout                      # the edited duration, not the shipped 500 steps
        assert "configs/paper_flag.yaml" in r.stdout and str(ROOT) not in r.stdout
    assert "paper_flag: using configs/paper_flag.yaml in the working folder" in cli("check", "paper_flag", cwd=here).stderr
    for typed in ("paper", "rules/paper.yaml"):
        r = cli("rules", "show", typed, "--quiet", cwd=here)
        assert r.returncode == 0, r.stderr
        assert r.stdout.startswith("my_rules (rules/paper.yaml, "), r.stdout
    assert "paper: using rules/paper.yaml in the working folder" in cli("rules", "show", "paper", "--quiet", cwd=here).stderr
    r = cli("run", "paper_flag", "-o", "out", "--quiet", "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=null",
            "--set", "reference.method=none", cwd=here)
    assert r.returncode == 0, r.stderr
    assert "paper_flag: using configs/paper_flag.yaml" in r.stderr
    assert r.stdout.startswith("my_flag (configs/paper_flag.yaml)"), r.stdout
    summary = json.loads((here / "out" / "summary.json").read_text())
    assert summary["scene"] == "my_flag" and summary["steps"] == 3
    assert "my_rules" in summary["stepper_description"]            # the scene's ../rules/paper.yaml is the copy
    # the shipped example is still what runs from a folder without a copy, and no note is printed
    r = cli("check", "paper_flag", cwd=tmp_path)
    assert r.returncode == 0 and "500 steps" in r.stdout and "using" not in r.stderr
