"""Kept command line: ``python -m analysis.quasi2d.study2`` runs :mod:`analysis.studies.dispersion2.plan` (moved there, issue 37)."""

if __name__ == "__main__":
    from analysis.studies.dispersion2.plan import main

    raise SystemExit(main())
