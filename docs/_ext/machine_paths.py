"""No machine path in the built pages: the checkout's absolute path, and the Python environment's,
become ``<checkout>`` and ``<python env>`` wherever autodoc or sphinx-argparse print one.

Module constants such as ``SCHEMA = ROOT / "workflow" / ...`` and defaults such as
``--schema SCHEMA`` are computed from ``__file__`` when the package is imported, so autodoc shows
their values as ``PosixPath('/home/someone/granular-ripples/workflow/...')``: the path of the
machine that built the site.  After each page is read, every text node of its doctree (values,
signatures, option defaults, literal blocks) has those prefixes replaced; ``PosixPath('...')``
reads ``Path('...')``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from docutils import nodes

ROOT = Path(__file__).resolve().parents[2]


def prefixes() -> list[tuple[str, str]]:
    """(absolute prefix, its placeholder), longest first: the checkout (as given and resolved)
    and the Python environment (``sys.prefix``, as given and resolved)."""
    out = {}
    for p, name in ((ROOT, "<checkout>"), (Path(__file__).parents[2], "<checkout>"),
                    (Path(sys.prefix), "<python env>"), (Path(sys.prefix).resolve(), "<python env>")):
        s = str(p)
        if len(s) > 1:  # never "/"
            out.setdefault(s, name)
    return sorted(out.items(), key=lambda kv: -len(kv[0]))


_PATH_REPR = re.compile(r"\b(?:Posix|Windows)Path\(")


def scrub(text: str, pairs: list[tuple[str, str]] | None = None) -> str:
    """``text`` with every machine prefix replaced by its placeholder (a prefix only where it ends
    at a path separator, a quote or the end, so ``/work/a`` never eats ``/work/ab``)."""
    for prefix, name in pairs if pairs is not None else prefixes():
        text = re.sub(re.escape(prefix) + r"(?=[/\\'\"\s)\],]|$)", name, text)
    return _PATH_REPR.sub("Path(", text) if "<checkout>" in text or "<python env>" in text else text


def _scrub_doctree(app, doctree) -> None:
    pairs = prefixes()
    for node in list(doctree.findall(nodes.Text)):
        old = str(node)
        if any(p in old for p, _ in pairs):
            node.parent.replace(node, nodes.Text(scrub(old, pairs)))


def setup(app):
    app.connect("doctree-read", _scrub_doctree)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
