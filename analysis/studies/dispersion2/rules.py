r"""The second quasi-2D dispersion study's verdicts: the rules V1-V10 of
``docs/quasi2d/second_study.md`` ("Verdict rules for the new points"), fixed and committed
(50ad3fa) before the cells of the session that applied them ran.  Nothing runs here: the inputs
are the committed summaries of both studies and the first study's reclassification.

**Cells.**  The first study's cells enter through their reclassification
(``studies/quasi2d_dispersion2/reclassify/reclassify.json``, the top-bead surface, one stored
phase) with the predictions of their own summaries; the new cells through their summaries'
``detector`` block (half-density surface, 4 stored phases) and ``heights.npz``.

**V1** (:func:`cell_error`): sigma_cell = sqrt(sigma_Fisher^2 + s_phi^2), s_phi the sample
standard deviation of lambda over the stored phases whose verdict is f/2 with sigma/lambda < 0.25.

**V2** (:func:`pool`): a row is a cell with an f/2 verdict at mode >= 5; seeds of one point (same
study, N, omega, Gamma, W and knobs) pooled: mean, error sqrt(s^2 + <sigma_cell^2>).

**V3** (:func:`experimental`, :func:`agree`): |lambda_m - lambda_p| <= 2 sqrt(sigma_m^2 +
sigma_p^2); the experimental relation's sigma from its exponent +-0.03 (larger side), at
H = N d and at the packed depth H_p = N / n_rest (:func:`rest_density`).

**V4-V9**: :func:`follows`, :func:`exponent`, :func:`saturation`, :func:`undulation`,
:func:`f4_onset`, :func:`scaling`, each as the page states it.

Choices the rules leave open, made in this code after some new cells had been seen, and so
labelled **post hoc** wherever they are reported:

- *the cell of a point for V5 and V6*: per (N, omega) the widest point that is not on a
  robustness row (V5 says "the widest cell of each omega", V6 "not the 2W cells"; robustness
  rows repeat a base point, as in the first study's scaling rule), whether or not it has a row;
- *the first study's n_rest*: the rule's fall-back (the median of the new cells with the same N,
  else of all new cells) is used for every first-study cell, since none stored heights;
- *a row's λ must be determined*: σ_cell < 0.25 λ (one f/2 cell's peak fit gave σ = 600 λ);
- *equal widths* in both studies: the new study's cell is taken;
- *V5's error*: the verdict uses the fit's standard error from the weights (the rule's words);
  the error scaled by sqrt(chi2/dof) and its verdict are reported beside it;
- *the other reading of V5/V6*: the widest cell *with* a row of each omega (N), reported beside;
- *seen before*: the rules were written after the first study's cells and three new cells
  (``SEEN_BEFORE``) had been looked at; every verdict says how many of its points rest only on
  such cells (an independent review asked for this, after the rules).

**The same rules with the statistics of issue 31, post hoc** (``pool(cells, POST)``): an
independent review found that V2's pooling counts each seed's noise twice and that V3's "2σ"
ignores the errors' degrees of freedom.  Beside the pre-registered verdicts, which stay reported:
σ_cell is published at its Welch–Satterthwaite dof (:func:`cell_dof`: the Fisher error exact,
s_phi of phases - 1 dof), seeds are pooled by :func:`analysis.inference.pool`, the 2πd/β
predictions are finite where β is significant at its record's dof, and V3, V5, V6 and V7 compare
by :func:`analysis.inference.agree` (V5's scaled error at n - 2 dof, V6's ratio at the Welch dof
of its two points).

A point's predictions are pooled over its analysable seeds as the first study pools them, and its
n_rest is the median over them.  A new cell whose summary has no detector verdict is ``not
analysable``.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np

from analysis import inference as inf
from analysis.studies.dispersion1 import rules as col
from analysis.patterns import modes1d as det
from analysis.cells.quasi2d.experiment import EXP_A, EXP_B, EXP_EXPONENT, ONSET_F4, drive_frequency
from analysis.studyfiles import StudyFileError, read_json, read_summary

MIN_MODE = 5                 # V2
PHASE_REL_ERR = 0.25         # V1
EXP_EXPONENT_ERR = 0.03      # V3
REST_PERCENTILE = 95.0       # V3
HOLDS_EXP, FAILS_EXP, HOLDS_BETA = 0.8, 0.5, 0.2   # V4
BETA_KEYS = ("lammps_1d", "ref_tc", "layers")      # V4
F4_WIDEN = 0.5               # V8: the row's Gamma step
MIN_ONSET_CELLS = 3          # V8
DEPTHS = ("Nd", "packed")
#: the new cells published (and looked at) before the rules were written (50ad3fa); every cell
#: of the first study was seen too.  Verdicts say how many of their points rest on such cells.
SEEN_BEFORE = frozenset({"N7_w1_G3_W320_s1", "N10_w1.4_G3_W280_s1", "N10_w1.2_G3_W320_s1"})
#: the statistics of a set of points: the pre-registered rules, or those of issue 31 (post hoc)
PRE, POST = "pre-registered", "post hoc"


# --------------------------------------------------------------------------- V1, V3: one cell


def cell_error(det_block: dict) -> tuple[float | None, float, int]:
    """(sigma_cell, s_phi, phases used) of one new cell's detector block (V1)."""
    fisher = det_block.get("lambda_err")
    lams = [ph["lambda"] for ph in (det_block.get("phases") or {}).values()
            if ph.get("verdict") == "f/2" and ph.get("lambda") and ph.get("lambda_err") is not None
            and ph["lambda_err"] / ph["lambda"] < PHASE_REL_ERR]
    s_phi = float(np.std(lams, ddof=1)) if len(lams) >= 2 else 0.0
    if fisher is None:
        return None, s_phi, len(lams)
    return math.hypot(fisher, s_phi), s_phi, len(lams)


