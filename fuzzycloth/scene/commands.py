"""`fuzzycloth run` and `fuzzycloth paper`."""
from __future__ import annotations


from pathlib import Path


def cmd_run(args) -> int:
    from .config import load_scene
    scene = load_scene(args.config, args.set or [])  # validate before importing the numerics
    from .run import format_summary, run_scene
    out = Path(args.output) if args.output else Path("runs") / scene.name
    # --- harden (issue 9): the output folder is checked before any work, created only now,
    # locked against a second run and marked while this one writes
    from ..errors import Location
    from ..outdir import check_output_dir, claim_output_dir
    where = Location(f"-o {out}" if args.output else f"output folder {out}")
    check_output_dir(out, where)
    with claim_output_dir(out, where):
        s = run_scene(scene, out, progress=not args.quiet, animate=args.animate)
    # --- end harden
    print(format_summary(s))
    return 0


def cmd_paper(args) -> int:
    from .paper import reproduce
    report = reproduce(Path(args.output), config=args.config, progress=not args.quiet, quick=args.quick)
    print(f"wrote {report}")
    return 0


def register(sub) -> None:
    r = sub.add_parser("run", help="run a scene config and write its outputs")
    r.add_argument("config")
    r.add_argument("-o", "--output", metavar="DIR", help="output folder (default runs/SCENE_NAME)")
    r.add_argument("--set", action="append", metavar="KEY.PATH=VALUE", help="override a config entry")
    r.add_argument("--animate", action="store_true", help="also write a GIF of the cloth")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_run)
    p = sub.add_parser("paper", help="reproduce the seed paper's tables and figures into plots/")
    p.add_argument("-o", "--output", metavar="DIR", default="plots")
    p.add_argument("--config", default=None,
                   help="the paper's scene (default configs/paper_flag.yaml, from the current folder)")
    p.add_argument("--quick", action="store_true", help="shorter runs (for tests); figures are not the committed ones")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=cmd_paper)



