"""Stage one of validation: the *form* of a YAML document, checked against a JSON Schema.

Schemas live in ``fuzzycloth/schemas/*.yaml`` (shipped with the package). jsonschema
does the checking; this module turns its errors into located, readable messages that say
what is allowed (and suggest the nearest valid key for a typo). Stage two, the
*meaning* (names that must exist, ordering of parameters, coverage...), belongs to the
module that owns the document type.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources

import jsonschema
import yaml

from .errors import InputError, Problem, one_of, suggest
from .limits import excerpt
from .yamlsource import Document, non_finite_problems

_TYPE_NAMES = {
    "object": "a mapping", "array": "a list", "string": "a string", "number": "a number",
    "integer": "a whole number", "boolean": "true or false", "null": "null",
}


@functools.lru_cache(maxsize=None)
def load_schema(name: str) -> dict:
    """A shipped schema, its registries filled. It is read with libyaml's parser where PyYAML has
    it (the same safe constructors, a third of the time); that it is a valid draft 2020-12 schema
    is a test (tests/study/test_registries.py), not work done at every start."""
    text = resources.files("fuzzycloth").joinpath("schemas", f"{name}.yaml").read_text(encoding="utf-8")
    schema = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    _fill_registries(schema)
    return schema


def registry_names(source: str) -> tuple:
    """The names of the registry `source` ('MODULE:NAME', e.g. 'fuzzycloth.methods:NAMES': a
    tuple of names or a dict keyed by them). A schema names its registries itself, so each
    registry lives with what it describes and this module imports none of them."""
    from importlib import import_module
    module, _, name = source.partition(":")
    return tuple(getattr(import_module(module), name))


def _fill_registries(node) -> None:
    """`{x-enum-from: MODULE:NAME}` in a schema: the enum is that registry's names (`registry_names`)."""
    if isinstance(node, dict):
        if "x-enum-from" in node:
            node["enum"] = list(registry_names(node["x-enum-from"]))
        for v in node.values():
            _fill_registries(v)
    elif isinstance(node, list):
        for v in node:
            _fill_registries(v)


def _describe(value) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if value is None:
        return "null"
    if isinstance(value, (int, float)):
        return f"number {value!r}"
    if isinstance(value, str):
        return f"string '{excerpt(value)}'"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping"
    return excerpt(repr(value))


def _type_phrase(t) -> str:
    if isinstance(t, list):
        return " or ".join(_TYPE_NAMES.get(x, x) for x in t)
    return _TYPE_NAMES.get(t, t)


@dataclass(frozen=True)
class DocumentKind:
    """A kind of fuzzycloth file: its `format:` value, its schema, what it is called in messages,
    and what it is when one is given where another belongs. `fuzzycloth check` has a checker for
    each (fuzzycloth.commands.check.CHECKERS)."""
    format: str
    schema: str
    name: str                  # "a {name} starts with 'format: ...'"
    is_text: str               # "this is {is_text}"


#: the one registry of document kinds
DOCUMENT_KINDS: dict = {k.format: k for k in (
    DocumentKind("fuzzycloth/rules", "rules-1", "rule file",
                 "a rule file, not a scene config; a scene names it under stepper.controller.rules; "
                 "inspect it with 'fuzzycloth rules show'"),
    DocumentKind("fuzzycloth/scene", "scene-1", "scene config",
                 "a scene config, not a rule file; run it with 'fuzzycloth run', or check it with 'fuzzycloth check'"),
    DocumentKind("fuzzycloth/study", "study-1", "study file",
                 "a study file; run it with 'fuzzycloth study', or check it with 'fuzzycloth check'"),
    DocumentKind("fuzzycloth/tune", "tune-1", "tuning file",
                 "a tuning file; run it with 'fuzzycloth tune', or check it with 'fuzzycloth check'"),
)}
# What each kind of file is, for the message when one is given where the other belongs.
KINDS = {f: k.is_text for f, k in DOCUMENT_KINDS.items()}


FORMAT_PREFIX = "fuzzycloth/"
KNOWN_FORMATS = tuple(DOCUMENT_KINDS)


