"""Kept command line: ``python -m analysis.quasi2d.verdicts2_report`` runs :mod:`analysis.studies.dispersion2.report` (moved there, issue 37)."""

if __name__ == "__main__":
    from analysis.studies.dispersion2.report import main

    raise SystemExit(main())