def rest_density(heights: str | Path) -> float:
    """n_rest (beads per d^2): the 95th percentile over the stored frames (all phases) of the
    detector's per-frame bulk density (V3)."""
    from analysis.studies.dispersion2.plan import load_heights

    H = load_heights(heights)
    rho = []
    for zs in H["zs"].values():
        rho.append(det.bulk_density(zs, H["width"] / zs.shape[1]))
    rho = np.concatenate(rho)
    rho = rho[np.isfinite(rho)]
    if rho.size == 0:
        raise ValueError(f"{heights}: no frame with a bulk density")
    return float(np.percentile(rho, REST_PERCENTILE))


def experimental(omega: float, H: float, exponent: float = EXP_EXPONENT) -> tuple[float, float]:
    """(lambda_exp, sigma from the exponent +-0.03, the larger side) at depth H (V3)."""
    x = drive_frequency(omega) * math.sqrt(H)

    def lam(p):
        return H * (EXP_A + EXP_B * x ** (-p))

    l0 = lam(exponent)
    return l0, max(abs(lam(exponent + EXP_EXPONENT_ERR) - l0), abs(lam(exponent - EXP_EXPONENT_ERR) - l0))


def agree(lam, err, lp, ep, dof=None, dofp=math.inf) -> bool | None:
    """V3: None when either side is missing.  With ``dof`` (the post hoc statistics): the errors are
    published at dof and dofp, compared by :func:`analysis.inference.agree`."""
    if lam is None or lp is None:
        return None
    if dof is not None:
        return inf.agree(lam, err or 0.0, dof, lp, ep or 0.0, dofp)
    return abs(lam - lp) <= col.AGREE_SIGMAS * math.hypot(err or 0.0, ep or 0.0)


def cell_dof(c: dict) -> float:
    """The dof of σ_cell = sqrt(σ_Fisher² + s_phi²) (V1): Welch–Satterthwaite of the Fisher error
    (asymptotic: exact) and s_phi (phases used - 1 dof); inf with fewer than two phases."""
    nph, sp = c.get("phases_used") or 0, c.get("s_phi") or 0.0
    if nph < 2 or sp == 0:
        return math.inf
    return inf.welch_dof([(c.get("fisher") or 0.0) ** 2, sp * sp], [math.inf, nph - 1])


def _post(points: list[dict]) -> bool:
    return any(g.get("stats") == POST for g in points)


# --------------------------------------------------------------------------- loading


def _params(s: dict) -> dict:
    p = s.get("params") or {}
    return {k: p.get(k) for k in ("row", "omega", "gamma", "N", "width", "seed", "kn",
                                  "dt_fraction", "mu", "e", "e_wall", "a", "a_omega")} | {
        "changed": ",".join(p.get("changed") or [])}


def _preds(s: dict) -> dict:
    out = {}
    for k, (lam, err, _note) in col.predictions(s).items():
        if k in BETA_KEYS:
            out[k] = (lam, err)
    return out


def _preds_post_hoc(s: dict) -> dict:
    """The 2πd/β predictions by the issue-31 rule: key -> (lambda, published err, dof)."""
    return {k: (lam, err, dof) for k, (lam, err, dof, _note) in col.predictions_post_hoc(s).items()
            if k in BETA_KEYS}


