r"""The score of each reading of the paper (issue 25), fixed before the study's runs.

Each reading's runs (analysis.studies.readings.plan) are turned into the tables of the default campaign
(scenes, map tables, maxima, line fits, the Fig. 3 atlas) and judged by the *same* rules as
``comparison.html`` -- the functions of :mod:`analysis.verdicts`, unchanged:

=====================  ==========================================================================
statement              rule (analysis.verdicts)
=====================  ==========================================================================
Fig. 3(a) .. 3(e')     :func:`~analysis.verdicts.fig3_claims`: the stroboscope's regime is the
(7 statements)         paper's, and where the paper states a solid-like lower part, the atlas's
                       two-part criterion gives the paper's answer
T and 2T, N = 10,      :func:`~analysis.verdicts.regular_claims` (rows ``regular_*``): both
12, 14 (3)             regimes present among the map's cells
λ at the maxima (1)    :func:`~analysis.verdicts.lambda_scale_claims` over the counted maxima of β:
                       the median of λ / λ_paper lies in [0.5, 2]
the line's slope (1)   :func:`~analysis.verdicts.lambda_line_claims` (``lambda_line``): slope and
                       intercept of the line through the maxima within 2σ of the paper's
critical aω ≈ 1.75 (1) the same (``aomega_c``): the x-intercept within 2σ of 1.75
=====================  ==========================================================================

A reading's *score* is the number of these 13 statements whose verdict is ``agrees``.  Where two
readings score alike, the closer one is the one whose median λ / λ_paper over the map cells with
β > 2σ lies nearer 1 in log (:func:`closeness`).  A reading of e ≠ 0.95 is judged as if its runs
stood at the paper's points (the rules look the Fig. 3 points up at e = e′ = 0.95): the reading's
own e is in the table.  No reading becomes the project's default: this is a diagnosis.
"""
from __future__ import annotations

import math

import numpy as np

from analysis.paper import PAPER_E, paper_lambda

#: The statements scored, in the table's order (id of analysis.verdicts, short name).
STATEMENTS = ([(f"fig3{lab}", f"Fig. 3{lab}") for lab in ("(a)", "(b)", "(b')", "(c)", "(d)", "(e)", "(e')")]
              + [(f"regular_N{N}", f"T & 2T, N = {N}") for N in (10, 12, 14)]
              + [("lambda_scale", "λ at the maxima"), ("lambda_line", "slope of the line"),
                 ("aomega_c", "critical aω ≈ 1.75")])
N_STATEMENTS = len(STATEMENTS)


def campaign_frames(rows, profiles, reading: str):
    """(scenes, profiles) of one reading in the form of campaign.csv and profiles.csv, for the
    verdict rules: one reference run per cell, grids 'maps' and 'fig3', e = e′ relabelled to the
    paper's 0.95 (the reading's own e is kept in ``e_true``)."""
    r = rows[rows["reading"] == reading].copy()
    r["e_true"] = r["e"]
    r["e"] = r["e_wall"] = PAPER_E
    r["solver"] = "reference"
    r["grids"] = r["grid"].map({"maps": "maps", "fig3": "fig3", "point": "point"}).fillna("")
    # a run at a Fig. 3 point that is also a map cell feeds both
    from analysis.verdicts import FIG3

    f3 = {(round(w, 9), round(a, 9)) for _, w, a, *_ in FIG3}
    both = (r["N"] == 10) & np.array([(round(w, 9), round(a, 9)) in f3 for w, a in zip(r["omega"], r["a"])], dtype=bool)
    r.loc[both & (r["grids"] == "maps"), "grids"] = "maps;fig3"
    r.loc[both & (r["grids"] == "point"), "grids"] = "point;fig3"
    r["measure"], r["seed"], r["initial"] = 1.0, 1, "touching"
    p = profiles[profiles["scene_id"].isin(set(r["scene_id"]))] if profiles is not None else None
    return r.reset_index(drop=True), p


def verdict_rows(rows, profiles, reading: str) -> dict:
    """The verdict rows (analysis.verdicts' claim dicts) of the scored statements of one reading,
    by statement id, plus the tables they came from."""
    import pandas as pd

    from analysis import map_tables as T
    from analysis import verdicts as V

    scenes, profs = campaign_frames(rows, profiles, reading)
    ok = scenes[scenes["status"] == "ok"]
    atlas = T.atlas_table(scenes, profs, ["fig3"]) if len(scenes) else None
    out = {c["id"]: c for c in V.fig3_claims(ok, atlas)}
    tabs = {}
    for N in (10, 12, 14):
        sl = f"N~{N}_e~0.95_e_wall~0.95"
        tab = T.map_table(scenes, None, sl, grids=["maps"])
        tabs[sl] = tab
        rc = [c for c in V.regular_claims({sl: tab}) if c["id"].startswith("regular_")]
        out[f"regular_N{N}"] = rc[0] if rc else V.claim(f"regular_N{N}", f"T and 2T in the map N = {N}",
                                                        "T and 2T", "no map", "inconclusive", "", "")
    maxima = T.maxima_table(list(tabs.values()))
    cells = pd.concat([t for t in tabs.values() if len(t)], ignore_index=True) if any(len(t) for t in tabs.values()) \
        else None
    fits = T.lambda_fit_table(maxima, cells)
    scale = V.lambda_scale_claims(maxima)
    out["lambda_scale"] = scale[0] if scale else V.claim("lambda_scale", "λ at the maxima", "", "no maxima of β "
                                                         "with β > 2σ", "inconclusive", "", "")
    for c in V.lambda_line_claims(fits):
        out[c["id"]] = c
    return dict(claims=out, maxima=maxima, cells=cells, fits=fits)


