"""Safe YAML loading that remembers where every node came from.

`load_document(path)` returns a `Document`: plain Python data (dicts, lists, str, int,
float, bool, None) plus the line and column of every key and value, addressed by the
path of keys/indices that leads to it. Only PyYAML's SafeLoader constructors are used,
so no user text is ever executed. Duplicate keys, which PyYAML would silently
overwrite, are reported; so are YAML syntax errors, with their position.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError, Location, Problem

KeyPath = tuple  # of str | int


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads 1e-6 style floats (YAML 1.2), not only 1.0e-6."""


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

    def get(self, keypath: KeyPath, default=None):
        node = self.data
        for k in keypath:
            try:
                node = node[k]
            except (KeyError, IndexError, TypeError):
                return default
        return node


def load_document(path: str | Path, text: str | None = None) -> Document:
    path_s = str(path)
    if text is None:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError(Problem(Location(path_s), "file not found")) from None
        except IsADirectoryError:
            raise InputError(Problem(Location(path_s), "is a directory, expected a YAML file")) from None
        except UnicodeDecodeError as e:
            raise InputError(Problem(Location(path_s), f"not UTF-8 text ({e.reason})")) from None
        except OSError as e:
            raise InputError(Problem(Location(path_s), f"cannot read file: {e.strerror}")) from None
    doc = Document(path=path_s, data=None, text=text)
    try:
        loader = _Loader(text)
    except yaml.reader.ReaderError as e:
        raise InputError(_reader_problem(path_s, text, e)) from None
    try:
        node = loader.get_single_node()
        if node is None:
            raise InputError(Problem(Location(path_s, 1, 1), "the file is empty; expected a YAML mapping"))
        doc.data = _convert(node, loader, (), doc)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = e.problem or "invalid YAML"
        if e.context:
            what = f"{e.context}, {what}"
        raise InputError(Problem(Location(path_s, line, col), f"YAML syntax error: {what}")) from None
    except yaml.reader.ReaderError as e:
        raise InputError(_reader_problem(path_s, text, e)) from None
    except yaml.YAMLError as e:
        raise InputError(Problem(Location(path_s, 1, 1), f"YAML error: {e}")) from None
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


def _convert(node, loader, keypath: KeyPath, doc: Document):
    doc.value_marks[keypath] = _mark(node)
    plain = _PLAIN_TAGS.get(type(node))
    if plain is not None and node.tag != plain:
        # SafeLoader would build these (or refuse them), but _convert walks collections itself:
        # without this check a tag such as !!python/object/apply:... on a list would be ignored
        raise InputError(Problem(Location(doc.path, *_mark(node)),
                                 f"YAML tag '{node.tag}' is not allowed; fuzzycloth files use plain "
                                 "mappings, lists and scalars"))
    if isinstance(node, yaml.MappingNode):
        out: dict = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise InputError(Problem(Location(doc.path, *_mark(key_node)), "mapping keys must be plain scalars"))
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise InputError(Problem(Location(doc.path, *_mark(key_node)), "YAML merge keys ('<<') are not supported; write the keys out"))
            key = loader.construct_object(key_node)
            if not isinstance(key, str):
                key = str(key) if not isinstance(key, bool) else str(key).lower()
            if key in out:
                first = doc.key_marks[keypath + (key,)]
                raise InputError(Problem(Location(doc.path, *_mark(key_node)),
                                         f"duplicate key '{key}' (first given at line {first[0]}); each key may appear once"))
            doc.key_marks[keypath + (key,)] = _mark(key_node)
            out[key] = _convert(value_node, loader, keypath + (key,), doc)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_convert(item, loader, keypath + (i,), doc) for i, item in enumerate(node.value)]
    value = loader.construct_object(node, deep=True)
    if not isinstance(value, (str, int, float, bool, type(None))):
        # dates, binary, sets... : keep the source text, the schema will judge it
        value = node.value
    return value


def parse_value(text: str):
    """A YAML value from a command line (`--set k=1e-3`), read exactly as in a file."""
    return yaml.load(text, Loader=_Loader)  # _Loader is a SafeLoader: no tags that construct objects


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
