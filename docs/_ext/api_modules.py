"""Sphinx directive ``analysis-api``: one ``automodule`` section per module of the ``analysis``
package, found by walking the package, so a new module appears on the API page by itself.

The docstrings are written as plain text with reStructuredText's ``literal`` markup.  One that
docutils cannot read without a warning (a table of aligned columns, say) is shown as it is, in a
literal block, rather than failing the warnings-as-errors build: the API page is a view of the
code, and the build test is there for the hand-written pages."""

from __future__ import annotations

import io
import re
import pkgutil
from pathlib import Path

from docutils import nodes
from docutils.core import publish_doctree
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]
#: docutils alone does not know Sphinx's roles and directives; those messages are not faults.
_SPHINX_ONLY = ("Unknown interpreted text role", "Unknown directive type", "No role entry", "No directive entry")


def module_names(package: str = "analysis") -> list[tuple[str, bool]]:
    """(name, is_package) of every module and subpackage of ``package`` (found on disk, not imported)."""
    base = ROOT / package
    names = [(package, True)]
    for info in pkgutil.walk_packages([str(base)], prefix=package + "."):
        if info.name.rsplit(".", 1)[-1] != "__main__":
            names.append((info.name, info.ispkg))
    return sorted(names)


def docutils_complaints(text: str) -> list[str]:
    """The warnings docutils gives for ``text`` read as reStructuredText (Sphinx-only roles aside)."""
    # roles are replaced by literals first: inside a Sphinx build, docutils looks a role up in
    # Sphinx's registry, which needs the build environment this stand-alone parse does not have
    # (the same for directives, read here as comments)
    text = re.sub(r":[A-Za-z][\w:.-]*:`([^`]+)`", r"``\1``", text)
    text = re.sub(r"(?m)^(\s*)\.\. [\w:-]+::", r"\1..", text)
    stream = io.StringIO()
    doc = publish_doctree(text, settings_overrides={"report_level": 2, "halt_level": 5, "warning_stream": stream})
    out = [m.astext() for m in doc.findall(nodes.system_message) if m["level"] >= 2]
    out += [ln for ln in stream.getvalue().splitlines() if "WARNING/" in ln or "ERROR/" in ln or "SEVERE/" in ln]
    out += [p.astext() for p in doc.findall(nodes.problematic)]
    return [m for m in out if not any(s in m for s in _SPHINX_ONLY)]


#: ``|x − y|`` in running text is an absolute value, not a reST substitution: a bar that does not
#: open a line (a grid table's) and stands outside a ``literal`` is escaped
_BAR = re.compile(r"(``.*?``)|(?<!\\)\|")


def escape_bars(line: str) -> str:
    """``line`` with its absolute-value bars escaped (``|a|`` -> ``\\|a\\|``), literals and table rows kept."""
    row = line.strip()
    if row.startswith(("+-", "+=")) or (row.startswith("| ") and row.endswith(" |")):
        return line
    return _BAR.sub(lambda m: m.group(1) or "\\|", line)


def literal_if_unreadable(app, what, name, obj, options, lines) -> None:
    """autodoc-process-docstring: absolute-value bars are escaped; a docstring docutils still
    cannot read cleanly becomes a plain-text block (no highlighting)."""
    lines[:] = [escape_bars(ln) for ln in lines]
    text = "\n".join(lines)
    if text.strip() and docutils_complaints(text):
        lines[:] = [".. code-block:: text", ""] + ["    " + plain(ln) for ln in text.split("\n")] + [""]


def plain(line: str) -> str:
    """A docstring line as it reads in a literal block: no escapes, no ``literal`` quotes, a
    role's target only (``:func:`~a.b``` -> ``b``).  One that ends a column (two spaces follow)
    is padded to its old width, so that aligned columns stay aligned."""
    def sub(pattern, short):
        def one(m):
            new = short(m)
            gap = m.string[m.end():m.end() + 2] == "  "
            return new + " " * (len(m.group(0)) - len(new)) if gap else new
        return lambda text: re.sub(pattern, one, text)

    line = sub(r":[A-Za-z][\w:.-]*:`(~?)([^`]+)`",
               lambda m: m.group(2).rsplit(".", 1)[-1] if m.group(1) else m.group(2))(line)
    line = sub(r"``([^`]+)``", lambda m: m.group(1))(line)
    return line.replace("\\|", "|")


class AnalysisApi(SphinxDirective):
    has_content = False

    def run(self):
        lines = []
        for name, is_pkg in module_names():
            # the page is MyST Markdown; autodoc writes reStructuredText, hence eval-rst.  A
            # package's members are documented (and indexed) in the modules that define them.
            lines += [f"## `{name}`", "", "```{eval-rst}", f".. automodule:: {name}", "   :members:"]
            lines += ["   :no-index:"] if is_pkg else []
            lines += ["```", ""]
        container = nodes.section()
        container.document = self.state.document
        self.state.nested_parse(StringList(lines, source="analysis-api"), self.content_offset, container,
                                match_titles=True)
        return container.children


def setup(app):
    app.add_directive("analysis-api", AnalysisApi)
    app.connect("autodoc-process-docstring", literal_if_unreadable)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
