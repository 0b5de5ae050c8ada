"""How our results compare with the paper's claims, point by point: the verdict table.

Every verdict is computed here from the campaign's tables (analysis.map_tables), by a rule stated
next to it; nothing is tuned toward the paper.  Verdicts:

* ``agrees``        our number or observation matches the claim by the stated rule;
* ``differs``       it does not;
* ``inconclusive``  the campaign has too few points (or too large errors) to decide.

:func:`compare` returns one row per claim (columns COLUMNS); the workflow writes them to
``comparison.csv`` (rule ``verdicts``), and analysis.report renders them.  Each group of claims
is one function of the tables it reads.  No plotting, no file writing, no Snakemake here.
"""
from __future__ import annotations

import math

import numpy as np

from . import fmt as F
from . import maps as M
from .beta import BLOCK_DOF, k_sigma, t_factor
from .inference import significant
from .map_tables import ALL_CELLS, SEED_RULE, significant_cells
from .paper import PAPER_AOMEGA_C, PAPER_INTERCEPT, PAPER_SLOPE, paper_lambda

#: Columns of comparison.csv; ``value`` is the claim's key number (NaN where it has none), which the
#: summaries (analysis.report.findings) quote.
COLUMNS = ["id", "claim", "paper", "ours", "verdict", "rule", "evidence", "value"]
VERDICTS = ("agrees", "differs", "inconclusive")
LINE = "λ = −30.418 + 17.378 aω"
#: The fit groups of lambda_fit.csv in words.
GROUP_WORDS = {ALL_CELLS: "all map cells with β > 2σ", "all maxima": "all maxima of β"}

#: The paper's Fig. 3 points (N = 10, e = e' = 0.95) and what it says of each.
FIG3 = [
    ("(a)", 0.9, 2.0, ("T",), False, "all beads move up and down in one cluster with period T"),
    ("(b)", 0.925, 2.5, ("T", "2T", "4T"), True,
     "upper part moves periodically with larger amplitude; lower part almost solid-like"),
    ("(b')", 0.975, 2.75, ("irregular",), None, "upper part moves aperiodically"),
    ("(c)", 1.15, 2.0, ("irregular",), True, "upper part aperiodic; lower part almost solid-like"),
    ("(d)", 1.15, 3.75, ("2T",), False, "all beads move in one cluster with period 2T"),
    ("(e)", 1.2, 4.0, ("2T", "irregular"), None, "mainly period 2T, the column sometimes splits in two"),
    ("(e')", 1.1, 4.5, ("2T", "irregular"), None, "irregular, but mainly period 2T"),
]


def claim(cid, text, paper, ours, verdict, rule, evidence, value=math.nan) -> dict:
    """One row of the verdict table."""
    assert verdict in VERDICTS, verdict
    return dict(id=cid, claim=text, paper=paper, ours=ours, verdict=verdict, rule=rule, evidence=evidence,
                value=float(value))


def frame(rows):
    """The verdict rows as the DataFrame of comparison.csv (columns COLUMNS)."""
    import pandas as pd

    return pd.DataFrame(rows, columns=COLUMNS)


def _near(df, w, a, tol=1e-9):
    return df[(np.abs(df["omega"].astype(float) - w) < tol) & (np.abs(df["a"].astype(float) - a) < tol)]


def _at(df, N, e):
    return df[(df["N"] == N) & (np.abs(df["e"].astype(float) - e) < 1e-9)]


# --------------------------------------------------------------------------- Fig. 3 regimes