def new_cell(point_dir: str | Path) -> dict:
    """One cell of this study (its summary, detector block and heights.npz)."""
    d = Path(point_dir)
    try:
        s = read_summary(d / "summary.json", d.name)  # bounded, checked, its id its folder's
    except (OSError, ValueError) as exc:
        return {"id": d.name, "study": 2, "status": "not analysable", "reason": f"summary.json: {exc}"}
    c = {"id": s.get("id", d.name), "study": 2, **_params(s), "status": s.get("status"),
         "reason": s.get("reason") or "", "surface": "half-density", "preds": _preds(s),
         "preds_ph": _preds_post_hoc(s),
         "cpu_seconds": s.get("cpu_seconds"), "wall_seconds": s.get("total_wall_seconds")}
    if c.get("row") == "hysteresis":  # a ramp: read by analysis.studies.dispersion2.hysteresis, pooled nowhere
        c["hysteresis"] = s.get("hysteresis")
        c["periods_per_step"] = (s.get("params") or {}).get("periods_per_step")
        return c
    blk = s.get("detector") or {}
    if c["status"] == "ok" and blk.get("status") == "not analysable":
        c.update(status="not analysable", reason=blk.get("reason") or "")
    if c["status"] == "ok" and blk.get("verdict") is None:
        c.update(status="not analysable", reason="no detector block in summary.json")
    if c["status"] != "ok":
        return c
    sig, s_phi, nph = cell_error(blk)
    c.update(verdict=blk.get("verdict"), mode=blk.get("mode"), lambda_=blk.get("lambda"),
             fisher=blk.get("lambda_err"), s_phi=s_phi, phases_used=nph, err=sig,
             phase=blk.get("phase"),
             cell_scale=(blk.get("broadband") or {}).get("cell_scale_fraction"))
    bad = (OSError, ValueError, KeyError, det.DetectorError)
    try:
        c["n_rest"] = rest_density(d / "heights.npz")
        c["max_S_mode"] = max_s_mode(d / "heights.npz", blk.get("phase"))
    except bad as exc:
        c.update(n_rest=None, max_S_mode=None, heights_reason=f"{type(exc).__name__}: {exc}")
    try:  # a diagnostic: its failure touches nothing else
        c["growth"] = (stationarity(d / "heights.npz", blk.get("phase"), int(blk["mode"]))
                       if blk.get("verdict") == "f/2" and blk.get("mode") else None)
    except bad:
        c["growth"] = None
    return c


def half_density(heights: str | Path, phase=None) -> tuple[np.ndarray, float, int]:
    """(h[k, j] of the half-density surface at ``phase`` (the lowest stored phase for None),
    width, number of stored phases) from heights.npz; computed once per file version."""
    p = Path(heights).resolve()
    st = p.stat()
    return _half_density(str(p), None if phase is None else int(phase), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=8)
def _half_density(path: str, phase, _mtime: int, _size: int):
    from analysis.studies.dispersion2.plan import load_heights

    H = load_heights(path)
    zs = H["zs"][phase if phase is not None else min(H["zs"])]
    with warnings.catch_warnings():  # slices with no bead below the 2nd: the surface says NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        h = det.half_density_surface(zs, H["width"])
    h.setflags(write=False)
    return h, H["width"], len(H["zs"])


def stationarity(heights: str | Path, phase, mode: int, window: int = det.WINDOW) -> float | None:
    """A diagnostic, not a rule (added after cells were seen, post hoc): the A₂ power at
    ``mode`` averaged over the last third of the 8-period windows of the measuring run, over
    that of the first third (1 for a stationary ripple, > 1 for one still growing)."""
    h, _w, _n = half_density(heights, phase)
    g = det.relief(h)
    if not np.all(np.isfinite(g)):
        from analysis.cells.quasi2d.surface import fill_empty

        g, _ = fill_empty(g)
    P = det.window_power(det.fields(g, window)["f2"])[:, mode]
    k = len(P) // 3
    if k < 1 or P[:k].mean() <= 0:
        return None
    return float(P[-k:].mean() / P[:k].mean())


def max_s_mode(heights: str | Path, phase) -> int:
    """The mode (>= 1) of the largest S(q) of the half-density surface at ``phase`` (V7)."""
    h, _w, _n = half_density(heights, phase)
    g = det.relief(h)
    g = g[np.all(np.isfinite(g), axis=1)]
    S = det.window_power(g).mean(axis=0)
    return int(np.argmax(S[1:]) + 1)


