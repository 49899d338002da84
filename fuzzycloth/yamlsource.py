"""Safe YAML loading that remembers where every node came from.

`load_document(path)` returns a `Document`: plain Python data (dicts, lists, str, int,
float, bool, None) plus the line and column of every key and value, addressed by the
path of keys/indices that leads to it. Only PyYAML's SafeLoader constructors are used,
so no user text is ever executed. Duplicate keys, which PyYAML would silently
overwrite, are reported; so are YAML syntax errors, with their position.
"""
from __future__ import annotations

import functools
import math
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import limits
from .errors import InputError, Location, Problem

KeyPath = tuple  # of str | int


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads 1e-6 style floats (YAML 1.2), not only 1.0e-6, and stops
    composing past limits.DEPTH levels of nesting (PyYAML's composer is recursive)."""

    doc_path = "<text>"
    _depth = 0
    _max_depth = None   # limits.DEPTH, read once per document (a limit read is an environment look-up)

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._max_depth is None:
                self._max_depth = limits.DEPTH.value
            if self._depth > self._max_depth:
                m = self.peek_event().start_mark
                raise _LimitReached(Location(self.doc_path, m.line + 1, m.column + 1),
                                    limits.DEPTH.exceeded("the nesting here", self._depth))
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


@dataclass
class Document:
    path: str
    data: Any
    value_marks: dict = field(default_factory=dict)  # KeyPath -> (line, col)
    key_marks: dict = field(default_factory=dict)  # KeyPath -> (line, col) of the key
    text: str = ""
    origins: dict = field(default_factory=dict)  # KeyPath -> Location of a command-line override

    def at(self, keypath: KeyPath, key: bool = False) -> Location:
        """Location of the value (or, with key=True, of the key) at keypath.

        Falls back to the nearest enclosing node that has a mark. A value set from the
        command line (`--set`) is located at that option."""
        keypath = tuple(keypath)
        for n in range(len(keypath), 0, -1):
            if keypath[:n] in self.origins:
                return self.origins[keypath[:n]]
        marks = self.key_marks if key else self.value_marks
        while True:
            if keypath in marks:
                line, col = marks[keypath]
                return Location(self.path, line, col)
            if key and keypath in self.value_marks:
                line, col = self.value_marks[keypath]
                return Location(self.path, line, col)
            if not keypath:
                return Location(self.path, 1, 1)
            keypath = keypath[:-1]

    @functools.cached_property
    def line_starts(self) -> list[int]:
        """Offset in `text` of the start of every line (computed once: locating is linear)."""
        return [0] + [m.end() for m in re.finditer("\n", self.text)]

    def line(self, number: int) -> str:
        """Line `number` (1-based) of the text, without its line break."""
        starts = self.line_starts
        if not 0 < number <= len(starts):
            return ""
        end = starts[number] - 1 if number < len(starts) else len(self.text)
        return self.text[starts[number - 1]:end]

    def get(self, keypath: KeyPath, default=None):
        node = self.data
        for k in keypath:
            try:
                node = node[k]
            except (KeyError, IndexError, TypeError):
                return default
        return node


def path_problem(path_s: str) -> str | None:
    """Why a path cannot name a file (too long, NUL), or None. The OS would raise deep inside."""
    if len(path_s) > limits.PATH_CHARS.value:
        return limits.PATH_CHARS.exceeded("the file name", len(path_s))
    if any(len(part.encode("utf-8", "surrogatepass")) > 255 for part in Path(path_s).parts):
        return "a part of the file name is longer than 255 bytes, which no file system allows"
    if "\0" in path_s:
        return "the file name contains a NUL character"
    return None


def check_path(path_s: str, where: Location | None = None) -> None:
    """Refuse an over-long path with one message."""
    problem = path_problem(path_s)
    if problem:
        raise InputError(Problem(where or Location(limits.excerpt(path_s, 200), 1, 1), problem))


def read_text(path: str | Path, what: str = "a YAML file") -> str:
    """The text of a regular file, bounded: special files (FIFO, device, folder) are refused
    without being opened, and a file past limits.FILE_BYTES without being read."""
    return decode_utf8(str(path), read_bytes(path, what))


def decode_utf8(path_s: str, data: bytes) -> str:
    """`data` as UTF-8, or a refusal located at the first byte that is not."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(Problem(_position(path_s, data[:e.start].decode("utf-8", "replace"), e.start),
                                 f"not UTF-8 text ({e.reason})")) from None


def read_bytes(path: str | Path, what: str = "a YAML file") -> bytes:
    """The bytes of a regular file, bounded as `read_text` says."""
    path_s = str(path)
    check_path(path_s)
    try:
        st = os.stat(path_s)
    except FileNotFoundError:
        raise InputError(Problem(Location(path_s), "file not found")) from None
    except OSError as e:
        raise InputError(Problem(Location(path_s), f"cannot read file: {e.strerror}")) from None
    loc = Location(path_s, 1, 1)   # a refusal of an existing file as a whole is located at its start
    if stat.S_ISDIR(st.st_mode):
        raise InputError(Problem(loc, f"is a directory, expected {what}"))
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode) or
                stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "a special file")
        raise InputError(Problem(loc, f"is {kind}, not a regular file; fuzzycloth reads only regular files"))
    limit = int(limits.FILE_BYTES.value)
    if st.st_size > limit:
        raise InputError(Problem(loc, limits.FILE_BYTES.exceeded("the file", st.st_size)))
    try:
        with open(path_s, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as e:
        raise InputError(Problem(loc, f"cannot read file: {e.strerror}")) from None
    if len(data) > limit:
        raise InputError(Problem(loc, limits.FILE_BYTES.exceeded("the file", len(data))))
    return data


@dataclass(frozen=True)
class _Bounds:
    nodes: int
    depth: int
    scalar_chars: int
    magnitude: float
    tiny: float


class _LimitReached(Exception):
    def __init__(self, location: Location, message: str):
        self.problem = Problem(location, message)


def load_document(path: str | Path, text: str | None = None) -> Document:
    path_s = str(path)
    if text is None:
        text = read_text(path_s)
    else:
        check_path(path_s)
        if len(text) > limits.FILE_BYTES.value:
            raise InputError(Problem(Location(path_s, 1, 1), limits.FILE_BYTES.exceeded("the text", len(text))))
    doc = Document(path=path_s, data=None, text=text)
    if Path(path_s).suffix.lower() in _FOREIGN_MARKS:
        raise InputError(_foreign_rules(path_s, Path(path_s).suffix.lower(), by_name=True))
    try:
        loader = _Loader(text)
    except yaml.reader.ReaderError as e:
        raise InputError(_reader_problem(path_s, text, e)) from None
    loader.doc_path = path_s
    # the limits a node is checked against, read once per document, not once per node
    loader.bounds = _Bounds(limits.NODES.value, limits.DEPTH.value, limits.SCALAR_CHARS.value,
                            limits.NUMBER_MAGNITUDE.value, limits.NUMBER_TINY.value)
    try:
        node = loader.get_single_node()
        if node is not None:
            doc.data = _convert(node, loader, (), doc, [0], 0)
    except _LimitReached as e:
        raise InputError(e.problem) from None
    except yaml.MarkedYAMLError as e:
        sniffed = foreign_rule_format(text)
        if sniffed is not None:   # another tool's rule file under a YAML name: say so, quote none of it
            raise InputError(_foreign_rules(path_s, sniffed, by_name=False)) from None
        line, col, what = _syntax_message_or_raw(text, e)   # plain words, a direction
        raise InputError(_unquoted(Problem(Location(path_s, line, col), what), text, path_s)) from None
    except InputError as e:   # a duplicate key, a tag, ...: quoted only from a file that says it is fuzzycloth's
        raise InputError([_unquoted(p, text, path_s) for p in e.problems]) from None
    except yaml.reader.ReaderError as e:
        raise InputError(_reader_problem(path_s, text, e)) from None
    except yaml.YAMLError as e:
        raise InputError(Problem(Location(path_s, 1, 1), f"YAML error: {limits.excerpt(e, 200)}")) from None
    finally:
        loader.dispose()
    if node is None:
        raise InputError(Problem(Location(path_s, 1, 1), "the file is empty; expected a YAML mapping"))
    return doc


# the first statement of a rule file in another tool's format (after comments), by extension
_FOREIGN_MARKS = {".fis": re.compile(r"\[system\]", re.I), ".fcl": re.compile(r"function_block\b", re.I),
                  ".fll": re.compile(r"engine\s*:", re.I)}
_COMMENTS = re.compile(r"[ \t]*(?:(?:[#%][^\n]*|//[^\n]*)?\n|/\*.*?\*/)", re.S)


OPTION_PATH = "<--set>"   # the "file" of a --set value: the user's own words, quoted back
_FUZZYCLOTH_FORMAT = re.compile(r"^[ \t]*['\"]?format['\"]?[ \t]*:[ \t]*['\"]?fuzzycloth/", re.M)


def _unquoted(p: Problem, text: str, path: str) -> Problem:
    """`p`, or where no line of `text` says `format: fuzzycloth/...` (some other file, such as
    /etc/profile), the same place in neutral words: nothing of the file is quoted."""
    if path == OPTION_PATH or _FUZZYCLOTH_FORMAT.search(text):
        return p
    return Problem(p.location, "this is not a YAML file fuzzycloth can read (it stops being YAML here, or holds "
                               "what no fuzzycloth file does), and no 'format: fuzzycloth/...' line says it is a "
                               "fuzzycloth file; nothing of it is quoted", p.severity)


def foreign_rule_format(text: str) -> str | None:
    """The extension (.fis, .fll, .fcl) of the rule format `text` is written in, judged by its
    first statement after blank and comment lines (`[System]`, `Engine:`, `FUNCTION_BLOCK`); None
    when it starts otherwise."""
    pos = 0
    for _ in range(10_000):   # bounded: each step consumes a comment or a blank line
        m = _COMMENTS.match(text, pos)
        if not m or m.end() == pos:
            break
        pos = m.end()
    head = text[pos:pos + 100].lstrip()
    return next((ext for ext, mark in _FOREIGN_MARKS.items() if mark.match(head)), None)


def _foreign_rules(path: str, ext: str, by_name: bool) -> Problem:
    from .rule_formats import FOREIGN
    what = f"{'an' if FOREIGN[ext][0] in 'AEIOU' else 'a'} {FOREIGN[ext]} rule file"
    if by_name:
        said = f"this is {what} (by its extension), not a YAML file such as a scene config"
        use = "read it with `fuzzycloth rules show`, `check` or `convert`"
    else:
        said = f"this reads as {what} (by its first statement), not a YAML file such as a scene config"
        use = f"give it the {ext} extension to read it as one (`fuzzycloth rules show NAME{ext}`)"
    return Problem(Location(path, 1, 1), f"{said}; {use}, and a scene names it under stepper.controller.rules")


def _reader_problem(path: str, text: str, e) -> Problem:
    c = e.character
    code = c if isinstance(c, int) else ord(c) if isinstance(c, str) and len(c) == 1 else None
    what = f"U+{code:04X}" if code is not None else repr(c)
    return Problem(_position(path, text, e.position),
                   f"the control character {what} is not allowed in a YAML file; remove it")


def _position(path: str, text: str, offset: int) -> Location:
    before = text[:offset]
    return Location(path, before.count("\n") + 1, offset - (before.rfind("\n") + 1) + 1)


def _mark(node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


_PLAIN_TAGS = {yaml.MappingNode: "tag:yaml.org,2002:map", yaml.SequenceNode: "tag:yaml.org,2002:seq"}


def _convert(node, loader, keypath: KeyPath, doc: Document, count: list, depth: int):
    """Plain data from the node graph, walked as a tree. PyYAML shares aliased nodes, so the
    walk counts every node it visits (count[0]) and stops at limits.NODES: an alias bomb is
    refused after at most that many steps, never expanded. A self-referencing alias is
    stopped by the depth bound."""
    bounds = loader.bounds
    count[0] += 1
    if count[0] > bounds.nodes:
        raise _LimitReached(Location(doc.path, *_mark(node)),
                            f"the document, with its aliases expanded, has more nodes than the limit nodes = "
                            f"{limits.NODES.value} (counted up to here); to go past it on purpose set "
                            f"{limits.NODES.env}=N")
    if depth > bounds.depth:
        raise _LimitReached(Location(doc.path, *_mark(node)),
                            limits.DEPTH.exceeded("the nesting here (with aliases expanded)", depth)
                            + "; an alias may not refer to the node that contains it")
    if keypath not in doc.value_marks:
        doc.value_marks[keypath] = _mark(node)
    plain = _PLAIN_TAGS.get(type(node))
    if plain is not None and node.tag != plain:
        # SafeLoader would build these (or refuse them), but _convert walks collections itself:
        # without this check a tag such as !!python/object/apply:... on a list would be ignored
        raise InputError(Problem(Location(doc.path, *_mark(node)),
                                 f"YAML tag '{limits.excerpt(node.tag)}' is not allowed; fuzzycloth files use "
                                 "plain mappings, lists and scalars"))
    if isinstance(node, yaml.MappingNode):
        out: dict = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise InputError(Problem(Location(doc.path, *_mark(key_node)), "mapping keys must be plain scalars"))
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise InputError(Problem(Location(doc.path, *_mark(key_node)), "YAML merge keys ('<<') are not supported; write the keys out"))
            key = _scalar(key_node, loader, doc)
            if not isinstance(key, str):
                key = str(key) if not isinstance(key, bool) else str(key).lower()
            if key in out:
                first = doc.key_marks[keypath + (key,)]
                raise InputError(Problem(Location(doc.path, *_mark(key_node)),
                                         f"duplicate key '{limits.excerpt(key)}' (first given at line {first[0]}); "
                                         "each key may appear once"))
            if keypath + (key,) not in doc.key_marks:
                doc.key_marks[keypath + (key,)] = _mark(key_node)
            out[key] = _convert(value_node, loader, keypath + (key,), doc, count, depth + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        for item in node.value:   # an over-indented item read as text
            problem = continued_list_item(item, doc)
            if problem is not None:
                raise InputError(problem)
        return [_convert(item, loader, keypath + (i,), doc, count, depth + 1) for i, item in enumerate(node.value)]
    return _scalar(node, loader, doc)


def _scalar(node, loader, doc: Document):
    """One scalar, bounded: its length, the tag it names, and the range of a number."""
    where = Location(doc.path, *_mark(node))
    if len(node.value) > loader.bounds.scalar_chars:
        raise InputError(Problem(where, limits.SCALAR_CHARS.exceeded("this value", len(node.value))))
    try:
        value = loader.construct_object(node, deep=True)
    except yaml.constructor.ConstructorError:
        raise
    except Exception:  # an explicit tag on text it cannot read: !!int abc, !!bool 0.0, !!float x
        tag = node.tag.replace("tag:yaml.org,2002:", "!!")
        raise InputError(Problem(where, f"'{limits.excerpt(node.value)}' cannot be read as {limits.excerpt(tag)}; "
                                        "remove the tag or write a value of that type")) from None
    if not isinstance(value, (str, int, float, bool, type(None))):
        # dates, binary, sets... : keep the source text, the schema will judge it
        return node.value
    problem = number_problem(value, loader.bounds.magnitude, loader.bounds.tiny)
    if problem:
        raise InputError(Problem(where, problem))
    return value


def number_problem(value, big=None, tiny=None) -> str | None:
    """Why a number is out of the range fuzzycloth reads (limits.NUMBER_MAGNITUDE / NUMBER_TINY), or None.
    Non-finite floats are left to `non_finite_problems` (their own message)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return None
    big = limits.NUMBER_MAGNITUDE.value if big is None else big
    tiny = limits.NUMBER_TINY.value if tiny is None else tiny
    if abs(value) > big:
        if isinstance(value, int) and value.bit_length() > 64:
            shown = f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
        else:
            shown = f"{value:.6g}"
        return (f"{shown} is too large; numbers in a fuzzycloth file are at most {big:g} in magnitude "
                f"(limit number_magnitude, {limits.NUMBER_MAGNITUDE.env})")
    if value != 0 and abs(value) < tiny:
        return (f"{value!r} is too small; a non-zero number is at least {tiny:g} in magnitude "
                f"(limit number_tiny, {limits.NUMBER_TINY.env}); write 0 for zero")
    return None


class OverrideValueError(yaml.YAMLError):
    """A `--set` value that cannot be read (its `problem` is the message)."""

    def __init__(self, problem: str):
        super().__init__(problem)
        self.problem = problem


def parse_value(text: str):
    """A YAML value from a command line (`--set k=1e-3`), read exactly as in a file, with the
    same bounds (limits, tags, number range)."""
    try:
        doc = load_document(OPTION_PATH, text)
    except InputError as e:
        msg = e.problems[0].message
        raise OverrideValueError(msg.replace("the file is empty; expected a YAML mapping", "empty value")) from None
    bad = non_finite_problems(doc)
    if bad:
        raise OverrideValueError(bad[0].message)
    return doc.data


def non_finite_problems(doc: Document) -> list[Problem]:
    """NaN and infinity are never valid in a fuzzycloth file."""
    return [Problem(doc.at(keypath), f"{value} is not allowed here; numbers must be finite")
            for keypath, value in non_finite_values(doc.data)]


def non_finite_values(data) -> list[tuple]:
    """(keypath, value) of every NaN or infinity in `data`, in document order."""
    found: list[tuple] = []

    def walk(value, keypath):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, keypath + (k,))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                walk(v, keypath + (i,))
        elif isinstance(value, float) and not math.isfinite(value):
            found.append((keypath, value))

    walk(data, ())
    return found


