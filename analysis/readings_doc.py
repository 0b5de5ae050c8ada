"""Kept command line: ``python -m analysis.readings_doc`` runs :mod:`analysis.studies.readings.report` (moved there, issue 37)."""

if __name__ == "__main__":
    from analysis.studies.readings.report import main

    raise SystemExit(main())
