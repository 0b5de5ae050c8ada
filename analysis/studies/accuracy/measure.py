"""Running a rung: an ensemble of seeds through a solver, its pooled statistics and its cost.

Stage 2 of the accuracy study (see :mod:`analysis.studies.accuracy` for the statistics and the cost).
"""

from __future__ import annotations

import math
import re
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from analysis.beta import fit_beta
from analysis.errors import AnalysisError, FitError
from analysis.scene import Scene, canon
from analysis.stats import summarize
from analysis.studies.accuracy.settings import Setting



_LAMMPS_WARM = [False]


def warm(scene: Scene) -> None:
    """Compile (or load) the solver's kernels / library before anything is timed."""
    if scene.solver == "reference":
        from analysis.reference.engine import warm_up

        warm_up(scene.reference.method)
    elif not _LAMMPS_WARM[0]:
        import MDAnalysis  # noqa: F401 -- the dump reader: a one-time import, not a cost of the run

        from analysis import dumps  # noqa: F401
        from analysis.lammps_env import lammps

        lmp = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        lmp.close()
        _LAMMPS_WARM[0] = True


def simulate(scene: Scene):
    """The scene's Trajectory from its solver (the reference solver or LAMMPS), in this process.

    A LAMMPS run works in a temporary directory that is removed afterwards, also when the run
    fails (the failure's message keeps the LAMMPS error; the study writes no file but its
    rules' outputs and logs).
    """
    if scene.solver == "reference":
        from analysis.reference import simulate as reference_simulate

        return reference_simulate(scene)
    from analysis.lammps_driver import simulate as lammps_simulate

    with tempfile.TemporaryDirectory(prefix="accuracy_lammps_") as wd:
        try:
            return lammps_simulate(scene, workdir=wd)
        except AnalysisError as exc:
            text = str(exc).replace(f" (log: {Path(wd) / 'log.lammps'})", "")
            raise AnalysisError(text) from None


_BUDGET_RE = re.compile(r"(\d+) events by this time")
_PERIODS_RE = re.compile(r"\(([0-9.eE+-]+) periods\)")


def ensemble_stats(zs: Sequence[np.ndarray], spp: int) -> dict:
    """Pooled profile and beta of independent runs, with jackknife-over-runs errors.

    ``zs``: list of z[k, i] arrays (one per run, same N).  Returns zbar, sigma,
    beta (pooled, :func:`analysis.stats.summarize`), their standard errors
    zbar_se, sigma_se, beta_se (jackknife over runs if there are >= 2, else the
    block errors), beta_se_block (from the runs' own block errors), per-run
    betas and regimes.
    """
    zs = [np.asarray(z, dtype=float) for z in zs]
    R = len(zs)
    if R == 0:
        raise ValueError("no runs")
    pooled = np.concatenate(zs, axis=0)
    res = summarize(pooled, spp)
    per = [summarize(z, spp) for z in zs]
    out = {
        "zbar": np.asarray(res["zbar"]), "sigma": np.asarray(res["sigma"]), "beta": res["beta"],
        "fit_error": res["fit_error"], "runs": R,
        "betas": [p["beta"] for p in per], "regimes": [p["regime"] for p in per],
        "beta_se_runs_block": [p["beta_stat_err"] for p in per],
    }
    be = [p["beta_stat_err"] for p in per]
    out["beta_se_block"] = (float(math.sqrt(sum(b * b for b in be)) / R)
                            if all(b is not None for b in be) else math.nan)
    if R >= 2:
        mu = pooled.mean(axis=0)
        s1 = np.array([(z - mu).sum(axis=0) for z in zs])
        s2 = np.array([((z - mu) ** 2).sum(axis=0) for z in zs])
        n = np.array([z.shape[0] for z in zs], dtype=float)
        T1, T2, Tn = s1.sum(0), s2.sum(0), n.sum()
        zl, sl, bl = [], [], []
        for i in range(R):
            m = Tn - n[i]
            a1 = (T1 - s1[i]) / m
            a2 = (T2 - s2[i]) / m
            sig = np.sqrt(np.maximum(a2 - a1 * a1, 0.0))
            zb = a1 + mu
            zl.append(zb)
            sl.append(sig)
            try:
                bl.append(fit_beta(zb, sig).beta)
            except FitError:
                bl.append(math.nan)
        zl, sl, bl = np.array(zl), np.array(sl), np.array(bl)
        f = (R - 1) / R
        out["zbar_se"] = np.sqrt(f * ((zl - zl.mean(0)) ** 2).sum(0))
        out["sigma_se"] = np.sqrt(f * ((sl - sl.mean(0)) ** 2).sum(0))
        out["beta_se"] = float(math.sqrt(f * float(np.sum((bl - bl.mean()) ** 2)))) \
            if np.all(np.isfinite(bl)) else math.nan
        out["se_kind"] = "jackknife over runs"
    else:
        out["zbar_se"] = np.asarray(res["zbar_err"])
        out["sigma_se"] = np.asarray(res["sigma_err"])
        out["beta_se"] = res["beta_stat_err"] if res["beta_stat_err"] is not None else math.nan
        out["se_kind"] = "blocks of the one run"
    return out


def regime_summary(regimes: Iterable[str]) -> str:
    """One regime if all runs agree, else counts: ``irregular:2,2T:1``."""
    c = Counter(regimes)
    if len(c) == 1:
        return next(iter(c))
    return ",".join(f"{k}:{v}" for k, v in c.most_common())