def fig3_claims(ok, atlas) -> list[dict]:
    """The motion regime (and the two-part column where the paper states one) at the Fig. 3 points."""
    rows = []
    ok10 = _at(ok, 10, 0.95)
    ok10 = ok10[np.abs(ok10["e_wall"].astype(float) - 0.95) < 1e-9]
    for label, w, a, expect, solid, text in FIG3:
        cid, what = f"fig3{label}", f"Fig. 3{label}, {F.scene_name(10, 0.95, 0.95, w, a)}: {text}"
        rule = "the stroboscope's regime (analysis.stats.classify_regime) is the paper's"
        sel = _near(ok10, w, a)
        if sel.empty:
            rows.append(claim(cid, what, f"regime {' or '.join(expect)}", "not in this campaign",
                              "inconclusive", rule, "campaign.csv"))
            continue
        sel = sel.sort_values("measure", ascending=False)  # the longest window where a point repeats
        reg = str(sel["regime"].iloc[0])
        parts = [f"regime {reg}"]
        verdict = "agrees" if reg in expect else "differs"
        if solid is not None and atlas is not None and len(atlas):
            at = _near(_at(atlas, 10, 0.95), w, a)
            if len(at) and at["two_part"].notna().any():
                tp = bool(at["two_part"].dropna().iloc[0])
                parts.append(f"solid-like lower part under a dilated top: {'yes' if tp else 'no'} "
                             f"(a solid-like run of {int(at['n_solid'].dropna().iloc[0])} beads)")
                if tp != solid:
                    verdict = "differs"
        rows.append(claim(cid, what, f"regime {' or '.join(expect)}" + ("; solid-like lower part" if solid else ""),
                          "; ".join(parts), verdict,
                          rule + ("; and the regime atlas's two-part criterion (analysis.maps.two_part_profile) "
                                  "gives the paper's answer" if solid is not None else ""),
                          "campaign.csv, figures/regime_atlas.csv"))
    return rows


# --------------------------------------------------------------------------- maps


def regular_claims(map_tables: dict) -> list[dict]:
    """Regular (T, 2T) motion in every map, and 2T at larger Γ than T."""
    rows = []
    for sl, tab in map_tables.items():
        if tab is None or tab.empty:
            continue
        name = F.slice_name(sl)
        regs = set(tab.loc[tab["status"] == "ok", "regime"].dropna())
        has_t, has_2t = "T" in regs, "2T" in regs
        count = lambda r: int((tab["regime"] == r).sum())  # noqa: E731
        rows.append(claim(f"regular_{sl}", f"Regular cluster motion with period T and 2T appears in the map ({name})",
                          "T at low acceleration, 2T at higher acceleration (Figs. 4, 6, 8)",
                          f"T cells: {count('T')}, 2T cells: {count('2T')}, irregular: {count('irregular')} "
                          f"of {len(tab)}", "agrees" if has_t and has_2t else "differs",
                          "both regimes present among the map's cells", f"figures/beta_map_{sl}.csv"))
        if has_t and has_2t:
            gt = tab[tab["status"] == "ok"]
            g_t = gt.loc[gt["regime"] == "T", "Gamma"].astype(float)
            g_2t = gt.loc[gt["regime"] == "2T", "Gamma"].astype(float)
            rows.append(claim(f"order_{sl}", f"Period 2T needs a larger acceleration than period T ({name})",
                              "2T at larger Γ than T",
                              f"median Γ: T {F.num(np.median(g_t))}, 2T {F.num(np.median(g_2t))}",
                              "agrees" if np.median(g_2t) > np.median(g_t) else "differs",
                              "the median Γ = aω² of the 2T cells lies above that of the T cells",
                              f"figures/beta_map_{sl}.csv"))
    return rows


def _seeds_text(g) -> str:
    """How many of the maxima in ``g`` sit on cells combined from several seeds."""
    if "n_seeds" not in g or not len(g):
        return ""
    n = int((g["n_seeds"].fillna(1).astype(float) > 1).sum())
    return f"; {n} of them on seed-ensemble cells" if n else ""


def spearman(x, y) -> tuple[float, float]:
    """Spearman's rho and its two-sided p: exact (all n! orderings of the ranks of y, ties kept
    as average ranks) for n <= 8, where the t approximation of scipy is far too small (rho = -1
    of 4 points has p = 1/12, not 0); scipy's otherwise."""
    import itertools

    from scipy import stats

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    rho = float(stats.spearmanr(x, y)[0])
    if len(x) > 8 or not np.isfinite(rho):
        return rho, float(stats.spearmanr(x, y)[1])
    rx, ry = stats.rankdata(x), stats.rankdata(y)
    rx, ry = rx - rx.mean(), ry - ry.mean()
    norm = math.sqrt(float(np.sum(rx**2) * np.sum(ry**2)))
    obs = abs(float(np.dot(rx, ry))) / norm
    perms = list(itertools.permutations(ry))
    hits = sum(abs(float(np.dot(rx, q))) / norm >= obs - 1e-12 for q in perms)
    return rho, hits / len(perms)


