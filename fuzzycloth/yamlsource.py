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

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > limits.DEPTH.value:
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
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(Problem(_position(path_s, data[:e.start].decode("utf-8", "replace"), e.start),
                                 f"not UTF-8 text ({e.reason})")) from None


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
    try:
        loader = _Loader(text)
    except yaml.reader.ReaderError as e:
        raise InputError(_reader_problem(path_s, text, e)) from None
    loader.doc_path = path_s
    try:
        node = loader.get_single_node()
        if node is None:
            raise InputError(Problem(Location(path_s, 1, 1), "the file is empty; expected a YAML mapping"))
        doc.data = _convert(node, loader, (), doc, [0], 0)
    except _LimitReached as e:
        raise InputError(e.problem) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = limits.excerpt(e.problem or "invalid YAML", 200)
        if e.context:
            what = f"{e.context}, {what}"
        raise InputError(Problem(Location(path_s, line, col), f"YAML syntax error: {what}")) from None
    except yaml.reader.ReaderError as e:
        raise InputError(_reader_problem(path_s, text, e)) from None
    except yaml.YAMLError as e:
        raise InputError(Problem(Location(path_s, 1, 1), f"YAML error: {limits.excerpt(e, 200)}")) from None
    finally:
        loader.dispose()
    return doc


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
    count[0] += 1
    if count[0] > limits.NODES.value:
        raise _LimitReached(Location(doc.path, *_mark(node)),
                            f"the document, with its aliases expanded, has more nodes than the limit nodes = "
                            f"{limits.NODES.value} (counted up to here); to go past it on purpose set "
                            f"{limits.NODES.env}=N")
    if depth > limits.DEPTH.value:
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
        return [_convert(item, loader, keypath + (i,), doc, count, depth + 1) for i, item in enumerate(node.value)]
    return _scalar(node, loader, doc)


def _scalar(node, loader, doc: Document):
    """One scalar, bounded: its length, the tag it names, and the range of a number."""
    where = Location(doc.path, *_mark(node))
    if len(node.value) > limits.SCALAR_CHARS.value:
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
    problem = number_problem(value)
    if problem:
        raise InputError(Problem(where, problem))
    return value


def number_problem(value) -> str | None:
    """Why a number is out of the range fuzzycloth reads (limits.NUMBER_MAGNITUDE / NUMBER_TINY), or None.
    Non-finite floats are left to `non_finite_problems` (their own message)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return None
    big, tiny = limits.NUMBER_MAGNITUDE.value, limits.NUMBER_TINY.value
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
        doc = load_document("<--set>", text)
    except InputError as e:
        msg = e.problems[0].message
        raise OverrideValueError(msg.replace("the file is empty; expected a YAML mapping", "empty value")) from None
    bad = non_finite_problems(doc)
    if bad:
        raise OverrideValueError(bad[0].message)
    return doc.data


def non_finite_problems(doc: Document) -> list[Problem]:
    """NaN and infinity are never valid in a fuzzycloth file."""
    found: list[Problem] = []

    def walk(value, keypath):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, keypath + (k,))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                walk(v, keypath + (i,))
        elif isinstance(value, float) and not math.isfinite(value):
            found.append(Problem(doc.at(keypath), f"{value} is not allowed here; numbers must be finite"))

    walk(doc.data, ())
    return found
