"""Generated text stays true (issue 31): every generated block of README.md and docs/ that can be
rebuilt from committed data is rebuilt here, and any difference fails.

Rebuilt: the first quasi-2D study's headline and results blocks (docs/quasi2d/first_study.md)
from studies/quasi2d_dispersion/points; the cost page's three blocks (docs/quasi2d/cost.md) from
studies/quasi2d_cost; the second study's headline and summary (README) from
studies/quasi2d_dispersion2 and the first study's points (slow: it reads every stored heights.npz,
about 2 minutes).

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


@pytest.mark.parametrize("page, block", [("docs/quasi2d/first_study.md", "quasi2d-headline"),
                                         ("docs/quasi2d/first_study.md", "quasi2d-dispersion-results")])
def test_a_stale_first_study_block_fails(tmp_path, page, block):
    from analysis.studies.dispersion1.report import BLOCK_MARKERS

    copies = []
    for p in FIRST_PAGES:
        dst = tmp_path / Path(p).name
        shutil.copy(ROOT / p, dst)
        copies.append(dst)
    _spoil(tmp_path / Path(page).name, *BLOCK_MARKERS[block])
    assert _first_study_check(copies, tmp_path / "out") == 1


def _cost_page(doc: Path, tmp_path: Path) -> str:
    from analysis.studies.quasi2d_cost.report import write_report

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


@pytest.mark.slow
def test_second_quasi2d_study_blocks_match_the_committed_cells(tmp_path):
    """As `python -m analysis.quasi2d.verdicts2_report --readme README.md --check`, and the committed
    report text the study page includes (verdicts.md) with its table (dispersion.csv), with the
    cells loaded once for every check."""
    from analysis.studies.dispersion2 import rules as v2
    from analysis.studies.dispersion2.report import HEADLINE, SUMMARY, update_readme, write_report

    args = (ROOT / "studies/quasi2d_dispersion2/points",
            ROOT / "studies/quasi2d_dispersion2/reclassify/reclassify.json",
            ROOT / "studies/quasi2d_dispersion/points")
    cells = v2.load_cells(*args)
    points = v2.pool(cells)
    assert not update_readme(ROOT / "README.md", cells, points, check=True)
    for markers in (HEADLINE, SUMMARY):
        copy = tmp_path / "README.md"
        shutil.copy(ROOT / "README.md", copy)
        _spoil(copy, *markers)
        assert update_readme(copy, cells, points, check=True)
    write_report(tmp_path / "report", *args, config=ROOT / "config.yaml", figures=False, cells=cells)
    committed = ROOT / "studies/quasi2d_dispersion2/report"
    assert (tmp_path / "report" / "verdicts.md").read_text() == (committed / "verdicts.md").read_text()
    # the table to round-off: its stationarity column is an FFT ratio whose last digit moves
    # between machines
    new, old = (_csv(d / "dispersion.csv") for d in (tmp_path / "report", committed))
    assert len(new) == len(old) and new[0] == old[0]
    for a, b in zip(new[1:], old[1:]):
        assert len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b)), (a[0], b[0])


def _csv(path: Path) -> list[list[str]]:
    import csv

    return list(csv.reader(line for line in path.read_text().splitlines() if not line.startswith("#")))


def _same(x: str, y: str) -> bool:
    try:
        return float(x) == pytest.approx(float(y), rel=1e-9, abs=1e-12)
    except ValueError:
        return x == y
