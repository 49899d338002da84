"""`fuzzycloth paper`: its arguments, and the call into fuzzycloth.paper (imported when it runs:
that module pulls in the plant, the scene runner and matplotlib)."""
from __future__ import annotations

from pathlib import Path


def cmd_paper(args) -> int:
    from ..examples import resolve
    from ..paper import report_files, reproduce
    config = resolve(args.config, "scene") if args.config else None
    report = reproduce(Path(args.output), config=config, progress=not args.quiet, quick=args.quick)
    for f in report_files(report):
        print(f"wrote {f}")
    return 0


def register(sub) -> None:
    import argparse
    fmt = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser("paper", help="reproduce the seed paper's tables and figures into plots/", formatter_class=fmt,
                       description="Reproduce the seed paper's tables and figures on our model, with a report "
                                   "(DIR/paper.md) saying where its claims hold.",
                       epilog="example:\n  fuzzycloth paper -o plots\n  fuzzycloth paper --quick -o /tmp/paper")
    p.add_argument("-o", "--output", metavar="DIR", default="plots", help="output folder (default plots)")
    p.add_argument("--config", default=None, metavar="SCENE",
                   help="the paper's scene: a path or a shipped scene's name (default paper_flag: "
                        "configs/paper_flag.yaml in the working folder if there is one, else the shipped one)")
    p.add_argument("--quick", action="store_true", help="shorter runs (for tests); figures are not the committed ones")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_paper)