def closeness(cells) -> float:
    """|ln(median λ / λ_paper)| over the map cells with β > 2σ and a positive paper line (inf if none)."""
    from analysis.map_tables import significant_cells

    sig = significant_cells(cells)
    if sig is None or not len(sig):
        return math.inf
    line = paper_lambda(sig["a_omega"].astype(float))
    pos = line > 0
    if not pos.any():
        return math.inf
    return abs(math.log(float(np.median(sig["lambda"].astype(float)[pos] / line[pos]))))


def median_ratio(cells) -> float:
    """Median λ / λ_paper over the map cells with β > 2σ (NaN if none)."""
    c = closeness(cells)
    if not math.isfinite(c):
        return math.nan
    from analysis.map_tables import significant_cells

    sig = significant_cells(cells)
    line = paper_lambda(sig["a_omega"].astype(float))
    return float(np.median(sig["lambda"].astype(float)[line > 0] / line[line > 0]))


def half_ratio(rows, reading: str) -> float:
    """Median of beta_lower / beta_upper (lower against upper half of the fitted beads) over the
    reading's map cells with beta > 2 sigma and both halves positive: the factor by which lambda
    depends on which beads are fitted."""
    from analysis.studies.readings.plan import significant_rows

    s = significant_rows(rows[(rows["reading"] == reading) & (rows["grid"] == "maps")])
    lo, up = s["beta_lower"].astype(float), s["beta_upper"].astype(float)
    good = (lo > 0) & (up > 0)
    return float(np.median(lo[good] / up[good])) if good.any() else math.nan


SCORE_COLUMNS = ["reading", "score", "n_agrees", "n_differs", "n_inconclusive", "closeness", "median_ratio",
                 "n_maxima", "half_ratio", "slope", "slope_err", "aomega_c_value", "aomega_c_err",
                 "maxima_ratio"] + [s for s, _ in STATEMENTS]


def _line_numbers(fits) -> dict:
    """Slope and x-intercept (with errors) of the line the verdicts judge (NaN where there is none)."""
    from analysis.verdicts import pick_line

    nan = math.nan
    out = dict(slope=nan, slope_err=nan, aomega_c_value=nan, aomega_c_err=nan)
    if fits is None or not len(fits):
        return out
    _, pick = pick_line(fits)
    if pick is None:
        return out
    return dict(slope=float(pick["slope"]), slope_err=float(pick["slope_err"]),
                aomega_c_value=float(pick["x_intercept"]), aomega_c_err=float(pick["x_intercept_err"]))


def score_table(rows, profiles, readings):
    """One row per reading: its score, closeness, and the verdict of each statement (ids as columns);
    and the long table of the verdict rows (reading, id, claim, ours, verdict, rule)."""
    import pandas as pd

    wide, long = [], []
    for r in readings:
        v = verdict_rows(rows, profiles, r)
        claims = v["claims"]
        verdicts = {s: claims[s]["verdict"] if s in claims else "inconclusive" for s, _ in STATEMENTS}
        n = {k: sum(x == k for x in verdicts.values()) for k in ("agrees", "differs", "inconclusive")}
        wide.append(dict(reading=r, score=n["agrees"], n_agrees=n["agrees"], n_differs=n["differs"],
                         n_inconclusive=n["inconclusive"], closeness=closeness(v["cells"]),
                         median_ratio=median_ratio(v["cells"]), n_maxima=len(v["maxima"]),
                         half_ratio=half_ratio(rows, r), **_line_numbers(v["fits"]),
                         maxima_ratio=claims["lambda_scale"]["value"], **verdicts))
        for s, name in STATEMENTS:
            c = claims.get(s)
            long.append(dict(reading=r, id=s, statement=name, verdict=verdicts[s],
                             ours=c["ours"] if c else "", rule=c["rule"] if c else "", value=c["value"] if c else math.nan))
    return pd.DataFrame(wide, columns=SCORE_COLUMNS), pd.DataFrame(long)


def closest(scores) -> str:
    """The reading that comes closest: highest score, then smallest closeness, then table order."""
    s = scores.reset_index(drop=True)
    order = sorted(range(len(s)), key=lambda i: (-int(s.loc[i, "score"]), float(s.loc[i, "closeness"]), i))
    return str(s.loc[order[0], "reading"])
