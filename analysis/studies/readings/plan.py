r"""Readings of the paper (issue 25): why our beta is ~15 times smaller than Sano's.

The default campaign's lambda = 2 pi d / beta is about 15 times the paper's line.  The paper
leaves open several choices; each *reading* below changes one of them alone from today's default
(the campaign's ``base`` scene: the exact event-driven solver with the cluster regularization,
e = e' = 0.95, Delta_i the standard deviation of bead i's height over every sample of the window,
beta the least-squares slope of ln Delta_i against the mean height over beads 3..N-2):

==========================  ====================================================================
reading                     what changes
==========================  ====================================================================
``default``                 nothing (today's default)
``e_0.9`` ... ``e_0.7``     e = e' (a more dissipative column than the paper says)
``stepped_approaching``     the paper's stepped scheme, dt = 1e-3, a collision applied only to an
                            overlapping pair that approaches (analysis.reference._kernels)
``stepped_every_pair``      the same, a collision applied to every pair with |z_{i+1} - z_i| <= d
                            (an overlapping pair can collide again in the next step)
``phase_fixed``             Delta over the samples at one plate phase (``phase``), not all phases
``phase_impact``            Delta at the plate phase of the plate-layer impact (the phase where the
                            mean gap between bead 1 and the plate is smallest)
``phase_max``               Delta at the plate phase where beta(phi) is largest
``gaps``                    Delta of the gaps z_{i+1} - z_i (the dilatation), fitted against the
                            pairs' mean mid-height, pairs 3..N-3
``top_half``                the fit over the top half of the beads, N//2 + 1 .. N
``bead_index``              z in the fit is the bead index i, not the mean height
``log10``                   log10 instead of ln in the fit of Delta ~ exp(beta z)
==========================  ====================================================================

A *physics* reading (``default``, ``e_*``, ``stepped_*``) needs runs of its own; an *analysis*
reading reads the samples of the default runs differently, so each default run is analysed once
per analysis reading in the process that ran it (never stored samples).  The study runs in batches
of scenes, one process per batch (:func:`plan`, :func:`run_tasks`); the scoring is in
:mod:`analysis.studies.readings.rules`.  Pure Python: no Snakemake, no file writing here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.beta import BLOCK_DOF, fit_beta, record_dof, significant, wavelength
from analysis.errors import FitError, SceneError, SimulationError
from analysis.paper import FIT_FIRST, FIT_LAST_FROM_TOP, PAPER_DT, PAPER_E

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Reading:
    name: str
    kind: str  # "physics" or "analysis"
    label: str  # one line for the table


def _registry() -> dict[str, Reading]:
    rows = [("default", "physics", "today's default (exact solver, e = e′ = 0.95, Δ of positions over all phases, "
                                   "beads 3..N−2, z = mean height, ln)")]
    rows += [(f"e_{e:g}", "physics", f"e = e′ = {e:g}") for e in (0.9, 0.85, 0.8, 0.7)]
    rows += [("stepped_approaching", "physics", "stepped scheme, dt = 1e-3, collision only for an approaching overlapping pair"),
             ("stepped_every_pair", "physics", "stepped scheme, dt = 1e-3, collision for every pair with |z_{i+1} − z_i| ≤ d"),
             ("phase_fixed", "analysis", "Δ at one fixed plate phase"),
             ("phase_impact", "analysis", "Δ at the plate phase of the plate–layer impact"),
             ("phase_max", "analysis", "Δ at the plate phase where β(φ) is largest"),
             ("gaps", "analysis", "Δ of the gaps z_{i+1} − z_i (the dilatation)"),
             ("top_half", "analysis", "fit over the top half of the beads"),
             ("bead_index", "analysis", "z = bead index in the fit"),
             ("log10", "analysis", "log₁₀ instead of ln in the fit")]
    return {n: Reading(n, k, lab) for n, k, lab in rows}


READINGS = _registry()
ANALYSIS = tuple(n for n, r in READINGS.items() if r.kind == "analysis")


def check_readings(names) -> list[str]:
    """The reading names, each one of READINGS (SceneError naming the unknown one and the known ones)."""
    out = []
    for n in names:
        if n not in READINGS:
            raise SceneError("paper_readings.readings", n, "a known reading (" + ", ".join(READINGS) + ")")
        out.append(str(n))
    return out


def check_phase(phase, where: str = "paper_readings.phase") -> float:
    """A plate phase in [0, 2 pi) (SceneError naming ``where`` otherwise)."""
    ok = isinstance(phase, (int, float)) and not isinstance(phase, bool) and math.isfinite(phase) \
        and 0.0 <= float(phase) < TWO_PI
    if not ok:
        raise SceneError(where, phase, "a plate phase in [0, 2π) (radians)")
    return float(phase)


def check_fit_range(first, last_from_top, N: int, where: str = "paper_readings.fit") -> tuple[int, int]:
    """(first, last_from_top) of a fit over beads first .. N - last_from_top with at least 3 beads."""
    for key, v in (("first", first), ("last_from_top", last_from_top)):
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "first" else 0):
            raise SceneError(f"{where}.{key}", v, "an integer >= 1" if key == "first" else "an integer >= 0")
    n = N - last_from_top - first + 1
    if n < 3:
        raise SceneError(where, f"beads {first}..N−{last_from_top}",
                         f"a fit range of at least 3 beads (N = {N} gives {max(n, 0)})")
    return int(first), int(last_from_top)


def top_half(N: int) -> tuple[int, int]:
    """(first, last_from_top) of the top half of N beads: N//2 + 1 .. N."""
    return N // 2 + 1, 0


