"""Errors against the best answer, ladder convergence, the reference method, the Pareto front.

Stage 3 of the accuracy study (definitions in :mod:`analysis.studies.accuracy`).
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

import numpy as np

from analysis.beta import fit_range
from analysis.errors import AnalysisError
from analysis.studies.accuracy.text import fmt, pct


def _arr(x):
    return np.asarray(x if x is not None else [], dtype=float)


def compare(row: Mapping, best: Mapping, criteria: Mapping) -> dict:
    """Errors of ``row`` against ``best`` and whether it reaches it (see the module docstring)."""
    rel_tol, ns, bz = criteria["rel_tol"], criteria["n_sigma"], criteria["beta_zero"]
    out = {k: math.nan for k in ("beta_diff", "beta_floor", "beta_rel_err", "beta_rel_floor",
                                 "sigma_rms", "sigma_floor", "primary_error", "primary_floor")}
    out.update(beta_best=best.get("beta"), beta_se_best=best.get("beta_se"), beta_resolved=None,
               beta_tol_abs=None,
               reach_beta=None, reach_sigma=None, reach=None, criterion=None)
    if row.get("status") not in ("ok", "partial") or best.get("sigma") is None or row.get("sigma") is None:
        return out
    s, sb = _arr(row["sigma"]), _arr(best["sigma"])
    se, seb = _arr(row.get("sigma_se")), _arr(best.get("sigma_se"))
    se = np.where(np.isfinite(se), se, 0.0) if se.size == s.size else np.zeros_like(s)
    seb = np.where(np.isfinite(seb), seb, 0.0) if seb.size == sb.size else np.zeros_like(sb)
    if s.shape == sb.shape and np.all(sb > 0):
        out["sigma_rms"] = float(np.sqrt(np.mean((s / sb - 1.0) ** 2)))
        out["sigma_floor"] = float(np.sqrt(np.mean((se**2 + seb**2) / sb**2)))
        out["reach_sigma"] = bool(out["sigma_rms"] <= max(rel_tol, ns * out["sigma_floor"]))
    b, bb = row.get("beta"), best.get("beta")
    if b is None or bb is None:
        out["criterion"] = "sigma"
        out["reach"] = out["reach_sigma"]
        out["primary_error"], out["primary_floor"] = out["sigma_rms"], out["sigma_floor"]
        return out
    bse = row.get("beta_se")
    bse = bse if bse is not None and math.isfinite(bse) else 0.0
    bbse = best.get("beta_se")
    bbse = bbse if bbse is not None and math.isfinite(bbse) else 0.0
    diff = float(b - bb)
    floor = math.hypot(bse, bbse)
    resolved = abs(bb) > max(bz, ns * bbse)
    out.update(beta_diff=diff, beta_floor=floor, beta_resolved=bool(resolved))
    if resolved:
        out["beta_rel_err"] = abs(diff) / abs(bb)
        out["beta_rel_floor"] = floor / abs(bb)
        out["reach_beta"] = bool(abs(diff) <= max(rel_tol * abs(bb), ns * floor))
        out["criterion"] = "beta"
        out["reach"] = out["reach_beta"]
        out["primary_error"], out["primary_floor"] = out["beta_rel_err"], out["beta_rel_floor"]
    else:
        # beta_best = 0: the 2 % notion applied to the profile's shape -- ln sigma may change by
        # rel_tol across the fit range (height H_fit), i.e. |beta| <= rel_tol / H_fit
        tol = beta_tolerance_abs(best, rel_tol)
        out["beta_tol_abs"] = tol
        tol = tol if math.isfinite(tol) else 0.0
        out["reach_beta"] = bool(abs(diff) <= max(tol, ns * floor) + bz)
        out["criterion"] = "sigma (beta_best = 0)"
        out["reach"] = bool(out["reach_beta"] and bool(out["reach_sigma"]))
        out["primary_error"], out["primary_floor"] = out["sigma_rms"], out["sigma_floor"]
    return out


def beta_tolerance_abs(best: Mapping, rel_tol: float) -> float:
    """rel_tol / H_fit, H_fit = zbar_{N-2} - zbar_3 of the best answer (the height beta is fitted over)."""

    zb = _arr(best.get("zbar"))
    if zb.size < 6:
        return math.nan
    sl = fit_range(zb.size)
    h = float(zb[sl][-1] - zb[sl][0])
    return rel_tol / h if h > 0 else math.nan


def agrees(fine: Mapping, coarse: Mapping, criteria: Mapping) -> tuple[bool, dict]:
    """Do two measurements give one answer (``coarse`` judged against ``fine``)?  Both beta and sigma."""
    c = compare(coarse, fine, criteria)
    ok = bool(c["reach_beta"]) and bool(c["reach_sigma"])
    return ok, c


def ok_rows(rows: Iterable[Mapping]) -> list[Mapping]:
    return [r for r in rows if r.get("status") in ("ok", "partial") and r.get("sigma") is not None]


def ladder_convergence(rows: Sequence[Mapping], criteria: Mapping) -> dict:
    """Whether a ladder's two finest rungs that ran agree; the finest one is its answer."""
    good = sorted(ok_rows(rows), key=lambda r: tuple(r["setting"]["order"]))
    if not good:
        return {"converged": False, "finest": None, "previous": None, "reason": "no rung ran"}
    if len(good) < 2:
        return {"converged": False, "finest": good[-1], "previous": None,
                "reason": "only one rung ran: convergence cannot be judged"}
    ok, c = agrees(good[-1], good[-2], criteria)
    how = ""
    if ok:
        tight = (c["sigma_rms"] <= criteria["rel_tol"] and
                 (not c["beta_resolved"] or c["beta_rel_err"] <= criteria["rel_tol"]))
        how = "agree within the tolerance; " if tight else "agree only within the statistical floor; "
    reason = (f"{how}{good[-2]['setting']['label']} vs {good[-1]['setting']['label']}: "
              f"beta {fmt(good[-2].get('beta'))} vs {fmt(good[-1].get('beta'))} "
              f"(diff {fmt(c['beta_diff'])}, 2-sigma floor {fmt(2 * c['beta_floor'])}), "
              f"sigma rms {pct(c['sigma_rms'])} (floor {pct(c['sigma_floor'])})")
    return {"converged": ok, "finest": good[-1], "previous": good[-2], "reason": reason, "compare": c}