def first_cells(reclassify_json: str | Path, first_points: str | Path) -> list[dict]:
    """The first study's cells through their reclassification (top-bead surface)."""
    rows = read_json(reclassify_json)
    if not isinstance(rows, list) or not all(isinstance(r, dict) and isinstance(r.get("id"), str) for r in rows):
        raise StudyFileError(reclassify_json, "not a list of rows with an id each")
    out = []
    for r in rows:
        try:
            s = read_summary(Path(first_points) / r["id"] / "summary.json", r["id"])
        except (OSError, ValueError) as exc:
            out.append({"id": r["id"], "study": 1, "status": "not analysable",
                        "reason": f"summary.json: {exc}"})
            continue
        c = {"id": r["id"], "study": 1, **_params(s), "status": s.get("status"),
             "reason": s.get("reason") or "", "surface": "top bead", "preds": _preds(s),
             "preds_ph": _preds_post_hoc(s),
             "wall_seconds": (s.get("cost") or {}).get("wall_seconds"), "n_rest": None}
        if c["status"] == "ok" and r.get("top_verdict") not in (None, "not analysable"):
            c.update(verdict=r["top_verdict"], mode=r.get("top_mode"), lambda_=r.get("top_lambda"),
                     fisher=r.get("top_lambda_err"), s_phi=0.0, phases_used=1,
                     err=r.get("top_lambda_err"), cell_scale=r.get("top_cell_scale"))
        elif c["status"] == "ok":
            c.update(status="not analysable", reason=r.get("top_reason") or "no stored strobe")
        out.append(c)
    return out


def load_cells(new_points: str | Path, reclassify_json: str | Path,
               first_points: str | Path) -> list[dict]:
    """Every cell of both studies, with n_rest filled by V3's fall-back where not measured.  Each
    new cell's surface is re-read from its heights.npz (seconds a cell): stderr gets the cells done,
    of how many, and the estimated end (analysis.progress)."""
    from ...progress import Progress

    dirs = [d for d in sorted(Path(new_points).iterdir()) if d.is_dir()]
    shown = Progress(len(dirs), "quasi-2D cells re-read from heights.npz", unit="cells", every=20)
    new = []
    for k, d in enumerate(dirs, 1):
        new.append(new_cell(d))
        shown.update(k)
    cells = first_cells(reclassify_json, first_points) + new
    for c in cells:
        c["seen_before"] = c["study"] == 1 or c["id"] in SEEN_BEFORE
    measured = [c for c in new if c.get("n_rest")]
    every = [c["n_rest"] for c in measured]
    for c in cells:
        if c.get("row") == "hysteresis":
            continue
        if c.get("status") == "ok" and not c.get("n_rest"):
            same = [m["n_rest"] for m in measured if m["N"] == c["N"]]
            pool_ = same or every
            c["n_rest"] = float(np.median(pool_)) if pool_ else None
            c["n_rest_from"] = ("new cells with the same N" if same else "all new cells"
                                ) if pool_ else "none measured"
        elif c.get("n_rest"):
            c["n_rest_from"] = "measured"
    return cells


def is_row(c: dict) -> bool:
    """V2: an f/2 verdict at mode >= 5 with a *measured* lambda: finite, with an error under
    PHASE_REL_ERR of it (the V1 threshold of a determined phase; post hoc, added when a cell's
    peak fit came back with sigma = 600 lambda)."""
    return (c.get("status") == "ok" and c.get("verdict") == "f/2" and (c.get("mode") or 0) >= MIN_MODE
            and c.get("lambda_") is not None and c.get("err") is not None
            and c["err"] < PHASE_REL_ERR * c["lambda_"])


def undetermined(c: dict) -> bool:
    """An f/2 verdict at mode >= 5 whose lambda is not measured (is_row's post hoc condition)."""
    return (c.get("status") == "ok" and c.get("verdict") == "f/2" and (c.get("mode") or 0) >= MIN_MODE
            and c.get("lambda_") is not None and not is_row(c))


# --------------------------------------------------------------------------- V2, V3: points


def point_key(c: dict) -> tuple:
    return (c["study"], c["N"], c["omega"], c["gamma"], c["width"], c.get("kn"),
            c.get("dt_fraction"), c.get("mu"), c.get("e"), c.get("e_wall"))


def depth(c: dict, which: str) -> float | None:
    if which == "Nd":
        return float(c["N"])
    return float(c["N"]) / c["n_rest"] if c.get("n_rest") else None


