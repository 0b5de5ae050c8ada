"""Kept command line: ``python -m analysis.quasi2d.cost`` runs :mod:`analysis.studies.quasi2d_cost.plan` (moved there, issue 37)."""

if __name__ == "__main__":
    from analysis.studies.quasi2d_cost.plan import main

    raise SystemExit(main())
