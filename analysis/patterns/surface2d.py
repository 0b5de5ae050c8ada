r"""The top surface h(x, y) of a 3D layer from its bead centres (issue 32).

The quasi-2D cell's half-density surface (:func:`analysis.patterns.modes1d.half_density_surface`)
generalised from slices to the columns of a grid: per column, the height where the
coarse-grained number density of bead centres, scanned upward from inside the bed, first falls
below half the bed's bulk density.

**Grid** (:func:`grid_shape`): ``n = max(MIN_COLUMNS, round(L / COLUMN))`` columns along a
side of length L, ``COLUMN`` = 2 d.  *Why*: the Nyquist wavelength is then 4 d, below the
smallest wavelength searched (``shells2d.LAMBDA_MIN`` = 6 d) and far below the benchmark's
(20-33 d); a column holds about 24 beads at Bizon's 6 beads per d^2; a 100 d box is 50 x 50
columns, 2 500 heights per frame (5 kB as float16), so that 8 phases over 200 periods stay
within the issue's storage budget after compression.

**Density**: the bead centres counted on the columns x height bins of ``DZ`` = 0.1 d (numpy
``bincount``; no loop over beads), smoothed by a Gaussian of ``SIGMA_XY`` = 1 d across
columns (periodic in x and y: ``mode="wrap"``; ``walls=True``: reflected at the walls) and
``SIGMA_Z`` = 0.5 d in height, divided by the bin volume.  *Why*: the kernel then holds about
25 beads of a packed bed (number density 1.1 d^-3), so the density's noise is about 20 %, and it
damps a mode of wavelength 10 d by 18 % and of 20 d by 5 % in amplitude; sigma_z = 0.5 d
smooths out the bed's layering (spacing ~0.87 d: damped to 0.2 %).

**Bulk density** of a frame: the median over columns of the density at the column's median
bead height (inside the bed; a column's median is moved by one saltating bead by at most one
bead's share).  **Surface**: from that median height upward (from the densest height for a
column holding no bead), the first height where the density is below half the bulk, linearly
interpolated between bins.  *Saltation*: one isolated bead adds at most
1/((2 pi)^{3/2} SIGMA_XY^2 SIGMA_Z) = 0.13 d^-3 to the density, under a quarter of the half
bulk density (0.55 d^-3), and the scan stops at the bed's top before it reaches a bead in
flight, so beads in flight never move the surface; a bead resting on the bed raises it by a
fraction of a diameter.  Beads more than ``Z_ABOVE`` = 40 d above the median bead are left out
of the histogram (only to bound its size; such beads could not move the surface anyway).
The surface is always finite: a column without beads and without neighbours' density gets the
height where its scan starts.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

COLUMN = 2.0
MIN_COLUMNS = 8
SIGMA_XY = 1.0
SIGMA_Z = 0.5
DZ = 0.1
Z_ABOVE = 40.0


class SurfaceError(ValueError):
    """Bad input to the surface (one line naming it)."""


def grid_shape(Lx: float, Ly: float, column: float = COLUMN) -> tuple[int, int]:
    """(ny, nx): the grid's columns, n = max(MIN_COLUMNS, round(L / column)) per side."""
    for name, v in (("Lx", Lx), ("Ly", Ly), ("column", column)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
            raise SurfaceError(f"surface2d: {name} = {v!r} must be a finite length > 0")
    return (max(MIN_COLUMNS, int(round(Ly / column))), max(MIN_COLUMNS, int(round(Lx / column))))


def _check(x, y, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x, y, z = (np.asarray(a, dtype=float).ravel() for a in (x, y, z))
    if not (x.size == y.size == z.size):
        raise SurfaceError(f"surface2d: x, y, z have different lengths "
                           f"({x.size}, {y.size}, {z.size})")
    if x.size < 2:
        raise SurfaceError(f"surface2d: {x.size} beads: at least 2 are needed")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
        raise SurfaceError("surface2d: non-finite bead positions")
    return x, y, z


def height_field(x, y, z, Lx: float, Ly: float, shape: tuple[int, int] | None = None,
                 walls: bool = False, sigma_xy: float = SIGMA_XY, sigma_z: float = SIGMA_Z,
                 dz: float = DZ) -> np.ndarray:
    """h[iy, ix]: the half-density surface of one frame (module docstring), in the units of z.

    x, y, z: bead centres (x in [0, Lx), y in [0, Ly); periodic images are folded back);
    ``shape`` = (ny, nx) (default :func:`grid_shape`); column (iy, ix) covers
    [ix Lx/nx, (ix + 1) Lx/nx) x [iy Ly/ny, (iy + 1) Ly/ny)."""
    x, y, z = _check(x, y, z)
    ny, nx = shape if shape is not None else grid_shape(Lx, Ly)
    if ny < 2 or nx < 2:
        raise SurfaceError(f"surface2d: grid {ny} x {nx}: at least 2 x 2 columns")
    dxc, dyc = Lx / nx, Ly / ny
    ix = np.minimum((np.mod(x, Lx) / dxc).astype(np.int64), nx - 1)
    iy = np.minimum((np.mod(y, Ly) / dyc).astype(np.int64), ny - 1)
    zmed = float(np.median(z))
    keep = z <= zmed + Z_ABOVE
    z0 = float(z.min()) - 4 * sigma_z
    z1 = float(z[keep].max()) + 4 * sigma_z
    nz = int(math.ceil((z1 - z0) / dz)) + 1
    iz = np.minimum(((z[keep] - z0) / dz).astype(np.int64), nz - 1)
    col = iy[keep] * nx + ix[keep]
    hist = np.bincount(col * nz + iz, minlength=ny * nx * nz).astype(float)
    hist = hist.reshape(ny, nx, nz)
    mode = ("reflect", "reflect", "constant") if walls else ("wrap", "wrap", "constant")
    rho = ndimage.gaussian_filter(hist, sigma=(sigma_xy / dyc, sigma_xy / dxc, sigma_z / dz),
                                  mode=mode) / (dxc * dyc * dz)
    count = hist.sum(axis=2)
    cum = np.cumsum(hist, axis=2)
    med = np.argmax(cum >= 0.5 * count[..., None], axis=2)  # the column's median bead
    start = np.where(count > 0, med, np.argmax(rho, axis=2))
    at_start = np.take_along_axis(rho, start[..., None], axis=2)[..., 0]
    filled = count > 0
    bulk = float(np.median(at_start[filled])) if filled.any() else float(at_start.max())
    half = 0.5 * bulk
    zi = np.arange(nz)
    below = (rho < half) & (zi[None, None, :] >= start[..., None])
    idx = np.argmax(below, axis=2)  # the grid ends 4 sigma_z above the top bead: always found
    i1 = np.clip(idx, 1, nz - 1)
    r0 = np.take_along_axis(rho, (i1 - 1)[..., None], axis=2)[..., 0]
    r1 = np.take_along_axis(rho, i1[..., None], axis=2)[..., 0]
    frac = np.clip((r0 - half) / np.where(r0 - r1 > 0, r0 - r1, 1.0), 0.0, 1.0)
    h = z0 + (i1 - 1 + frac) * dz
    at_once = idx == start  # already below half where the scan starts (a hole)
    return np.where(at_once, z0 + start * dz, h)


def height_fields(frames, Lx: float, Ly: float, shape: tuple[int, int] | None = None,
                  walls: bool = False) -> np.ndarray:
    """h[k, iy, ix] for an iterable of (x, y, z) frames."""
    return np.stack([height_field(x, y, z, Lx, Ly, shape, walls) for x, y, z in frames])