def maxima_claims(mx, Ns=()) -> list[dict]:
    """The maxima of β along a falling curve (per N; a map of ``Ns`` without a maximum gives an
    inconclusive row), their shift with N and its saturation."""
    import pandas as pd

    rows = []
    groups = dict(list(mx.groupby("N")) if len(mx) else [])
    for N in sorted(set(groups) | {int(n) for n in Ns}):
        g = groups.get(N, pd.DataFrame(columns=mx.columns))
        if len(g) >= 3 and g["omega"].nunique() >= 2 and g["a"].nunique() >= 2:
            rho, p = spearman(g["omega"], g["a"])
            verdict = "agrees" if rho < 0 and p < 0.05 else ("differs" if rho > 0 and p < 0.05 else "inconclusive")
            ours = f"{len(g)} maxima, Spearman ρ(ω, a) = {F.signed(rho)} (p = {F.num(p, 2)})"
        else:
            verdict, ours = "inconclusive", f"{len(g)} maxima"
        ours += _seeds_text(g)
        rows.append(claim(f"maxima_curve_N{N}", f"N = {N}: the local maxima of β lie along a curve from "
                          "small ω / large a to large ω / small a",
                          "a falling curve in the (ω, a) plane (Figs. 4, 6, 8, 9)", ours, verdict,
                          "Spearman rank correlation of ω and a over the maxima (p exact for up to 8 maxima): "
                          "negative with p < 0.05 agrees, positive with p < 0.05 differs, else inconclusive "
                          "(needs at least 3 maxima); "
                          f"a maximum stands above its 8 neighbours by 1 error each side; {SEED_RULE}",
                          "figures/beta_maxima.csv", len(g)))
    if len(mx) and mx["N"].nunique() >= 2:
        rows += _shift_claims(mx)
    return rows


def _ws_k2(st, Ns) -> float:
    """2σ in standard errors of a sum of the means of ``Ns`` (rows of ``st``: sem, count): Student's t of
    the Welch–Satterthwaite degrees of freedom (a mean of one maximum has no error and adds none)."""
    terms = [(float(st.loc[n, "sem"]) ** 2, int(st.loc[n, "count"]) - 1) for n in Ns
             if np.isfinite(st.loc[n, "sem"]) and int(st.loc[n, "count"]) > 1]
    var = sum(v for v, _ in terms)
    den = sum(v * v / d for v, d in terms)
    return t_factor(var * var / den, 2.0) if den > 0 and var > 0 else 2.0


def _shift_claims(mx) -> list[dict]:
    rows = []
    st = mx.groupby("N")["a_omega"].agg(["mean", "std", "count"]).sort_index()
    st["sem"] = st["std"] / np.sqrt(st["count"])
    Ns = list(st.index)
    desc = ", ".join(f"N = {n}: {F.pm(st.loc[n, 'mean'], st.loc[n, 'sem'])} ({int(st.loc[n, 'count'])} maxima)"
                     for n in Ns)
    sem = lambda n: st.loc[n, "sem"] if np.isfinite(st.loc[n, "sem"]) else 0  # noqa: E731
    diffs = [(st.loc[b, "mean"] - st.loc[a, "mean"], math.hypot(sem(a), sem(b)), _ws_k2(st, [a, b]))
             for a, b in zip(Ns, Ns[1:])]
    if all(d > k * s and s > 0 for d, s, k in diffs):
        verdict = "agrees"
    elif any(d < -k * s and s > 0 for d, s, k in diffs):
        verdict = "differs"
    else:
        verdict = "inconclusive"
    rows.append(claim("maxima_shift", "The maxima shift to larger a and ω (larger aω) as N grows",
                      "shift to larger aω with N (Sec. 2, Fig. 9)", f"mean aω of the maxima: {desc}", verdict,
                      "each step in N raises the mean aω by more than 2σ (Student's t of the Welch–Satterthwaite "
                      f"degrees of freedom of the two means' standard errors): agrees; a drop by more than 2σ: "
                      f"differs; else inconclusive; {SEED_RULE}",
                      "figures/beta_maxima.csv"))
    if len(diffs) >= 2:
        (d1, s1, _), (d2, s2, _) = diffs[0], diffs[1]
        s = math.hypot(s1, s2)
        k = _ws_k2(st, Ns[:3])
        verdict = "agrees" if d1 - d2 > k * s > 0 else ("differs" if d2 - d1 > k * s > 0 else "inconclusive")
        rows.append(claim("maxima_shift_saturates",
                          f"The shift between N = {Ns[1]} and {Ns[2]} is smaller than between {Ns[0]} and {Ns[1]}",
                          "smaller shift for the thicker columns (saturation, Fig. 10)",
                          f"shifts of the mean aω: {F.pm(d1, s1)} then {F.pm(d2, s2)}", verdict,
                          "the two shifts differ by more than 2σ of the combined standard errors (Student's t, "
                          "Welch–Satterthwaite degrees of freedom)",
                          "figures/beta_maxima.csv"))
    return rows