# --------------------------------------------------------------------------- the study's settings


@dataclass(frozen=True)
class Settings:
    readings: tuple
    Ns: tuple
    omegas: tuple
    amps: tuple
    fig3: tuple  # ((label, omega, a), ...) at N = 10
    points: tuple  # ((name, N, omega, a), ...): the named points of the table
    transient: float
    measure: float
    samples_per_period: int
    dt: float
    phase: float
    first: int
    last_from_top: int
    batches: int
    base: dict  # the campaign's base scene (today's default)


def grid_values(spec, where):
    """A list of numbers, or a range {start, stop, step} (SceneError naming ``where``)."""
    if isinstance(spec, dict):
        start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
        if not step > 0 or stop < start:
            raise SceneError(where, spec, "a range {start, stop, step} with step > 0 and stop >= start")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        return tuple(round(start + k * step, 10) for k in range(n))
    vals = spec if isinstance(spec, list) else [spec]
    return tuple(float(v) for v in vals)


def settings(cfg: dict, base: dict) -> Settings:
    """The study's settings from the config's ``paper_readings`` section (schema-checked) and the
    campaign's ``base`` scene; bad readings, phases and fit ranges are refused by name."""
    from analysis.verdicts import FIG3

    readings = check_readings(cfg.get("readings") or list(READINGS))
    if "default" not in readings:
        readings = ["default"] + readings  # every reading is scored against today's default
    Ns = tuple(int(n) for n in cfg["N"])
    first, last = cfg["fit"]["first"], cfg["fit"]["last_from_top"]
    for N in Ns:
        check_fit_range(first, last, N)
    points = tuple((str(p["name"]), int(p["N"]), float(p["omega"]), float(p["a"])) for p in cfg["points"])
    return Settings(readings=tuple(readings), Ns=Ns, omegas=grid_values(cfg["omega"], "paper_readings.omega"),
                    amps=grid_values(cfg["a"], "paper_readings.a"),
                    fig3=tuple((lab, w, a) for lab, w, a, *_ in FIG3), points=points,
                    transient=float(cfg["transient"]), measure=float(cfg["measure"]),
                    samples_per_period=int(cfg["samples_per_period"]), dt=float(cfg.get("dt", PAPER_DT)),
                    phase=check_phase(cfg.get("phase", 0.0)), first=int(first), last_from_top=int(last),
                    batches=int(cfg["batches"]), base=dict(base))


# --------------------------------------------------------------------------- the tasks


def physics_of(reading: str) -> str:
    """The physics reading whose runs a reading reads (analysis readings read the default's)."""
    return "default" if READINGS[reading].kind == "analysis" else reading


