"""Every limit is documented: in fuzzycloth/limits.py (a docstring each) and in the README's
table, which is `limits.describe()`; and each can be raised with its environment variable."""
from pathlib import Path

from fuzzycloth import limits

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")


def test_readme_table_is_the_limits_module():
    assert limits.describe() in README


def test_every_limit_has_a_doc_and_an_override(monkeypatch):
    for lim in limits.all_limits():
        assert len(lim.doc) > 20 and lim.env == f"FUZZYCLOTH_LIMIT_{lim.name.upper()}"
        monkeypatch.setenv(lim.env, "12345")
        assert lim.value == 12345
        monkeypatch.setenv(lim.env, "nonsense")
        assert lim.value == lim.default
        monkeypatch.delenv(lim.env)
        assert lim.name in lim.exceeded("x", 1) and lim.env in lim.exceeded("x", 1)