# --- YAML syntax errors, indentation above all, as one plain message
# with the direction of the fix. PyYAML's own words ("while parsing a block mapping, expected
# <block end>, but found '<block mapping start>'", "mapping values are not allowed here") say
# what the parser met, not what the writer did; the lines around the mark say that.
_BLOCK_SCALAR = re.compile(r"^(?:- +)*(?:[^#\s][^#]*?:\s+|-\s+)?[|>][-+0-9]*\s*(?:#.*)?$")


@dataclass
class _Line:
    number: int          # 1-based
    indent: int          # leading spaces
    text: str            # without indentation and trailing comment/space
    in_text_block: bool  # a line of a `key: >` / `key: |` block's text


def _content_lines(text: str) -> list:
    """Every line with its indentation, and whether it lies inside a block scalar's text."""
    out, block_of = [], None   # block_of: the indentation of the `key: >` line whose text we are in
    for number, raw in enumerate(text.split("\n"), 1):
        stripped = raw.strip()
        indent = len(raw) - len(raw.lstrip(" "))
        if block_of is not None and (not stripped or indent > block_of):
            out.append(_Line(number, indent, stripped, True))
            continue
        block_of = None
        if not stripped or stripped.startswith("#"):
            continue
        body = re.sub(r"\s+#.*$", "", stripped)
        out.append(_Line(number, indent, body, False))
        if _BLOCK_SCALAR.match(body):
            block_of = indent
    return out