def pool(cells: list[dict], stats: str = PRE) -> list[dict]:
    """One point per key: seeds pooled (V2) and every prediction's verdict (V3), by the
    pre-registered rules or (``stats = POST``) the issue-31 statistics (module docstring)."""
    by = defaultdict(list)
    for c in cells:
        if "N" in c and c.get("row") != "hysteresis":
            by[point_key(c)].append(c)
    out = []
    for key, cs in by.items():
        ok = [c for c in cs if c.get("status") == "ok"]
        rows = [c for c in ok if is_row(c)]
        first = ok[0] if ok else cs[0]
        g = {k: first.get(k) for k in ("study", "row", "omega", "gamma", "N", "width", "kn",
                                       "dt_fraction", "mu", "e", "e_wall", "a", "a_omega",
                                       "changed", "surface")}
        g.update(ids=[c["id"] for c in cs], seeds=len(cs), seeds_ok=len(ok), seeds_row=len(rows),
                 verdicts=[c.get("verdict") or c.get("status") for c in cs],
                 reasons=[f"{c['id']}: {c['reason']}" for c in cs if c.get("status") != "ok"],
                 modes=[c.get("mode") for c in rows], one_phase=any(c.get("phases_used", 0) < 2 for c in rows),
                 n_rest=(float(np.median([c["n_rest"] for c in ok if c.get("n_rest")]))
                         if any(c.get("n_rest") for c in ok) else None),
                 n_rest_from=first.get("n_rest_from"),
                 seen_before=all(c.get("seen_before") for c in cs),
                 cpu_seconds=sum(c.get("cpu_seconds") or 0.0 for c in cs),
                 max_S_mode=[c.get("max_S_mode") for c in ok])
        if stats == POST:
            p = col.pool_post_hoc((c["lambda_"], inf.t_factor(cell_dof(c)) * c["err"], cell_dof(c))
                                  for c in rows)
            lam, err, dof = (p.value, p.err, p.dof) if p else (None, None, math.inf)
            g["pool_method"] = p.method if p else ""
        else:
            (lam, err), dof = col.pool_seeds((c["lambda_"], c["err"]) for c in rows), None
        g.update(lambda_=lam, err=err, dof=dof, stats=stats)
        for which in DEPTHS:
            H = depth(g, which)
            lp, ep = experimental(g["omega"], H) if H else (None, None)
            g[f"H_{which}"], g[f"exp_{which}"], g[f"exp_{which}_err"] = H, lp, ep
            g[f"agree_exp_{which}"] = agree(lam, err, lp, ep, dof)
        for k in BETA_KEYS:
            lp, ep, dp = _pooled_prediction(k, ok, stats)
            g[f"{k}"], g[f"{k}_err"], g[f"{k}_dof"] = lp, ep, dp
            g[f"agree_{k}"] = agree(lam, err, lp, ep, dof, dp)
        out.append(g)
    return sorted(out, key=lambda g: (g["study"], g["row"] or "", g["N"], g["omega"], g["gamma"],
                                      g["width"]))


def _pooled_prediction(key: str, ok: list[dict], stats: str = PRE) -> tuple:
    """(lambda, err, dof) of a prediction of a point over its analysable seeds, as the first study
    pools them (collect.group_rows): the 1D ones are the same for every seed; the cell's own layers
    are averaged, their error sqrt(<err^2> + s^2) (dof None: the pre-registered rule); with the
    post hoc statistics, pooled by analysis.inference.pool."""
    if stats == POST:
        vals = [c.get("preds_ph", {}).get(key, (None, None, math.inf)) for c in ok]
        vals = [v for v in vals if v[0] is not None]
        if vals and key != "layers":
            return vals[0]
        p = col.pool_post_hoc(vals)
        return (p.value, p.err, p.dof) if p else (None, None, math.inf)
    vals = [c["preds"].get(key, (None, None)) for c in ok]
    vals = [(v, e) for v, e in vals if v is not None]
    if vals and key != "layers":
        return (*vals[0], None)
    return (*col.pool_seeds(vals), None)


def seen_count(points: list[dict]) -> tuple[int, int]:
    """(points resting only on cells seen before the rules, points)."""
    return sum(bool(g.get("seen_before")) for g in points), len(points)


# --------------------------------------------------------------------------- V4-V9


def follows(points: list[dict]) -> dict:
    """V4 at each depth: the share of points where experiment agrees, and of points (with a
    finite prediction) where each 2 pi d / beta prediction agrees."""
    pts = [g for g in points if g["lambda_"] is not None]
    out = {"points": len(pts), "seen": seen_count(pts),
           "robust": sum(g["row"] == "robust" or bool(g["changed"]) for g in pts)}
    beta = {}
    for k in BETA_KEYS:
        fin = [g for g in pts if g[f"agree_{k}"] is not None]
        beta[k] = (sum(g[f"agree_{k}"] for g in fin), len(fin))
    beta_ok = all(n == 0 or a / n <= HOLDS_BETA for a, n in beta.values())
    out["beta"] = beta
    out["beta_verdict"] = ("no 2πd/β prediction agrees at more than 20 % of the points" if beta_ok
                           else "some 2πd/β prediction agrees at more than 20 % of the points")
    for which in DEPTHS:
        fin = [g for g in pts if g[f"agree_exp_{which}"] is not None]
        a = sum(g[f"agree_exp_{which}"] for g in fin)
        share = a / len(fin) if fin else math.nan
        if not fin:
            word = "inconclusive: no point"
        elif share >= HOLDS_EXP and beta_ok:
            word = "holds"
        elif share < FAILS_EXP:
            word = "fails for experiment"
        else:
            word = "partly"
        out[which] = {"agree": a, "of": len(fin), "share": share, "verdict": word}
    return out