def choose_reference(ladders: Mapping[str, Sequence[Mapping]], order: Sequence[str],
                     criteria: Mapping) -> dict:
    """The reference method of a scene: the first converged ladder in ``order`` (see module doc)."""
    conv = {m: ladder_convergence(ladders.get(m, []), criteria) for m in order}
    for m in order:
        if conv[m]["converged"]:
            return {"method": m, "setting": conv[m]["finest"]["setting"], "converged": True,
                    "reason": (f"{m} is the first converged ladder in reference_order "
                               f"{list(order)}: {conv[m]['reason']}"),
                    "ladders": {k: _conv_brief(v) for k, v in conv.items()}}
    for m in order:
        if conv[m]["finest"] is not None:
            return {"method": m, "setting": conv[m]["finest"]["setting"], "converged": False,
                    "reason": (f"no reference ladder converged; {m} (first in reference_order) at its "
                               f"finest rung that ran: {conv[m]['reason']}"),
                    "ladders": {k: _conv_brief(v) for k, v in conv.items()}}
    raise AnalysisError("no reference-solver rung ran for this scene: nothing to compare against")


def _conv_brief(c: Mapping) -> dict:
    return {"converged": c["converged"], "reason": c["reason"],
            "finest": c["finest"]["setting"]["label"] if c["finest"] else None}


def pareto_front(cost: Sequence[float], error: Sequence[float]) -> np.ndarray:
    """Mask of the non-dominated points (minimize both): no other point is at most as costly and
    at most as wrong, and strictly better in one.  NaN points are never on the front."""
    c = np.asarray(cost, dtype=float)
    e = np.asarray(error, dtype=float)
    ok = np.isfinite(c) & np.isfinite(e)
    mask = np.zeros(c.size, dtype=bool)
    for i in np.nonzero(ok)[0]:
        dom = ok & (c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i]))
        mask[i] = not dom.any()
    return mask