def scene_of(st: Settings, physics: str, N: int, omega: float, a: float):
    """The validated Scene of one run of a physics reading."""
    from analysis.scene import Scene

    d = {k: v for k, v in st.base.items()}
    d.update(N=N, omega=omega, a=a, transient=st.transient, measure=st.measure,
             samples_per_period=st.samples_per_period, solver="reference")
    if physics.startswith("e_"):
        d["e"] = d["e_wall"] = float(physics[2:])
    else:
        d.setdefault("e", PAPER_E)
        d.setdefault("e_wall", d["e"])
    if physics.startswith("stepped_"):
        d["reference"] = {**dict(d.get("reference") or {}), "method": "stepped", "dt": st.dt}
    return Scene.from_dict(d)


def cells(st) -> list[tuple]:
    """The (grid, N, omega, a) of one physics reading's runs: the maps, the Fig. 3 points and the
    named points, each (N, omega, a) once (the first grid that names it keeps it)."""
    out = [("maps", N, w, a) for N in st.Ns for w in st.omegas for a in st.amps]
    out += [("fig3", 10, w, a) for _, w, a in st.fig3]
    out += [("point", N, w, a) for _, N, w, a in st.points]
    seen, unique = set(), []
    for grid, N, w, a in out:
        key = (N, round(w, 10), round(a, 10))
        if key not in seen:
            seen.add(key)
            unique.append((grid, N, w, a))
    return unique


def deal(runs: list[dict], batches: int, cost) -> list[list[dict]]:
    """Runs dealt round-robin into ``batches`` batches (at most one per run) after sorting them by
    ``cost``, largest first: batches of about equal cost."""
    runs = sorted(runs, key=cost, reverse=True)
    nb = max(1, min(batches, len(runs)))
    out = [[] for _ in range(nb)]
    for k, r in enumerate(runs):
        out[k % nb].append(r)
    return out


def plan(st: Settings) -> list[list[dict]]:
    """The runs of the study cut into st.batches batches of about equal cost: each run is a dict
    (physics, grid, N, omega, a, readings: the readings it feeds).  Stepped runs cost more (about
    N T / dt steps a period), so batches are dealt round-robin after sorting by a cost estimate."""
    physics = sorted({physics_of(r) for r in st.readings}, key=list(READINGS).index)
    feeds = {p: [r for r in st.readings if physics_of(r) == p] for p in physics}
    runs = [dict(physics=p, grid=grid, N=N, omega=w, a=a, readings=feeds[p])
            for p in physics for grid, N, w, a in cells(st)]
    return deal(runs, st.batches,
                lambda r: (50.0 if r["physics"].startswith("stepped") else 1.0) * r["N"] / r["omega"])


def batch_of(batches, index) -> list[dict]:
    """The runs of batch ``index`` (its number, as the workflow's 3-digit text) of a plan; a
    SceneError naming the batches there are (none without a paper_readings section)."""
    i = int(index)
    if not 0 <= i < len(batches):
        there = f"a batch 000..{len(batches) - 1:03d}" if batches else "no batch: the config has no paper_readings section"
        raise SceneError("paper_readings batch", index, there)
    return batches[i]


# --------------------------------------------------------------------------- one run, every reading


def simulate(scene, physics: str):
    """(t, z[k, i]) of one run of a physics reading (the reference solver; the stepped readings on
    its stepped engine with the reading's collision rule)."""
    from analysis import reference as R
    from analysis.reference.engine import integrate_stepped

    if physics.startswith("stepped_"):
        z0, v0 = R.initial_state(scene)
        ts = R.sample_times(scene)
        raw = integrate_stepped(R.column_of(scene), z0, v0, ts, scene.reference.dt,
                                every_pair=physics == "stepped_every_pair")
        return ts, raw.z
    tr = R.simulate(scene)
    return tr.t, tr.z


def plate_phases(t, omega: float) -> np.ndarray:
    """The plate phase omega t mod 2 pi of each sample (the plate law a sin(omega t))."""
    return np.mod(omega * np.asarray(t, dtype=float), TWO_PI)


def phase_bins(t, omega: float, spp: int) -> np.ndarray:
    """The phase bin 0 .. spp-1 of each sample (samples are spp per period, so a bin is one phase)."""
    return np.rint(plate_phases(t, omega) / TWO_PI * spp).astype(int) % spp


