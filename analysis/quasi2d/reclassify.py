"""Kept command line: ``python -m analysis.quasi2d.reclassify`` runs :mod:`analysis.studies.dispersion2.reclassify` (moved there, issue 37)."""

if __name__ == "__main__":
    from analysis.studies.dispersion2.reclassify import main

    raise SystemExit(main())
