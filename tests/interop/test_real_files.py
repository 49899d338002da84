"""Real files from the field, imported and compared with the outputs their own engine published
(pyfuzzylite's .fld files), within one output step of the two engines' discretisation."""
import pytest

from fuzzycloth.errors import InputError

from pathlib import Path

from .survey import BOUND_REL, construct, examples_root, files, summary, survey

pytestmark = pytest.mark.skipif(examples_root() is None, reason="pyfuzzylite (test extra) is not installed")


@pytest.fixture(scope="module")
def results():
    return survey()


def test_every_real_file_imports_or_is_refused_with_one_located_message(results):
    assert len(results) == len(files()) >= 60
    for r in results:
        if r.status == "refused":
            where, _, message = r.detail.partition(": ")
            path, line, col = where.rsplit(":", 2)
            assert path.endswith(r.name.split("/")[-1]) and int(line) > 0 and int(col) > 0, r.detail
            assert any(w in message for w in (
                "no scikit-fuzzy equivalent", "cannot evaluate", "no rule for output", "not a triangle",
                "is not one fuzzycloth evaluates", "keeps the previous output", "lies outside the universe",
                "duplicate term", "must not be empty", "never evaluates user text",
                "a condition can only name inputs",              # fuzzylite chains outputs
                "a conclusion cannot be hedged", "evaluates to inf")), r.detail


def test_how_many_of_fuzzylites_examples_import_and_match(results):
    """Of fuzzylite's 72 example systems, the count that import and the count that match their
    published outputs within BOUND_REL (exact memberships, NaN on the same rows); every refusal
    names a construct the README lists as unsupported."""
    from .survey import matching
    assert len(results) == 72
    imported = [r for r in results if r.status == "imported"]
    assert len(imported) == 72, [r.name for r in results if r.status == "refused"]
    assert len(matching(results)) >= 70, [r.name for r in imported if r not in matching(results)]
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for r in results:
        if r.status == "refused":
            assert construct(r.detail) == "lock-previous", r.detail
            assert "`lock-previous`" in readme


def test_imported_files_agree_with_their_published_outputs(results):
    compared = [r for r in results if r.max_rel is not None]
    assert len(compared) >= 10
    for r in compared:
        # skfuzzy samples the input terms on the universe: beside a step or kink between grid points
        # (all_terms.fll: a Rectangle from 1.75 on a 0.0065 grid) that alone can exceed the bound; the
        # evaluator states it (Deviation.sampling_rel), and with exact input memberships every file agrees
        assert r.exact_rel <= BOUND_REL, (r.name, r.exact_rel)
        assert r.max_rel <= BOUND_REL + r.sampling_rel, (r.name, r.detail, r.sampling_rel)


def test_term_mappings_agree_with_published_outputs_where_fuzzylite_gives_a_number(results):
    """The terms/*.fll examples give NaN where no rule fires (`default: nan`), which is read as
    NaN there: they import as published and check every mapped term class (Triangle ...
    Rectangle, Ramp, Sigmoid*), NaN on exactly the rows where fuzzylite gives NaN."""
    terms = [r for r in results if r.name.startswith("terms/") and r.max_rel is not None]
    assert len(terms) >= 12
    for r in terms:
        assert r.max_rel <= BOUND_REL, (r.name, r.detail)
        assert r.nan_mismatch == 0 and "where no rule fires in either (NaN)" in r.detail, (r.name, r.detail)


def test_the_three_formats_of_one_system_give_one_spec():
    from fuzzycloth.fuzzy.rulefile import load_rules
    from .conftest import DATA, canonical
    import dataclasses
    specs = [load_rules(DATA / "fuzzylite" / f"shower.{x}") for x in ("fis", "fcl")]
    specs.append(load_rules(examples_root() / "mamdani" / "matlab" / "shower.fll"))
    # the formats differ only in what the file leaves unsaid: MATLAB's no-rule value is the middle
    # of the range, fuzzylite's is NaN (none); fuzzylite's lock-range false refuses inputs outside
    fis, fcl, fll = (canonical(s) for s in specs)
    strip = lambda s: dataclasses.replace(s, inputs=tuple(dataclasses.replace(v, out_of_range="clip") for v in s.inputs),
                                          outputs=tuple(dataclasses.replace(v, no_fire=None) for v in s.outputs))
    assert strip(fis) == strip(fcl) == strip(fll)


def test_survey_summary_names_counts_per_format(results):
    text = summary(results)
    for fmt in ("fis", "fll", "fcl"):
        assert f"{fmt}: " in text
    assert all(f"{fmt}: " in text and " tried, " in text and " imported" in text for fmt in ("fis", "fll", "fcl"))