def foreign_format(doc: Document) -> Problem | None:
    """The one message for a YAML file whose `format:` names no fuzzycloth format and is not a
    near miss of one (a typo gets the usual message with a suggestion): it is some other
    program's file, so nothing of it is quoted back (its format value may be anything, a token
    included), and none of its keys are listed as unknown."""
    fmt = doc.data.get("format") if isinstance(doc.data, dict) else None
    if not isinstance(fmt, str) or fmt.startswith(FORMAT_PREFIX) or suggest(fmt[:200], KNOWN_FORMATS):
        return None
    return Problem(doc.at(("format",)), "this is not a fuzzycloth file: its 'format' names no fuzzycloth format "
                                        f"(not quoted here); a fuzzycloth file starts with 'format:' one of "
                                        f"{', '.join(repr(k) for k in KNOWN_FORMATS)}")


def document_format(doc: Document):
    """The document's `format:` string, or None when it has none; a list, mapping or number
    there is refused with one message (it cannot name a format), and so is another program's
    format (`foreign_format`)."""
    fmt = doc.data.get("format") if isinstance(doc.data, dict) else None
    if fmt is not None and not isinstance(fmt, str):
        raise InputError(Problem(doc.at(("format",)), f"format must be a string such as '{FORMATS[0]}' or "
                                                      f"'{FORMATS[1]}', got {_describe(fmt)}"))
    foreign = foreign_format(doc)
    if foreign is not None:
        raise InputError(foreign)
    return fmt


def require_kind(doc: Document, expected: str) -> None:
    """One clear message when a fuzzycloth file of the other kind is given, instead of a list
    of schema errors about every key that does not belong."""
    if not isinstance(doc.data, dict) or "format" not in doc.data:
        # not a fuzzycloth file at all: one message, quoting none of its contents
        got = "a YAML mapping without a 'format' key" if isinstance(doc.data, dict) else \
            f"{_TYPE_NAMES.get(_json_type(doc.data), 'a value')}, not a mapping"
        raise InputError(Problem(doc.at(()), f"no 'format' key: this is not a fuzzycloth file ({got}); "
                                             f"a {KIND_NAMES[expected]} starts with 'format: {expected}'"))
    fmt = document_format(doc)
    if fmt in KINDS and fmt != expected:
        raise InputError(Problem(doc.at(("format",)), f"this is {KINDS[fmt]}"))


FORMATS = tuple(DOCUMENT_KINDS)
KIND_NAMES = {f: k.name for f, k in DOCUMENT_KINDS.items()}


def _json_type(value) -> str:
    if isinstance(value, bool):
        return "boolean"
    if value is None:
        return "null"
    return {str: "string", int: "integer", float: "number", list: "array", dict: "object"}.get(type(value), "")


def check_form(doc: Document, schema_name: str) -> list[Problem]:
    """All form problems of `doc` (empty list when the form is right), one per mistake, in
    line order: a misspelt key is one message (not also 'missing required key'), several
    unknown keys in one mapping are one message, and an entry that looks mis-indented (a
    known key where a free name is expected, with errors in all it holds) is one message."""
    foreign = foreign_format(doc)
    if foreign is not None:
        return [foreign]
    problems = non_finite_problems(doc)
    schema = load_schema(schema_name)
    validator = jsonschema.Draft202012Validator(schema)
    errors = list(validator.iter_errors(doc.data))
    known = property_names(schema)
    moved: set = set()   # (mapping path, key) of a key found mis-indented elsewhere: not also 'missing'
    collapsed = _misindented(doc, errors, known, schema, moved)
    typos: dict = {}
    for err in errors:
        if err.validator == "additionalProperties" and isinstance(err.instance, dict):
            allowed = list(err.schema.get("properties", {}))
            for k in err.instance:
                if k not in allowed:
                    close = suggest(k, allowed)
                    if close:
                        typos.setdefault(tuple(err.absolute_path), set()).add(close.split("'")[1])
    seen = set()
    for path, problem in collapsed:
        problems.append(problem)
    for err in errors:
        path = tuple(err.absolute_path)
        if any(path[:len(c)] == c for c, _ in collapsed):
            continue
        if err.validator == "required" and "'" in err.message and err.message.split("'")[1] in typos.get(path, ()):
            continue  # the misspelt key's message says it
        if err.validator == "required" and "'" in err.message and (path, err.message.split("'")[1]) in moved:
            continue  # the mis-indented key's message says it
        for problem in _translate(doc, err):
            key = (problem.location, problem.message)
            if key not in seen:
                seen.add(key)
                problems.append(problem)
    return sorted(problems, key=lambda p: (p.location.line, p.location.col, p.message))


