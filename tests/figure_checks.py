"""Readability checks of a matplotlib figure, through matplotlib's own objects (issue 16).

``assert_readable(fig)``: every axes that holds data has tick labels on both axes, an x and a y
label, and no two tick labels of one axis overlap on the rendered canvas.  Used by the figure
tests of every stage (campaign figures, accuracy Pareto plots, quasi-2D plots).
"""
from __future__ import annotations


def _has_data(ax) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches or ax.containers)


def _visible_labels(labels):
    return [t for t in labels if t.get_visible() and t.get_text().strip()]


def _overlaps(texts, renderer) -> list[tuple[str, str]]:
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in texts]
    bad = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            (ta, a), (tb, b) = boxes[i], boxes[j]
            # overlap of more than one pixel in both directions
            if (min(a.x1, b.x1) - max(a.x0, b.x0) > 1) and (min(a.y1, b.y1) - max(a.y0, b.y0) > 1):
                bad.append((ta, tb))
    return bad


def problems(fig) -> list[str]:
    """A list of readability problems of ``fig`` (empty when it is readable)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    out = []
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible() or not _has_data(ax):
            continue
        name = ax.get_title() or f"axes {k}"
        if getattr(ax, "_colorbar", None) is not None or ax.get_label() == "<colorbar>":
            continue
        for axis_name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            labels = _visible_labels(axis.get_ticklabels(which="both"))
            if not labels:
                out.append(f"{name}: no {axis_name} tick labels")
            bad = _overlaps(labels, renderer)
            if bad:
                out.append(f"{name}: overlapping {axis_name} tick labels {bad[:3]}")
            if not axis.get_label().get_text().strip():
                out.append(f"{name}: no {axis_name} axis label")
    return out


def assert_readable(fig) -> None:
    bad = problems(fig)
    assert not bad, "figure not readable:\n  " + "\n  ".join(bad)


# --------------------------------------------------------------------------- colours and text


def _handle_colour(h):
    """The colour a legend entry shows (hex), or None for entries without one."""
    from matplotlib.colors import to_hex

    cand = None
    if hasattr(h, "lines") and h.lines and h.lines[0] is not None:  # errorbar container
        h = h.lines[0]
    if hasattr(h, "get_markerfacecolor"):
        mfc = h.get_markerfacecolor()
        marker = h.get_marker() not in (None, "None", "", " ")
        cand = h.get_markeredgecolor() if marker and (mfc in ("none", "None") or mfc is None) else h.get_color()
    elif hasattr(h, "get_facecolor"):
        fc = h.get_facecolor()
        fc = fc[0] if hasattr(fc, "ndim") and fc.ndim == 2 and len(fc) else fc
        cand = fc if (len(fc) == 4 and fc[3] > 0) else h.get_edgecolor()
        cand = cand[0] if hasattr(cand, "ndim") and cand.ndim == 2 and len(cand) else cand
    try:
        return to_hex(cand)
    except (ValueError, TypeError):
        return None


def _neutral(hexcolour: str) -> bool:
    """Greys, black and white carry no meaning of their own (frames, references, neutral marks)."""
    r, g, b = (int(hexcolour[i:i + 2], 16) for i in (1, 3, 5))
    return max(r, g, b) - min(r, g, b) < 24


def subject(label: str) -> str:
    """What a legend entry is about: its text before the first ':' or ','."""
    return label.split(":")[0].split(",")[0].strip()


def colour_problems(fig) -> list[str]:
    """Colours that mean two things in one axes: two legend entries of one colour (greys aside)
    about different subjects, e.g. blue for "N = 10" and for "maxima, branch f/2"."""
    out = []
    for k, ax in enumerate(fig.axes):
        handles, labels = ax.get_legend_handles_labels()
        seen: dict[str, set] = {}
        for h, lab in zip(handles, labels):
            c = _handle_colour(h)
            if c is None or _neutral(c) or not lab or lab.startswith("_"):
                continue
            seen.setdefault(c, set()).add(subject(lab))
        for c, subjects in seen.items():
            if len(subjects) > 1:
                out.append(f"{ax.get_title()[:40] or f'axes {k}'!r}: colour {c} means {sorted(subjects)}")
    return out


#: ASCII stand-ins the generated text must not use (Unicode instead: ±, χ², ×, aω, f√(H/g))
ASCII_PATTERNS = {r"\+-": "'+-' for ±", r"chi2": "'chi2' for χ²", r"(?:^|\s)x (?=[\d−-])": "' x ' for ×",
                  r"\d(?:\.\d+)?x\)": "'(43x)' for (43×)", r"\ba omega\b": "'a omega' for aω",
                  r"f sqrt\(H/g\)": "'f sqrt(H/g)' for f√(H/g)"}


def ascii_problems(text: str) -> list[str]:
    """Where ``text`` uses an ASCII stand-in for a Unicode sign (ASCII_PATTERNS)."""
    import re

    out = []
    for pat, what in ASCII_PATTERNS.items():
        for m in re.finditer(pat, text):
            out.append(f"{what}: …{text[max(0, m.start() - 30):m.end() + 20]}…")
    return out


def figure_text(fig) -> str:
    """Every piece of text drawn in ``fig`` (titles, labels, ticks, legends, notes), one a line."""
    from matplotlib.text import Text

    fig.canvas.draw()
    return "\n".join(t.get_text() for t in fig.findobj(Text) if t.get_visible() and t.get_text())


def hatched_centres(ax, hatch: str | None = None) -> list[tuple[float, float]]:
    """Centres (data units) of the hatched rectangles drawn in ``ax`` (of one hatch pattern)."""
    from matplotlib.patches import Rectangle

    return [(p.get_x() + p.get_width() / 2, p.get_y() + p.get_height() / 2)
            for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()
            and (hatch is None or p.get_hatch() == hatch)]
