"""Generated text stays true (issue 31): every generated block of README.md and docs/ that can be
rebuilt from committed data is rebuilt here, and any difference fails.

Rebuilt: the first quasi-2D study's headline (README) and results block (docs/quasi2d/first_study.md)
from studies/quasi2d_dispersion/points; the cost page's three blocks (docs/quasi2d/cost.md) from
studies/quasi2d_cost; the second study's headline (README) from studies/quasi2d_dispersion2 and the
first study's points (slow: it reads every stored heights.npz, about 2 minutes).

Not rebuilt here, because their inputs are not committed: the 1D findings (README "findings",
docs/paper/findings.md "results") and docs/paper/readings.md, which come from a full campaign run
(`make run` ends with their `--check`).

Each check is shown able to fail: the same command on a copy of the page with one number changed
reports the difference.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FIRST_PAGES = ("README.md", "docs/quasi2d/first_study.md")


def _first_study_check(pages, out) -> int:
    from analysis.quasi2d.cli import main

    return main(["dispersion-report", "--points", str(ROOT / "studies/quasi2d_dispersion/points"),
                 "--config", str(ROOT / "config.yaml"), "--out", str(out), "--readme",
                 *map(str, pages), "--check"])


def _spoil(page: Path, begin: str, end: str) -> None:
    """Change one character inside the block between ``begin`` and ``end`` of ``page``."""
    text = page.read_text()
    i = text.index("\n", text.index(begin)) + 1  # after the whole marker line
    j = text.index(end, i)
    block = text[i:j]
    k = next(n for n, ch in enumerate(block) if ch.isdigit())
    spoiled = block[:k] + ("1" if block[k] != "1" else "2") + block[k + 1:]
    page.write_text(text[:i] + spoiled + text[j:])


def test_first_quasi2d_study_blocks_match_the_committed_cells(tmp_path):
    assert _first_study_check([ROOT / p for p in FIRST_PAGES], tmp_path / "out") == 0


@pytest.mark.parametrize("page, block", [("README.md", "quasi2d-headline"),
                                         ("docs/quasi2d/first_study.md", "quasi2d-dispersion-results")])
def test_a_stale_first_study_block_fails(tmp_path, page, block):
    from analysis.quasi2d.study_report import BLOCK_MARKERS

    copies = []
    for p in FIRST_PAGES:
        dst = tmp_path / Path(p).name
        shutil.copy(ROOT / p, dst)
        copies.append(dst)
    _spoil(tmp_path / Path(page).name, *BLOCK_MARKERS[block])
    assert _first_study_check(copies, tmp_path / "out") == 1


def _cost_page(doc: Path, tmp_path: Path) -> str:
    from analysis.quasi2d.cost_report import write_report

    write_report(doc, figure=tmp_path / "cost_pareto.png", rungs=ROOT / "studies/quasi2d_cost/rungs",
                 study=ROOT / "studies/quasi2d_cost")
    return doc.read_text()


def test_cost_page_blocks_match_the_committed_study(tmp_path):
    doc = tmp_path / "cost.md"
    shutil.copy(ROOT / "docs/quasi2d/cost.md", doc)
    assert _cost_page(doc, tmp_path) == (ROOT / "docs/quasi2d/cost.md").read_text()


@pytest.mark.parametrize("block", ["profile", "ladder", "perf"])
def test_a_stale_cost_block_is_rewritten(tmp_path, block):
    doc = tmp_path / "cost.md"
    shutil.copy(ROOT / "docs/quasi2d/cost.md", doc)
    text = doc.read_text()
    _spoil(doc, f"<!-- quasi2d-cost {block} BEGIN", f"<!-- quasi2d-cost {block} END -->")
    assert doc.read_text() != text  # spoiled
    assert _cost_page(doc, tmp_path) == text  # the generator restores it: a stale page differs


def _second_study_check(readme: Path, out: Path) -> int:
    from analysis.quasi2d.verdicts2_report import main

    return main(["--points", str(ROOT / "studies/quasi2d_dispersion2/points"),
                 "--reclassify", str(ROOT / "studies/quasi2d_dispersion2/reclassify/reclassify.json"),
                 "--first", str(ROOT / "studies/quasi2d_dispersion/points"),
                 "--config", str(ROOT / "config.yaml"), "--out", str(out),
                 "--readme", str(readme), "--check"])


@pytest.mark.slow
def test_second_quasi2d_study_headline_matches_the_committed_cells(tmp_path):
    from analysis.quasi2d.verdicts2_report import HEADLINE

    assert _second_study_check(ROOT / "README.md", tmp_path / "out") == 0
    copy = tmp_path / "README.md"
    shutil.copy(ROOT / "README.md", copy)
    _spoil(copy, *HEADLINE)
    assert _second_study_check(copy, tmp_path / "out") == 1
