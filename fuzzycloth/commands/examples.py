"""`fuzzycloth examples [copy NAME... --to DIR]`: the shipped scenes, studies, tuning and rule files."""
from __future__ import annotations

import re
import sys
from pathlib import Path

from .base import command


def cmd_examples(args) -> int:
    from ..examples import examples, root
    found = examples()
    if args.json:
        import json
        print(json.dumps([e.as_dict() for e in found], indent=2))
        return 0
    if not found:
        print("no shipped examples found (a broken install?)", file=sys.stderr)
        return 1
    print(f"shipped examples (in {root()}); give the name to any command, or copy them out for editing:")
    width = max(len(e.name) for e in found)
    pathw = max(28, max(len(e.relpath) for e in found))
    for kind, title in (("scene", "scenes (fuzzycloth run NAME)"), ("study", "studies (fuzzycloth study NAME)"),
                        ("tuning", "tuning files (fuzzycloth tune NAME)"),
                        ("rules", "rule files (fuzzycloth rules show NAME)")):
        group = [e for e in found if e.kind == kind]
        if group:
            print(f"\n{title}:")
            for e in group:
                desc = re.split(r"\.\s+(?=[A-Z])", e.description)[0].rstrip(".")   # its first sentence
                desc = desc if len(desc) <= 80 else desc[:77] + "..."
                print(f"  {e.name:<{width}}  {e.relpath:<{pathw}} {desc}")
    print("\nfuzzycloth examples copy [NAME...] --to DIR   copies them (all without a NAME), keeping configs/ and rules/")
    return 0


def cmd_examples_copy(args) -> int:
    from ..examples import copy
    written = copy(args.names or [], Path(args.to), overwrite=args.force)
    for w in written:
        print(f"wrote {w}")
    scenes = [w for w in written if w.parent.name == "configs"]
    tunings = [w for w in written if w.parent.name == "tuning" and w.parent.parent.name == "configs"]
    if tunings and args.names:   # a tuning file asked for by name (all of them: a scene to start with)
        print(f"\ntry: fuzzycloth tune {tunings[0]} --trials 2")
    elif scenes:
        print(f"\ntry: fuzzycloth run {scenes[0]}")
    return 0


def register(sub) -> None:
    e = command(sub, "examples", "list the shipped scenes, studies and rule files, or copy them out",
                "  fuzzycloth examples\n  fuzzycloth examples copy paper_flag --to myflag\n"
                "  fuzzycloth run myflag/configs/paper_flag.yaml")
    e.add_argument("--json", action="store_true", help="list them as JSON (kind, name, path, description)")
    e.set_defaults(func=cmd_examples)
    es = e.add_subparsers(dest="examples_command", metavar="ACTION")
    cp = command(es, "copy", "copy shipped examples into a folder, to edit them",
                 "  fuzzycloth examples copy paper_flag --to myflag   # myflag/configs/paper_flag.yaml, "
                 "myflag/rules/paper.yaml\n  fuzzycloth examples copy --to all   # every example",
                 description="Copy shipped examples into DIR, keeping their layout (configs/, rules/), so a "
                             "scene's `rules: ../rules/paper.yaml` still finds its rule file; a scene brings "
                             "the rule files it names along. Nothing is overwritten without --force.")
    cp.add_argument("names", nargs="*", metavar="NAME", help="the examples to copy (default: all of them)")
    cp.add_argument("--to", default=".", metavar="DIR", help="the folder to copy into (default: the working folder)")
    cp.add_argument("--force", action="store_true", help="overwrite files that are already there")
    cp.set_defaults(func=cmd_examples_copy)
