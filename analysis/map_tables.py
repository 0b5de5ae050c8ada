"""The maps stage: the tables behind every campaign figure and every verdict.

Each function takes the aggregated campaign tables (``campaign.csv`` as ``scenes``,
``profiles.csv`` as ``profiles``; pandas DataFrames) and returns one table; the workflow writes
each to ``results/<campaign>/figures/<name>.csv`` through a rule of its own
(workflow/rules/maps.smk).  The figures (analysis.plots) and the comparison
(analysis.verdicts, analysis.report) only read these tables.  No plotting, no file writing and no
Snakemake here; the numerics are in analysis.maps.

Tables:

* :func:`combine_seeds`: the runs of one (omega, a) cell (seeds) combined into one row -- the rule
  every map table, maximum and line below uses (:data:`SEED_RULE`);
* :func:`trajectory_table`: the samples of the Fig. 3 trajectories in long form;
* :func:`map_table`: every cell of one (N, e, e') slice of the (omega, a) maps -- beta and its
  errors, lambda with its status (analysis.maps.wavelength), the local-maximum flags and the
  branch, and the quality of the exponential fit of the sigma profile (analysis.maps.exp_fit);
* :func:`fit_quality_table`: the exponential premise cell by cell over every map;
* :func:`maxima_table`: the counted maxima of every slice (Fig. 9);
* :func:`lambda_fit_table`: least-squares lines of lambda against a and a omega (Figs. 11, 12);
* :func:`atlas_table`: the two-part criterion over (N, e) (the regime atlas);
* :func:`crosscheck_table`: LAMMPS against the reference solver, beta and the whole sigma profile.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from . import maps as M
from .beta import record_dof, t_factor
from .inference import agreement
from .errors import FitError

#: Columns of the map table in order (the CSV behind beta_map_<slice>.png).
MAP_COLUMNS = [
    "slice", "scene_id", "N", "e", "e_wall", "omega", "a", "a_omega", "Gamma", "status", "regime",
    "beta", "beta_err", "beta_total_err", "lambda", "lambda_err", "lambda_status",
    "is_max", "above_errors", "is_max_by_value", "on_edge", "counted", "neighbour_upper", "nearest_regular",
    "branch", "omega_step", "a_step", "rigid",
    "fit_rel_err", "exp_intercept", "exp_chi2", "exp_dof", "exp_chi2_red", "exp_p", "exponential",
    "beta_lower", "beta_upper", "half_ratio", "exp_model", "exp_delta_chi2", "exp_curvature",
    "n_runs", "n_seeds", "beta_seed_sem", "beta_prop_err", "regime_share",
]


def read_table(path):
    """A CSV as a DataFrame (``#`` comment lines skipped); an empty DataFrame for an empty file."""
    import pandas as pd

    try:
        return pd.read_csv(path, comment="#")
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def read_trajectory(path):
    """(header comment, DataFrame) of a trajectory CSV; the DataFrame is empty for a failed run."""
    import pandas as pd

    text = Path(path).read_text()
    comments = [ln[2:] for ln in text.splitlines() if ln.startswith("# ")]
    df = pd.read_csv(io.StringIO(text), comment="#")
    return " ".join(comments), df


def trajectory_table(paths, labels):
    """Every sample of the trajectory CSVs in long form (label, trajectory, t, plate, bead, z)."""
    import pandas as pd

    frames = []
    for p, lab in zip(paths, labels):
        _, df = read_trajectory(p)
        if df.empty:
            continue
        zc = [c for c in df.columns if c.startswith("z")]
        long = df.melt(id_vars=["t", "plate"], value_vars=zc, var_name="bead", value_name="z")
        long.insert(0, "label", lab)
        long.insert(1, "trajectory", str(p))
        frames.append(long)
    return pd.concat(frames) if frames else pd.DataFrame(columns=["label", "trajectory", "t", "plate", "bead", "z"])


def in_grids(scenes, grids):
    """Boolean mask of the scenes that belong to any of ``grids``."""
    return scenes["grids"].fillna("").apply(lambda g: any(x in g.split(";") for x in grids))


def _canon(x):
    from .scene import canon

    return canon(float(x))


def slice_key(row) -> str:
    """The map slice id of a campaign row: 'N~10_e~0.95_e_wall~0.95'."""
    return f"N~{int(row['N'])}_e~{_canon(row['e'])}_e_wall~{_canon(row['e_wall'])}"


def slice_table(scenes, slice_id: str, grids=None):
    """Reference-solver rows of one (N, e, e') slice of the map grids."""
    df = scenes[scenes["solver"] == "reference"]
    if grids is not None:
        df = df[in_grids(df, grids)]
    if not len(df):
        return df
    return df[df.apply(slice_key, axis=1) == slice_id]


# --------------------------------------------------------------------------- seed ensembles

#: How the runs (seeds) of one map cell become its beta; quoted in the verdict table's rules.
SEED_RULE = ("β of a cell is the mean over its k runs (seeds, random initial gaps; the touching run "
             "counts once), with error max(sample standard error of the mean × Student's t of k − 1 "
             "degrees of freedom, √(Σ Eᵢ²)/k), Eᵢ each run's own total error; a cell of one run keeps "
             "that run's β and error")

def _distinct_runs(g):
    """The runs of one cell, with touching runs that differ only in their seed counted once
    (the lowest seed kept): their initial state is the same, so they are copies, not samples."""
    if "initial" not in g or len(g) < 2:
        return g
    touching = g["initial"].astype(str) == "touching"
    if touching.sum() < 2:
        return g
    # what makes a run another scene (the cross-check's pairing keys), but its seed and start
    keys = [c for c in ("solver", *CROSS_KEYS, *CROSS_EXTRA_KEYS) if c in g and c not in ("seed", "initial")] \
        + sorted(c for c in g if c.startswith(("reference_", "lammps_")))
    t = g[touching].sort_values("seed") if "seed" in g else g[touching]
    t = t[~t[keys].astype(str).duplicated(keep="first")]
    return g.loc[sorted(set(t.index) | set(g.index[~touching]), key=list(g.index).index)]


def _representative(g):
    """The run a multi-run cell is named by (scene_id, profile): the touching run, else the
    lowest seed."""
    if "initial" in g and (g["initial"].astype(str) == "touching").any():
        g = g[g["initial"].astype(str) == "touching"]
    return g.sort_values("seed").iloc[0] if "seed" in g else g.iloc[0]


def _modal_regime(regimes, first) -> tuple:
    vals = [r for r in regimes if isinstance(r, str)]
    if not vals:
        return first, math.nan
    counts = {r: vals.count(r) for r in dict.fromkeys(vals)}
    top = max(counts.values())
    best = first if counts.get(first) == top else sorted(r for r, n in counts.items() if n == top)[0]
    return best, top / len(vals)


def combine_seeds(df):
    """One row per (omega, a) cell of a slice's runs (:data:`SEED_RULE`).

    A cell of one run is that run's row unchanged (plus n_runs = 1, n_seeds = 1 or 0,
    beta_prop_err = its beta_total_err, regime_share = 1).  A cell of several runs is the row of
    its representative run (:func:`_representative`; its scene_id, profile and fit quality) with
    over the k runs of status ok and a finite beta:

    * ``beta`` = mean of beta_i;
    * ``beta_prop_err`` = sqrt(sum E_i^2) / k with E_i each run's beta_total_err, what the runs'
      own errors give the mean;  ``beta_seed_sem`` = t_factor(k - 1) std(beta_i, ddof=1) / sqrt(k),
      the scatter between the seeds as a published 68.27 % interval (NaN for k = 1);
    * ``beta_total_err`` = max of the two (the scatter of 2-8 seeds can be small by chance, the
      runs' errors miss what differs between initial states);  ``beta_err`` (fit error) = sqrt(sum
      beta_err_i^2) / k;
    * ``regime`` = the most common regime (ties: the representative's), ``regime_share`` its share;
    * ``status`` = ok if k >= 1 (the representative is then an ok run; failed runs are left out
      and counted in n_runs - n_seeds).
    """
    import pandas as pd

    if df is None or not len(df):
        return df
    out = []
    for _, g in df.groupby(["omega", "a"], sort=False):
        g = _distinct_runs(g)
        ok = g[(g["status"] == "ok") & np.isfinite(g["beta"].astype(float))]
        rep = _representative(ok if len(ok) else g).copy()
        rep["n_runs"], rep["n_seeds"] = len(g), len(ok)
        if len(g) == 1:
            rep["beta_seed_sem"], rep["regime_share"] = math.nan, 1.0
            rep["beta_prop_err"] = rep.get("beta_total_err")
            out.append(rep)
            continue
        k = len(ok)
        if k:
            b = ok["beta"].astype(float).to_numpy()
            err = np.nan_to_num(ok["beta_total_err"].astype(float).to_numpy(), nan=0.0)
            fit = np.nan_to_num(ok["beta_err"].astype(float).to_numpy(), nan=0.0)
            prop = float(np.sqrt(np.sum(err**2)) / k)
            sem = float(t_factor(k - 1) * np.std(b, ddof=1) / math.sqrt(k)) if k > 1 else math.nan
            rep["beta"], rep["beta_prop_err"], rep["beta_seed_sem"] = float(np.mean(b)), prop, sem
            rep["beta_total_err"] = max(prop, sem) if k > 1 else prop
            rep["beta_err"] = float(np.sqrt(np.sum(fit**2)) / k)
            rep["regime"], rep["regime_share"] = _modal_regime(list(ok["regime"]), rep["regime"])
        else:
            rep["beta_prop_err"] = rep["beta_seed_sem"] = rep["regime_share"] = math.nan
        out.append(rep)
    return pd.DataFrame(out).reset_index(drop=True)


def _profiles_by_scene(profiles) -> dict:
    if profiles is None or not len(profiles):
        return {}
    return {k: g.sort_values("bead") for k, g in profiles.groupby("scene_id")}


def _fit_quality(row, prof) -> dict:
    """The exponential-premise columns of one cell (NaN where there is no profile or no fit)."""
    nan = math.nan
    out = dict(fit_rel_err=nan, exp_intercept=nan, exp_chi2=nan, exp_dof=nan, exp_chi2_red=nan,
               exp_p=nan, exponential=None, beta_lower=nan, beta_upper=nan, half_ratio=nan,
               exp_model=M.EXP_NONE, exp_delta_chi2=nan, exp_curvature=nan)
    b, be = row.get("beta"), row.get("beta_err")
    if b is not None and np.isfinite(b) and b != 0 and be is not None and np.isfinite(be):
        out["fit_rel_err"] = float(be) / abs(float(b))
    if row["status"] != "ok" or prof is None or not len(prof):
        return out
    try:
        f = M.exp_fit(prof["zbar"].to_numpy(float), prof["sigma"].to_numpy(float),
                      prof["sigma_err"].to_numpy(float))
    except FitError:
        return out
    zb, sg, se = (prof[c].to_numpy(float) for c in ("zbar", "sigma", "sigma_err"))
    lower, upper = M.half_slopes(zb, sg)
    mc = M.compare_models(zb, sg, se)
    out.update(exp_intercept=f.intercept, exp_chi2=f.chi2, exp_dof=f.dof, exp_chi2_red=f.chi2_red,
               exp_p=f.p, exponential=bool(f.p >= M.EXP_P_MIN) if np.isfinite(f.p) else None,
               beta_lower=lower, beta_upper=upper,
               half_ratio=lower / upper if np.isfinite(lower) and np.isfinite(upper) and upper > 0 and lower > 0
               else nan, exp_model=mc.status, exp_delta_chi2=mc.delta_chi2, exp_curvature=mc.curvature)
    return out


def map_table(scenes, profiles, slice_id: str, grids=None, size=3, n_sigma=1.0, include_edge=False):
    """Every cell of a slice: beta, lambda and its status, maximum flags, branch, grid steps and
    the quality of the exponential fit (columns MAP_COLUMNS).  A maximum is ``counted`` (Fig. 9;
    ``is_max`` is the same flag, what the figures show; ``above_errors`` the first test alone)
    when it stands above its neighbours' error bars, is off the grid's edge (unless include_edge)
    and has a wavelength (lambda_status ok: beta > 2 sigma and 2 pi d / beta <= 1e6 d; a rigid
    column's beta of 1e-6 over neighbours of 1e-15 is no ripple maximum).  The runs of a cell (seeds) are
    combined first (:func:`combine_seeds`), so maxima and lambda use the ensemble's beta; the fit
    quality columns (fit_rel_err, exp_*, beta_lower/upper) are those of the cell's representative
    run (its own profile, beta and fit error), a shape measure that averaging does not change.
    ``rigid`` marks a rigid-block cell (``exp_model`` is ``rigid``, :func:`analysis.maps.compare_models`:
    the same σᵢ for every bead), where the χ² test is not made: its ``exponential`` is empty."""
    import pandas as pd

    df = slice_table(scenes, slice_id, grids)
    if df.empty:
        return pd.DataFrame(columns=MAP_COLUMNS)
    runs = df.set_index("scene_id")
    df = combine_seeds(df)
    g = M.to_grid(df)
    is_max, on_edge = M.local_maxima(g.beta, g.err, size=size, n_sigma=n_sigma)
    is_max0, _ = M.local_maxima(g.beta, g.err, size=size, n_sigma=0.0)  # by value alone
    upper = M.neighbour_upper(g.beta, g.err, size=size, n_sigma=n_sigma)
    near = M.nearest_regular(g.regime)
    dw = float(np.min(np.diff(g.omegas))) if g.omegas.size > 1 else math.nan
    da = float(np.min(np.diff(g.amps))) if g.amps.size > 1 else math.nan
    byid = df.set_index("scene_id")
    profs = _profiles_by_scene(profiles)
    out = []
    for i, a in enumerate(g.amps):
        for j, w in enumerate(g.omegas):
            sid = g.scene_id[i, j]
            if not sid:
                continue
            r = byid.loc[sid]
            lam, lam_err, lam_status = M.wavelength(g.beta[i, j], g.err[i, j])
            if g.status[i, j] != "ok":
                lam_status = f"scene {g.status[i, j]}"
            # the maximum the figures show (Fig. 9): above its neighbours' errors, off the edge,
            # with a wavelength; ``above_errors`` is the first test alone
            counted = bool(is_max[i, j] and (include_edge or not on_edge[i, j]) and lam_status == M.LAMBDA_OK)
            rec = dict(slice=slice_id, scene_id=sid, N=int(r["N"]), e=float(r["e"]),
                       e_wall=float(r["e_wall"]), omega=float(w), a=float(a), a_omega=float(w * a),
                       Gamma=float(a * w * w), status=g.status[i, j], regime=g.regime[i, j],
                       beta=g.beta[i, j], beta_err=r.get("beta_err"), beta_total_err=g.err[i, j],
                       **{"lambda": lam, "lambda_err": lam_err}, lambda_status=lam_status,
                       above_errors=bool(is_max[i, j]), is_max_by_value=bool(is_max0[i, j]),
                       on_edge=bool(on_edge[i, j]), counted=counted, is_max=counted,
                       rigid=False,
                       neighbour_upper=float(upper[i, j]), nearest_regular=near[i, j],
                       branch=M.branch_of(near[i, j]), omega_step=dw, a_step=da,
                       **{c: r.get(c) for c in ("n_runs", "n_seeds", "beta_seed_sem", "beta_prop_err",
                                                "regime_share")})
            rec.update(_fit_quality(runs.loc[sid], profs.get(sid)))  # the representative run's own fit
            rec["rigid"] = rec["exp_model"] == M.EXP_RIGID  # the one rule: analysis.maps.compare_models
            if rec["rigid"]:  # a flat profile: no growth to test, neither accepted nor rejected
                rec["exponential"] = None
            out.append(rec)
    return pd.DataFrame(out, columns=MAP_COLUMNS)


#: Columns of fit_quality.csv: the exponential premise, cell by cell over every map.
FIT_QUALITY_COLUMNS = ["slice", "scene_id", "N", "e", "e_wall", "omega", "a", "status", "regime", "beta",
                       "beta_err", "rigid", "fit_rel_err", "exp_chi2", "exp_dof", "exp_chi2_red", "exp_p", "exponential",
                       "beta_lower", "beta_upper", "half_ratio", "exp_model", "exp_delta_chi2", "exp_curvature"]


def fit_quality_table(tables):
    """The fit-quality columns of every map cell of every slice (FIT_QUALITY_COLUMNS)."""
    import pandas as pd

    tables = [t[FIT_QUALITY_COLUMNS] for t in tables if t is not None and len(t)]
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=FIT_QUALITY_COLUMNS)


