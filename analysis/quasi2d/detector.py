"""The quasi-2D detector of issue 24, moved to :mod:`analysis.patterns.modes1d` (issue 32, where
the 3D layer's detector shares its spectral logic through :mod:`analysis.patterns.spectra`).
This module re-exports it unchanged so that existing imports keep working."""

from __future__ import annotations

from analysis.patterns.modes1d import *  # noqa: F401,F403
from analysis.patterns.modes1d import __doc__ as _DOC  # noqa: F401
from analysis.patterns.modes1d import bulk_density as _bulk_density  # noqa: F401
