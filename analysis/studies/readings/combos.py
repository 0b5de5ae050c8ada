r"""The paper's readings in combination (issue 35): the plan, its runs and its score.

The one-change study (:mod:`analysis.studies.readings.plan`) changed one choice at a time.  Its finding: more dissipation
gives the paper's regimes, the phase and the fit's z shrink λ, and no single change does both.
Here a *combination* is one physics reading and one analysis reading made of three choices:

=====================  ======================================================================
choice                 values
=====================  ======================================================================
physics (runs)         e = e′ ∈ {0.95, 0.9, 0.85, 0.8} on today's solver (exact event-driven,
                       rigid-cluster regularization); e = 0.95 with a plate more dissipative
                       than the beads, e′ ∈ {0.8, 0.7}; and the collapse model as a reading
                       where today's cluster regularization turns many columns into rigid
                       blocks: the TC model with the config's t_c (``base.reference.tc``,
                       10⁻⁴) at e = e′ = 0.85, and the paper's stepped scheme (dt = 10⁻³, a
                       collision only for an approaching overlapping pair) at e = e′ = 0.85
                       and 0.8
phase (analysis)       Δ over ``all`` samples; at a ``fixed`` plate phase; at the ``impact``
                       (the phase where the mean gap between bead 1 and the plate is smallest);
                       at the phase where β(φ) is largest (``max``, β(φ) under the same z and
                       fit range as the combination)
z (analysis)           the mean ``height`` of bead i, or the bead ``index`` i
fit range (analysis)   beads 3..N−2 (``paper``), the ``top`` half N/2 + 1..N, the ``lower``
                       half 1..N/2 (the complement of the top half: the part the paper calls
                       solid-like)
=====================  ======================================================================

Why e′ ∈ {0.8, 0.7} at e = 0.95: the paper states e′ separately from e (its Eq. 3) and shows
results "for e = e′ = 0.95".  A plate of another material than the beads is the ordinary case,
and a plate that dissipates more than the bead pairs puts the dissipation where the energy enters.
The one-change study found the paper's regimes at e = e′ ≤ 0.85 and a rigid column at 0.7; the
values 0.8 and 0.7 for e′ alone ask whether the plate's dissipation by itself gives those regimes
while the beads keep the paper's stated e = 0.95.

Every combination of one physics reading and one value of each analysis choice is run: 9
physics readings × 4 × 2 × 3 = 216 combinations.  (The plan as first committed also had TC at
e = e′ = 0.8; it was dropped after that commit and before any result was seen, for cost: its runs
near the event budget take ~5 CPU s each, and at the machine's load of ~13 on 2 cores the study
would not have finished in time.)  The analysis readings never make runs of their
own: each run of a physics reading is analysed once per analysis reading in the process that ran
it (:func:`plan` gives each run the list of combinations it feeds).

The score (fixed before the runs, as in the one-change study)
-------------------------------------------------------------
Each combination is judged by the 13 statements of :mod:`analysis.studies.readings.rules` with its functions, unchanged
(:func:`analysis.studies.readings.rules.score_table`): the 7 Fig. 3 regimes, T and 2T in each of
the N = 10, 12, 14 maps, the size of λ at the maxima of β, the slope of the line through them and
the critical aω ≈ 1.75.  The score is the number of statements that agree; ties are broken by how
close the median λ / λ(paper) over the map cells with β > 2σ comes to 1 in log, then by the
table's order (:func:`analysis.studies.readings.rules.closest`).

The diagnosis (fixed before the runs): a combination *reproduces the paper's size of λ and its
regimes together* when its verdict on λ at the maxima agrees (median λ / λ(paper) there in
[0.5, 2]) and so do the three statements "T and 2T in the map N = 10, 12, 14"
(:func:`reproduces`).  The page names the best such combination, or states that none does.

The maps are coarser than the one-change study's (every other cell of its 9 × 13: 5 × 7 cells
per N, ``paper_readings.combos`` in config/paper_readings.yaml) so that the TC runs, which cost
~1 CPU s each at e ≤ 0.85, fit the budget.  A coarser map has fewer cells to find maxima of β in,
so the λ statements can be inconclusive more often than on the finer map.

Pure Python: no Snakemake, no file writing here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from analysis.beta import fit_beta
from analysis.errors import FitError, SceneError, SimulationError
from analysis.studies.readings import plan as P

MODELS = ("cluster", "tc", "stepped")
PHASES = ("all", "fixed", "impact", "max")
ZS = ("height", "index")
FITS = ("paper", "top", "lower")

#: the physics readings of the committed plan: (e, e′, collapse model)
PHYSICS = ((0.95, 0.95, "cluster"), (0.9, 0.9, "cluster"), (0.85, 0.85, "cluster"), (0.8, 0.8, "cluster"),
           (0.95, 0.8, "cluster"), (0.95, 0.7, "cluster"),
           (0.85, 0.85, "tc"), (0.85, 0.85, "stepped"), (0.8, 0.8, "stepped"))


@dataclass(frozen=True)
class Physics:
    e: float
    e_wall: float
    model: str  # cluster, tc or stepped

    @property
    def name(self) -> str:
        s = f"e{self.e:g}" + ("" if self.e_wall == self.e else f"_ew{self.e_wall:g}")
        return s if self.model == "cluster" else f"{self.model}_{s}"

    @property
    def label(self) -> str:
        ee = f"e = e′ = {self.e:g}" if self.e_wall == self.e else f"e = {self.e:g}, e′ = {self.e_wall:g}"
        return {"cluster": f"{ee}, rigid cluster", "tc": f"{ee}, TC model", "stepped": f"{ee}, stepped scheme"}[self.model]


@dataclass(frozen=True)
class Analysis:
    phase: str
    z: str
    fit: str

    @property
    def name(self) -> str:
        return f"{self.phase}/{self.z}/{self.fit}"


def combo_name(ph: Physics, an: Analysis) -> str:
    """The combination's name, e.g. ``e0.85|max/index/lower``."""
    return f"{ph.name}|{an.name}"