def property_names(schema) -> set:
    out = set()
    stack = [schema]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            props = node.get("properties")
            if isinstance(props, dict):
                out.update(props)
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    return out


def _subschema(schema: dict, path) -> dict | None:
    """The schema that applies at `path` (following properties, additionalProperties, items and
    local $refs; None where the path leaves the schema or meets a combinator)."""
    node = schema
    for k in list(path) + [None]:
        for _ in range(20):
            if isinstance(node, dict) and "$ref" in node and node["$ref"].startswith("#/"):
                target = schema
                for part in node["$ref"][2:].split("/"):
                    target = target.get(part, {}) if isinstance(target, dict) else {}
                node = target
            else:
                break
        if k is None:
            return node if isinstance(node, dict) else None
        if not isinstance(node, dict):
            return None
        if isinstance(k, int):
            node = node.get("items")
        elif k in node.get("properties", {}):
            node = node["properties"][k]
        else:
            node = node.get("additionalProperties")
    return None


def _free_names(schema: dict, path) -> bool:
    sub = _subschema(schema, path)
    return isinstance(sub, dict) and isinstance(sub.get("additionalProperties"), dict)


def _misindented(doc: Document, errors, known: set, schema: dict, moved: set | None = None) -> list:
    """[(path, Problem)] for entries that look mis-indented: a mapping entry named like a
    known key (e.g. 'terms') sitting where free names go (e.g. among the inputs), right after a
    sibling mapping that lacks that key, with form errors inside it. All its errors become one."""
    out = []
    paths = {tuple(e.absolute_path) for e in errors}
    candidates = set()
    for p in paths:
        for n in range(1, len(p) + 1):
            candidates.add(p[:n])
    for path in sorted(candidates, key=len):
        if not path or not isinstance(path[-1], str) or path[-1] not in known:
            continue
        if any(path[:len(c)] == c for c, _ in out):
            continue
        parent = doc.get(path[:-1])
        if not isinstance(parent, dict):
            continue
        keys = list(parent)
        idx = keys.index(path[-1]) if path[-1] in keys else -1
        if idx <= 0:
            continue
        prev = keys[idx - 1]
        if not isinstance(parent[prev], dict) or path[-1] in parent[prev]:
            continue
        # the parent must take free names (a schema of additionalProperties, not fixed properties)
        if not _free_names(schema, path[:-1]):
            continue
        where = "/".join(map(str, path[:-1])) or "the document"
        here = doc.at(path, key=True)
        # The direction of the fix. A key that an enclosing mapping
        # takes (e.g. 'outputs' under 'inputs') is indented too far: less, to line up with the
        # entry of that mapping it sits under; a key the entry above takes, one level more.
        home = next((path[:n] for n in range(len(path) - 2, -1, -1)
                     if path[-1] in ((_subschema(schema, path[:n]) or {}).get("properties") or {})), None)
        below = (_subschema(schema, path[:-1] + (prev,)) or {}).get("properties") or {}
        if home is not None and path[-1] not in below:
            sibling = doc.at(path[:len(home) + 1], key=True)
            inside = "/".join(map(str, home)) or "the top level"
            text = (f"'{path[-1]}' is indented under '{excerpt(path[len(home)])}' (line {sibling.line}), where it "
                    f"is read as the name of an entry of {excerpt(where, 80)}; '{path[-1]}' belongs to "
                    f"{excerpt(inside, 80)}: indent it (and the lines under it) less, to column {sibling.col}, "
                    f"in line with '{excerpt(path[len(home)])}:'")
            if moved is not None:
                moved.add((home, path[-1]))
        else:
            text = (f"'{path[-1]}' is indented as an entry of {excerpt(where, 80)}, where it is read as a "
                    f"name; if it belongs to '{excerpt(prev)}' above (line {doc.at(path[:-1] + (prev,), key=True).line}), "
                    f"indent it (and the lines under it) one level more, to column {_child_column(doc, path[:-1] + (prev,))}")
        out.append((path, Problem(here, text)))
    return out


