r"""Per-layer statistics of a quasi-2D dump (the quasi-2D beta) and the packing checks.

:class:`SliceLayerProfile` (an ``AnalysisBase``, subclass of
:class:`analysis.dumps.LayerProfile`) cuts the cell into slices of width ~1 d
(:func:`analysis.cells.quasi2d.surface.n_slices`).  In every frame, **layer i of slice j is
the i-th lowest bead whose centre lies in slice j** (height rank, 1 = lowest).
A slice of width d holds N beads on average, but the count fluctuates; a
(frame, slice) pair with fewer than L beads is left out for every layer, where
L is the largest number of layers <= N such that at least 95 % of the pairs
hold L beads (``layers_used``, ``layer_coverage`` in the result).  sigma_i is
the *temporal* spread: each slice's own time mean of layer i is removed before
pooling, so sigma_i^2 is the mean over slices of the variance in time of layer
i, and zbar_i is the mean height of layer i.  The pooled, centred samples go
through :func:`analysis.stats.summarize` (the one statistics path): beta fitted
over layers 3..L-2 as in 1D, its error from blocks of slices.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.cells.quasi2d import surface as surf
from analysis.dumps import LayerProfile
from analysis.scene import Scene
from analysis.cells.quasi2d.cell import LAYER_COVERAGE, SURFACE_RANK, Q2DTiming, timing


def open_dcd(path: str | Path, n_atoms: int, dt: float):
    """An MDAnalysis Universe on a LAMMPS DCD dump of n_atoms beads (frame spacing dt).

    LAMMPS writes DCD positions as they are (no box-origin shift, float32,
    sorted by atom id); ``dt`` is passed explicitly because DCD headers carry
    the LAMMPS time step rather than the sampling interval.
    """
    import warnings

    import MDAnalysis as mda

    u = mda.Universe.empty(n_atoms, trajectory=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # DCD headers written by LAMMPS lack some fields
        u.load_new(str(path), format="DCD", dt=dt)
    return u


# =========================================================================== analysis


class SliceLayerProfile(LayerProfile):
    """Per-layer heights of a quasi-2D cell: layer i = the i-th lowest bead of each slice.

    Besides the layers it collects the free surface h[k, j] (the topmost bead of
    slice j in frame k) and the bead count of each slice.  See the module
    docstring for the definitions.  After :meth:`run`, ``results`` holds
    ``rank_z`` (frames, slices, L_max; NaN where a slice has fewer beads),
    ``counts`` (frames, slices), ``surface`` (frames, slices), ``layers_used``
    (L), ``layer_coverage`` (fraction of (frame, slice) pairs with >= L beads),
    ``layer_mean`` (frames, L: slice-averaged layer heights), ``stacked``
    (the pooled, slice-centred samples, rows = valid (slice, frame) pairs),
    ``zbar``, ``sigma`` and ``summary`` (:func:`analysis.stats.summarize` of
    ``stacked``).
    """

    def __init__(self, atomgroup, samples_per_period: int, width: float, n_layers: int,
                 z_offset: float = 0.0, slice_width: float = surf.SLICE_WIDTH,
                 n_blocks: int = 10, coverage: float = LAYER_COVERAGE, **kwargs):
        super().__init__(atomgroup, samples_per_period, z_offset=z_offset, n_blocks=n_blocks,
                         **kwargs)
        self.width = float(width)
        self.n_nominal = int(n_layers)
        self.n_slices = surf.n_slices(self.width, slice_width)
        self.l_max = int(n_layers) + 3
        self.coverage = float(coverage)

    @property
    def n_layers(self) -> int:
        return self.l_max

    def _prepare(self):
        K, S = self.n_frames, self.n_slices
        self._rank = np.full((K, S, self.l_max), np.nan)
        self._surface = np.full((K, S), np.nan)
        self._surface_k = np.full((K, S), np.nan)
        self._counts = np.zeros((K, S), dtype=np.int32)
        self._steps = np.empty(K, dtype=np.int64)
        self._times = np.empty(K, dtype=np.float64)
        self._nonfinite = 0

    def _single_frame(self):
        i = self._frame_index
        pos = self.atomgroup.positions
        if not np.all(np.isfinite(pos)):
            self._nonfinite += 1
        x = pos[:, 0].astype(np.float64)
        z = pos[:, 2].astype(np.float64) - self.z_offset
        S = self.n_slices
        j = surf.slice_index(x, self.width, S)
        order = np.lexsort((z, j))
        js, zs = j[order], z[order]
        counts = np.bincount(js, minlength=S)
        starts = np.cumsum(counts) - counts
        rank = np.arange(js.size) - starts[js]
        keep = rank < self.l_max
        self._rank[i, js[keep], rank[keep]] = zs[keep]
        occ = counts > 0
        self._surface[i, occ] = zs[(starts + counts - 1)[occ]]
        deep = counts >= SURFACE_RANK
        self._surface_k[i, deep] = zs[(starts + counts - SURFACE_RANK)[deep]]
        self._counts[i] = counts
        self._steps[i] = int(self._ts.data.get("step", self._ts.frame))
        self._times[i] = float(self._ts.time)

    def _conclude(self):
        from analysis.stats import summarize

        K, S = self.n_frames, self.n_slices
        counts = self._counts
        L = 0
        for cand in range(min(self.n_nominal, self.l_max), 0, -1):
            if np.mean(counts >= cand) >= self.coverage:
                L = cand
                break
        res = self.results
        res.rank_z = self._rank
        res.counts = counts
        res.surface = self._surface
        res.surface_k = self._surface_k
        res.steps = self._steps
        res.times = self._times
        res.layers_used = L
        res.nonfinite_frames = self._nonfinite
        res.layer_coverage = float(np.mean(counts >= L)) if L else 0.0
        if L == 0:
            res.stacked = np.empty((0, 0))
            res.layer_mean = res.z = np.empty((K, 0))
            res.zbar = res.sigma = np.empty(0)
            res.summary = None
            return
        valid = counts >= L  # (K, S)
        z = self._rank[:, :, :L]  # (K, S, L)
        rows, means = [], []
        for j in range(S):
            zj = z[valid[:, j], j, :]
            if zj.shape[0] == 0:
                continue
            m = zj.mean(axis=0)
            rows.append(zj - m)
            means.append((m, zj.shape[0]))
        w = np.array([n for _, n in means], dtype=float)
        grand = np.sum([m * n for m, n in means], axis=0) / w.sum()
        stacked = np.concatenate(rows) + grand  # slice-major: the blocks are groups of slices
        zz = np.where(valid[:, :, None], z, np.nan)
        with np.errstate(invalid="ignore"):
            layer_mean = np.nanmean(zz, axis=1)
        res.stacked = stacked
        res.layer_mean = layer_mean
        res.z = layer_mean  # LayerProfile's name for the per-frame layer heights
        summary = summarize(stacked, self.samples_per_period, self.n_blocks)
        res.zbar = np.asarray(summary["zbar"])
        res.sigma = np.asarray(summary["sigma"])
        res.summary = summary


def analyse_dcd(scene: Scene, dcd: str | Path, tm: Q2DTiming | None = None,
                slice_width: float = surf.SLICE_WIDTH):
    """Run :class:`SliceLayerProfile` on a quasi-2D DCD dump; returns the finished analysis."""
    tm = tm or timing(scene)
    zoff = math.ceil(scene.a) + 1.0
    u = open_dcd(dcd, tm.nbeads, scene.period / scene.samples_per_period)
    prof = SliceLayerProfile(u.atoms, scene.samples_per_period, scene.width, scene.N,
                             z_offset=zoff, slice_width=slice_width)
    prof.run()
    return prof


def rest_surfaces(xyz: np.ndarray, width: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(topmost, SURFACE_RANK-th highest) bead height per slice of one frame x y z (NaN-free)."""
    x, z = xyz[:, 0], xyz[:, 2]
    j = surf.slice_index(x, width, n)
    order = np.lexsort((z, j))
    js, zs = j[order], z[order]
    counts = np.bincount(js, minlength=n)
    ends = np.cumsum(counts) - 1
    top = np.where(counts > 0, zs[np.clip(ends, 0, None)], np.nan)
    kth = np.where(counts >= SURFACE_RANK, zs[np.clip(ends - SURFACE_RANK + 1, 0, None)], np.nan)
    return surf.fill_empty(top)[0], surf.fill_empty(kth)[0]