def _widest(points: list[dict], pred, need_row: bool = False, with_2w: bool = False) -> dict:
    """Per (N, omega): the widest point passing ``pred`` that is not on a robustness row (post
    hoc reading of V5/V6, module docstring)."""
    best = {}
    for g in points:
        robust = g["row"] == "robust" and not (with_2w and not g["changed"])
        if not pred(g) or robust or (need_row and g["lambda_"] is None):
            continue
        k = (g["N"], g["omega"])
        if k not in best or (g["width"], g["study"]) > (best[k]["width"], best[k]["study"]):
            best[k] = g  # equal widths: the new study's cell (post hoc)
    return best


def default_knobs(g: dict) -> bool:
    return not g["changed"] and (g["kn"] or 1e4) == 1e4 and g.get("mu", 0.5) == 0.5


def exponent(points: list[dict], need_row: bool = False) -> dict:
    """V5: the fit of ln(lambda/H - 1) on ln(f sqrt(H/g)) over the lambda(f) points.  The
    verdict uses the fit's own standard error (the weights from sigma_m, the rule's reading);
    ``p_err_scaled`` (x sqrt(chi2/dof) when > 1) and its verdict are reported beside it, post
    hoc.  ``need_row``: the widest cell *with* a row of each omega (the other reading, post hoc)."""
    best = _widest(points, lambda g: g["N"] == 10 and g["gamma"] == 3.0 and default_knobs(g),
                   need_row)
    pts = sorted((g for g in best.values() if g["lambda_"] is not None), key=lambda g: g["omega"])
    out = {"omegas": [g["omega"] for g in pts], "cells": [g["ids"] for g in pts],
           "seen": seen_count(pts), "studies": sorted({g["study"] for g in pts})}
    for which in DEPTHS:
        use = [g for g in pts if g[f"H_{which}"] and g["lambda_"] > g[f"H_{which}"]]
        left = len(pts) - len(use)
        r = {"points": len(use), "left_out": left}
        if len(use) >= 4:
            H = np.array([g[f"H_{which}"] for g in use])
            lam = np.array([g["lambda_"] for g in use])
            e = np.array([g["err"] for g in use])
            x = np.log(np.array([drive_frequency(g["omega"]) for g in use]) * np.sqrt(H))
            y = np.log(lam / H - 1.0)
            ey = e / H / (lam / H - 1.0)
            p, sp, sps, chi = _wline(x, y, ey)
            r.update(p=-p[1], p_err=sp[1], p_err_scaled=sps[1], B=math.exp(p[0]), chi2_dof=chi)
            for key, se, dof in (("verdict", sp[1], math.inf), ("verdict_scaled", sps[1], len(use) - 2.0)):
                if _post(points):  # Student-t at the scaled error's n - 2 dof
                    ok = inf.agree(-p[1], inf.t_factor(dof) * se, dof, EXP_EXPONENT, EXP_EXPONENT_ERR)
                else:
                    ok = abs(-p[1] - EXP_EXPONENT) <= 2 * math.hypot(se, EXP_EXPONENT_ERR)
                r[key] = "agrees" if ok else "differs"
            pp, spp, _s, chip = _wline(np.log([drive_frequency(g["omega"]) for g in use]),
                                       np.log(lam), e / lam)
            r.update(pure_p=-pp[1], pure_p_err=spp[1], pure_chi2_dof=chip)
        else:
            r["verdict"] = f"inconclusive: {len(use)} frequencies with a row, 4 needed"
        out[which] = r
    return out


def _wline(x, y, e):
    """Weighted least squares y = c0 + c1 x: (coef, standard errors, the same scaled by
    sqrt(chi2/dof) when > 1, chi2/dof)."""
    x, y, e = (np.asarray(v, float) for v in (x, y, e))
    w = 1.0 / np.maximum(e, 1e-12) ** 2
    A = np.vstack([np.ones_like(x), x]).T
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * y))
    dof = len(x) - 2
    chi = float(np.sum(w * (y - A @ coef) ** 2) / dof) if dof > 0 else math.nan
    scale = math.sqrt(chi) if dof > 0 and chi > 1 else 1.0
    se = np.sqrt(np.diag(cov))
    return coef, se, se * scale, chi