def _child_column(doc: Document, path) -> int:
    """The column of the first key inside the mapping at `path` (its key's column + 2 if empty)."""
    value = doc.get(path)
    if isinstance(value, dict) and value:
        return doc.at(tuple(path) + (next(iter(value)),), key=True).col
    return doc.at(path, key=True).col + 2


def _translate(doc: Document, err: jsonschema.ValidationError) -> list[Problem]:
    path = tuple(err.absolute_path)
    where = doc.at(path)
    if "propertyNames" in err.relative_schema_path and isinstance(err.instance, str):
        where = doc.at(path + (err.instance,), key=True)  # the offending key, not its mapping
    schema = err.schema
    v = err.validator
    name = excerpt("/".join(str(p) for p in path) or "the document", 120)
    if v == "additionalProperties":
        allowed = list(schema.get("properties", {}))
        extra = [k for k in err.instance if k not in allowed]
        out = []
        plain = []
        refused = schema.get("x-command-line-only", {})   # a key a file may not hold: why, and what instead
        for k in extra:
            if k in refused:
                out.append(Problem(doc.at(path + (k,), key=True), refused[k]))
            elif suggest(k, allowed):
                out.append(Problem(doc.at(path + (k,), key=True),
                                   f"unknown key '{excerpt(k)}'{suggest(k, allowed)}; allowed here: {one_of(allowed)}"))
            else:
                plain.append(k)
        if len(plain) == 1:
            k = plain[0]
            out.append(Problem(doc.at(path + (k,), key=True),
                               f"unknown key '{excerpt(k)}'; allowed here: {one_of(allowed)}"))
        elif plain:  # several unknown keys in one mapping: one message
            shown = ", ".join(f"'{excerpt(k, 30)}'" for k in plain[:8]) + (" ..." if len(plain) > 8 else "")
            out.append(Problem(doc.at(path + (plain[0],), key=True),
                               f"unknown keys {shown} ({len(plain)} in {name}); allowed here: {one_of(allowed)}"))
        return out
    if v == "required":
        missing = err.message.split("'")[1] if "'" in err.message else err.message
        what = schema.get("properties", {}).get(missing, {}).get("description", "")
        hint = f" ({what})" if what else ""
        return [Problem(where, f"missing required key '{missing}' in {name}{hint}")]
    if v == "type":
        return [Problem(where, f"{name} must be {_type_phrase(err.validator_value)}, got {_describe(err.instance)}")]
    if v in ("enum", "const"):
        allowed = err.validator_value if v == "enum" else [err.validator_value]
        return [Problem(where, f"{name}: {_describe(err.instance)} is not allowed{suggest(err.instance, allowed)}; "
                               f"allowed: {one_of(map(str, allowed))}")]
    if v in ("minItems", "maxItems"):
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        n = len(err.instance)
        if lo is not None and lo == hi:
            want = f"exactly {lo}"
        elif hi is None:
            want = f"at least {lo}"
        elif lo is None:
            want = f"at most {hi}"
        else:
            want = f"{lo} to {hi}"
        desc = schema.get("description")
        return [Problem(where, f"{name} must have {want} items{f' ({desc})' if desc else ''}, got {n}")]
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        rel = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<"}[v]
        return [Problem(where, f"{name} must be {rel} {err.validator_value}, got {excerpt(repr(err.instance))}")]
    if v == "minProperties":
        return [Problem(where, f"{name} must not be empty")]
    if v == "pattern":
        desc = schema.get("description", f"matching {err.validator_value}")
        return [Problem(where, f"{name}: {_describe(err.instance)} is not allowed; expected {desc}")]
    if v == "propertyNames":
        return [Problem(where, f"{name}: {excerpt(err.message, 200)}")]
    return [Problem(where, f"{name}: {excerpt(err.message, 200)}")]