def measure(base: Scene, setting: Setting, *, spp: int | None = None, max_cpu_seconds: float = math.inf,
            log=None) -> dict:
    """Run one (scene, method, setting) as an ensemble; never raises for a failed run.

    Returns a JSON-able dict: the setting, status (ok / partial / failed),
    error_message, the ensemble statistics (:func:`ensemble_stats`), costs and
    diagnostics.  A run that fails (event budget, beads passing through each
    other, a refused LAMMPS step ...) makes the measurement ``failed`` with the
    message and the CPU time spent.  If the CPU time of the runs so far exceeds
    ``max_cpu_seconds``, the remaining seeds are skipped (``partial``).
    """
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    zs, cpu, events, steps, periods = [], 0.0, 0, 0, 0.0
    diag = {"tc_elastic": 0, "collisions": 0, "sticks": 0, "pair_contact_fraction": [], "max_overlap": []}
    status, msg, spp_used = "ok", None, spp
    done = []
    for seed in setting.seeds:
        sc = setting.scene(base, seed)
        spp_used = sc.samples_per_period
        warm(sc)
        c0 = time.process_time()
        try:
            tr = simulate(sc)
        except AnalysisError as exc:
            cpu += time.process_time() - c0
            status, msg = "failed", str(exc)
            m, mp = _BUDGET_RE.search(msg), _PERIODS_RE.search(msg)
            if m and mp:
                diag["failed_events_per_period"] = float(m.group(1)) / max(float(mp.group(1)), 1e-9)
            log(f"  {setting.method} {setting.label} seed {seed}: FAILED: {msg}")
            break
        c = time.process_time() - c0
        cpu += c
        zs.append(tr.z)
        done.append(seed)
        x = tr.extra
        periods += sc.transient + sc.measure
        events += int(tr.events)
        if "steps" in x:
            steps += int(x["steps"])
        counts = x.get("counts") or {}
        diag["tc_elastic"] += int(counts.get("tc_elastic", 0))
        diag["collisions"] += int(counts.get("collisions", x.get("collisions", 0)) or 0)
        diag["sticks"] += int(counts.get("stick", 0))
        ov = x.get("overlap")
        if ov:
            diag["pair_contact_fraction"].append(ov["fraction_pair_contacts"])
            diag["max_overlap"].append(max(ov["max_pair_overlap"], ov["max_wall_overlap"]))
        log(f"  {setting.method} {setting.label} seed {seed}: {c:.2f} s CPU, "
            f"{tr.events} {'steps' if sc.solver == 'lammps' else 'events'}")
        if cpu > max_cpu_seconds and seed != setting.seeds[-1]:
            status = "partial"
            msg = (f"stopped after {len(done)} of {len(setting.seeds)} seeds: {cpu:.0f} s CPU exceeds "
                   f"max_cpu_seconds = {max_cpu_seconds:g}")
            log(f"  {setting.method} {setting.label}: {msg}")
            break
    out = {"setting": setting.as_dict(), "status": status, "error_message": msg, "seeds_done": done,
           "cpu_seconds": cpu, "events": events, "steps": steps, "periods": periods,
           "events_per_period": events / periods if periods > 0 else None,
           "cpu_per_period": cpu / periods if periods > 0 else None,
           "tc_elastic_fraction": (diag["tc_elastic"] / diag["collisions"]) if diag["collisions"] else None,
           "sticks_per_period": (diag["sticks"] / periods if periods > 0 and
                                 setting.changes.get("reference", {}).get("regularization") == "cluster"
                                 else None),
           "pair_contact_fraction": float(np.mean(diag["pair_contact_fraction"]))
           if diag["pair_contact_fraction"] else None,
           "max_overlap": float(np.max(diag["max_overlap"])) if diag["max_overlap"] else None,
           "failed_events_per_period": diag.get("failed_events_per_period")}
    # a failed setting has no answer (its finished runs only count in the cost)
    if zs and status != "failed":
        st = ensemble_stats(zs, spp_used or base.samples_per_period)
        out.update(jsonable(st))
        out["regime"] = regime_summary(st["regimes"])
    return out


def jsonable(d: Mapping) -> dict:
    """``d`` with numpy arrays as lists and numpy floats as floats."""
    out = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray):
            out[k] = v.tolist()
        elif isinstance(v, (np.floating,)):
            out[k] = float(v)
        else:
            out[k] = v
    return out


def measure_ladder(base: Scene, settings: Sequence[Setting], *, max_cpu_seconds=math.inf, log=None,
                   stop_after_failure: bool = True) -> list[dict]:
    """Measure the rungs coarse to fine.  After a rung fails for cost (event budget or CPU cap),
    the finer rungs of a t_c / v_stick / dt ladder cost more still: they are recorded as skipped."""
    log = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    rows, blocked = [], None
    for s in settings:
        if blocked is not None:
            rows.append({"setting": s.as_dict(), "status": "skipped", "cpu_seconds": 0.0,
                         "error_message": f"not run: the coarser rung {blocked} already exceeded the budget"})
            log(f"  {s.method} {s.label}: skipped ({rows[-1]['error_message']})")
            continue
        log(f"{s.method} {s.label}: {len(s.seeds)} seeds x ({canon(s.transient)} + {canon(s.window)}) T")
        r = measure(base, s, max_cpu_seconds=max_cpu_seconds, log=log)
        rows.append(r)
        costly = (r["status"] == "partial" or
                  (r["status"] == "failed" and "budget" in (r["error_message"] or "")))
        if stop_after_failure and costly and not s.method.startswith("lammps"):
            blocked = s.label
    return rows