def beta_of_phase(z, t, omega: float, spp: int, first: int = FIT_FIRST, last: int = FIT_LAST_FROM_TOP):
    """(phases, beta(phi)): beta from the samples of each plate phase bin alone (NaN where no fit)."""
    z = np.asarray(z, dtype=float)
    bins = phase_bins(t, omega, spp)
    phis, betas = [], []
    for j in range(spp):
        sel = z[bins == j]
        phis.append(TWO_PI * j / spp)
        try:
            betas.append(fit_beta(sel.mean(axis=0), sel.std(axis=0), first, last).beta if len(sel) >= 2 else math.nan)
        except FitError:
            betas.append(math.nan)
    return np.array(phis), np.array(betas)


def impact_phase(z, t, scene) -> float:
    """The plate phase of the plate-layer impact: the phase bin where the mean gap between bead 1
    and the plate, z_1 - z_p - 1/2, is smallest."""
    zp, _ = scene.plate(np.asarray(t, dtype=float))
    gap = np.asarray(z, dtype=float)[:, 0] - zp - 0.5
    bins = phase_bins(t, scene.omega, scene.samples_per_period)
    means = [gap[bins == j].mean() if np.any(bins == j) else np.inf for j in range(scene.samples_per_period)]
    return TWO_PI * int(np.argmin(means)) / scene.samples_per_period


def with_means(x, means):
    """x[k, i] shifted so that column i has the mean ``means[i]`` (spreads unchanged)."""
    return x - x.mean(axis=0) + np.asarray(means, dtype=float)[None, :]


def analyse(z, t, scene, reading: str, st: Settings) -> dict:
    """beta, its errors, lambda and the half-column betas of one run read by ``reading`` (the
    summarize keys of analysis.stats, plus phase, beta_lower, beta_upper).  The regime is always
    the stroboscope's of the positions (a reading changes Delta or the fit, not the motion)."""
    from analysis.maps import half_slopes
    from analysis.stats import classify_regime, summarize

    z = np.asarray(z, dtype=float)
    spp, N = scene.samples_per_period, scene.N
    first, last = st.first, st.last_from_top
    phase = math.nan
    scale = 1.0
    x, x_spp = z, spp
    if reading in ("phase_fixed", "phase_impact", "phase_max"):
        if reading == "phase_fixed":
            phase = st.phase
        elif reading == "phase_impact":
            phase = impact_phase(z, t, scene)
        else:
            phis, betas = beta_of_phase(z, t, scene.omega, spp, first, last)
            phase = float(phis[int(np.nanargmax(betas))]) if np.any(np.isfinite(betas)) else 0.0
        j = int(round(phase / TWO_PI * spp)) % spp
        x, x_spp = z[phase_bins(t, scene.omega, spp) == j], 1
    elif reading == "gaps":
        mid = 0.5 * (z[:, 1:] + z[:, :-1])
        x = with_means(np.diff(z, axis=1), mid.mean(axis=0))  # pairs (i, i+1), i = 1 .. N-1:
        # first .. (N-1) - last_from_top = 3 .. N-3, both beads of each pair inside 3 .. N-2
    elif reading == "top_half":
        first, last = top_half(N)
    elif reading == "bead_index":
        x = with_means(z, np.arange(1, N + 1))
    elif reading == "log10":
        scale = 1.0 / math.log(10.0)
    res = summarize(x, x_spp, first=first, last_from_top=last)
    res["regime"] = classify_regime(z[::spp])
    if scale != 1.0 and res["beta"] is not None:
        for k in ("beta", "beta_err", "beta_stat_err", "beta_total_err"):
            res[k] = res[k] * scale if res[k] is not None else None
        lam, lam_err, status = wavelength(res["beta"], res["beta_total_err"], dof=record_dof(res))
        res.update({"lambda": lam if math.isfinite(lam) else None,
                    "lambda_err": lam_err if math.isfinite(lam_err) else None, "lambda_status": status})
    lo, up = half_slopes(res["zbar"], res["sigma"], first, last)
    res.update(phase=phase, beta_lower=lo * scale, beta_upper=up * scale)
    return res


ROW_KEYS = ("reading", "physics", "grid", "scene_id", "N", "e", "e_wall", "omega", "a", "status", "regime",
            "beta", "beta_err", "beta_stat_err", "beta_total_err", "beta_total_dof", "lambda", "lambda_err",
            "lambda_status", "beta_lower", "beta_upper", "phase", "impact_phase", "error", "wall_seconds")


