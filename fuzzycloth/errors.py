"""Located problems in user input, and the exception that carries them.

Every message a user sees about a bad file has the form
``path:line:col: what is wrong, and what is allowed`` (lines and columns 1-based).
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from typing import Iterable, Sequence


@dataclass(frozen=True)
class Location:
    path: str
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        path = escape(self.path)
        if self.line <= 0:
            return path
        return f"{path}:{self.line}:{self.col}"


_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def escape(text: str) -> str:
    """One line of printable text: line breaks, tabs and other control characters of a user's
    file name (or value) written as escapes, so one message stays one line."""
    if text.isprintable():
        return text
    return "".join(_ESCAPES.get(c, c if c.isprintable() or c == " " else f"\\x{ord(c):02x}"
                                if ord(c) < 256 else f"\\u{ord(c):04x}") for c in text)


@dataclass(frozen=True)
class Problem:
    location: Location
    message: str
    severity: str = "error"  # "error" or "warning"

    def __str__(self) -> str:
        tag = "" if self.severity == "error" else "warning: "
        return f"{self.location}: {tag}{self.message}"


class InputError(Exception):
    """Bad user input: one or more located problems. The CLI prints them and exits 2."""

    def __init__(self, problems: Problem | Sequence[Problem]):
        if isinstance(problems, Problem):
            problems = [problems]
        # the same problem found twice (by two checks of one value) is said once, in order
        self.problems = list(dict.fromkeys(problems))
        super().__init__("\n".join(str(p) for p in self.problems))


class BadSetting(InputError, ValueError):
    """A bad value in an environment variable the package reads (FUZZYCLOTH_THREADS,
    FUZZYCLOTH_CURVE_LOOKUP): user input like a file's, so it is located at the variable and the
    CLI prints it and exits 2; still a ValueError for code that calls the API."""

    def __init__(self, variable: str, message: str):
        super().__init__(Problem(Location(variable), message))


class RefusedInput(ValueError):
    """A component deliberately refused a value outside what it accepts (for example an
    evaluator input outside its universe with `out_of_range: error`). Distinct from the
    ValueError of a bug: the controlled stepper reports only this one as a controller
    "refusing the observation"; anything else a controller raises propagates as what it is."""


@dataclass
class ProblemList:
    """Collects problems during validation; `raise_if_errors` ends a stage."""

    problems: list[Problem] = field(default_factory=list)

    def error(self, location: Location, message: str) -> None:
        self.problems.append(Problem(location, message, "error"))

    def warning(self, location: Location, message: str) -> None:
        self.problems.append(Problem(location, message, "warning"))

    @property
    def errors(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "warning"]

    def raise_if_errors(self) -> None:
        if self.errors:
            raise InputError(sorted(self.errors, key=_order))


def _order(p: Problem):
    return (p.location.path, p.location.line, p.location.col)


def suggest(word: str, allowed: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the nearest allowed word, or ''."""
    allowed = [a for a in allowed if isinstance(a, str)]
    if len(str(word)) > 100:  # difflib is quadratic: a long word is no typo of a short name
        return ""
    close = difflib.get_close_matches(str(word), allowed, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def one_of(allowed: Iterable[str]) -> str:
    return ", ".join(f"'{a}'" for a in sorted(allowed))


def counted(n: int, word: str, plural: str | None = None) -> str:
    """'1 case', '3 cases' ('1 study', '2 studies' with `plural` given)."""
    return f"{n} {word if n == 1 else plural or word + 's'}"