def maxima_table(tables):
    """The counted local maxima of beta of every slice (rows of the map tables)."""
    import pandas as pd

    tables = [t for t in tables if t is not None and len(t)]
    if not tables:
        return pd.DataFrame(columns=MAP_COLUMNS)
    return pd.concat([t[t["counted"].astype(bool)] for t in tables], ignore_index=True)


def significant_cells(cells):
    """The map cells with beta > 2 sigma (analysis.beta.significant: k_sigma(2) = 2.19 published total
    errors) and a finite lambda (analysis.maps.wavelength)."""
    if cells is None or not len(cells):
        return cells
    from .beta import significant

    sig = significant(cells["beta"].astype(float), cells["beta_total_err"].astype(float)) & (cells["status"] == "ok")
    return cells[sig & np.isfinite(cells["lambda"].astype(float))]


#: Group name of the line through every significant map cell (lambda_fit.csv).
ALL_CELLS = "all map cells, beta > 2 sigma"


def _fit_rows(pts, xcol, min_points, extra=()):
    """Lines through the maxima (weighted by their errors: few points, the paper's Fig. 12 test)
    and through the ``extra`` groups of map cells, unweighted: over a cloud of cells the errors
    of λ grow as λ², so weights would pull the line along the bottom of the cloud."""
    rows = []
    groups = [("all maxima", pts)] + [(f"branch {b}", g) for b, g in pts.groupby("branch")] if len(pts) else []
    unweighted = {name for name, _ in extra}
    groups += list(extra)
    for name, g in groups:
        g = g[np.isfinite(g["lambda"].astype(float))]
        if len(g) < min_points or g[xcol].nunique() < 2:
            rows.append(dict(x=xcol, group=name, n=len(g), slope=None, slope_err=None, intercept=None,
                             intercept_err=None, x_intercept=None, x_intercept_err=None, chi2_red=None,
                             weighted=None))
            continue
        f = M.fit_line(g[xcol].astype(float), g["lambda"].astype(float),
                       None if name in unweighted else g["lambda_err"].astype(float))
        rows.append(dict(x=xcol, group=name, n=f.n, slope=f.slope, slope_err=f.slope_err,
                         intercept=f.intercept, intercept_err=f.intercept_err, x_intercept=f.x_intercept,
                         x_intercept_err=f.x_intercept_err, chi2_red=f.chi2_red, weighted=f.weighted,
                         cov=f.cov, rel_scatter=float(np.std(g["lambda"] - f.predict(g[xcol]))
                                                      / np.mean(g["lambda"]))))
    return rows