def _show(line: "_Line") -> str:
    t = line.text
    shown = t.split(":", 1)[0] + ":" if (":" in t and not t.startswith(("-", "{", "["))) else t
    return "`" + limits.excerpt(shown, 40) + "`"


def _col(indent: int) -> str:
    return f"column {indent + 1}"


def _opens_block(line: "_Line") -> bool:
    return line.text.endswith(":") or bool(_BLOCK_SCALAR.match(line.text))


def _levels(lines, before: int):
    """The lines whose indentation a line after line `before` may line up with: the content
    line just above (outside a text block), then each line above it that is indented less."""
    chain, limit = [], None
    for ln in reversed([x for x in lines if x.number < before and not x.in_text_block]):
        if limit is None or ln.indent < limit:
            chain.append(ln)
            limit = ln.indent
            if limit == 0:
                break
    return chain


def _options(chain, n: int, more_than: int | None = None) -> str:
    opts = [ln for ln in chain if (more_than is None or ln.indent < more_than) and ln.indent != n][:3]
    return " or ".join(f"{_col(ln.indent)}, as {_show(ln)} on line {ln.number}" for ln in opts)


def _spaces(k: int) -> str:
    return f"{k} space{'s' if k != 1 else ''}"


def _syntax_message_or_raw(text: str, error) -> tuple[int, int, str]:
    """`syntax_message`, or the parser's own words if working out plain ones fails (a message is
    never lost to a bug in the translation)."""
    try:
        return syntax_message(text, error)
    except Exception:  # noqa: BLE001
        mark = error.problem_mark or error.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = limits.excerpt(error.problem or "invalid YAML", 200)
        if error.context:
            what = f"{error.context}, {what}"
        return line, col, f"YAML syntax error: {what}"