def saturation(points: list[dict], need_row: bool = False, with_2w: bool = False) -> dict:
    """V6 at each depth (omega = 1, Gamma = 3); ``need_row`` as in :func:`exponent`;
    ``with_2w``: the 2W robustness cells count too (a third reading, post hoc)."""
    best = _widest(points, lambda g: g["omega"] == 1.0 and g["gamma"] == 3.0 and default_knobs(g),
                   need_row, with_2w)
    byN = {}
    for (N, _w), g in best.items():
        if g["lambda_"] is not None and (N not in byN or g["width"] > byN[N]["width"]):
            byN[N] = g
    Ns = sorted(byN)
    out = {"N": Ns, "lambda": [byN[n]["lambda_"] for n in Ns], "err": [byN[n]["err"] for n in Ns],
           "cells": [byN[n]["ids"] for n in Ns], "studies": [byN[n]["study"] for n in Ns],
           "seen": seen_count([byN[n] for n in Ns[-2:]])}
    if len(Ns) < 3:
        out["verdict"] = {w: f"inconclusive: {len(Ns)} N with a row, 3 needed" for w in DEPTHS}
        return out
    g1, g2 = byN[Ns[-2]], byN[Ns[-1]]
    r = g2["lambda_"] / g1["lambda_"]
    sr = r * math.hypot(g1["err"] / g1["lambda_"], g2["err"] / g2["lambda_"])
    dof = None
    if _post(points):  # the ratio's error published at the Welch dof of its two points
        v = [(inf.standard_error(g["err"], g["dof"]) / g["lambda_"]) ** 2 for g in (g1, g2)]
        dof = inf.welch_dof(v, [g1["dof"], g2["dof"]])
        sr = inf.t_factor(dof) * r * math.sqrt(sum(v))
    out.update(N1=Ns[-2], N2=Ns[-1], r=r, r_err=sr, r_dof=dof, verdict={})
    for which in DEPTHS:
        if not (g1[f"exp_{which}"] and g2[f"exp_{which}"]):
            out["verdict"][which] = "inconclusive: no depth"
            continue
        rexp = g2[f"exp_{which}"] / g1[f"exp_{which}"]
        if dof is not None:
            one, grow = inf.agree(r, sr, dof, 1.0, 0.0), inf.agree(r, sr, dof, rexp, 0.0)
        else:
            one, grow = abs(r - 1) <= 2 * sr, abs(r - rexp) <= 2 * sr
        out[f"r_exp_{which}"] = rexp
        out["verdict"][which] = ("saturates" if one and not grow else
                                 "keeps growing as experiment does" if grow and not one else
                                 "inconclusive: consistent with both" if one else
                                 "inconclusive: consistent with neither")
    return out


def undulation(points: list[dict]) -> list[dict]:
    """V7 for N >= 15 at omega = 1, Gamma = 3: the W cell against the 2W robustness cell."""
    out = []
    base = [g for g in points if g["study"] == 2 and g["N"] >= 15 and g["omega"] == 1.0
            and g["gamma"] == 3.0 and g["row"] == "N" and default_knobs(g)]
    for g in base:
        wide = [h for h in points if h["study"] == 2 and h["row"] == "robust" and h["N"] == g["N"]
                and h["omega"] == 1.0 and h["gamma"] == 3.0 and default_knobs(h)
                and abs(h["width"] - 2 * g["width"]) < 0.5 * g["width"]]
        if not wide:
            out.append({"N": g["N"], "verdict": "inconclusive: the 2W cell has not run"})
            continue
        h = wide[0]
        r = {"N": g["N"], "W": g["width"], "W2": h["width"], "lambda_W": g["lambda_"],
             "lambda_2W": h["lambda_"], "modes_W": g["max_S_mode"], "modes_2W": h["max_S_mode"]}
        if g["lambda_"] is not None and h["lambda_"] is not None:
            dg, dh = (g["dof"], h["dof"]) if _post(points) else (None, math.inf)
            same = agree(g["lambda_"], g["err"], h["lambda_"], h["err"], dg, dh)
            double = agree(2 * g["lambda_"], 2 * g["err"], h["lambda_"], h["err"], dg, dh)
            r["verdict"] = ("ripple: keeps its λ" if same and not double else
                            "undulation: follows W" if double else "inconclusive: λ moves, not ×2")
        elif g["lambda_"] is None and h["lambda_"] is None:
            mw = [m for m in g["max_S_mode"] if m is not None]
            m2 = [m for m in h["max_S_mode"] if m is not None]
            r["verdict"] = ("inconclusive: no largest S(q) (heights.npz unreadable)" if not (mw and m2)
                            else "undulation: the largest S(q) stays at the same mode"
                            if sorted(set(mw)) == sorted(set(m2))
                            else "inconclusive: no row, the largest S(q) moves")
        else:
            r["verdict"] = "inconclusive: a row in one cell only"
        out.append(r)
    return out


