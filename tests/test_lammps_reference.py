"""LAMMPS against the hard-sphere reference solver (issue 3 cross-check tests; slow).

Ensembles of independent runs (random initial gaps, seeds 1..R) of each solver
at one point of the paper; ensemble means of sigma_i and beta are compared with
their ensemble standard errors (independent runs: an honest error even where the
block errors of one chaotic run are not).  ``benchmarks/lammps_vs_reference.py``
prints the same comparison as a table.

Run with ``make test-slow`` (pytest -m slow).
"""

import functools
import math

import numpy as np
import pytest

pytest.importorskip("analysis.reference")

from analysis.run import run_scene  # noqa: E402
from analysis.scene import Scene  # noqa: E402

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_lammps_reference")

POINT = dict(N=10, omega=0.9, a=2.0, transient=50, measure=200, samples_per_period=50)
SEEDS = range(1, 5)


@functools.lru_cache(maxsize=None)
def lammps_ensemble(kn, e):
    return ensemble("lammps", e, lammps={"kn": kn})


def ensemble(solver, e, **extra):
    sig, beta = [], []
    for s in SEEDS:
        sc = Scene.from_dict({**POINT, "e": e, "e_wall": e, "solver": solver, "seed": s,
                              "initial": "random", **extra})
        r = run_scene(sc)
        sig.append(r["sigma"])
        beta.append(r["beta"])
    sig, beta = np.array(sig), np.array(beta, dtype=float)
    n = len(SEEDS)
    return sig.mean(0), sig.std(0, ddof=1) / math.sqrt(n), beta.mean(), beta.std(ddof=1) / math.sqrt(n)


def disagreement(kn, e, ref):
    s, se, b, bse = lammps_ensemble(kn, e)
    rs, rse, rb, rbse = ref
    z = (s - rs) / np.hypot(se, rse)
    return {"z": z, "beta_z": (b - rb) / math.hypot(bse, rbse),
            "rms_rel": float(np.sqrt(np.mean(((s - rs) / rs) ** 2)))}


@pytest.fixture(scope="module")
def reference_095():
    return ensemble("reference", 0.95)


@pytest.mark.slow
def test_fluidized_point_agrees_within_combined_error(reference_095):
    """N=10, omega=0.9, a=2, e=e'=0.95 at kn=1e6: sigma profile and beta agree with the reference."""
    d = disagreement(1e6, 0.95, reference_095)
    assert abs(d["beta_z"]) < 3, d
    assert np.mean(d["z"] ** 2) < 3 and np.max(np.abs(d["z"])) < 4, d


@pytest.mark.slow
def test_disagreement_shrinks_as_kn_grows(reference_095):
    rms = [disagreement(kn, 0.95, reference_095)["rms_rel"] for kn in (1e4, 1e5, 1e6)]
    assert rms[2] < rms[0], rms
