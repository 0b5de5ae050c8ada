"""Kept command line: ``python -m analysis.quasi2d.cost_report`` runs :mod:`analysis.studies.quasi2d_cost.report` (moved there, issue 37)."""

if __name__ == "__main__":
    from analysis.studies.quasi2d_cost.report import main

    raise SystemExit(main())