def lambda_fit_table(maxima, cells=None, min_points=3):
    """Least-squares lines lambda(a) and lambda(a omega) through the maxima (all, and per branch)
    and through every significant map cell; one row per (x, group)."""
    import pandas as pd

    pts = maxima if maxima is not None and len(maxima) else pd.DataFrame(columns=MAP_COLUMNS)
    if len(pts):
        pts = pts[np.isfinite(pts["lambda"].astype(float))]
    bg = significant_cells(cells)
    extra = [(ALL_CELLS, bg)] if bg is not None and len(bg) else []
    rows = []
    for xcol in ("a", "a_omega"):
        rows += _fit_rows(pts, xcol, min_points, extra)
    return pd.DataFrame(rows)


def line_of(row) -> M.LineFit | None:
    """The LineFit of one row of lambda_fit.csv, or None where there was no line."""
    if row.get("slope") is None or not np.isfinite(float(row["slope"])):
        return None
    chi = row.get("chi2_red")
    return M.LineFit(float(row["slope"]), float(row["slope_err"]), float(row["intercept"]),
                     float(row["intercept_err"]), float(row["cov"]), int(row["n"]),
                     float(chi) if chi is not None and np.isfinite(chi) else math.nan,
                     bool(row["weighted"]))


# --------------------------------------------------------------------------- atlas