def syntax_message(text: str, error) -> tuple[int, int, str]:
    """(line, column, message) for a PyYAML MarkedYAMLError on `text`."""
    mark = error.problem_mark or error.context_mark
    line_no, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
    problem, context = (error.problem or ""), (error.context or "")
    raw = (problem if not context else f"{context}, {problem}")
    lines = _content_lines(text)
    here = next((ln for ln in lines if ln.number == line_no), None)
    if "\t" in problem or "'\\t'" in problem or ("tab" in problem.lower()):
        return line_no, col, ("a tab character here: YAML indents with spaces only; replace the tab with spaces, "
                              "lining the line up with its siblings")
    quote = next((ln for ln in reversed(lines) if ln.number < line_no and not ln.in_text_block
                  and _unclosed_quote(ln.text)), None)
    if quote is not None and "expected <block end>" in problem:
        q = _unclosed_quote(quote.text)
        return line_no, col, (f"the {q} on line {quote.number} opens a quoted text that is never closed on its line, "
                              f"so YAML reads on into the lines after it: close the quote on line {quote.number}, "
                              "or remove it")
    if here is None:
        return line_no, col, _plain_fallback(problem, context, raw, error.context_mark)
    n = here.indent
    above = [ln for ln in lines if ln.number < line_no and not ln.in_text_block]
    prev = above[-1] if above else None
    chain = _levels(lines, line_no)
    found = problem.split("but found", 1)[-1].strip() if "but found" in problem else ""
    # 1. the text of a `key: >` block, one of whose lines is indented less than its first line
    block = [ln for ln in lines if ln.number < line_no and ln.in_text_block]
    if block and prev is not None and block[-1].number > prev.number and n > prev.indent \
            and n < block[0 if block[0].number > prev.number else -1].indent:
        first = next(ln for ln in block if ln.number > prev.number and ln.text)
        return line_no, col, (f"this line of the text under {_show(prev)} (line {prev.number}) is indented "
                              f"{_spaces(n)}, less than the text's first line (line {first.number}, "
                              f"{_col(first.indent)}); indent the text's lines alike: this one "
                              f"{_spaces(first.indent - n)} more, or line {first.number} less")
    # 2. the document's first entry indented more than the top-level entries after it
    first = lines[0] if lines else None
    if "document start" in problem and first is not None and first.indent > n:
        return line_no, col, (f"this top-level entry is at {_col(n)}, but the file's first entry, {_show(first)} "
                              f"on line {first.number}, is at {_col(first.indent)}: the top-level entries must "
                              f"start in the same column; indent line {first.number} less, to {_col(n)}")
    # 3a. the line above indented less than the entries on either side of it: it is the odd one
    if (len(above) >= 2 and prev.indent < n == above[-2].indent and not _opens_block(above[-2])
            and not prev.in_text_block and ("<block" in found or "mapping values" in problem or found)):
        return prev.number, prev.indent + 1, (
            f"this line is indented {_spaces(n - prev.indent)} less than the entries on either side of it "
            f"(line {above[-2].number} and line {line_no}, {_col(n)}): indent it {_spaces(n - prev.indent)} more, "
            f"to {_col(n)}")
    # 3. a line indented more than the line above, which already has its value
    if prev is not None and n > prev.indent and not _opens_block(prev) and (
            "mapping values are not allowed" in problem or "<block mapping start>" in found
            or "<block sequence start>" in found or found in ("'?'", "'-'", "'<scalar>'")):
        extra = (" YAML reads it as the rest of that value, where a 'key:' cannot stand;" if "mapping values" in problem
                 else "")
        after = next((ln for ln in lines if ln.number > line_no and not ln.in_text_block), None)
        first_in_block = len(above) >= 2 and _opens_block(above[-2]) and above[-2].indent < prev.indent
        odd = (f" (or, as line {after.number} is at {_col(n)} too, indent line {prev.number} more, to {_col(n)})"
               if first_in_block and after is not None and after.indent == n else "")
        item = here.text.startswith("-")
        target = next((ln for ln in chain if ln.indent < n and ln.text.startswith("-") == item), chain[0])
        return line_no, col, (f"this line is indented {_spaces(n - prev.indent)} more than {_show(prev)} on the "
                              f"line above (line {prev.number}), which already has its value;{extra} indent it "
                              f"less, to {_col(target.indent)}, in line with {_show(target)}"
                              + (f" on line {target.number}" if target is not prev else "") + odd)
    # 4. a second ': ' on one line
    if "mapping values are not allowed" in problem:
        return line_no, col, ("a second ': ' on this line: a value cannot hold 'key: value' on the same line; "
                              "put the value in quotes if the colon belongs to it, or move the inner key to its own "
                              "line, indented under its parent")
    # 5. a list item where the mapping above goes on (a `key:` above it opens a block it is not in)
    if found == "'-'" or ("block collection" in context and found):
        opener = next((ln for ln in reversed(above) if _opens_block(ln) and ln.indent >= n), None)
        item_above = next((ln for ln in reversed(above) if ln.text.startswith("-") and ln.indent > n), None)
        if found == "'-'" and item_above is not None and (opener is None or item_above.number > opener.number):
            return line_no, col, (f"this list item is indented {_spaces(item_above.indent - n)} less than the item "
                                  f"above (line {item_above.number}, {_col(item_above.indent)}): the items of one "
                                  f"list start in the same column; indent it {_spaces(item_above.indent - n)} more, "
                                  f"to {_col(item_above.indent)}")
        if opener is not None and found == "'-'":
            return line_no, col, (f"this list item, at {_col(n)}, is not inside {_show(opener)} (line "
                                  f"{opener.number}, {_col(opener.indent)}), and a list cannot start among the "
                                  f"keys of a mapping: indent the list's items more than {_show(opener)} "
                                  f"(to {_col(opener.indent + 2)}), or that key less")
    # 6. a line between two levels of the lines above
    if chain and n not in {ln.indent for ln in chain}:
        deeper = [ln for ln in chain if ln.indent > n]
        shallower = [ln for ln in chain if ln.indent < n]
        parts = []
        if deeper:
            d = deeper[-1]
            parts.append(f"{_spaces(d.indent - n)} more, to {_col(d.indent)} as {_show(d)} on line {d.number}")
        if shallower:
            s = shallower[0]
            parts.append(f"{_spaces(n - s.indent)} less, to {_col(s.indent)} as {_show(s)} on line {s.number}")
        return line_no, col, (f"this line is indented {_spaces(n)}, which lines it up with no entry above; "
                              f"entries of one mapping or list start in the same column: indent it "
                              + ", or ".join(parts))
    # 7. a line with no 'key:' that is not inside a value
    if "could not find expected ':'" in problem:
        deeper = prev is not None and prev.indent > n
        hint = (f"if it continues the text on line {prev.number}, indent it like that line ({_col(prev.indent)}); "
                if deeper else "")
        return line_no, col, (f"this line is neither 'key: value' nor a list item '- ...': {hint}otherwise "
                              "write it as 'key: value' (or put quotes around a text that has a ':' in it)")
    if found and chain:
        return line_no, col, (f"this line, at {_col(n)}, does not fit the structure above: line it up with "
                              f"{_options(chain, -1)}")
    return line_no, col, _plain_fallback(problem, context, raw, error.context_mark)