# --------------------------------------------------------------------------- wavelength


#: "Within 2σ" of a published error (a Student-t interval of 9 degrees of freedom, analysis.stats):
#: within k_sigma(2) = 2.19 of them.
K2 = k_sigma(2.0, BLOCK_DOF)
K2_TEXT = f"{K2:.2f} published errors: Student's t of 9 degrees of freedom"


def _line_dof(row) -> float:
    """The degrees of freedom of a line fit's standard errors: n − 2 where they come from the
    residuals (unweighted, or weighted with χ²/dof > 1), else inf (from the points' own errors)."""
    n = int(row["n"])
    chi = row.get("chi2_red")
    from_residuals = not bool(row.get("weighted")) or (chi is not None and np.isfinite(chi) and float(chi) > 1)
    return float(n - 2) if from_residuals and n > 2 else math.inf


def _k2_line(row) -> float:
    """2σ in standard errors of a line fit's parameter: Student's t of :func:`_line_dof` (2 for inf)."""
    return t_factor(_line_dof(row), 2.0)


def _slope_significant(row, m: float, me: float) -> bool:
    """|slope| > 2σ, the one rule (analysis.inference.significant) at the fit's dof (issue 31: was a
    plain 2 standard errors, while the slope's other tests used Student's t)."""
    dof = _line_dof(row)
    return significant(abs(m), t_factor(dof) * me, dof)


def _halves(r) -> str:
    """The half-column β beside a λ: lower and upper half of beads 3..N−2 (λ depends on the beads fitted)."""
    lo, up = r.get("beta_lower"), r.get("beta_upper")
    if lo is None or up is None or not (np.isfinite(float(lo)) and np.isfinite(float(up))):
        return ""
    return f", β of the lower / upper half of beads 3..N−2 {F.num(float(lo))} / {F.num(float(up))}"


def lambda_point_claims(mx) -> list[dict]:
    """λ at each maximum against the paper's line at its aω."""
    if not len(mx):
        return []
    g = mx[np.isfinite(mx["lambda"].astype(float))]
    if not len(g):
        return []
    pred = paper_lambda(g["a_omega"].astype(float))
    z = (g["lambda"].astype(float) - pred) / g["lambda_err"].astype(float)
    pts = "; ".join(f"{F.scene_name(int(r['N']), omega=r['omega'], a=r['a'])}: λ = {F.pm(r['lambda'], r['lambda_err'], 'd')}"
                    f" against {F.num(p_, unit='d')} ({F.signed(zz, 1)} errors){_halves(r)}"
                    for (_, r), p_, zz in zip(g.iterrows(), pred, z))
    return [claim("lambda_points", f"The wavelength at the maxima of β follows {LINE}",
                  "λ on the paper's line (Fig. 12)", pts, "agrees" if np.all(np.abs(z) <= K2) else "differs",
                  f"every maximum lies within 2σ of the paper's line at its aω ({K2_TEXT}); {SEED_RULE}",
                  "figures/beta_maxima.csv, figures/lambda_vs_aomega.png")]