def atlas_table(scenes, profiles, grids, **crit):
    """Per atlas scene: N(1-e), regime and the two-part criterion of analysis.maps."""
    import pandas as pd

    df = scenes[in_grids(scenes, grids) & (scenes["solver"] == "reference")]
    profs = _profiles_by_scene(profiles)
    out = []
    for _, r in df.iterrows():
        rec = dict(scene_id=r["scene_id"], N=int(r["N"]), e=float(r["e"]), e_wall=float(r["e_wall"]),
                   omega=float(r["omega"]), a=float(r["a"]), N_1_minus_e=int(r["N"]) * (1 - float(r["e"])),
                   status=r["status"], regime=r["regime"], beta=r["beta"], beta_total_err=r["beta_total_err"],
                   n_solid=None, solid_fraction=None, solid_gap_mean=None, upper_gap_mean=None,
                   sigma_ratio=None, two_part=None)
        p = profs.get(r["scene_id"])
        if r["status"] == "ok" and p is not None and len(p):
            tp = M.two_part_profile(p["zbar"].to_numpy(float), p["sigma"].to_numpy(float), **crit)
            rec.update(n_solid=tp.n_solid, solid_fraction=tp.solid_fraction, solid_gap_mean=tp.solid_gap_mean,
                       upper_gap_mean=tp.upper_gap_mean, sigma_ratio=tp.sigma_ratio, two_part=tp.two_part)
        out.append(rec)
    return pd.DataFrame(out)