_PLAIN = (
    ("found unexpected end of stream", "the file ends inside a quoted text: close the quote"),
    ("found unknown escape character", "an unknown escape (\\x) in a double-quoted text: write \\\\ for a "
                                       "backslash, or use single quotes"),
    ("expected ',' or ']'", "a list in brackets [...] is not closed, or lacks a ',' between items: add the ']' "
                            "or the ','"),
    ("expected ',' or '}'", "a mapping in braces {...} is not closed, or lacks a ',' between entries: add the "
                            "'}' or the ','"),
    ("found undefined alias", "an alias (*name) that no anchor (&name) defines above it: define the anchor or "
                              "write the value out"),
    ("found character '@' that cannot start any token", "a value cannot start with '@' or '`': put it in quotes"),
    ("found character '`' that cannot start any token", "a value cannot start with '@' or '`': put it in quotes"),
    ("found character '%' that cannot start any token", "a value cannot start with '%': put it in quotes"),
    ("could not find expected ':'", "expected 'key: value' here: add the ':' (and a space after it)"),
    ("expected '<document start>'", "this text goes on after the file's top-level entries ended (a value that "
                                    "runs on after a closing quote or bracket, or a line outside any entry): end the "
                                    "value there, or put all of it in quotes"),
    ("while scanning a block scalar", "after '|' or '>' only '+', '-' or an indentation digit may follow on the line: "
                                      "start the text on the next line, or put the value in quotes"),
    ("expected <block end>", "this line does not fit the structure of the lines above it: check their "
                             "indentation, and that every quote or bracket opened above is closed"),
    ("while scanning an alias", "a value starting with '*' is read as an alias (*name): put the value in quotes"),
    ("while scanning an anchor", "a value starting with '&' is read as an anchor (&name): put the value in quotes"),
    ("that cannot start any token", "a value cannot start with this character here: put the value in quotes"),
)


