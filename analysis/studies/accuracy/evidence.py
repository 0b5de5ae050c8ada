"""The column-drop experiment: why the TC model and soft spheres differ from the hard-sphere limit.

Evidence for the verdicts (:mod:`analysis.studies.accuracy.verdict`): one impact of a touching column on a
static plate, with every model.
"""

from __future__ import annotations

import numpy as np

from analysis.scene import Scene

def column_drop(N: int, e: float, e_wall: float, model: str, value: float | None = None,
                gap: float = 1e-9) -> dict:
    """A touching column dropped at speed 1 onto a static plate, no gravity: outgoing velocities.

    model: ``icm`` (hard spheres, binary collisions in time order, no regularization:
    :func:`analysis.lammps_driver.hard_sphere_column_drop`), ``cluster`` (v_stick =
    value) or ``tc`` (t_c = value) with the reference solver's exact kernel, or
    ``hooke`` / ``hertz`` (kn = value) with LAMMPS
    (:func:`analysis.lammps_driver.column_drop`).  Returns the column's restitution
    (centre-of-mass speed out / in), the kinetic-energy ratio and the velocities;
    ``collapse`` is True if the binary collisions never end (inelastic collapse).
    """
    from analysis import lammps_driver as ld

    v = None
    collapse = False
    if model == "icm":
        v = ld.hard_sphere_column_drop(N, e, e_wall, gap=gap)
        collapse = v is None
    elif model in ("cluster", "tc"):
        from analysis.reference.engine import Column, integrate_exact

        kw = {"v_stick": value} if model == "cluster" else {"tc": value}
        col = Column(N=N, omega=1.0, a=0.0, e=e, e_wall=e_wall, g=0.0, regularization=model,
                     max_events_per_period=10**6, **kw)
        z0 = 0.5 + np.arange(N) * (1.0 + gap) + gap
        raw = integrate_exact(col, z0, -np.ones(N), np.array([2.0 * N]))
        v = raw.extra["v_end"]
    elif model in ("hooke", "hertz"):
        v = ld.column_drop(N, e, e_wall, kn=float(value), normal=model)
    else:
        raise ValueError(model)
    if v is None:
        return {"model": model, "value": value, "collapse": collapse, "restitution": 0.0,
                "energy_ratio": 0.0, "v_bottom": 0.0, "v_top": 0.0}
    v = np.asarray(v, dtype=float)
    return {"model": model, "value": value, "collapse": collapse, "restitution": float(v.mean()),
            "energy_ratio": float(np.mean(v**2)), "v_bottom": float(v[0]), "v_top": float(v[-1])}


def drop_evidence(scene: Scene, kns=(1e4, 1e5, 1e6, 1e7), tcs=(1e-3, 1e-4, 1e-5),
                  v_sticks=(1e-3, 1e-6)) -> list[dict]:
    """The column-drop experiment (:func:`column_drop`) for the scene's N, e, e' with every model."""
    N, e, ew = scene.N, scene.e, scene.e_wall
    out = [column_drop(N, e, ew, "icm")]
    out += [column_drop(N, e, ew, "cluster", v) for v in v_sticks]
    out += [column_drop(N, e, ew, "tc", t) for t in tcs]
    if e > 0 and ew > 0:
        for normal in ("hooke", "hertz"):
            out += [column_drop(N, e, ew, normal, kn) for kn in kns]
    return out


