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
from ...yamlsource import Document, decode_utf8, read_bytes

# the legacy code pages MATLAB and Java on Windows write, each with the letters only it gives
# (the bytes of one are other letters, or no letters, in the others)
CODE_PAGES = {"cp1252": "àâãåèêëìîïòõùûÀÂÃÅÈÊËÌÎÏÒÕÙÛ",
              "cp1250": "ąćęłńśźżĄĆĘŁŃŚŹŻťľĺŕřůďňŤĽĹŔŘŮĎŇ",
              "cp1254": "ğışĞİŞ"}


def decode_foreign(path_s: str, data: bytes) -> tuple[str, str | None]:
    """(text, code page or None): UTF-8 where the bytes are UTF-8; otherwise the code page of
    CODE_PAGES whose reading gives most of its own letters and fewest non-letters (cp1252 first
    on a tie); a file that is none of them is refused at its first non-UTF-8 byte."""
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError:
        pass
    best, best_score = None, None
    for enc, own in CODE_PAGES.items():
        try:
            text = data.decode(enc)
        except UnicodeDecodeError:
            continue
        wide = [c for c in text if ord(c) > 127]
        score = sum(c in own for c in wide) - sum(not c.isalpha() for c in wide)
        if best_score is None or score > best_score:
            best, best_score = (text, enc), score
    if best is None or best_score < 0:
        decode_utf8(path_s, data)      # raises, located at the first byte that is not UTF-8
    return best


def _module(suffix: str):
    """The module of this package that reads and writes the format of `suffix` (rule_formats.FORMATS)."""
    return import_module(f"{__name__}.{FORMATS[suffix].module}")


def load_document(path, text: str | None = None) -> Document:
    """The rule-file document of a .fis, .fll or .fcl file (bounded like the YAML loader:
    a regular file under limits.FILE_BYTES; terms and rules counted while reading)."""
    path_s = str(path)
    encoding = None
    if text is None:
        data = read_bytes(path_s, f"a {FOREIGN[Path(path_s).suffix.lower()]} file")
        text, encoding = decode_foreign(path_s, data)
    if "\0" in text:
        at = text.index("\0")
        line = text.count("\n", 0, at) + 1
        raise InputError(Problem(Location(path_s, line, at - (text.rfind("\n", 0, at) + 1) + 1),
                                 "a NUL character; a rule file is text, without NUL characters"))
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if text.startswith("\ufeff"):
        text = text[1:]
    doc = _module(Path(path_s).suffix.lower()).read(path_s, text)
    if encoding:
        at = data.decode("utf-8", "replace").find("\ufffd")
        before = text[:max(at, 0)]
        line, col = before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1
        doc.foreign_warnings.insert(0, Problem(Location(path_s, line, col), f"not UTF-8: read as the Windows code "
                                               f"page {encoding} (its letters fit this file best); save it as UTF-8 "
                                               "to say so", "warning"))
    return doc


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
