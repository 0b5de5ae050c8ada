"""Number and table formatting of the accuracy texts (verdicts, summary, README table).

Every missing value (None, NaN, a float read back from an empty CSV cell) prints as ``-`` in a
number column and as an empty cell in a text column, never as ``nan``.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence


def missing(x) -> bool:
    """None, or a float NaN (what pandas reads from an empty CSV cell)."""
    return x is None or (isinstance(x, float) and math.isnan(x))


def fmt(x, f=".4g"):
    """A number in format ``f``; ``-`` for a missing or non-finite one."""
    try:
        if x is None or (isinstance(x, float) and not math.isfinite(x)):
            return "-"
        return format(float(x), f)
    except (TypeError, ValueError):
        return str(x)


def pct(x):
    """A fraction as a percentage with 2 significant digits (0.0213 -> '2.1%'); ``-`` if missing."""
    try:
        if x is None or not math.isfinite(float(x)):
            return "-"
    except (TypeError, ValueError):
        return "-"
    return f"{100 * float(x):.2g}%"


def dash(x):
    """A text value, ``-`` if missing."""
    return "-" if missing(x) else str(x)


def clip(text, n: int = 90) -> str:
    """``text`` (missing -> '') shortened to at most about ``n`` characters at a word boundary.

    A shortened text ends with `` …``; a word is never cut in the middle.
    """
    if missing(text):
        return ""
    text = " ".join(str(text).split())
    if len(text) <= n:
        return text
    cut = text.rfind(" ", 0, n + 1)
    if cut <= 0:
        cut = text.find(" ", n)
        if cut < 0:
            return text
    return text[:cut].rstrip(" ,;:") + " …"


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A GitHub markdown table; ``None`` cells are empty."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    for r in rows:
        lines.append("| " + " | ".join("" if v is None else str(v) for v in r) + " |")
    return "\n".join(lines)
