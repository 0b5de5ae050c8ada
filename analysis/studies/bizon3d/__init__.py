"""The 3D benchmark against Bizon et al. 1998 and the 3D dispersion (issue 33): the paper's cases
(:mod:`.benchmark`) and the verdict rules fixed before the first cell (:mod:`.rules`)."""
