"""Messages of the real CLI for inputs of the wrong kind or left out: a shipped name of another
kind says what it is and which command takes it, a misspelt one gets the nearest name; a rule
file in another tool's format given as a scene says it is a rule file; an empty `--set` value
is blamed on the option; a scene may name a shipped rule file by its name."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FUZZYLITE = ROOT / "tests" / "interop" / "data" / "fuzzylite"


def cli(*args, cwd):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def one_message(r) -> str:
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_a_shipped_name_of_another_kind_says_what_it_is(tmp_path):
    for args, kind, command in [(("run", "paper"), "rule file", "fuzzycloth rules show paper"),
                                (("run", "designs"), "study", "fuzzycloth study designs"),
                                (("study", "sanity"), "tuning file", "fuzzycloth tune sanity"),
                                (("rules", "show", "paper_flag"), "scene", "fuzzycloth run paper_flag")]:
        msg = one_message(cli(*args, cwd=tmp_path))
        assert "file not found" not in msg, msg
        assert f"is a shipped {kind} (" in msg and f"`{command}` takes it" in msg, msg


def test_a_misspelt_name_gets_the_nearest_and_plurals_are_words(tmp_path):
    msg = one_message(cli("run", "paper_flg", cwd=tmp_path))
    assert "(did you mean 'paper_flag'?)" in msg, msg
    msg = one_message(cli("run", "hanging_clth.yaml", cwd=tmp_path))
    assert "(did you mean 'hanging_cloth'?)" in msg, msg
    msg = one_message(cli("study", "nosuch", cwd=tmp_path))
    assert "shipped studies: designs" in msg and "studys" not in msg, msg


def test_a_file_of_another_kind_by_path_is_one_message(tmp_path):
    msg = one_message(cli("run", ROOT / "configs" / "studies" / "designs.yaml", cwd=tmp_path))
    assert "this is a study file; run it with 'fuzzycloth study'" in msg, msg
    msg = one_message(cli("rules", "show", ROOT / "configs" / "tuning" / "sanity.yaml", cwd=tmp_path))
    assert "this is a tuning file; run it with 'fuzzycloth tune'" in msg, msg


def test_a_foreign_rule_file_given_as_a_scene_is_named_a_rule_file(tmp_path):
    msg = one_message(cli("run", FUZZYLITE / "tipper.fis", cwd=tmp_path))
    assert ":1:1: this is a MATLAB FIS rule file" in msg and "not a YAML file such as a scene config" in msg, msg
    assert "line it up" not in msg and "[System]" not in msg, msg
    for source, ext in ((FUZZYLITE / "tipper.fis", ".fis"), (FUZZYLITE / "tipper.fcl", ".fcl"),
                        (ROOT / "tests" / "interop" / "data" / "jfuzzylogic" / "tipper.fcl", ".fcl")):
        named_yaml = tmp_path / f"{source.parent.name}_{source.stem}.yaml"   # by content: a YAML name
        shutil.copy(source, named_yaml)
        msg = one_message(cli("run", named_yaml, cwd=tmp_path))
        assert f"rule file (by its first statement)" in msg and f"give it the {ext} extension" in msg, msg
        assert "indent" not in msg and "line it up" not in msg, msg
    assert not (tmp_path / "runs").exists()


def test_an_empty_set_value_is_blamed_on_the_option(tmp_path):
    msg = one_message(cli("run", "paper_flag", "--set", "stepper.dt=", "-o", "out", cwd=tmp_path))
    assert msg.startswith("--set stepper.dt=: no value after '='"), msg
    assert "stepper.dt=null to remove the entry" in msg and "missing required key" not in msg, msg
    assert not (tmp_path / "out").exists()


def test_a_scene_names_a_shipped_rule_file_by_its_name(tmp_path):
    scene = tmp_path / "mine.yaml"
    text = (ROOT / "configs" / "paper_flag.yaml").read_text(encoding="utf-8")
    assert "rules: ../rules/paper.yaml" in text
    scene.write_text(text.replace("rules: ../rules/paper.yaml", "rules: tri5"), encoding="utf-8")
    r = cli("check", scene, cwd=tmp_path)
    assert r.returncode == 0 and "mine.yaml: ok (scene:" in r.stdout, r.stderr
    scene.write_text(text.replace("rules: ../rules/paper.yaml", "rules: tri55"), encoding="utf-8")
    msg = one_message(cli("check", scene, cwd=tmp_path))
    assert "rule file 'tri55' not found" in msg and "name a shipped rule file by its name alone" in msg, msg
    assert "(did you mean 'tri5'?)" in msg, msg
    # a missing file named by a path is not replaced by a shipped one of the same stem
    scene.write_text(text.replace("rules: ../rules/paper.yaml", "rules: paper.yaml"), encoding="utf-8")
    msg = one_message(cli("check", scene, cwd=tmp_path))
    assert "rule file 'paper.yaml' not found" in msg, msg


def test_a_file_that_is_not_a_fuzzycloth_file_is_not_quoted(tmp_path):
    """A shell profile given as a scene: its YAML syntax error is located, but none of its lines
    is quoted (no 'format: fuzzycloth/...' line says it is a fuzzycloth file)."""
    profile = tmp_path / "profile"
    profile.write_text('# ~/.profile\nexport TOKEN="s3cr3t-value"\nif [ "$BASH" ]; then\n'
                       '  PS1=\'$ \'\n    . ~/.bashrc: secret-path\nfi\n')
    duplicated = tmp_path / "dup.yaml"
    duplicated.write_text("password: hunter2-a\npassword: hunter2-b\n")
    for f in (profile, duplicated):
        msg = one_message(cli("run", f, cwd=tmp_path))
        assert "s3cr3t" not in msg and "bashrc" not in msg and "TOKEN" not in msg and "password" not in msg, msg
        assert re.match(rf"{re.escape(str(f))}:\d+:\d+: this is not a YAML file fuzzycloth can read", msg), msg
    # a fuzzycloth file keeps its precise hints
    own = tmp_path / "own.yaml"
    own.write_text("format: fuzzycloth/rules\nname: a: b\n")
    msg = one_message(cli("check", own, cwd=tmp_path))
    assert "a second ': ' on this line" in msg, msg
