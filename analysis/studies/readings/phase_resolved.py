r"""The phase-resolved β (issue 35): β(φ) over the whole period, and the maximum over φ with its
error and its bias.

The readings study (docs/paper/readings.md) found that β depends on the plate phase at which Δ is
taken (Fig. 3(b): tenfold over one period), and that Δ at the phase where β(φ) is largest shrinks
λ 6.8-fold.  A maximum over noisy phases is biased upward, so here:

* **β(φ)**: the samples are spp per period at the plate phases φ_j = 2π j / spp (the sampling
  contract of analysis.reference.sample_times), so phase bin j holds one sample per period.  Δ_i(φ_j)
  is the spread (standard deviation, ddof 0, as :func:`analysis.studies.readings.plan.beta_of_phase`)
  of bead i's height over the periods at φ_j, and β(φ_j) the least-squares slope of ln Δ_i(φ_j)
  against the mean height at that phase, over beads ``first .. N − last_from_top``.
* **its error: a block bootstrap over periods.**  The measured window is cut into n_b blocks of
  :data:`BLOCK_PERIODS` consecutive periods (whole periods: the phases of one period stay together,
  so every replicate has one joint β(φ) curve); a replicate draws n_b blocks with replacement and
  recomputes β(φ_j) at every phase.  The published error is the replicates' standard deviation times
  Student's t_factor(n_b − 1) (the project's convention: every published error is a standard error
  times t_factor(dof), analysis.inference), with dof = n_b − 1.
* **the maximum over φ**: θ̂ = max_j β̂(φ_j).  Its bootstrap distribution θ*_b = max_j β*_b(φ_j)
  gives the error (std of θ*, times t_factor(dof)) and the bias estimate
  bias = mean_b θ*_b − θ̂ (> 0: the max over noisy phases picks the phases noise lifted); the
  bias-corrected maximum is θ̂ − bias.  ``max_of_means`` = max_j mean_b β*_b(φ_j) is reported too:
  the bootstrap distribution of the max against the max of the means.

Pure Python: no Snakemake, no file writing here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.errors import FitError, SimulationError
from analysis.inference import significant, t_factor
from analysis.paper import FIT_FIRST, FIT_LAST_FROM_TOP
from analysis.stats import REGIME_TOL

TWO_PI = 2.0 * math.pi
#: e = e′ of the study's runs; BEST_E the one that scored best in the one-change study (e_0.85).
E_VALUES = (0.95, 0.9, 0.85, 0.8)
BEST_E = 0.85
#: periods per bootstrap block (150 measured periods: 15 blocks), replicates, the generator's seed
BLOCK_PERIODS = 10
N_BOOT = 400
SEED = 35


# --------------------------------------------------------------------------- numerics


def period_stack(z, t, omega: float, spp: int) -> np.ndarray:
    """The samples as [period, phase bin, bead] (whole periods only); ValueError when the samples
    are not spp per period on the phase grid φ_j = 2π j / spp starting at φ = 0."""
    z = np.asarray(z, dtype=float)
    t = np.asarray(t, dtype=float)
    if z.ndim != 2 or t.shape != (z.shape[0],):
        raise ValueError(f"z must be [sample, bead] with one time per sample, got {z.shape} and {t.shape}")
    k = np.arange(t.size)
    ph = np.mod(omega * t, TWO_PI) / TWO_PI * spp
    j = np.rint(ph).astype(int) % spp
    if np.any(j != k % spp) or np.any(np.abs(ph - np.rint(ph)) > 1e-6):
        raise ValueError(f"the samples are not {spp} per period on the phase grid 2π j/{spp} from φ = 0")
    P = t.size // spp
    if P < 2:
        raise ValueError(f"β(φ) needs at least 2 whole periods, got {t.size} samples of {spp} per period")
    return z[: P * spp].reshape(P, spp, z.shape[1])


def slopes(zbar, sigma, first: int = FIT_FIRST, last_from_top: int = FIT_LAST_FROM_TOP) -> np.ndarray:
    """Least-squares slope of ln sigma against zbar over beads first .. N − last_from_top, along the
    last axis (any leading shape); NaN where a sigma is 0 or not finite (what analysis.beta.fit_beta
    refuses)."""
    zbar, sigma = np.asarray(zbar, dtype=float), np.asarray(sigma, dtype=float)
    N = zbar.shape[-1]
    sl = slice(first - 1, N - last_from_top)
    z, s = zbar[..., sl], sigma[..., sl]
    if z.shape[-1] < 2:
        raise FitError(f"beta needs at least two beads in i = {first}..N-{last_from_top}; N = {N}")
    good = np.all(np.isfinite(s) & (s > 0) & np.isfinite(z), axis=-1)
    y = np.log(np.where(s > 0, s, 1.0))
    zc = z - z.mean(axis=-1, keepdims=True)
    sxx = np.sum(zc * zc, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        b = np.sum(zc * (y - y.mean(axis=-1, keepdims=True)), axis=-1) / sxx
    return np.where(good & (sxx > 0), b, np.nan)


def block_counts(n_periods: int, block: int, n_boot: int, seed: int = SEED) -> np.ndarray:
    """[n_boot, n_blocks] counts: how often each block of ``block`` periods is drawn in each
    replicate (n_blocks draws with replacement; the periods after the last whole block are unused)."""
    nb = n_periods // block
    if nb < 2:
        raise ValueError(f"a block bootstrap needs at least 2 blocks: {n_periods} periods of {block}")
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, nb, size=(n_boot, nb))
    return np.stack([np.bincount(d, minlength=nb) for d in draws]).astype(float)


def periodic_phases(sigma, first: int = FIT_FIRST, last_from_top: int = FIT_LAST_FROM_TOP,
                    floor: float = REGIME_TOL) -> np.ndarray:
    """True where every spread of the fit range is below ``floor`` (along the last axis): the column
    comes back to the same place every period at that phase, to the stroboscope's tolerance
    (analysis.stats.REGIME_TOL), so there is no spread to grow and β(φ) is undefined (NaN)."""
    s = np.asarray(sigma, dtype=float)
    N = s.shape[-1]
    return np.all(s[..., first - 1: N - last_from_top] < floor, axis=-1)


def weighted_beta_phi(stack, counts=None, block: int = BLOCK_PERIODS, first: int = FIT_FIRST,
                      last_from_top: int = FIT_LAST_FROM_TOP, floor: float = REGIME_TOL,
                      all_phases: bool = False) -> np.ndarray:
    """β(φ_j) of a [period, phase, bead] stack: [phase] from all periods (counts None), or
    [replicate, phase] from the blocks of ``block`` periods weighted by ``counts`` [replicate, block];
    NaN at a periodic phase (:func:`periodic_phases`).  ``all_phases``: the one β over all phases
    instead ([] or [replicate])."""
    x = np.asarray(stack, dtype=float)
    if counts is None:
        if all_phases:
            flat = x.reshape(-1, x.shape[-1])
            m, sd = flat.mean(axis=0), flat.std(axis=0)
        else:
            m, sd = x.mean(axis=0), x.std(axis=0)
        b = slopes(m, sd, first, last_from_top)
        return np.where(periodic_phases(sd, first, last_from_top, floor), np.nan, b)
    nb = counts.shape[1]
    xb = x[: nb * block].reshape(nb, block, *x.shape[1:])
    s1, s2 = xb.sum(axis=1), (xb * xb).sum(axis=1)  # [block, phase, bead]
    n = counts.sum(axis=1)[:, None, None] * block
    if all_phases:
        s1, s2 = s1.sum(axis=1, keepdims=True), s2.sum(axis=1, keepdims=True)
        n = n * x.shape[1]
    m = np.tensordot(counts, s1, axes=1) / n
    var = np.maximum(np.tensordot(counts, s2, axes=1) / n - m * m, 0.0)
    sd = np.sqrt(var)
    b = np.where(periodic_phases(sd, first, last_from_top, floor), np.nan, slopes(m, sd, first, last_from_top))
    return b[:, 0] if all_phases else b


@dataclass(frozen=True)
class MaxOverPhase:
    """θ̂ = max over φ of β(φ) with its bootstrap error (published, at dof) and bias (module docstring)."""

    value: float
    phase: float
    err: float
    dof: float
    boot_mean: float
    bias: float
    max_of_means: float

    @property
    def corrected(self) -> float:
        return self.value - self.bias

    @property
    def significant(self) -> bool:
        """The bias-corrected maximum above 2σ (analysis.inference.significant at dof)."""
        return bool(math.isfinite(self.corrected) and significant(self.corrected, self.err, self.dof))


def max_over_phase(estimate, boot, phases, dof: float) -> MaxOverPhase:
    """The maximum over phases of ``estimate`` [phase] with the replicates ``boot`` [replicate, phase]
    (NaN phases ignored; all NaN: a NaN maximum)."""
    est, bt = np.asarray(estimate, dtype=float), np.asarray(boot, dtype=float)
    nan = math.nan
    if not np.any(np.isfinite(est)):
        return MaxOverPhase(nan, nan, nan, float(dof), nan, nan, nan)
    j = int(np.nanargmax(est))
    with np.errstate(invalid="ignore"):
        fin = np.isfinite(bt)
        bmax = np.where(fin.any(axis=1), np.max(np.where(fin, bt, -np.inf), axis=1), np.nan)
    bmax = bmax[np.isfinite(bmax)]
    if bmax.size < 2:
        return MaxOverPhase(float(est[j]), float(phases[j]), nan, float(dof), nan, nan, nan)
    means = np.array([np.nanmean(c) if np.isfinite(c).any() else np.nan for c in bt.T])
    bm = float(bmax.mean())
    return MaxOverPhase(float(est[j]), float(phases[j]), float(np.std(bmax, ddof=1) * t_factor(dof)), float(dof),
                        bm, bm - float(est[j]), float(np.nanmax(means)))


@dataclass(frozen=True)
class PhaseBeta:
    """β(φ) of one run: phases, β at each, its published error (bootstrap, dof = n_blocks − 1), the
    replicates, and the maximum over φ."""

    phases: np.ndarray
    beta: np.ndarray
    err: np.ndarray
    dof: float
    boot: np.ndarray
    maximum: MaxOverPhase
    all_beta: float  # β over all phases (the readings' default Δ), from the same samples
    all_err: float  # its block-bootstrap published error (same dof)
    sigma_min: np.ndarray  # [phase]: the smallest spread of the fitted beads at each phase (units d)


def phase_beta(z, t, omega: float, spp: int, first: int = FIT_FIRST, last_from_top: int = FIT_LAST_FROM_TOP,
               block: int = BLOCK_PERIODS, n_boot: int = N_BOOT, seed: int = SEED) -> PhaseBeta:
    """β(φ) of one run with its block-bootstrap errors and its maximum over φ (module docstring)."""
    stack = period_stack(z, t, omega, spp)
    counts = block_counts(stack.shape[0], block, n_boot, seed)
    dof = float(counts.shape[1] - 1)
    est = weighted_beta_phi(stack, None, block, first, last_from_top)
    boot = weighted_beta_phi(stack, counts, block, first, last_from_top)
    fin = np.isfinite(boot)
    with np.errstate(invalid="ignore"):
        sd = np.array([np.std(c[f], ddof=1) if f.sum() >= 2 else np.nan for c, f in zip(boot.T, fin.T)])
    phases = TWO_PI * np.arange(spp) / spp
    ball = float(weighted_beta_phi(stack, None, block, first, last_from_top, all_phases=True))
    ab = weighted_beta_phi(stack, counts, block, first, last_from_top, all_phases=True)
    ab = ab[np.isfinite(ab)]
    aerr = float(np.std(ab, ddof=1) * t_factor(dof)) if ab.size >= 2 and math.isfinite(ball) else math.nan
    smin = stack.std(axis=0)[:, first - 1: stack.shape[2] - last_from_top].min(axis=1)
    return PhaseBeta(phases, est, sd * t_factor(dof), dof, boot, max_over_phase(est, boot, phases, dof), ball, aerr,
                     smin)


# --------------------------------------------------------------------------- the study's runs


def tasks(st) -> list[dict]:
    """Every run: for each e of E_VALUES, the map cells of the readings study (st.Ns x omegas x amps)
    and the Fig. 3 points at N = 10 (dict(e, grid, N, omega, a); a Fig. 3 point on the map is run once)."""
    out = []
    for e in E_VALUES:
        seen = set()
        cells = [("maps", N, w, a) for N in st.Ns for w in st.omegas for a in st.amps]
        cells += [("fig3", 10, w, a) for _, w, a in st.fig3]
        for grid, N, w, a in cells:
            key = (N, round(w, 10), round(a, 10))
            if key not in seen:
                seen.add(key)
                out.append(dict(e=e, grid=grid, N=N, omega=w, a=a))
    return out


ROW_KEYS = ("e", "grid", "N", "omega", "a", "status", "regime", "beta_all", "beta_all_err", "beta_max", "beta_max_phase",
            "beta_max_err", "beta_max_dof", "beta_max_bias", "beta_max_corrected", "beta_max_of_means",
            "beta_max_significant", "beta_max_sigma_min", "beta_min", "error")
CURVE_KEYS = ("e", "grid", "N", "omega", "a", "phase", "beta", "beta_err", "dof")


def run_one(task: dict, st) -> tuple[dict, list[dict]]:
    """(row, curve) of one run: β over all phases, the maximum over φ with error and bias; β(φ) with
    its errors at every phase."""
    from analysis.stats import classify_regime
    from analysis.studies.readings.plan import scene_of, simulate

    base = dict(task)
    try:
        scene = scene_of(st, f"e_{task['e']:g}" if task["e"] != 0.95 else "default", task["N"], task["omega"],
                         task["a"])
        if abs(scene.e - task["e"]) > 1e-12:
            raise SimulationError(f"scene e {scene.e} is not the task's {task['e']}")
        t, z = simulate(scene, "default")
    except SimulationError as exc:
        return dict(base, status="failed", error=str(exc)), []
    spp = scene.samples_per_period
    pb = phase_beta(z, t, scene.omega, spp, st.first, st.last_from_top)
    m = pb.maximum
    jmax = int(np.nanargmax(pb.beta)) if np.isfinite(pb.beta).any() else None
    row = dict(base, status="ok", regime=classify_regime(z[::spp]), beta_all=pb.all_beta, beta_all_err=pb.all_err,
               beta_max=m.value, beta_max_sigma_min=float(pb.sigma_min[jmax]) if jmax is not None else math.nan,
               beta_max_phase=m.phase, beta_max_err=m.err, beta_max_dof=m.dof, beta_max_bias=m.bias,
               beta_max_corrected=m.corrected, beta_max_of_means=m.max_of_means, beta_max_significant=m.significant,
               beta_min=float(np.nanmin(pb.beta)) if np.isfinite(pb.beta).any() else math.nan, error=None)
    curve = [dict(base, phase=float(p), beta=float(b), beta_err=float(e), dof=pb.dof)
             for p, b, e in zip(pb.phases, pb.beta, pb.err)]
    return {k: row.get(k) for k in ROW_KEYS}, curve