def read_text_dump(path: Path) -> np.ndarray:
    """x y z (sorted by id) of a one-frame LAMMPS text dump ``id x y z``."""
    with open(path) as fh:
        lines = fh.readlines()
    n = int(lines[3])
    data = np.loadtxt(lines[9:9 + n])
    return data[np.argsort(data[:, 0]), 1:4]


def packing_overlaps(xyz: np.ndarray, width: float, plate_z: float) -> dict:
    """Max overlap between beads (periodic in x) and with the plane z = plate_z, units d."""
    from scipy.spatial import cKDTree

    p = np.array(xyz, dtype=float)
    p[:, 0] = np.mod(p[:, 0], width)
    hi = max(p[:, 1].max(), p[:, 2].max()) + 2.0
    tree = cKDTree(p, boxsize=[width, hi * 4, hi * 4])
    pairs = tree.query_pairs(1.0, output_type="ndarray")
    if len(pairs):
        d = p[pairs[:, 0]] - p[pairs[:, 1]]
        d[:, 0] -= width * np.round(d[:, 0] / width)
        pair_ov = float(1.0 - np.sqrt(np.sum(d * d, axis=1)).min())
    else:
        pair_ov = 0.0
    wall_ov = float(max(0.0, 0.5 - (p[:, 2].min() - plate_z)))
    return {"pair": max(pair_ov, 0.0), "wall": wall_ov, "n_contacts": int(len(pairs))}