def f4_onset(points: list[dict], cells: list[dict]) -> dict:
    """V8 for omega = 1 and 1.2 (kn = 1e5 rows), with the kn = 3e5 convergence check."""
    lo, hi = ONSET_F4[0] - F4_WIDEN, ONSET_F4[1] + F4_WIDEN
    out = {}
    for om in (1.0, 1.2):
        row = sorted((c for c in cells if c.get("study") == 2 and c.get("omega") == om
                      and c.get("kn") == 1e5 and c.get("row") == "pattern"), key=lambda c: c["gamma"])
        ok = [c for c in row if c.get("status") == "ok"]
        r = {"gammas": [c["gamma"] for c in row], "verdicts": [c.get("verdict") or c["status"] for c in row],
             "reasons": [f"{c['id']}: {c['reason']}" for c in row if c.get("status") != "ok"]}
        f4 = [c["gamma"] for c in ok if c.get("verdict") == "f/4"]
        if len(ok) < MIN_ONSET_CELLS:
            r["verdict"] = (f"inconclusive: {len(ok)} analysable cell{'' if len(ok) == 1 else 's'}, "
                            f"{MIN_ONSET_CELLS} needed")
        elif not f4:
            r["verdict"] = f"differs: no f/4 up to Γ = {max(c['gamma'] for c in ok):g}"
        else:
            g4 = min(f4)
            r["onset"] = g4
            r["verdict"] = "agrees" if lo <= g4 <= hi else "differs"
        if om == 1.0:
            conv = [c for c in cells if c.get("study") == 2 and c.get("omega") == 1.0
                    and c.get("kn") == 3e5 and c.get("gamma") == 6.0 and c.get("status") == "ok"]
            at6 = [c for c in ok if c["gamma"] == 6.0]
            if conv and at6:
                r["convergence"] = (at6[0].get("verdict"), conv[0].get("verdict"))
                if conv[0].get("verdict") != at6[0].get("verdict"):
                    r["verdict"] = "inconclusive: not converged in kn"
            else:
                r["convergence"] = None
        out[om] = r
    out["range"] = (lo, hi)
    return out


def scaling(points: list[dict]) -> dict:
    """V9: straight lines (then power laws) of lambda on a omega, Gamma, f sqrt(H/g)."""
    pts = [g for g in points if g["lambda_"] is not None and g["row"] != "robust"
           and not g["changed"]]  # as the first study's rule: robustness rows and changed knobs out
    out = {"points": len(pts), "seen": seen_count(pts)}
    if len(pts) < 3:
        out["verdict"] = f"inconclusive: {len(pts)} points, 3 needed"
        return out
    y = np.array([g["lambda_"] for g in pts])
    e = np.array([g["err"] for g in pts])
    for which in DEPTHS:
        xs = {"aω": [g["a_omega"] for g in pts], "Γ": [g["gamma"] for g in pts],
              "f√(H/g)": [drive_frequency(g["omega"]) * math.sqrt(g[f"H_{which}"] or math.nan)
                          for g in pts]}
        lines = {k: col.fit_chi2(v, y, e) for k, v in xs.items()}
        best = min(lines, key=lambda k: lines[k][0] if math.isfinite(lines[k][0]) else math.inf)
        c, d = lines[best]
        fits = d > 0 and c <= 1 + 2 * math.sqrt(2 / d)
        r = {"lines": lines, "best_line": best, "line_fits": fits,
             "decides": col.decides(lines, best)}
        if not fits:
            logs = {k: col.fit_chi2(np.log(v), np.log(y), e / y) for k, v in xs.items()
                    if np.all(np.asarray(v) > 0)}
            bp = min(logs, key=lambda k: logs[k][0] if math.isfinite(logs[k][0]) else math.inf)
            cp, dp = logs[bp]
            r.update(powers=logs, best_power=bp, power_decides=col.decides(logs, bp),
                     power_fits=dp > 0 and cp <= 1 + 2 * math.sqrt(2 / dp))
        out[which] = r
    return out
