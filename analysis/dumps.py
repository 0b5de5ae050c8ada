"""LAMMPS dumps read with MDAnalysis, and per-layer statistics as an ``AnalysisBase``.

The LAMMPS inputs of this project (``lammps_inputs/``) write a text dump
``id x y z`` (unscaled, ``dump_modify sort id``, ``format float %.9g``) on the
sample steps of the sampling contract, in a box whose lower corner is fixed at
z = 0 (``boundary f f fm``).  MDAnalysis reads it with its ``LAMMPSDUMP``
reader.  The reader's known traps, and what this module does about them:

* **Box-origin shift.**  ``DumpReader`` subtracts each frame's lower box corner
  from the positions (MDAnalysis boxes start at 0).  The inputs keep the lower z
  bound fixed at 0, so nothing is shifted in z; :func:`dump_header` reads the
  bounds and :func:`open_dump` refuses a dump whose lower z bound is not 0
  instead of silently returning shifted heights.
* **float32.**  MDAnalysis holds positions as float32: a height z is known to
  about ``|z| * 6e-8`` (1e-6 d at z = 16).  Everything downstream works in
  float64 on the rounded values (mean first, then squared deviations; never
  E[z^2] - E[z]^2 in float32).  Overlaps of soft contacts (~N g / kn) are far
  above that resolution for kn <= 1e6; note it when comparing smaller effects.
* **dt.**  ``DumpReader`` sets time = step * dt with dt = 1 unless told; pass
  the LAMMPS time step explicitly.  The analysis itself uses the integer step
  numbers, so scene times are exact: t = (step - step0) * dt.
* **Columns.**  The reader needs ``x y z``; ``id`` lets it order the atoms.  In
  the 1D column x = y = 0 and only z is used.

:class:`LayerProfile` is the one per-frame analysis: it collects per-layer
heights z[k, i] of every frame (float64) and hands them to
:func:`analysis.stats.summarize` -- the one code path for zbar, sigma, error
bars, beta and the regime.  In 1D a layer is a bead (beads never pass each
other).  Subclasses redefine :meth:`LayerProfile.n_layers` and
:meth:`LayerProfile.layer_heights` (e.g. the quasi-2D cell: layers = height
rank within vertical slices); everything else is inherited.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from .stats import profile as _profile
from .stats import summarize


@dataclass(frozen=True)
class DumpHeader:
    """The header of the first frame of a LAMMPS text dump."""

    step: int
    n_atoms: int
    bounds: tuple[tuple[float, float], tuple[float, float], tuple[float, float]]
    boundary: str  # e.g. "ff ff fm"
    columns: tuple[str, ...]


def dump_header(path: str | Path) -> DumpHeader:
    """Parse the first frame header of a LAMMPS text dump (orthogonal box)."""
    with open(path) as fh:
        lines = [fh.readline() for _ in range(9)]
    if not lines[0].startswith("ITEM: TIMESTEP"):
        raise ValueError(f"{path}: not a LAMMPS text dump (first line {lines[0].strip()!r})")
    if not lines[4].startswith("ITEM: BOX BOUNDS"):
        raise ValueError(f"{path}: unexpected header line {lines[4].strip()!r}")
    boundary = " ".join(lines[4].split()[3:])
    bounds = tuple(tuple(float(v) for v in lines[i].split()[:2]) for i in (5, 6, 7))
    if not lines[8].startswith("ITEM: ATOMS"):
        raise ValueError(f"{path}: unexpected header line {lines[8].strip()!r}")
    return DumpHeader(step=int(lines[1]), n_atoms=int(lines[3]), bounds=bounds,  # type: ignore[arg-type]
                      boundary=boundary, columns=tuple(lines[8].split()[2:]))


def open_dump(path: str | Path, dt: float, *, require_zlo_zero: bool = True):
    """An MDAnalysis Universe on a LAMMPS text dump written by ``lammps_inputs/``.

    ``dt`` is the LAMMPS time step (the reader's time is step * dt).  The dump
    must carry ``id`` and unscaled ``x y z``; with ``require_zlo_zero`` its lower
    z bound must be 0 so that MDAnalysis's box-origin shift is a no-op in z.
    """
    import MDAnalysis as mda

    head = dump_header(path)
    missing = [c for c in ("id", "x", "y", "z") if c not in head.columns]
    if missing:
        raise ValueError(f"{path}: dump lacks column(s) {missing}; need id and unscaled x y z "
                         f"(got {' '.join(head.columns)})")
    if require_zlo_zero and head.bounds[2][0] != 0.0:
        raise ValueError(f"{path}: lower z bound is {head.bounds[2][0]!r}, not 0: MDAnalysis would "
                         "shift every height by it (use a box with origin 0 in z)")
    with warnings.catch_warnings():
        # the dump topology has no masses or types; the analysis needs neither
        warnings.simplefilter("ignore", UserWarning)
        u = mda.Universe(str(path), topology_format="LAMMPSDUMP", format="LAMMPSDUMP",
                         lammps_coordinate_convention="unscaled", dt=dt)
    return u


class LayerProfile(AnalysisBase):
    """Per-layer heights of every frame, their mean and variance, and the common summary.

    Parameters
    ----------
    atomgroup : the beads (in 1D, in id order: bead 1 lowest).
    samples_per_period : frames per plate period (for the stroboscopic regime).
    z_offset : subtracted from every height (the input's ``zoff``: LAMMPS z = scene z + zoff).
    n_blocks : blocks for the error bars (see :mod:`analysis.stats`).

    After :meth:`run`, ``results`` holds ``z`` (n_frames, n_layers) float64,
    ``steps`` (LAMMPS step of each frame, or the frame index for readers without
    steps), ``times`` (the reader's times), ``zbar``, ``variance``, ``sigma``
    (float64, per layer), ``order_violations`` (frames in which layers were out
    of order: in 1D, beads passed through each other) and ``summary`` (the dict of
    :func:`analysis.stats.summarize`).
    """

    def __init__(self, atomgroup, samples_per_period: int, z_offset: float = 0.0,
                 n_blocks: int = 10, **kwargs):
        super().__init__(atomgroup.universe.trajectory, **kwargs)
        self.atomgroup = atomgroup
        self.samples_per_period = int(samples_per_period)
        self.z_offset = float(z_offset)
        self.n_blocks = int(n_blocks)

    # ------------------------------------------------------------ what a layer is
    @property
    def n_layers(self) -> int:
        """Number of layers (1D: one per bead)."""
        return self.atomgroup.n_atoms

    def layer_heights(self) -> np.ndarray:
        """Height of every layer in the current frame, float64, lowest layer first.

        1D column: bead i's z (atoms are in id order, bead 1 lowest), minus z_offset.
        """
        return self.atomgroup.positions[:, 2].astype(np.float64) - self.z_offset

    # ------------------------------------------------------------ AnalysisBase hooks
    def _prepare(self):
        self._z = np.empty((self.n_frames, self.n_layers), dtype=np.float64)
        self._steps = np.empty(self.n_frames, dtype=np.int64)
        self._times = np.empty(self.n_frames, dtype=np.float64)

    def _single_frame(self):
        i = self._frame_index
        self._z[i] = self.layer_heights()
        self._steps[i] = int(self._ts.data.get("step", self._ts.frame))
        self._times[i] = float(self._ts.time)

    def _conclude(self):
        z = self._z
        prof = _profile(z, self.n_blocks)
        self.results.z = z
        self.results.steps = self._steps
        self.results.times = self._times
        self.results.zbar = prof["zbar"]
        self.results.sigma = prof["sigma"]
        self.results.variance = prof["sigma"] ** 2
        self.results.order_violations = int(np.count_nonzero(np.any(np.diff(z, axis=1) <= 0, axis=1)))
        self.results.summary = summarize(z, self.samples_per_period, self.n_blocks)


def read_column(path: str | Path, dt: float, samples_per_period: int, z_offset: float = 0.0,
                n_blocks: int = 10) -> LayerProfile:
    """Read a 1D-column dump and run :class:`LayerProfile` on it (all beads, id order)."""
    u = open_dump(path, dt)
    prof = LayerProfile(u.atoms, samples_per_period, z_offset=z_offset, n_blocks=n_blocks)
    prof.run()
    return prof