def _unclosed_quote(text: str) -> str | None:
    """The quote character that starts a quoted value on this line and is not closed on it, or None
    (an apostrophe inside plain text is not a quote)."""
    m = re.search(r"""(?:^|:\s|-\s|[\[{,]\s*)(['"])""", text)
    if not m:
        return None
    q, rest = m.group(1), text[m.end():]
    rest = rest.replace("''", "") if q == "'" else re.sub(r'\\.', "", rest)
    return None if q in rest else q


def _plain_fallback(problem: str, context: str, raw: str, opened=None) -> str:
    for needle, message in _PLAIN:
        if needle in raw:
            if opened is not None and ("flow" in context or "quoted" in context):
                message += f" (it opens on line {opened.line + 1}, column {opened.column + 1})"
            return message
    return f"YAML syntax error: {limits.excerpt(raw, 200)}"


def continued_list_item(node, doc: "Document"):
    """A list item written as plain text that goes on over lines, one of which starts with '- ':
    an item indented more than the one above, which YAML reads as the rest of that item's text.
    Returns the Problem, or None."""
    if not isinstance(node, yaml.ScalarNode) or node.style is not None:
        return None
    first, last = node.start_mark.line, node.end_mark.line
    if first == last:
        return None
    lines = doc.text.split("\n")
    dash_col = node.start_mark.column - 2   # where the item's '- ' is (the text starts after it)
    for i in range(first + 1, min(last, len(lines) - 1) + 1):
        stripped = lines[i].lstrip(" ")
        if stripped.startswith("- ") or stripped == "-":
            n = len(lines[i]) - len(stripped)
            return Problem(Location(doc.path, i + 1, n + 1),
                           f"this list item is indented {_spaces(n - max(dash_col, 0))} more than the item above "
                           f"(line {first + 1}), so YAML reads it as the rest of that item's text; indent it less, "
                           f"to {_col(max(dash_col, 0))}, as the '-' on line {first + 1}")
    return None