def pick_line(fits):
    fa = fits[fits["x"] == "a_omega"] if len(fits) else fits
    for grp in ("branch f/2", "all maxima"):
        c = fa[(fa["group"] == grp) & fa["slope"].notna()] if len(fa) else fa
        if len(c):
            return fa, c.iloc[0]
    return fa, None


#: When the line through the maxima decides nothing: its slope is within 2σ of 0 (Student's t of the
#: fit's degrees of freedom, as the slope's other tests).
FLAT_RULE = ("inconclusive while the slope lies within 2σ of 0 (Student's t of the fit's degrees of freedom; "
             "the maxima do not determine a rising or falling line, so no value of slope, intercept or "
             "x-intercept is tested)")


def _flat_line_claims(pick, text_line, text_c, m, me, b, be) -> list[dict]:
    n = int(pick["n"])
    who = f"{GROUP_WORDS.get(pick['group'], pick['group'])} ({n} points)"
    x0, x0e = float(pick["x_intercept"]), float(pick["x_intercept_err"])
    return [claim("lambda_line", text_line, "slope 17.378, intercept −30.418 d",
                  f"{who}: slope {F.pm(m, me)}, intercept {F.pm(b, be, 'd')}: the slope is not distinguishable "
                  "from 0", "inconclusive",
                  f"slope and intercept each within 2 of our standard errors of the paper's values; {FLAT_RULE}; "
                  f"{SEED_RULE}", "figures/lambda_fit.csv, figures/lambda_vs_aomega.png", n),
            claim("aomega_c", text_c, "critical aω ≈ 1.75", f"{who}: critical aω = {F.pm(x0, x0e)}, from a line whose slope "
                  "is not distinguishable from 0", "inconclusive",
                  f"the x-intercept of our line lies within 2 standard errors of 1.75; {FLAT_RULE}; {SEED_RULE}",
                  "figures/lambda_fit.csv", x0)]


def lambda_line_claims(fits) -> list[dict]:
    """The paper's line through the maxima: slope, intercept and the critical aω."""
    fa, pick = pick_line(fits)
    text_line = f"{LINE} at the maxima (f/2 ripples)"
    text_c = "A critical aω ≈ 1.75 for the emergence of ripples"
    if pick is None:
        fm = fa[fa["group"] == "all maxima"] if len(fa) else fa
        n_max = int(fm["n"].iloc[0]) if len(fm) else 0
        cells = fa[(fa["group"] == ALL_CELLS) & fa["slope"].notna()] if len(fa) else fa
        extra = extra_c = ""
        if len(cells):
            c = cells.iloc[0]
            extra = (f"; for comparison, the line through all {int(c['n'])} map cells with β > 2σ: "
                     f"slope {F.pm(c['slope'], c['slope_err'])}, intercept {F.pm(c['intercept'], c['intercept_err'], 'd')}")
            extra_c = f"; all map cells with β > 2σ: x-intercept {F.pm(c['x_intercept'], c['x_intercept_err'])}"
        return [claim("lambda_line", text_line, "slope 17.378, intercept −30.418 d",
                      f"{n_max} maxima: too few for a line{extra}", "inconclusive",
                      f"a least-squares line through the maxima (needs figures.lambda.min_points of them); {SEED_RULE}",
                      "figures/lambda_fit.csv", n_max),
                claim("aomega_c", text_c, "critical aω ≈ 1.75", f"{n_max} maxima: too few for a line{extra_c}",
                      "inconclusive", f"the x-intercept of the least-squares line through the maxima; {SEED_RULE}",
                      "figures/lambda_fit.csv", n_max)]
    m, me, b, be = (float(pick[k]) for k in ("slope", "slope_err", "intercept", "intercept_err"))
    if not _slope_significant(pick, m, me):
        return _flat_line_claims(pick, text_line, text_c, m, me, b, be)
    zm = abs(m - PAPER_SLOPE) / me if me > 0 else math.inf
    zb = abs(b - PAPER_INTERCEPT) / be if be > 0 else math.inf
    x0, x0e = float(pick["x_intercept"]), float(pick["x_intercept_err"])
    z0 = abs(x0 - PAPER_AOMEGA_C) / x0e if x0e > 0 else math.inf
    k2 = _k2_line(pick)
    k2_text = f"2σ: {F.num(k2, 3)} standard errors, Student's t of n − 2 = {int(pick['n']) - 2} degrees of freedom" \
        if k2 != 2.0 else "2σ: 2 standard errors"
    return [claim("lambda_line", text_line, "slope 17.378, intercept −30.418 d",
                  f"{GROUP_WORDS.get(pick['group'], pick['group'])} ({int(pick['n'])} points): slope {F.pm(m, me)}, intercept {F.pm(b, be, 'd')} "
                  f"({F.num(zm, 2)} and {F.num(zb, 2)} errors from the paper's)",
                  "agrees" if zm <= k2 and zb <= k2 else "differs",
                  f"slope and intercept each within 2σ of the paper's values ({k2_text}); {SEED_RULE}",
                  "figures/lambda_fit.csv, figures/lambda_vs_aomega.png", int(pick["n"])),
            claim("aomega_c", text_c, "critical aω ≈ 1.75", f"critical aω = {F.pm(x0, x0e)} ({F.num(z0, 2)} errors from 1.75)",
                  "agrees" if z0 <= k2 else "differs", "the x-intercept of our line lies within 2σ of 1.75 "
                  f"({k2_text}); {SEED_RULE}", "figures/lambda_fit.csv", x0)]


