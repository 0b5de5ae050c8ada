r"""The dispersion study's table: every point's measured lambda beside every prediction, verdicts.

Input: per-point summaries (``<point-id>/summary.json``, :mod:`analysis.studies.dispersion1.plan`).
Nothing is run here; a fresh clone rebuilds every table and figure from the committed summaries.

**Measured lambda.**  Per cell: the S(q) peak when :func:`analysis.quasi2d.ripple_measured`
(peak prominence >= 3 over the median of the searched band, pattern not flat, mode >= 2), with the
peak's own error (spectral resolution and block statistics, :mod:`analysis.cells.quasi2d.surface`).  Over the
seeds of one point (same N, omega, Gamma, W and knobs): the mean of the seeds that show a ripple,
with error sqrt(s^2 + <err^2>), s the standard deviation over those seeds (0 for one seed) and
<err^2> the mean squared peak error.  ``seeds_with_ripple`` says how many of the seeds that ran
show one.

**Predictions** (units d): the experimental relation at H = N d
(:mod:`analysis.cells.quasi2d.experiment`); 2 pi d/beta of the 1D column (reference solver with the
cluster regularization and with TC, 1D LAMMPS) and of the quasi-2D cell's own layers, each only
where **beta > 2 sigma_beta** (otherwise "no finite prediction": the column is rigid or its spread
does not grow); the paper's line -30.418 + 17.378 a omega where it is positive.

**Highest peak with n >= 2** (``lambda_peak_n2``, table column): W/n and S/median of the highest
mode n >= 2, a supplementary statistic added after the first cells showed a maximum of S at n = 1
with a second peak near the experimental wavelength.  It is reported, not used in any verdict.

**Verdict rule** (one per prediction and point): ``agrees`` when |lambda_m - lambda_p| <=
2 sqrt(sigma_m^2 + sigma_p^2); otherwise ``differs: x k`` with k = lambda_p / lambda_m; ``no
ripple`` when no seed shows a measured ripple; ``no prediction`` when the prediction is not finite.

**The same verdicts with the statistics of issue 31, post hoc** (``*_ph`` columns,
:mod:`analysis.inference`; the rules above are the pre-registered ones and stay reported).  An
independent review found that the pooling above counts each seed's noise twice (its "1σ" covers
92 % at two seeds) and that "beta > 2 sigma" and "within 2 sigma" ignore the errors' degrees of
freedom.  So, beside each pre-registered verdict: a cell's lambda error is its standard error
times Student's t of its Welch–Satterthwaite dof (the block error's n_blocks - 1 with the exact
resolution term, :func:`measured_dof`); a 2 pi/beta prediction is finite where beta is
significant at its record's dof (:func:`analysis.inference.significant`: 2.19 published errors
for 9 dof); seeds are pooled by :func:`analysis.inference.pool` (inverse-variance mean where they
agree, random effects where they scatter); agreement is :func:`analysis.inference.agree`.

**Scaling claims** (on all points with a measured ripple, robustness points excluded: each repeats
its base): for x in {a omega, Gamma, f sqrt(H/g)}, a weighted straight-line fit lambda = c0 + c1 x (a weighted mean when x takes one
value only) and its reduced chi^2 with its standard error sqrt(2/dof); the variable with the
smallest chi^2/dof collapses lambda best, and the difference counts only if it exceeds the sum of
the two standard errors.  **Saturation with N**: at the two largest N with a ripple (omega = 1,
Gamma = 3; at least 3 N with a ripple needed), ``saturates`` if lambda differs by <= 2 sigma,
``keeps growing`` if it grows by more.
**Onsets**: the lowest Gamma classified f/2 (f/4) on a pattern row, against the experimental range
(:data:`~analysis.cells.quasi2d.experiment.ONSET_F2`, ``ONSET_F4``), ``agrees`` when it lies within the
range widened by the row's Gamma step below and above.  Given for each of the two pattern rules
(:data:`PATTERN_RULES`): rule 1, the correlations of the whole relief, fixed before the runs;
rule 2, the same correlations on the relief band-passed around the S(q) peak
(:func:`analysis.cells.quasi2d.surface.classify_pattern_band`), added after the first cells showed that
saltating beads decorrelate the whole relief.  Rule 2 (``pattern_band``) and the saturation
check (``saturation``) are computed from each cell's stored stroboscope
(:mod:`analysis.studies.dispersion1.robustness`), so committed cells are reclassified without rerunning.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np
from analysis import inference as inf
from analysis import paper as _paper
from analysis.beta import record_dof
from analysis.cells.quasi2d.experiment import MIN_WAVELENGTHS, ONSET_F2, ONSET_F4

#: prediction key -> label (the order of the table's columns)
PREDICTIONS = {
    "exp": "experimental relation",
    "ref_cluster": "1D reference (cluster)",
    "ref_tc": "1D reference (TC)",
    "lammps_1d": "1D LAMMPS",
    "layers": "quasi-2D layers",
    "paper": "paper's line",
}
BETA_SIGMAS = 2.0
AGREE_SIGMAS = 2.0


def load_summaries(dirs, refused: list | None = None) -> list[dict]:
    """The cells' summaries, read bounded and checked (analysis.studyfiles: a damaged summary, or
    one whose id is not its folder's name, or an id given twice, is left out, said in one line on
    stderr, and added to ``refused`` when given)."""
    import sys

    from analysis.studyfiles import StudyFileError, read_summary

    out, seen = [], set()
    for d in dirs:
        path = Path(d) / "summary.json"
        if path.exists() or path.is_symlink():
            try:
                s = read_summary(path, Path(d).name)
                if s["id"] in seen:
                    raise StudyFileError(path, f"cell {s['id']!r} given twice")
            except StudyFileError as exc:
                print(f"cell {Path(d).name} left out: {exc}", file=sys.stderr)
                if refused is not None:
                    refused.append(str(exc))
                continue
            seen.add(s["id"])
            s["_dir"] = str(Path(d))
            out.append(s)
    return out


def finite_beta(entry: dict | None) -> tuple[float | None, float | None, str]:
    """(lambda, err, note) of a 2 pi/beta prediction: finite only where beta > 2 sigma."""
    if not entry:
        return None, None, "not run"
    if entry.get("status", "ok") != "ok":
        return None, None, entry.get("status", "failed")
    beta = entry.get("beta")
    err = entry.get("beta_total_err") if entry.get("beta_total_err") is not None else entry.get("beta_err")
    if beta is None or not math.isfinite(beta):
        return None, None, "no beta"
    if not (beta > 0 and (err is None or beta > BETA_SIGMAS * err)):
        return None, None, "beta not > 2 sigma"
    lam = 2.0 * math.pi / beta
    lam_err = lam * (err / beta) if err is not None else None
    return lam, lam_err, "ok"


def finite_beta_post_hoc(entry: dict | None) -> tuple[float | None, float | None, float, str]:
    """(lambda, published err, dof, note) of a 2 pi/beta prediction by the issue-31 rule (module
    docstring): finite only where beta is significant at the record's dof."""
    lam, err, note = finite_beta(entry)
    if note not in ("ok", "beta not > 2 sigma"):
        return None, None, math.inf, note
    beta = entry["beta"]
    e = entry.get("beta_total_err") if entry.get("beta_total_err") is not None else entry.get("beta_err")
    dof = record_dof(entry)
    if e is None or not inf.significant(beta, e, dof):
        return None, None, dof, "beta not > 2 sigma (Student-t)"
    lam = 2.0 * math.pi / beta
    return lam, lam * e / beta, dof, "ok"


