"""Rule files in other tools' formats: MATLAB `.fis`, fuzzylite `.fll`, IEC 61131-7 `.fcl`.

`load_document(path)` reads any of them into the same located document a YAML rule file
gives, so `fuzzycloth.fuzzy.rulefile` validates it in the same two stages and reports
problems at path:line:col in the user's file (`in_own_terms` says a loader message in the
words of the user's format). `write(spec, path)` writes a spec in the format its extension
names (atomically). The readers import nothing of the loader (the loader imports them).
"""
from __future__ import annotations

import re
from importlib import import_module
from pathlib import Path

from ...errors import InputError, Location, Problem
from ...rule_formats import ALL, FOREIGN, FORMATS, YAML, is_foreign  # noqa: F401 - the formats' registry
from ...yamlsource import Document, read_text


def _module(suffix: str):
    """The module of this package that reads and writes the format of `suffix` (rule_formats.FORMATS)."""
    return import_module(f"{__name__}.{FORMATS[suffix].module}")


def load_document(path, text: str | None = None) -> Document:
    """The rule-file document of a .fis, .fll or .fcl file (bounded like the YAML loader:
    a regular file under limits.FILE_BYTES; terms and rules counted while reading)."""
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
    return _module(Path(path_s).suffix.lower()).read(path_s, text)


def render(spec, suffix: str) -> str:
    """The text of `spec` in the format of `suffix` (.fis, .fll, .fcl, .yaml); InputError,
    located in the source, for what the target cannot hold."""
    suffix = suffix.lower()
    if suffix not in FORMATS:
        raise InputError(Problem(Location("-o"), f"cannot write '{suffix or 'no extension'}' files; the output's "
                                                 f"name must end in {', '.join(ALL)}"))
    return _module(suffix).write(spec)


def write(spec, path) -> Path:
    """Write `spec` to `path` in the format its extension names, atomically (all or nothing)."""
    from ...atomic import write_text
    text = render(spec, Path(str(path)).suffix)
    return write_text(Path(path), text)


_NO_FIRE = re.compile(r"declare 'no_fire: VALUE' under outputs/(\w+) to say what the output is then")


_RULE_PATH = re.compile(r"\brules/(\d+)(?:/(\w+))?")


def in_own_terms(p: Problem, doc: Document) -> Problem:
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
