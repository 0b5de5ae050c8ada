"""The documentation site builds with warnings as errors (what `make docs` runs): a broken internal
link, a missing reference or a docstring Sphinx cannot place fails the suite.  One build of the
real site, into a temporary folder (the suite may run in parallel; docs/_build is left alone),
and one of a two-page site made here that must fail on its broken link, so the check can fail."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def sphinx(src: Path, out: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html", str(src),
                           str(out / "html"), "-d", str(out / "doctrees")],
                          capture_output=True, text=True, env=env, timeout=600)


def test_the_documentation_builds_with_warnings_as_errors(tmp_path):
    proc = sphinx(REPO / "docs", tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    html = tmp_path / "html"
    for page in ("index", "getting_started", "campaigns", "api", "cli", "paper/index", "quasi2d/index",
                 "reliability/index"):
        assert (html / f"{page}.html").exists(), page
    # every config key of the schema has its row (generated, not typed)
    assert "batching.cluster_target_seconds" in (html / "campaigns.html").read_text(encoding="utf-8")
    # no absolute path of this machine (autodoc prints module constants made from __file__)
    leaks = [str(f.relative_to(html)) for f in html.rglob("*.html") if str(REPO) in f.read_text(encoding="utf-8")]
    assert not leaks, f"{REPO} appears in {leaks}"
    assert "&lt;checkout&gt;/workflow/schemas/config.schema.yaml" in (html / "api.html").read_text(encoding="utf-8")


def test_machine_paths_become_placeholders():
    sys.path.insert(0, str(REPO / "docs" / "_ext"))
    try:
        from machine_paths import scrub
    finally:
        sys.path.remove(str(REPO / "docs" / "_ext"))
    pairs = [("/home/u/env", "<python env>"), ("/home/u/repo", "<checkout>")]
    assert scrub("PosixPath('/home/u/repo/workflow/a.yaml')", pairs) == "Path('<checkout>/workflow/a.yaml')"
    assert scrub("'/home/u/env/bin/python'", pairs) == "'<python env>/bin/python'"
    assert scrub("/home/u/repo", pairs) == "<checkout>"
    assert scrub("/home/u/repository/x and PosixPath('/etc')", pairs) == "/home/u/repository/x and PosixPath('/etc')"


def test_a_broken_internal_link_fails_the_build(tmp_path):
    src = tmp_path / "src"
    (src / "_ext").mkdir(parents=True)
    shutil.copy(REPO / "docs" / "conf.py", src / "conf.py")
    for f in (REPO / "docs" / "_ext").glob("*.py"):
        shutil.copy(f, src / "_ext" / f.name)
    (src / "index.md").write_text("# Top\n\n```{toctree}\nother\n```\n", encoding="utf-8")
    (src / "other.md").write_text("# Other\n\nSee [the missing page](nowhere.md).\n", encoding="utf-8")
    proc = sphinx(src, tmp_path / "out")
    assert proc.returncode != 0
    assert "nowhere" in proc.stdout + proc.stderr