def atlas_answer(atlas) -> dict:
    """At which N(1-e) does the two-part column appear?  Per forcing point (omega, a) of the atlas:
    n scenes, n_yes, first_yes, last_no_below, clean, threshold (analysis.maps.onset)."""
    out = {}
    if atlas is None or atlas.empty:
        return out
    for (w, a), g in atlas.groupby(["omega", "a"]):
        g = g[g["two_part"].notna()]
        if g.empty:
            continue
        x_yes, x_no, clean, thr = M.onset(g["N_1_minus_e"], g["two_part"].astype(bool))
        out[(float(w), float(a))] = dict(n=len(g), n_yes=int(g["two_part"].astype(bool).sum()),
                                         first_yes=x_yes, last_no_below=x_no, clean=clean, threshold=thr)
    return out


# --------------------------------------------------------------------------- cross-check

CROSS_KEYS = ["N", "omega", "a", "e", "e_wall", "seed", "transient", "measure", "samples_per_period",
              "plate_law"]
#: Scene columns a pair must also share where the table has them (a grid may list several initial
#: states or gaps: each LAMMPS run is compared with the reference run of its own initial state).
CROSS_EXTRA_KEYS = ["initial", "initial_gap", "width", "geometry"]


def _profile_columns(prof_ref, prof_lmp) -> dict:
    nan = math.nan
    out = dict(profile_chi2=nan, profile_dof=nan, profile_p=nan, worst_bead=None, worst_z=nan,
               reference_sigma_top=nan, reference_sigma_top_err=nan, lammps_sigma_top=nan,
               lammps_sigma_top_err=nan, reference_exp_intercept=nan, lammps_exp_intercept=nan,
               reference_exp_p=nan, lammps_exp_p=nan)
    if prof_ref is None or prof_lmp is None or len(prof_ref) != len(prof_lmp) or not len(prof_ref):
        return out
    for who, p in (("reference", prof_ref), ("lammps", prof_lmp)):
        try:
            f = M.exp_fit(p["zbar"].to_numpy(float), p["sigma"].to_numpy(float), p["sigma_err"].to_numpy(float))
        except FitError:
            continue
        out.update({f"{who}_exp_intercept": f.intercept, f"{who}_exp_p": f.p})
    c = M.profile_chi2(prof_lmp["sigma"].to_numpy(float), prof_lmp["sigma_err"].to_numpy(float),
                       prof_ref["sigma"].to_numpy(float), prof_ref["sigma_err"].to_numpy(float))
    out.update(profile_chi2=c.chi2, profile_dof=c.dof, profile_p=c.p, worst_bead=c.worst_bead,
               worst_z=c.worst_z, reference_sigma_top=float(prof_ref["sigma"].iloc[-1]),
               reference_sigma_top_err=float(prof_ref["sigma_err"].iloc[-1]),
               lammps_sigma_top=float(prof_lmp["sigma"].iloc[-1]),
               lammps_sigma_top_err=float(prof_lmp["sigma_err"].iloc[-1]))
    return out


