"""``python -m analysis.cells.layer3d``: see :mod:`analysis.cells.layer3d.cli`."""
from .cli import main

raise SystemExit(main())