def predictions_post_hoc(s: dict) -> dict[str, tuple[float | None, float | None, float, str]]:
    """Every prediction of one cell summary by the issue-31 rules: key -> (lambda, err, dof, note);
    the experimental relation and the paper's line are exact (dof inf)."""
    pre = predictions(s)
    pred = s.get("predictions") or {}
    out = {k: (v[0], v[1], math.inf, v[2]) for k, v in pre.items() if k in ("exp", "paper")}
    for key, entry in (("ref_cluster", pred.get("reference_cluster")), ("ref_tc", pred.get("reference_tc")),
                       ("lammps_1d", pred.get("lammps_1d"))):
        out[key] = finite_beta_post_hoc(entry)
    out["layers"] = (finite_beta_post_hoc(s.get("layers")) if s.get("status") == "ok"
                     else (None, None, math.inf, "failed"))
    return {k: out[k] for k in PREDICTIONS}


def measured_dof(s: dict) -> float:
    """The dof of a cell's lambda error sqrt(stat^2 + res^2) (:mod:`analysis.surface`):
    Welch–Satterthwaite of the block error (n_blocks - 1 dof, n_blocks = min(10, strobes / 2)) and
    the exact resolution term; inf without a block error."""
    surf = s.get("surface") or {}
    st, res = surf.get("lambda_stat_err"), surf.get("lambda_res_err") or 0.0
    nb = min(10, int(surf.get("n_strobes") or 0) // 2)
    if st is None or nb < 2:
        return math.inf
    return inf.welch_dof([st * st, res * res], [nb - 1, math.inf])


def verdict_post_hoc(lam, err, dof, lp, ep, dofp) -> str:
    """The verdict rule with :func:`analysis.inference.agree` (errors published at their dof)."""
    if lam is None:
        return "no ripple"
    if lp is None:
        return "no prediction"
    if inf.agree(lam, err or 0.0, dof, lp, ep or 0.0, dofp):
        return "agrees"
    return f"differs: × {lp / lam:.2g}"


def predictions(s: dict) -> dict[str, tuple[float | None, float | None, str]]:
    """Every prediction of one cell summary: key -> (lambda, err, note)."""
    p = s["params"]
    pred = s.get("predictions") or {}
    paper = _paper.paper_lambda(p["a"] * p["omega"])
    return {
        "exp": (p["lambda_exp"], 0.0, "ok"),
        "ref_cluster": finite_beta(pred.get("reference_cluster")),
        "ref_tc": finite_beta(pred.get("reference_tc")),
        "lammps_1d": finite_beta(pred.get("lammps_1d")),
        "layers": finite_beta(s.get("layers")) if s.get("status") == "ok" else (None, None, "failed"),
        "paper": (paper, 0.0, "ok") if paper > 0 else (None, None, "line <= 0"),
    }


def verdict(lam: float | None, err: float | None, lp: float | None, ep: float | None) -> str:
    """The verdict rule of the module docstring."""
    if lam is None:
        return "no ripple"
    if lp is None:
        return "no prediction"
    sig = math.hypot(err or 0.0, ep or 0.0)
    if abs(lam - lp) <= AGREE_SIGMAS * sig:
        return "agrees"
    return f"differs: × {lp / lam:.2g}"


# --------------------------------------------------------------------------- per cell


def second_peak(s: dict) -> tuple[float | None, float | None]:
    """(W/n, S/median) of the highest S(q) mode with n >= 2: a supplementary statistic (not the
    measured lambda, whose rule is above), for cells whose maximum of S is the n = 1 mode."""
    sq = s.get("sq") or {}
    if not sq.get("n") or not sq.get("median"):
        return None, None
    n, S, lam = (np.asarray(sq[k], dtype=float) for k in ("n", "S", "lambda"))
    sel = n >= 2
    if not sel.any():
        return None, None
    k = int(np.argmax(S[sel]))
    return float(lam[sel][k]), float(S[sel][k] / sq["median"])


def cell_row(s: dict) -> dict:
    """One row of dispersion.csv: one cell (one seed)."""
    p = s["params"]
    surf_ = s.get("surface") or {}
    cost = s.get("cost") or {}
    row = {
        "id": s["id"], "group": group_key(s), "row": s["row"], "status": s["status"],
        "reason": s.get("reason") or "", "omega": p["omega"], "gamma": p["gamma"], "a": p["a"],
        "a_omega": p["a_omega"], "N": p["N"], "H": p["H"], "f_sqrt_H": p["f_sqrt_H"],
        "width": p["width"], "seed": p["seed"], "kn": p["kn"], "dt_fraction": p["dt_fraction"],
        "mu": p["mu"], "changed": ",".join(p.get("changed") or []), "narrow": p["narrow"],
        "wavelengths_in_cell": p["width"] / p["lambda_exp"],
        "pattern": s.get("pattern"), "ripple": s.get("ripple"),
        "pattern_robust": (s.get("surface_robust") or {}).get("pattern"),
        "lambda_peak_robust": (s.get("surface_robust") or {}).get("lambda"),
        "prominence_robust": (s.get("surface_robust") or {}).get("prominence"),
        "lambda_measured": s.get("lambda_measured"), "lambda_measured_err": s.get("lambda_measured_err"),
        "lambda_peak": s.get("lambda_peak"), "prominence": surf_.get("prominence"),
        "mode": surf_.get("mode"), "amplitude": surf_.get("amplitude"),
        "lambda_peak_n2": second_peak(s)[0], "prominence_peak_n2": second_peak(s)[1],
        "corr1": surf_.get("corr1"), "corr2": surf_.get("corr2"), "corr4": surf_.get("corr4"),
    }
    for key, (lam, err, note) in predictions(s).items():
        row[f"lambda_{key}"] = lam
        row[f"lambda_{key}_err"] = err
        row[f"{key}_note"] = note
        row[f"verdict_{key}"] = verdict(s.get("lambda_measured"), s.get("lambda_measured_err"), lam, err)
    dof = measured_dof(s)
    se = s.get("lambda_measured_err")
    row.update(lambda_measured_dof=dof,
               lambda_measured_err_ph=inf.t_factor(dof) * se if se is not None else None)
    for key, (lam, err, pdof, note) in predictions_post_hoc(s).items():
        row[f"lambda_{key}_ph"], row[f"lambda_{key}_ph_err"], row[f"lambda_{key}_ph_dof"] = lam, err, pdof
        row[f"verdict_{key}_ph"] = verdict_post_hoc(s.get("lambda_measured"), row["lambda_measured_err_ph"],
                                                    dof, lam, err, pdof)
    row.update(wall_seconds=cost.get("wall_seconds"), ranks=cost.get("nprocs"),
               bead_steps=cost.get("bead_steps"), nbeads=cost.get("nbeads"),
               commit=s.get("commit"))
    return row


def group_key(s: dict) -> str:
    """The point without its seed (seeds of one point are pooled)."""
    p = s["params"]
    return s["id"].replace(f"_s{p['seed']}", "", 1)


# --------------------------------------------------------------------------- per point (seeds pooled)


def pool_seeds(vals) -> tuple[float | None, float | None]:
    """(mean, sqrt(s^2 + <err^2>)) of (value, err) pairs over the seeds of one point, s the
    standard deviation over the seeds (0 for one seed), a missing err counted 0; (None, None)
    for no pair.  The module docstring's rule for lambda and for the cell's own predictions."""
    vals = list(vals)
    if not vals:
        return None, None
    a = np.array([v for v, _ in vals], dtype=float)
    errs = np.array([e or 0.0 for _, e in vals], dtype=float)
    spread = float(np.std(a, ddof=1)) if len(a) > 1 else 0.0
    return float(a.mean()), float(math.sqrt(spread ** 2 + np.mean(errs ** 2)))


def pool_post_hoc(vals) -> inf.Pooled | None:
    """(value, published err, dof) triples over the seeds of one point pooled by
    :func:`analysis.inference.pool` (the issue-31 rule, module docstring); None for no triple."""
    vals = list(vals)
    if not vals:
        return None
    return inf.pool([v for v, _, _ in vals], [e for _, e, _ in vals], [d for _, _, d in vals])


def _post_hoc_columns(g: dict, ok: list[dict], rip: list[dict]) -> None:
    """The point's ``*_ph`` columns: lambda pooled and every verdict by the issue-31 rules."""
    p = pool_post_hoc((r["lambda_measured"], r["lambda_measured_err_ph"], r["lambda_measured_dof"])
                      for r in rip)
    lam, err, dof = (p.value, p.err, p.dof) if p else (None, None, math.inf)
    g.update(lambda_measured_ph=lam, lambda_measured_ph_err=err, lambda_measured_ph_dof=dof,
             pool_method_ph=p.method if p else "")
    for pk in PREDICTIONS:
        vals = [(r[f"lambda_{pk}_ph"], r[f"lambda_{pk}_ph_err"], r[f"lambda_{pk}_ph_dof"]) for r in ok
                if r[f"lambda_{pk}_ph"] is not None]
        if pk != "layers" and vals:
            lp, ep, dp = vals[0]  # the same for every seed of the point
        else:
            q = pool_post_hoc(vals)
            lp, ep, dp = (q.value, q.err, q.dof) if q else (None, None, math.inf)
        g[f"lambda_{pk}_ph"], g[f"lambda_{pk}_ph_err"], g[f"lambda_{pk}_ph_dof"] = lp, ep, dp
        g[f"verdict_{pk}_ph"] = verdict_post_hoc(lam, err, dof, lp, ep, dp) if ok else "failed"


def group_rows(cells: list[dict]) -> list[dict]:
    """One row per point: seeds pooled as the module docstring says."""
    by = defaultdict(list)
    for r in cells:
        by[r["group"]].append(r)
    out = []
    for key, rs in by.items():
        ok = [r for r in rs if r["status"] == "ok"]
        rip = [r for r in ok if r["lambda_measured"] is not None]
        lam, err = pool_seeds((r["lambda_measured"], r["lambda_measured_err"]) for r in rip)
        first = rs[0]
        patterns = sorted({r["pattern"] for r in ok if r["pattern"]})
        robust = sorted({r["pattern_robust"] for r in ok if r.get("pattern_robust")})
        band = [r.get("pattern_band") for r in ok if r.get("pattern_band")]
        sat = [r["saturation"] for r in ok if r.get("saturation")]
        g = {k: first[k] for k in ("row", "omega", "gamma", "a", "a_omega", "N", "H", "f_sqrt_H",
                                   "width", "kn", "dt_fraction", "mu", "changed", "narrow",
                                   "wavelengths_in_cell")}
        g.update(group=key, seeds=",".join(str(r["seed"]) for r in sorted(rs, key=lambda r: r["seed"])),
                 seeds_ok=len(ok), seeds_failed=len(rs) - len(ok), seeds_with_ripple=len(rip),
                 failed_reasons="; ".join(r["reason"] for r in rs if r["status"] != "ok"),
                 pattern="/".join(patterns) if len(patterns) == 1 else
                 ", ".join(f"{p} ({sum(r['pattern'] == p for r in ok)})" for p in patterns),
                 pattern_robust="/".join(robust), pattern_band=_pooled(band),
                 saturation=_pooled(sat),
                 peak_n2=", ".join(f"{r['lambda_peak_n2']:.3g} ({r['prominence_peak_n2']:.2g}×)"
                                   for r in ok if r.get("lambda_peak_n2") is not None),
                 lambda_measured=lam, lambda_measured_err=err,
                 ripple_min_mode=min((int(r["mode"]) for r in rip if r.get("mode")), default=None),
                 wall_seconds=sum(r["wall_seconds"] or 0.0 for r in rs),
                 bead_steps=sum(r["bead_steps"] or 0 for r in rs))
        for pk in PREDICTIONS:
            vals = [(r[f"lambda_{pk}"], r[f"lambda_{pk}_err"]) for r in ok if r[f"lambda_{pk}"] is not None]
            if pk in ("exp", "paper", "ref_cluster", "ref_tc", "lammps_1d") and vals:
                lp, ep = vals[0]  # the same for every seed of the point
            else:
                lp, ep = pool_seeds(vals)
            g[f"lambda_{pk}"], g[f"lambda_{pk}_err"] = lp, ep
            g[f"verdict_{pk}"] = verdict(lam, err, lp, ep) if ok else "failed"
        _post_hoc_columns(g, ok, rip)
        out.append(g)
    return sorted(out, key=lambda g: (_ROW_ORDER.get(g["row"], 9), g["N"], g["omega"], g["gamma"],
                                      g["width"], g["changed"]))


def _pooled(names: list[str]) -> str:
    """One name when every seed agrees, else each name with its count ('' for none)."""
    kinds = sorted(set(names))
    if len(kinds) <= 1:
        return kinds[0] if kinds else ""
    return ", ".join(f"{k} ({names.count(k)})" for k in kinds)


_ROW_ORDER = {"f": 0, "N": 1, "pattern": 2, "robust": 3}


# --------------------------------------------------------------------------- claims


def fit_chi2(x, y, e) -> tuple[float, int]:
    """Reduced chi^2 and dof of a weighted line (or mean, for one distinct x) through (x, y +- e)."""
    x, y, e = (np.asarray(v, dtype=float) for v in (x, y, e))
    w = 1.0 / np.maximum(e, 1e-9) ** 2
    if len(np.unique(x)) >= 2:
        A = np.vstack([np.ones_like(x), x]).T
        coef = np.linalg.lstsq(A * np.sqrt(w)[:, None], y * np.sqrt(w), rcond=None)[0]
        model, npar = A @ coef, 2
    else:
        model, npar = np.full_like(y, np.sum(w * y) / np.sum(w)), 1
    dof = len(y) - npar
    chi2 = float(np.sum(w * (y - model) ** 2))
    return (chi2 / dof if dof > 0 else math.nan), dof


def decides(res: dict, best: str) -> str:
    """Does the smallest chi^2/dof beat the next one by more than the sum of their standard
    errors sqrt(2/dof) (the rule of the module docstring)?"""
    others = sorted((c, d, k) for k, (c, d) in res.items() if k != best and math.isfinite(c))
    cb, db = res[best]
    if not others or db <= 0 or not math.isfinite(cb):
        return ""
    c2, d2, k2 = others[0]
    tol = math.sqrt(2 / db) + (math.sqrt(2 / d2) if d2 > 0 else math.inf)
    word = f"{best} fits better" if c2 - cb > tol else f"{best} and {k2} fit alike"
    return (f"; next {k2}, by {c2 - cb:.2g} against the sum of the standard errors {tol:.2g}: "
            f"{word}")


def _no_line_fits(res: dict, best: str) -> str:
    """A sentence when even the best variable's straight line misses the points: its χ²/dof is
    more than 2 standard errors √(2/dof) above 1."""
    cb, db = res[best]
    if db > 0 and math.isfinite(cb) and cb - 1 > 2 * math.sqrt(2 / db):
        return (f" Even so, no straight line fits within the errors (χ²/dof = {cb:.3g} ≫ 1), so the "
                "scaling variable is not settled.")
    return ""


def _collapse(rip: list[dict], what: str) -> str:
    """The collapse line: weighted line fits of lambda on a omega, Gamma and f sqrt(H/g)."""
    if len(rip) < 3:
        return (f"Collapse of λ (aω vs Γ vs f√(H/g)) over {what}: not tested, "
                f"{len(rip)} point(s), 3 needed.")
    x = {"aω": [g["a_omega"] for g in rip], "Γ": [g["gamma"] for g in rip],
         "f√(H/g)": [g["f_sqrt_H"] for g in rip]}
    y = [g["lambda_measured"] for g in rip]
    e = [g["lambda_measured_err"] or 1.0 for g in rip]
    res = {k: fit_chi2(v, y, e) for k, v in x.items()}
    parts = [f"{k}: χ²/dof = {c:.3g} ± {math.sqrt(2 / d) if d > 0 else math.nan:.2g} "
             f"({d} dof)" for k, (c, d) in res.items()]
    best = min(res, key=lambda k: res[k][0] if math.isfinite(res[k][0]) else math.inf)
    return (f"Collapse of λ over {len(rip)} {what}: " + "; ".join(parts)
            + f". Smallest: {best}" + decides(res, best) + "." + _no_line_fits(res, best))


def scaling_claims(groups: list[dict]) -> list[str]:
    """Lines of text: which variable collapses lambda best; saturation with N; onsets."""
    lines = []
    rip = [g for g in groups if g["lambda_measured"] is not None and not g["changed"]
           and g["row"] != "robust"]  # a robustness point repeats its base: not a new point
    lines.append(_collapse(rip, "ripple points"))
    # added after seeing the data: a peak at mode n < 5 has fewer than 5 wavelengths in the cell
    resolved = [g for g in rip if (g.get("ripple_min_mode") or 0) >= MIN_WAVELENGTHS]
    if len(resolved) < len(rip):
        lines.append(_collapse(resolved, f"ripple points with the peak at mode ≥ "
                                         f"{MIN_WAVELENGTHS} (restriction added after seeing the data)"))
    nrow = sorted((g for g in rip if g["omega"] == 1.0 and g["gamma"] == 3.0), key=lambda g: g["N"])
    if len({g["N"] for g in nrow}) >= 3:
        a, b = nrow[-2], nrow[-1]
        d = b["lambda_measured"] - a["lambda_measured"]
        sig = math.hypot(a["lambda_measured_err"] or 0.0, b["lambda_measured_err"] or 0.0)
        word = "saturates" if abs(d) <= AGREE_SIGMAS * sig else ("keeps growing" if d > 0 else "falls")
        lines.append(f"λ(N) between N = {a['N']} and {b['N']}: {d:+.3g} ± {sig:.2g} d: {word}.")
    else:
        lines.append(f"λ(N) saturation: not tested, {len({g['N'] for g in nrow})} N with a "
                     "ripple at ω = 1, Γ = 3 (3 needed: growth below, then the two largest).")
    lines += onsets(groups)
    lines += post_hoc_lines(groups)
    return lines


def post_hoc_lines(groups: list[dict]) -> list[str]:
    """The points whose λ or verdicts change with the issue-31 statistics (module docstring), the
    pre-registered value beside each; one line when none changes."""
    out, changed = [], 0
    for g in groups:
        diffs = [f"{PREDICTIONS[k]}: {g[f'verdict_{k}_ph']} (pre-registered: {g[f'verdict_{k}']})"
                 for k in PREDICTIONS if _word(g[f"verdict_{k}_ph"]) != _word(g[f"verdict_{k}"])]
        multi = g["lambda_measured"] is not None and g["seeds_with_ripple"] > 1
        if not diffs and not multi:
            continue
        changed += bool(diffs)
        lam = (f"λ = {_fmt(g['lambda_measured_ph'], g['lambda_measured_ph_err'])} d "
               f"({g['pool_method_ph']}, {_dof(g['lambda_measured_ph_dof'])}; pre-registered pooling: "
               f"{_fmt(g['lambda_measured'], g['lambda_measured_err'])} d)"
               if g["lambda_measured"] is not None else "no ripple")
        out.append(f"Post hoc, issue-31 statistics: `{g['group']}`: {lam}; "
                   + ("; ".join(diffs) if diffs else "every verdict word as pre-registered") + ".")
    head = (f"Post hoc, issue-31 statistics (seeds pooled by analysis.inference.pool, Student-t at each "
            f"error's dof; the verdicts above are the pre-registered ones): {changed} of {len(groups)} "
            "points change a verdict" + (":" if out else "."))
    return [head] + out


def _word(v: str) -> str:
    """A verdict without its factor ('differs: × 2.7' -> 'differs')."""
    return v.split(":")[0]


def _dof(d) -> str:
    return "Gaussian" if d is None or not math.isfinite(d) or d > 1000 else f"{d:.2g} dof"


#: the two pattern rules: key in the rows -> label (rule 2 was added after seeing the data)
PATTERN_RULES = {"pattern": "rule 1 (whole relief)",
                 "pattern_band": "rule 2 (band-passed relief, added after seeing the data)"}


def onsets(groups: list[dict]) -> list[str]:
    """The onset lines of the module docstring, for each pattern rule."""
    return [line for key, label in PATTERN_RULES.items() for line in _onsets(groups, key, label)]


def _onsets(groups: list[dict], key: str = "pattern", label: str = "") -> list[str]:
    out = []
    pre = f"{label}: " if label else ""
    pat = [g for g in groups if g["row"] == "pattern" or (g["row"] == "f" and not g["changed"])]
    for omega in sorted({g["omega"] for g in pat if g["row"] == "pattern"}):
        gs = sorted((g for g in pat if g["omega"] == omega and g["N"] == 10), key=lambda g: g["gamma"])
        if not gs:
            continue
        step = min(np.diff([g["gamma"] for g in gs])) if len(gs) > 1 else 0.5
        seen = ", ".join(f"{g['gamma']:g}: {g.get(key) or '–'}" for g in gs)
        for name, rng in (("f/2", ONSET_F2), ("f/4", ONSET_F4)):
            hit = [g["gamma"] for g in gs if name in (g.get(key) or "")]
            if hit:
                on = hit[0]
                ok = rng[0] - step <= on <= rng[1] + step
                out.append(f"{pre}ω = {omega:g}: {name} onset at Γ = {on:g} (experiment "
                           f"{rng[0]:g}–{rng[1]:g}; cells {seen}): {'agrees' if ok else 'differs'}.")
            else:
                out.append(f"{pre}ω = {omega:g}: no {name} cell among Γ = {seen}.")
    return out


# --------------------------------------------------------------------------- writing


def _fmt(v, err=None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if err:
        return f"{v:.3g} ± {err:.2g}"
    return f"{v:.3g}"


def _sat(word: str | None) -> str:
    return {"saturated": "yes", "not saturated": "**no**", None: "–", "": "–"}.get(word, word)


def table_markdown(groups: list[dict]) -> str:
    head = ["ω", "Γ", "N", "W (d)", "seeds", "pattern rule 1", "pattern rule 2 (band, post hoc)",
            "saturated", "λ measured (d)",
            "highest peak n ≥ 2 (d, × median S)", "λ exp. (d)",
            "2πd/β 1D ref. cluster", "2πd/β 1D ref. TC", "2πd/β 1D LAMMPS", "2πd/β layers",
            "paper's line", "verdicts (exp / cluster / TC / LAMMPS / layers / paper)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in groups:
        knobs = " (" + ", ".join(f"{k} = {g[k]:g}" for k in g["changed"].split(",")) \
            + ")" if g["changed"] else ""
        W = f"{g['width']:g}" + (" (narrow)" if g["narrow"] else "")
        seeds = f"{g['seeds']}" + (f", {g['seeds_failed']} failed" if g["seeds_failed"] else "")
        lam = _fmt(g["lambda_measured"], g["lambda_measured_err"])
        if g["lambda_measured"] is not None and g["seeds_ok"] > 1:
            lam += f" ({g['seeds_with_ripple']}/{g['seeds_ok']} seeds)"
        if g.get("ripple_min_mode") and g["ripple_min_mode"] < MIN_WAVELENGTHS:
            lam += f" (mode {g['ripple_min_mode']} < {MIN_WAVELENGTHS})"
        pat = g["pattern"] or ("failed" if g["seeds_failed"] else "–")
        if g.get("pattern_robust") and g["pattern_robust"] != g["pattern"]:
            pat += f" ({g['pattern_robust']} by the 3rd-highest bead)"
        cells = [f"{g['omega']:g}", f"{g['gamma']:g}", f"{g['N']}{knobs}", W, seeds, pat,
                 g.get("pattern_band") or "–", _sat(g.get("saturation")), lam,
                 g.get("peak_n2") or "–"]
        cells += [_fmt(g[f"lambda_{k}"], g[f"lambda_{k}_err"]) for k in PREDICTIONS]
        cells.append(" / ".join(g[f"verdict_{k}"] for k in PREDICTIONS))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines + settings_note(groups)) + "\n"


def settings_note(groups: list[dict]) -> list[str]:
    """A line under the table when its points (robustness knobs aside) ran at different settings."""
    by = defaultdict(list)
    for g in groups:
        if not g["changed"]:
            by[(g["kn"], g["dt_fraction"])].append(g)
    if len(by) < 2:
        return []
    parts = [f"kn = {kn:g}, dt_fraction = {dtf:g}: {len(gs)} points" for (kn, dtf), gs in
             sorted(by.items(), key=lambda kv: -len(kv[1]))]
    return ["", "**This table mixes settings** (quasi-2D cost default, issue 23): " +
            "; ".join(parts) + "."]
