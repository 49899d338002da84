"""What `fuzzycloth paper` says it wrote: the report and every figure it embeds."""
from pathlib import Path

from fuzzycloth.paper import report_files

ROOT = Path(__file__).resolve().parents[1]


def test_report_files_lists_the_report_then_each_embedded_figure_once(tmp_path):
    for name in ("a.png", "b.png", "unlinked.png"):
        (tmp_path / name).write_bytes(b"png")
    report = tmp_path / "paper.md"
    report.write_text("# r\n![A](a.png)\ntext [a link](b.png) is not a figure\n![B](b.png) ![A again](a.png)\n"
                      "![gone](missing.png)\n", encoding="utf-8")
    assert report_files(report) == [report, tmp_path / "a.png", tmp_path / "b.png"]


def test_the_committed_report_embeds_every_figure_the_paper_command_left_in_plots():
    """plots/ holds what the README's main command wrote (paper.md and its figures, beside the
    studies' and the tuning's own folders): every PNG there is one the summary names."""
    report = ROOT / "plots" / "paper.md"
    listed = set(report_files(report))
    pngs = set((ROOT / "plots").glob("*.png"))
    assert pngs and pngs <= listed