def run_one(task: dict, st: Settings) -> tuple[list[dict], list[dict], list[dict]]:
    """Rows (one per reading the run feeds), the position profile and (default runs at the Fig. 3
    and named points) beta(phi) over the period of one run."""
    import time

    scene = scene_of(st, task["physics"], task["N"], task["omega"], task["a"])
    sid = f"{task['physics']}/N~{scene.N}/omega~{scene.omega:g}_a~{scene.a:g}"
    base = dict(physics=task["physics"], grid=task["grid"], scene_id=sid, N=scene.N, e=scene.e,
                e_wall=scene.e_wall, omega=scene.omega, a=scene.a)
    t0 = time.perf_counter()
    try:
        t, z = simulate(scene, task["physics"])
    except SimulationError as exc:
        return [dict(base, reading=r, status="failed", error=str(exc)) for r in task["readings"]], [], []
    wall = time.perf_counter() - t0
    rows, prof, curve = [], [], []
    imp = impact_phase(z, t, scene)
    if task["grid"] in ("point", "fig3") and task["physics"] == "default":
        for phi, b in zip(*beta_of_phase(z, t, scene.omega, scene.samples_per_period, st.first, st.last_from_top)):
            curve.append(dict(scene_id=sid, N=scene.N, omega=scene.omega, a=scene.a, phase=float(phi),
                              beta=float(b), impact_phase=imp))
    for r in task["readings"]:
        res = analyse(z, t, scene, r, st)
        rows.append(dict(base, reading=r, status="ok", impact_phase=imp, wall_seconds=wall, error=None,
                         **{k: res.get(k) for k in ROW_KEYS if k in res}))
        if r == task["readings"][0]:
            from analysis.stats import profile

            p = profile(z)
            prof = [dict(scene_id=sid, bead=i + 1, zbar=float(p["zbar"][i]), zbar_err=float(p["zbar_err"][i]),
                         sigma=float(p["sigma"][i]), sigma_err=float(p["sigma_err"][i])) for i in range(scene.N)]
    return rows, prof, curve


CURVE_KEYS = ("scene_id", "N", "omega", "a", "phase", "beta", "impact_phase")
PROFILE_KEYS = ("scene_id", "bead", "zbar", "zbar_err", "sigma", "sigma_err")


def run_tasks(tasks, st: Settings, progress=None, label: str = "paper_readings batch"):
    """(rows, profiles, curves) DataFrames of a batch of runs, in one process.  ``progress(k, n)``
    is called after each run; inside a workflow job the terminal also gets a line every 30 s: runs
    done, of how many, the estimated end (analysis.progress)."""
    import pandas as pd

    from ...campaign.execute import terminal_stream
    from ...progress import Progress

    term = terminal_stream()
    shown = Progress(len(tasks), label, unit="runs", stream=term) if term is not None else None
    rows, profs, curves = [], [], []
    for k, task in enumerate(tasks):
        r, p, c = run_one(task, st)
        rows += r
        profs += p
        curves += c
        if progress is not None:
            progress(k + 1, len(tasks))
        if shown is not None:
            shown.update(k + 1)
    return (pd.DataFrame(rows, columns=list(ROW_KEYS)), pd.DataFrame(profs, columns=list(PROFILE_KEYS)),
            pd.DataFrame(curves, columns=list(CURVE_KEYS)))


def significant_rows(rows):
    """Rows with a status ok and beta > 2 sigma (analysis.beta.significant, Student-t at each row's
    beta_total_dof; rows without one, older than issue 31, at BLOCK_DOF)."""
    ok = rows[rows["status"] == "ok"]
    b, e = ok["beta"].astype(float).fillna(0.0), ok["beta_total_err"].astype(float).fillna(np.inf)
    d = (ok["beta_total_dof"].astype(float).fillna(BLOCK_DOF) if "beta_total_dof" in ok
         else np.full(len(ok), float(BLOCK_DOF)))
    keep = [bool(significant(bi, ei, dof=di)) for bi, ei, di in zip(b, e, np.asarray(d, dtype=float))]
    return ok[np.asarray(keep, dtype=bool)]