def lambda_scale_claims(cells) -> list[dict]:
    """The size of λ over every significant map cell against the paper's line."""
    sig = significant_cells(cells)
    if sig is None or not len(sig):
        return []
    line = paper_lambda(sig["a_omega"].astype(float))
    pos = line > 0
    if not pos.sum():
        return []
    ratio = sig["lambda"].astype(float)[pos] / line[pos]
    med = float(np.median(ratio))
    q1, q3 = (float(x) for x in np.percentile(ratio, [25, 75]))
    return [claim("lambda_scale", f"The size of λ = 2πd/β is set by the paper's line {LINE}",
                  "λ of order 10 d for aω of 2 to 3",
                  f"over {int(pos.sum())} map cells with β > 2σ and a positive paper line: median "
                  f"ratio of λ to the paper's line {F.num(med)} (quartiles {F.num(q1)}, {F.num(q3)}); "
                  f"median β = {F.num(float(np.median(sig['beta'])))} / d",
                  "agrees" if 0.5 <= med <= 2 else "differs",
                  "the median ratio of our λ to the paper's line at the same aω lies within [0.5, 2]",
                  "figures/beta_map_*.csv, figures/lambda_vs_aomega.png", med)]


def lambda_scatter_claims(fits) -> list[dict]:
    """λ scatters less about a line against aω than against a."""
    if not len(fits) or "rel_scatter" not in fits:
        return []
    for grp in ("all maxima", ALL_CELLS):
        fg = fits[(fits["group"] == grp) & fits["slope"].notna()]
        if len(fg) != 2:
            continue
        if grp != ALL_CELLS and not all(_slope_significant(r, float(r["slope"]), float(r["slope_err"]))
                                        for _, r in fg.iterrows()):
            continue  # the maxima do not determine the lines (FLAT_RULE): every map cell instead
        sa = float(fg[fg["x"] == "a"]["rel_scatter"].iloc[0])
        saw = float(fg[fg["x"] == "a_omega"]["rel_scatter"].iloc[0])
        line = fg[fg["x"] == "a_omega"].iloc[0]
        return [claim("lambda_scatter", "λ scales better with aω than with a (smaller variations)",
                      "smaller scatter about the line against aω (Figs. 11, 12)",
                      f"{GROUP_WORDS.get(grp, grp)} ({int(line['n'])} points): relative rms scatter about the line against a "
                      f"{F.num(sa)}, against aω {F.num(saw)}; line against aω: slope "
                      f"{F.pm(line['slope'], line['slope_err'])}, intercept {F.pm(line['intercept'], line['intercept_err'], 'd')}",
                      "agrees" if saw < sa else "differs",
                      "rms residual / mean λ of the least-squares lines (through the maxima if there are "
                      "at least min_points and both slopes lie more than 2σ from 0, else through every "
                      "map cell with β > 2σ)", "figures/lambda_fit.csv")]
    return []


