"""Rule files in other tools' formats: MATLAB `.fis`, fuzzylite `.fll`, IEC 61131-7 `.fcl`.

`load_document(path)` reads any of them into the same located document a YAML rule file
gives, so `fuzzycloth.fuzzy.rulefile` validates it in the same two stages and reports
problems at path:line:col in the user's file. `write(spec, path)` writes a spec in the
format its extension names (atomically). `convert(src, dst)` does both.
"""
from __future__ import annotations

import re
from pathlib import Path

from ...errors import InputError, Location, Problem
from ...yamlsource import Document, read_text

FOREIGN = {".fis": "MATLAB FIS", ".fll": "fuzzylite FLL", ".fcl": "IEC 61131-7 FCL"}
YAML = (".yaml", ".yml")
ALL = tuple(FOREIGN) + YAML


def is_foreign(path) -> bool:
    """Whether a rule file path names a .fis, .fll or .fcl file (by extension, any case)."""
    return Path(str(path)).suffix.lower() in FOREIGN


def load_document(path, text: str | None = None) -> Document:
    """The rule-file document of a .fis, .fll or .fcl file (bounded like the YAML loader:
    a regular file under limits.FILE_BYTES; terms and rules counted while reading)."""
    from . import fcl, fis, fll
    path_s = str(path)
    if text is None:
        text = read_text(path_s, f"a {FOREIGN[Path(path_s).suffix.lower()]} file")
    if "\0" in text:
        at = text.index("\0")
        line = text.count("\n", 0, at) + 1
        raise InputError(Problem(Location(path_s, line, at - (text.rfind("\n", 0, at) + 1) + 1),
                                 "a NUL character; a rule file is text, without NUL characters"))
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if text.startswith("\ufeff"):
        text = text[1:]
    reader = {".fis": fis.read, ".fll": fll.read, ".fcl": fcl.read}[Path(path_s).suffix.lower()]
    return reader(path_s, text)


def render(spec, suffix: str) -> str:
    """The text of `spec` in the format of `suffix` (.fis, .fll, .fcl, .yaml); InputError,
    located in the source, for what the target cannot hold."""
    from . import fcl, fis, fll, yamlout
    suffix = suffix.lower()
    writers = {".fis": fis.write, ".fll": fll.write, ".fcl": fcl.write, ".yaml": yamlout.write, ".yml": yamlout.write}
    if suffix not in writers:
        raise InputError(Problem(Location("-o"), f"cannot write '{suffix or 'no extension'}' files; the output's "
                                                 f"name must end in {', '.join(ALL)}"))
    return writers[suffix](spec)


def write(spec, path) -> Path:
    """Write `spec` to `path` in the format its extension names, atomically (all or nothing)."""
    from ...atomic import write_text
    text = render(spec, Path(str(path)).suffix)
    return write_text(Path(path), text)


def convert(src, dst):
    """Load `src` (any of the four formats, fully validated) and write it to `dst`. Returns the
    rule file's report (its warnings included)."""
    from ..rulefile import check_rules
    report = check_rules(src)
    write(report.spec, dst)
    return report


def check_document(doc: Document):
    """The rule loader's two stages on a foreign document, with the reader's own warnings."""
    from ..rulefile import check_rules_document
    try:
        report = check_rules_document(doc)
    except InputError as e:
        raise InputError([_in_own_terms(p, doc) for p in e.problems]) from None
    hedged = getattr(doc, "foreign_hedged", set())     # 'very good' uses 'good' in the user's file
    report.warnings[:] = [w for w in report.warnings
                          if not any(w.message.startswith(f"term '{t}' of '{v}' is not used") for v, t in hedged)]
    report.warnings[:0] = getattr(doc, "foreign_warnings", [])
    return report


def check_foreign(path, text: str | None = None):
    """`rulefile.check_rules` for a .fis, .fll or .fcl file."""
    return check_document(load_document(path, text))


_NO_FIRE = re.compile(r"declare 'no_fire: VALUE' under outputs/(\w+) to say what the output is then")


_RULE_PATH = re.compile(r"\brules/(\d+)(?:/(\w+))?")


def _in_own_terms(p: Problem, doc: Document) -> Problem:
    """A loader message that names a YAML key, said in the words of the user's format (a rule by
    its number, as the other messages count them: `rules/1/weight` is the weight of rule 2)."""
    kind = Path(doc.path).suffix.lower()
    if _RULE_PATH.search(p.message):
        p = Problem(p.location, _RULE_PATH.sub(lambda m: (f"the {m.group(2)} of " if m.group(2) else "")
                                               + f"rule {int(m.group(1)) + 1}", p.message), p.severity)
    m = _NO_FIRE.search(p.message)
    if m and kind in (".fll", ".fcl"):
        say = (f"give 'default: VALUE' under OutputVariable: {m.group(1)}" if kind == ".fll"
               else f"give 'DEFAULT := VALUE;' in DEFUZZIFY {m.group(1)}")
        msg = p.message[:m.start()] + say + (" to say what the output is then (fuzzylite's NaN there is no value "
                                              "a fuzzycloth output can take)")
        return Problem(p.location, msg, p.severity)
    return p