def split_name(name: str) -> tuple[str, str]:
    """(physics name, analysis name) of a combination's name."""
    p, _, a = str(name).partition("|")
    return p, a


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class Combos:
    st: P.Settings  # the one-change study's settings, with the combinations' map grid
    physics: tuple  # Physics
    analyses: tuple  # Analysis
    tc: float
    batches: int
    name: str

    @property
    def combos(self) -> tuple:
        return tuple(combo_name(p, a) for p in self.physics for a in self.analyses)


def _choices(values, known, where) -> tuple:
    vals = list(values) if isinstance(values, (list, tuple)) else [values]
    for v in vals:
        if v not in known:
            raise SceneError(where, v, "one of " + ", ".join(known))
    if not vals:
        raise SceneError(where, values, "a non-empty list of " + ", ".join(known))
    return tuple(vals)


def _physics(spec, where="paper_readings.combos.physics") -> tuple:
    out = []
    for k, p in enumerate(spec):
        if not isinstance(p, dict) or "e" not in p:
            raise SceneError(f"{where}[{k}]", p, "a mapping {e, e_wall (default e), model (default cluster)}")
        e, ew = p["e"], p.get("e_wall", p["e"])
        for key, v in (("e", e), ("e_wall", ew)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 < float(v) <= 1.0:
                raise SceneError(f"{where}[{k}].{key}", v, "a restitution coefficient in (0, 1]")
        model = _choices(p.get("model", "cluster"), MODELS, f"{where}[{k}].model")[0]
        out.append(Physics(float(e), float(ew), model))
    names = [p.name for p in out]
    if len(set(names)) != len(names):
        raise SceneError(where, names, "physics readings without repeats")
    if not out:
        raise SceneError(where, spec, "at least one physics reading")
    return tuple(out)


def settings(cfg: dict, base: dict) -> Combos:
    """The combinations' settings from the ``paper_readings`` section (its ``combos`` subsection)
    and the campaign's ``base`` scene; unknown choices are refused by name."""
    c = dict(cfg.get("combos") or {})
    if not c:
        raise SceneError("paper_readings.combos", None, "a combos section (config/paper_readings.yaml)")
    st = P.settings(cfg, base)
    st = replace(st, omegas=P.grid_values(c.get("omega", cfg["omega"]), "paper_readings.combos.omega"),
                 amps=P.grid_values(c.get("a", cfg["a"]), "paper_readings.combos.a"), readings=("default",))
    spec = c.get("physics")
    physics = _physics(spec) if spec is not None else tuple(Physics(*p) for p in PHYSICS)
    analyses = tuple(Analysis(ph, z, f) for ph in _choices(c.get("phase", list(PHASES)), PHASES, "paper_readings.combos.phase")
                     for z in _choices(c.get("z", list(ZS)), ZS, "paper_readings.combos.z")
                     for f in _choices(c.get("fit", list(FITS)), FITS, "paper_readings.combos.fit"))
    for N in st.Ns:
        for f in {a.fit for a in analyses}:
            P.check_fit_range(*fit_of(f, N, st), N, where=f"paper_readings.combos.fit ({f})")
    tc = float((base.get("reference") or {}).get("tc", 1e-4))
    return Combos(st=st, physics=physics, analyses=analyses, tc=tc, batches=int(c.get("batches", 6)),
                  name=str(c.get("name", "combos")))


def fit_of(fit: str, N: int, st: P.Settings) -> tuple[int, int]:
    """(first, last_from_top) of a fit range: ``paper`` (the study's 3..N−2), ``top`` (N/2 + 1..N),
    ``lower`` (1..N/2)."""
    if fit == "paper":
        return st.first, st.last_from_top
    if fit == "top":
        return P.top_half(N)
    if fit == "lower":
        return 1, N - N // 2
    raise SceneError("paper_readings.combos.fit", fit, "one of " + ", ".join(FITS))


# --------------------------------------------------------------------------- the runs


def scene_of(cs: Combos, ph: Physics, N: int, omega: float, a: float):
    """The validated Scene of one run of a physics reading."""
    from analysis.scene import Scene

    st = cs.st
    d = dict(st.base)
    d.update(N=N, omega=omega, a=a, transient=st.transient, measure=st.measure,
             samples_per_period=st.samples_per_period, solver="reference", e=ph.e, e_wall=ph.e_wall)
    ref = dict(d.get("reference") or {})
    if ph.model == "stepped":
        ref.update(method="stepped", dt=st.dt)
    else:
        ref.update(method="exact", regularization=ph.model, tc=cs.tc)
    d["reference"] = ref
    return Scene.from_dict(d)


#: relative CPU cost of a run of each model (measured at e = 0.85: cluster ~0.05 s, stepped
#: ~0.1 s, TC ~0.9 s a run of 250 periods), for dealing runs into batches of about equal cost
COST = {"cluster": 1.0, "stepped": 3.0, "tc": 20.0}


def plan(cs: Combos) -> list[list[dict]]:
    """The runs cut into cs.batches batches of about equal cost: one run per physics reading and
    cell (maps, Fig. 3 points, named points), each with the list of combinations it feeds (every
    analysis reading of its physics reading: those never make runs of their own)."""
    names = [an.name for an in cs.analyses]
    runs = [dict(physics=ph.name, e=ph.e, e_wall=ph.e_wall, model=ph.model, grid=grid, N=N, omega=w, a=a,
                 analyses=list(names)) for ph in cs.physics for grid, N, w, a in P.cells(cs.st)]
    return P.deal(runs, cs.batches, lambda r: COST[r["model"]] * r["N"] / r["omega"])


def phase_curve(z, t, omega: float, spp: int, zmode: str, first: int, last: int):
    """(phases, beta(phi)) from the samples of each plate phase bin alone, z the mean height of each
    bead in that bin (``height``) or the bead index (``index``); NaN where no fit."""
    z = np.asarray(z, dtype=float)
    bins = P.phase_bins(t, omega, spp)
    idx = np.arange(1, z.shape[1] + 1, dtype=float)
    phis, betas = [], []
    for j in range(spp):
        sel = z[bins == j]
        phis.append(P.TWO_PI * j / spp)
        if len(sel) < 2:
            betas.append(math.nan)
            continue
        try:
            betas.append(fit_beta(idx if zmode == "index" else sel.mean(axis=0), sel.std(axis=0), first, last).beta)
        except FitError:
            betas.append(math.nan)
    return np.array(phis), np.array(betas)


def analyse(z, t, scene, an: Analysis, cs: Combos, impact: float | None = None) -> dict:
    """beta, its errors, lambda and the half-column betas of one run read by one analysis reading
    (the keys of analysis.stats.summarize, plus phase, beta_lower, beta_upper).  The phase is
    chosen first (its samples alone), then z is the bead index if asked (each bead's mean moved to
    i, spreads unchanged), then the fit range.  The regime is the stroboscope's of the positions."""
    from analysis.maps import half_slopes
    from analysis.stats import classify_regime, summarize

    z = np.asarray(z, dtype=float)
    spp, N = scene.samples_per_period, scene.N
    first, last = fit_of(an.fit, N, cs.st)
    x, x_spp, phase = z, spp, math.nan
    if an.phase != "all":
        if an.phase == "fixed":
            phase = cs.st.phase
        elif an.phase == "impact":
            phase = P.impact_phase(z, t, scene) if impact is None else impact
        else:
            phis, betas = phase_curve(z, t, scene.omega, spp, an.z, first, last)
            phase = float(phis[int(np.nanargmax(betas))]) if np.any(np.isfinite(betas)) else 0.0
        j = int(round(phase / P.TWO_PI * spp)) % spp
        x, x_spp = z[P.phase_bins(t, scene.omega, spp) == j], 1
    if an.z == "index":
        x = P.with_means(x, np.arange(1, N + 1))
    res = summarize(x, x_spp, first=first, last_from_top=last)
    res["regime"] = classify_regime(z[::spp])
    lo, up = half_slopes(res["zbar"], res["sigma"], first, last)
    res.update(phase=phase, beta_lower=lo, beta_upper=up)
    return res


ROW_KEYS = ("reading", "physics", "model", "phase_reading", "z", "fit", "grid", "scene_id", "N", "e", "e_wall",
            "omega", "a", "status", "regime", "beta", "beta_err", "beta_stat_err", "beta_total_err",
            "beta_total_dof", "lambda", "lambda_err", "lambda_status", "beta_lower", "beta_upper", "phase",
            "impact_phase", "error", "wall_seconds", "cpu_seconds")


def run_one(task: dict, cs: Combos) -> tuple[list[dict], list[dict]]:
    """Rows (one per combination the run feeds) and the position profile of one run."""
    import time

    from analysis.stats import profile

    ph = Physics(task["e"], task["e_wall"], task["model"])
    scene = scene_of(cs, ph, task["N"], task["omega"], task["a"])
    sid = f"{ph.name}/N~{scene.N}/omega~{scene.omega:g}_a~{scene.a:g}"
    ans = [Analysis(*a.split("/")) for a in task["analyses"]]
    base = dict(physics=ph.name, model=ph.model, grid=task["grid"], scene_id=sid, N=scene.N, e=scene.e,
                e_wall=scene.e_wall, omega=scene.omega, a=scene.a)
    per = lambda an: dict(reading=combo_name(ph, an), phase_reading=an.phase, z=an.z, fit=an.fit)  # noqa: E731
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        t, z = P.simulate(scene, "stepped_approaching" if ph.model == "stepped" else ph.name)
    except SimulationError as exc:
        return [dict(base, **per(an), status="failed", error=str(exc)) for an in ans], []
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    imp = P.impact_phase(z, t, scene)
    rows = []
    for an in ans:
        res = analyse(z, t, scene, an, cs, impact=imp)
        rows.append(dict(base, **per(an), status="ok", impact_phase=imp, wall_seconds=wall, cpu_seconds=cpu,
                         error=None, **{k: res.get(k) for k in ROW_KEYS if k in res}))
    p = profile(z)
    prof = [dict(scene_id=sid, bead=i + 1, zbar=float(p["zbar"][i]), zbar_err=float(p["zbar_err"][i]),
                 sigma=float(p["sigma"][i]), sigma_err=float(p["sigma_err"][i])) for i in range(scene.N)]
    return rows, prof


def run_tasks(tasks, cs: Combos, progress=None, label: str = "paper_combos batch"):
    """(rows, profiles) DataFrames of a batch of runs, in one process (progress as in .plan)."""
    import pandas as pd

    from ...campaign.execute import terminal_stream
    from ...progress import Progress

    term = terminal_stream()
    shown = Progress(len(tasks), label, unit="runs", stream=term) if term is not None else None
    rows, profs = [], []
    for k, task in enumerate(tasks):
        r, p = run_one(task, cs)
        rows += r
        profs += p
        if progress is not None:
            progress(k + 1, len(tasks))
        if shown is not None:
            shown.update(k + 1)
    return pd.DataFrame(rows, columns=list(ROW_KEYS)), pd.DataFrame(profs, columns=list(P.PROFILE_KEYS))


# --------------------------------------------------------------------------- the score


def score_table(rows, profiles, cs_or_names):
    """(scores, statements) of every combination by the rules of .rules, unchanged; the scores
    gain the combination's parts (physics, phase, z, fit)."""
    from analysis.studies.readings import rules as RS

    names = cs_or_names.combos if isinstance(cs_or_names, Combos) else tuple(cs_or_names)
    scores, long = RS.score_table(rows, profiles, names)
    parts = [split_name(n) for n in scores["reading"]]
    scores.insert(1, "physics", [p for p, _ in parts])
    for k, key in enumerate(("phase_reading", "z", "fit")):
        scores.insert(2 + k, key, [a.split("/")[k] if a else "" for _, a in parts])
    return scores, long


REGIME_STATEMENTS = ("regular_N10", "regular_N12", "regular_N14")


def reproduces(score_row) -> bool:
    """Whether a combination reproduces the paper's size of λ and its regimes together: λ at the
    maxima agrees, and T and 2T appear in each of the three maps (fixed before the runs)."""
    return score_row["lambda_scale"] == "agrees" and all(score_row[s] == "agrees" for s in REGIME_STATEMENTS)


def of_physics(rows, profiles, cs: Combos, physics: str):
    """(rows, profiles, combination names) of one physics reading (SceneError for an unknown one)."""
    names = [combo_name(p, a) for p in cs.physics if p.name == physics for a in cs.analyses]
    if not names:
        raise SceneError("paper_combos physics", physics, "one of " + ", ".join(p.name for p in cs.physics))
    r = rows[rows["physics"] == physics]
    return r, profiles[profiles["scene_id"].isin(set(r["scene_id"]))], names