# --------------------------------------------------------------------------- the exponential premise


def _where(c) -> str:
    """Where a set of map cells lies: their count by regime and their median Γ."""
    if not len(c):
        return "none"
    regs = ", ".join(f"{k} {int(v)}" for k, v in c["regime"].fillna("?").value_counts().items())
    return f"{len(c)} ({regs}; median Γ = {F.num(float(np.median(c['Gamma'].astype(float))))})"


def exponential_claims(ok, cells) -> list[dict]:
    """σᵢ ∝ exp(βz) over beads 3..N−2 as a model comparison, cell by cell (its representative run):
    ln σᵢ linear in z against a quadratic, by Δχ² and AIC (analysis.maps.compare_models); rigid
    blocks (σᵢ equal to round-off) are neither; the half-column β beside it; and the χ² test of the
    fit against the sampling errors of σᵢ."""
    rows = []
    del ok  # the cells carry every run the comparison needs (one per map cell)
    if cells is not None and len(cells) and "exp_model" in cells:
        c = cells[cells["status"] == "ok"]
        st = c["exp_model"].fillna("").astype(str)
        pref, curved, rej = (c[st == k] for k in (M.EXP_PREFERRED, M.EXP_CURVED, M.EXP_REJECTED))
        rigid = int((st == M.EXP_RIGID).sum())
        n = len(pref) + len(curved) + len(rej)
        if n:
            frac = len(pref) / n
            sig = significant_cells(c)
            h = sig["half_ratio"].astype(float).dropna() if sig is not None and "half_ratio" in sig else sig
            half = (f"; λ depends on which beads are fitted: over the {len(h)} cells with β > 2σ the lower half of "
                    f"beads 3..N−2 gives a β {F.num(float(np.median(h)))} times the upper half's (median), so λ "
                    "from the upper half is that factor larger" if h is not None and len(h) else "")
            rows.append(claim("exponential", "Near the surface the spread grows as exp(βz) (beads 3..N−2)",
                              "well approximated by an exponential (Sec. 3)",
                              f"the exponential is preferred (AIC) in {len(pref)} of {n} map cells "
                              f"({F.num(100 * frac, 2)} %): {_where(pref)}; a curved profile preferred in "
                              f"{_where(curved)}; the data reject the exponential (Δχ² > {F.num(M.REJECT_DCHI2, 3)}) in "
                              f"{_where(rej)}; {rigid} rigid-block cells (σᵢ equal to round-off) are neither" + half,
                              "agrees" if frac >= 0.9 else "differs",
                              "per map cell, ln σᵢ linear in z against a quadratic in z, weighted by the sampling errors: "
                              "the exponential is preferred where Δχ² ≤ 2 (AIC), rejected where Δχ² > χ²₁(99 %); agrees "
                              "when it is preferred in at least 90 % of the cells that are not rigid blocks",
                              "figures/beta_map_*.csv, figures/fit_quality.csv", frac))
    if cells is not None and len(cells) and "exp_p" in cells:
        c, acc, n_rigid = M.exp_chi2_tested(cells)  # the one count of the figure, this table and the README
        if len(c):
            good = int(acc.sum())
            frac = good / len(c)
            left_out = f"; {n_rigid} rigid-block cells (σᵢ equal over the column) not tested" if n_rigid else ""
            rows.append(claim("exponential_chi2", "σᵢ ∝ exp(βz) describes each map cell's profile within its "
                              "sampling errors (beads 3..N−2)", "well approximated by an exponential (Sec. 3)",
                              f"the χ² test accepts the exponential in {good} of {len(c)} map cells "
                              f"({F.num(100 * frac, 2)} %); median χ²/dof = {F.num(float(np.median(c['exp_chi2_red'])))}"
                              + left_out,
                              "agrees" if frac >= 0.9 else "differs",
                              f"χ² of ln σᵢ about the fitted line with each bead's sampling error, p ≥ {M.EXP_P_MIN} "
                              "accepts; agrees when at least 90 % of the cells are accepted",
                              "figures/beta_map_*.csv, figures/fit_quality.png", frac))
    return rows