def crosscheck_table(scenes, grids, profiles=None):
    """Pairs of scenes equal but for the solver: beta and its error from each, their z-score (in
    published errors of the difference, with its Welch–Satterthwaite dof ``z_dof``:
    analysis.inference.agreement), and the whole sigma profiles compared bead by bead
    (analysis.maps.profile_chi2)."""
    import pandas as pd

    df = scenes[in_grids(scenes, grids)]
    keys = CROSS_KEYS + [c for c in CROSS_EXTRA_KEYS if c in df]
    profs = _profiles_by_scene(profiles)
    out = []
    for key, g in df.groupby(keys, sort=True, dropna=False):
        ref = g[g["solver"] == "reference"]
        for _, l in g[g["solver"] == "lammps"].iterrows():
            rec = dict(zip(keys, key))
            rec.update(lammps_scene=l["scene_id"], lammps_status=l["status"], lammps_beta=l["beta"],
                       lammps_beta_err=l["beta_total_err"], lammps_regime=l["regime"],
                       lammps_kn=l["lammps_kn"], lammps_normal=l["lammps_normal"],
                       lammps_wall_seconds=l["wall_seconds"], lammps_error=l["error"])
            if len(ref):
                r = ref.iloc[0]
                rec.update(reference_scene=r["scene_id"], reference_status=r["status"],
                           reference_beta=r["beta"], reference_beta_err=r["beta_total_err"],
                           reference_regime=r["regime"], reference_wall_seconds=r["wall_seconds"])
                try:
                    ag = agreement(float(l["beta"]), float(l["beta_total_err"] or 0), record_dof(l),
                                   float(r["beta"]), float(r["beta_total_err"] or 0), record_dof(r))
                    rec.update(delta_beta=ag.diff, delta_beta_err=ag.err,
                               z_score=ag.diff / ag.err if ag.err > 0 else math.nan, z_dof=ag.dof)
                except (TypeError, ValueError):
                    pass
                ok = r["status"] == "ok" and l["status"] == "ok"
                rec.update(_profile_columns(profs.get(r["scene_id"]) if ok else None,
                                            profs.get(l["scene_id"]) if ok else None))
            out.append(rec)
    return pd.DataFrame(out)
