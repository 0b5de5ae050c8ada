r"""The solid-like lower part of Fig. 3(b, c) (issue 35): which (e, e′, N) give a two-part column
there, and is N(1 − e) the parameter that decides it?

The paper says of Fig. 3(b) and 3(c) (N = 10, e = e′ = 0.95) that "the lower part of the layer is
almost solid-like, but the dilatation looks larger in the upper layers".  No one-change reading of
docs/paper/readings.md gives that column.  Here a small grid of columns at the two forcing points,

    e ∈ E_VALUES,  e′ ∈ E_WALL_VALUES,  N ∈ N_VALUES      (every combination, at each (ω, a)),

runs on the reference solver with today's default otherwise (the campaign's base scene: exact
solver; the readings study's transient, window and sampling), under each regularization of
:data:`REGULARIZATIONS` (today's cluster model, and the TC model with the base scene's t_c, which
keeps a dissipative column moving where the cluster model turns it into rigid blocks; the TC grid
was added after this test was committed, and is judged by it unchanged), and each
column is judged by the project's one two-part criterion, :func:`analysis.maps.two_part_profile`
with the campaign's ``figures.atlas`` settings (a run of pairs with mean gap ≤ solid_gap above the
lowest bead, of at least min_solid beads, under at least two beads whose mean gap is ≥ dilated_gap).

The test, fixed before the grid ran
-----------------------------------
x = N(1 − e), e the beads' restitution (the regime atlas's abscissa).  At each forcing point (and
each regularization, judged apart), over all its runs (every e′ pooled):

1. **no two-part column** when fewer than :data:`MIN_YES` runs are two-part: nothing to decide;
2. otherwise the best one-threshold rule on x (two-part ⇔ x ≥ x*, or ⇔ x ≤ x*; x* anywhere)
   misclassifies n_x runs (:func:`threshold_rule`).  N(1 − e) **decides** the two-part column when
   n_x ≤ :data:`MAX_MISS` of the point's runs;
3. the same rule on N alone and on e alone (n_N, n_e).  The verdict is

   - ``"N(1−e)"``: x decides, and neither N alone nor e alone does (n_N, n_e > MAX_MISS);
   - ``"N(1−e), or N / e alone"``: x decides, and so does a factor alone (the grid cannot tell);
   - ``"not N(1−e)"``: x does not decide (n_x > MAX_MISS);
   - ``"no two-part column"``: rule 1;
4. e′ matters at a point when the flag differs between two e′ at one (e, N) for more than MAX_MISS
   of its (e, N) pairs (reported beside the verdict; the verdict itself pools e′);
5. the solid-like fraction n_s / N collapses onto one curve of x when its best monotone
   (isotonic, either direction) fit on x leaves a residual RMS ≤ :data:`COLLAPSE_RMS` (a tenth of
   the column); reported beside the verdict, with the same RMS on N alone for scale.

Pure Python: no Snakemake, no file writing here.
"""
from __future__ import annotations

import math

import numpy as np

from analysis.errors import SceneError, SimulationError

#: The grid (every combination, at each of the two forcing points).
E_VALUES = (0.95, 0.9, 0.85, 0.8, 0.7)
E_WALL_VALUES = (0.95, 0.85, 0.7)
N_VALUES = (6, 8, 10, 14, 20)
#: The two forcing points of the paper's solid-like lower part at N = 10 (Fig. 3(b), 3(c)).
POINTS = (("Fig. 3(b)", 0.925, 2.5), ("Fig. 3(c)", 1.15, 2.0))
#: The regularizations of the reference solver the grid runs under (analysis.reference).
REGULARIZATIONS = ("cluster", "tc")

#: Rule 1: fewer two-part runs than this at a point: nothing to decide.
MIN_YES = 2
#: Rules 2-4: the largest fraction of a point's runs a threshold rule may misclassify.
MAX_MISS = 0.10
#: Rule 5: the largest residual RMS of n_s / N about its best monotone curve of x.
COLLAPSE_RMS = 0.10

DECIDES = "N(1−e)"
DECIDES_TOO = "N(1−e), or N / e alone"
NOT_X = "not N(1−e)"
NONE = "no two-part column"