# --------------------------------------------------------------------------- LAMMPS cross-check


def crosscheck_claims(cross) -> list[dict]:
    """LAMMPS (soft spheres) against the reference solver (hard spheres): β and the whole σ profile."""
    rows = []
    if cross is None or not len(cross):
        return rows
    for _, r in cross.iterrows():
        if r.get("reference_status") != "ok" or r.get("lammps_status") != "ok":
            continue
        name = F.scene_name(int(r["N"]), r["e"], r["e_wall"], r["omega"], r["a"])
        pid = f"{float(r['omega']):g}_{float(r['a']):g}"
        z = float(r.get("z_score", math.nan))
        zdof = float(r.get("z_dof", 2 * BLOCK_DOF))
        zdof = zdof if zdof > 0 else 2 * BLOCK_DOF  # NaN: a table older than issue 31
        if np.isfinite(z):
            k2 = k_sigma(2.0, zdof)
            rows.append(claim(f"crosscheck_beta_{pid}", f"LAMMPS gives the reference solver's β ({name})",
                              "(not in the paper: a check of our two solvers)",
                              f"β = {F.pm(r['reference_beta'], r['reference_beta_err'])} / d (reference), "
                              f"{F.pm(r['lammps_beta'], r['lammps_beta_err'])} / d (LAMMPS, kn = {F.num(r['lammps_kn'])}); "
                              f"z = {F.signed(z)}", "agrees" if abs(z) <= k2 else "differs",
                              f"|β(LAMMPS) − β(reference)| within 2σ of the combined errors ({k2:.2f} published "
                              f"errors: Student's t of the Welch–Satterthwaite {zdof:.3g} degrees of freedom, "
                              "analysis.inference.agreement)",
                              "figures/crosscheck.csv", z))
        p = float(r.get("profile_p", math.nan))
        if np.isfinite(p):
            rows.append(claim(f"crosscheck_profile_{pid}", f"LAMMPS gives the reference solver's σᵢ profile, "
                              f"bead by bead ({name})", "(not in the paper: a check of our two solvers)",
                              f"χ² = {F.num(r['profile_chi2'])} over {int(r['profile_dof'])} beads "
                              f"(p = {F.num(p, 2)}); largest difference at bead {int(r['worst_bead'])} "
                              f"({F.signed(r['worst_z'], 1)} errors); top bead σ = "
                              f"{F.pm(r['reference_sigma_top'], r['reference_sigma_top_err'], 'd')} (reference), "
                              f"{F.pm(r['lammps_sigma_top'], r['lammps_sigma_top_err'], 'd')} (LAMMPS)",
                              "agrees" if p >= 0.01 else "differs",
                              "χ² = Σᵢ (σᵢ(LAMMPS) − σᵢ(reference))² / (combined error)² over all N beads; p ≥ 0.01 agrees",
                              "figures/crosscheck.csv, figures/crosscheck.png", p))
    return rows


def compare(scenes, maxima, fits, atlas, crosscheck, map_tables: dict) -> list[dict]:
    """The list of claim rows (see the module docstring), in the order of the paper."""
    import pandas as pd

    ref = scenes[scenes["solver"] == "reference"]
    ok = ref[ref["status"] == "ok"]
    mx = maxima if maxima is not None else pd.DataFrame()
    fits = fits if fits is not None else pd.DataFrame()
    tabs = [t for t in map_tables.values() if t is not None and len(t)] if map_tables else []
    cells = pd.concat(tabs, ignore_index=True) if tabs else None
    Ns = sorted({int(t["N"].iloc[0]) for t in tabs})
    return (fig3_claims(ok, atlas) + regular_claims(map_tables) + maxima_claims(mx, Ns)
            + lambda_point_claims(mx) + lambda_line_claims(fits) + lambda_scale_claims(cells)
            + lambda_scatter_claims(fits) + exponential_claims(ok, cells) + crosscheck_claims(crosscheck))
