"""Pattern detectors on stored surfaces (pure numpy/scipy; never runs a simulation).

* :mod:`.spectra`   -- what the detectors share: smooth continuum, Gamma p-values, family-wise
  threshold, the Gaussian peak fit;
* :mod:`.modes1d`   -- the quasi-2D cell's detector (issue 24; ``analysis.quasi2d.detector``
  re-exports it);
* :mod:`.surface2d` -- the 3D layer's height field h(x, y) from bead positions;
* :mod:`.shells2d`  -- the 3D layer's detector: A2, A4 fields, radial spectra, lambda, the
  pattern class (issue 32).
"""
