"""The one registry of rule-file formats: the file name's ending, the format's name in messages,
and the module of fuzzycloth.fuzzy.formats that reads (`read(path, text) -> Document`) and
writes (`write(spec) -> str`) it. It imports nothing, so the YAML loader, the CLI's parser and
the readers all take the list from here. A new format is its module and one row below.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class RuleFormat:
    suffix: str                # how the file's name ends (compared in lower case)
    name: str                  # in messages: "a MATLAB FIS rule file"
    short: str                 # in help texts: ".fis (MATLAB)"
    module: str                # fuzzycloth.fuzzy.formats.<module>: its read and write
    foreign: bool = True       # another tool's format (read by a reader of fuzzy.formats)


FORMATS: dict[str, RuleFormat] = {f.suffix: f for f in (
    RuleFormat(".fis", "MATLAB FIS", "MATLAB", "fis"),
    RuleFormat(".fll", "fuzzylite FLL", "fuzzylite", "fll"),
    RuleFormat(".fcl", "IEC 61131-7 FCL", "IEC 61131-7", "fcl"),
    RuleFormat(".yaml", "fuzzycloth YAML", "", "yamlout", foreign=False),
    RuleFormat(".yml", "fuzzycloth YAML", "", "yamlout", foreign=False),
)}
FOREIGN = {s: f.name for s, f in FORMATS.items() if f.foreign}
YAML = tuple(s for s, f in FORMATS.items() if not f.foreign)
ALL = tuple(FOREIGN) + YAML


def is_foreign(path) -> bool:
    """Whether a rule file path names another tool's format (by extension, any case)."""
    return Path(str(path)).suffix.lower() in FOREIGN


def help_list() -> str:
    """'.yaml, .fis (MATLAB), .fll (fuzzylite) or .fcl (IEC 61131-7)': the formats for a help text."""
    items = [YAML[0]] + [f"{s} ({FORMATS[s].short})" for s in FOREIGN]
    return ", ".join(items[:-1]) + " or " + items[-1]