ROW_KEYS = ("point", "regularization", "N", "e", "e_wall", "omega", "a", "x", "status", "regime", "n_solid", "solid_fraction",
            "solid_gap_mean", "upper_gap_mean", "two_part", "error")


def tasks() -> list[dict]:
    """Every run of the grid: dict(point, N, e, e_wall, omega, a)."""
    return [dict(point=p, regularization=reg, N=N, e=e, e_wall=ew, omega=w, a=a) for reg in REGULARIZATIONS
            for p, w, a in POINTS for e in E_VALUES for ew in E_WALL_VALUES for N in N_VALUES]


def check_criterion(crit: dict) -> dict:
    """The two-part criterion's settings (the keys of analysis.maps.two_part_profile); a SceneError
    naming an unknown key."""
    known = ("solid_gap", "dilated_gap", "min_solid", "skip_bottom")
    for k in crit:
        if k not in known:
            raise SceneError(f"figures.atlas.{k}", crit[k], "one of " + ", ".join(known))
    return dict(crit)


def run_column(task: dict, st, crit: dict) -> dict:
    """One column of the grid run and judged: a row of ROW_KEYS (status failed with the error where
    the solver refuses).  ``st`` is the readings study's Settings (its base scene, window, sampling)."""
    from analysis import maps as M
    from analysis import reference as R
    from analysis.scene import Scene
    from analysis.stats import classify_regime, profile

    d = dict(st.base)
    d.update(N=int(task["N"]), omega=float(task["omega"]), a=float(task["a"]), e=float(task["e"]),
             e_wall=float(task["e_wall"]), transient=st.transient, measure=st.measure,
             samples_per_period=st.samples_per_period, solver="reference")
    d["reference"] = {**dict(d.get("reference") or {}), "regularization": task.get("regularization", "cluster")}
    row = dict(task, x=task["N"] * (1.0 - task["e"]), status="ok", error=None)
    try:
        scene = Scene.from_dict(d)
        tr = R.simulate(scene)
    except SimulationError as exc:
        return dict(row, status="failed", error=str(exc))
    p = profile(tr.z)
    tp = M.two_part_profile(p["zbar"], p["sigma"], **crit)
    row.update(regime=classify_regime(tr.z[::scene.samples_per_period]), n_solid=tp.n_solid,
               solid_fraction=tp.solid_fraction, solid_gap_mean=tp.solid_gap_mean,
               upper_gap_mean=tp.upper_gap_mean, two_part=bool(tp.two_part))
    return {k: row.get(k) for k in ROW_KEYS}


# --------------------------------------------------------------------------- the test


def threshold_rule(x, flag) -> tuple[int, float, str]:
    """(misclassified, x*, direction) of the best rule flag ⇔ x ≥ x* (direction "≥") or flag ⇔ x ≤ x*
    ("≤"), x* at a midpoint between distinct values (or beyond them all)."""
    x = np.asarray(x, dtype=float)
    f = np.asarray(flag, dtype=bool)
    if x.shape != f.shape or x.ndim != 1 or x.size == 0:
        raise ValueError(f"threshold_rule needs two 1-d arrays of one length, got {x.shape} and {f.shape}")
    u = np.unique(x)
    cuts = np.concatenate([[u[0] - 1.0], 0.5 * (u[1:] + u[:-1]), [u[-1] + 1.0]])
    best = (x.size + 1, math.nan, "")
    for c in cuts:
        for direction, pred in (("≥", x >= c), ("≤", x <= c)):
            n = int(np.sum(pred != f))
            if n < best[0]:
                best = (n, float(c), direction)
    return best


def isotonic(x, y, increasing: bool = True) -> np.ndarray:
    """The least-squares monotone fit of y on x (pool adjacent violators; ties in x pooled first)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    order = np.argsort(x, kind="stable")
    xs, ys = x[order], (y[order] if increasing else -y[order])
    vals, wts, sizes = [], [], []
    for xv in np.unique(xs):  # ties in x: one value, their mean
        sel = xs == xv
        vals.append(float(ys[sel].mean()))
        wts.append(float(sel.sum()))
        sizes.append(int(sel.sum()))
    blocks = []  # [value, weight, count of tie groups]
    for v, w in zip(vals, wts):
        blocks.append([v, w, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            v2, w2, c2 = blocks.pop()
            v1, w1, c1 = blocks.pop()
            blocks.append([(v1 * w1 + v2 * w2) / (w1 + w2), w1 + w2, c1 + c2])
    fitted_groups = np.concatenate([[b[0]] * b[2] for b in blocks])
    fitted = np.repeat(fitted_groups, sizes)
    out = np.empty_like(fitted)
    out[order] = fitted if increasing else -fitted
    return out


def monotone_rms(x, y) -> float:
    """The residual RMS of y about its best monotone fit on x (either direction)."""
    y = np.asarray(y, dtype=float)
    return float(min(np.sqrt(np.mean((y - isotonic(x, y, inc)) ** 2)) for inc in (True, False)))


def wall_matters(rows) -> tuple[int, int]:
    """(pairs where the flag differs between two e′, pairs): over the (e, N) of one point."""
    n_diff = n = 0
    for _, g in rows.groupby(["e", "N"]):
        f = g["two_part"].astype(bool)
        if len(f) > 1:
            n += 1
            n_diff += int(f.nunique() > 1)
    return n_diff, n


def decide_point(rows, max_miss: float = MAX_MISS, min_yes: int = MIN_YES,
                 collapse_rms: float = COLLAPSE_RMS) -> dict:
    """The test of the module docstring at one forcing point (its rows with status ok)."""
    ok = rows[(rows["status"] == "ok") & rows["two_part"].notna()]
    n = len(ok)
    out = dict(n=n, n_yes=0, n_x=None, x_star=math.nan, direction="", n_N=None, n_e=None, verdict=NONE,
               wall_diff=0, wall_pairs=0, wall_matters=False, rms_x=math.nan, rms_N=math.nan,
               collapses=False, yes=[], degenerate=False)
    if n == 0:
        return out
    f = ok["two_part"].astype(bool).to_numpy()
    out["n_yes"] = int(f.sum())
    out["yes"] = [(float(e), float(ew), int(N)) for e, ew, N in ok.loc[f, ["e", "e_wall", "N"]].to_numpy()]
    limit = max_miss * n
    nx, xs, dr = threshold_rule(ok["x"], f)
    nN = threshold_rule(ok["N"], f)[0]
    ne = threshold_rule(ok["e"], f)[0]
    out.update(n_x=nx, x_star=xs, direction=dr, n_N=nN, n_e=ne)
    # reported, not part of the verdict: a cut outside the data predicts one answer for every run
    out["degenerate"] = bool(xs < float(ok["x"].min()) or xs > float(ok["x"].max()))
    wd, wp = wall_matters(ok)
    out.update(wall_diff=wd, wall_pairs=wp, wall_matters=bool(wp and wd > max_miss * wp))
    frac = ok["solid_fraction"].astype(float).to_numpy()
    out["rms_x"], out["rms_N"] = monotone_rms(ok["x"], frac), monotone_rms(ok["N"], frac)
    out["collapses"] = bool(out["rms_x"] <= collapse_rms)
    if out["n_yes"] < min_yes:
        out["verdict"] = NONE
    elif nx > limit:
        out["verdict"] = NOT_X
    else:
        out["verdict"] = DECIDES if (nN > limit and ne > limit) else DECIDES_TOO
    return out


def decide(rows) -> dict:
    """The test at each forcing point and regularization: {(point name, regularization):
    decide_point(...)}, in POINTS and REGULARIZATIONS order (rows without a regularization column:
    today's cluster model)."""
    reg = rows["regularization"] if "regularization" in rows else None
    out = {}
    for r in REGULARIZATIONS:
        for p, _, _ in POINTS:
            sel = (rows["point"] == p) & ((reg == r) if reg is not None else (r == "cluster"))
            if sel.any():
                out[(p, r)] = decide_point(rows[sel])
    return out
