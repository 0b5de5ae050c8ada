"""``python -m analysis.studies.bizon3d plan|status``: the 3D study's cells in the order of value.

    python -m analysis.studies.bizon3d plan          # the cell ids, one per line (the publisher's plan)
    python -m analysis.studies.bizon3d status        # estimated and measured CPU hours per cell
    python -m analysis.studies.bizon3d report [--check]   # the generated blocks of docs/layer3d/

Run the cells with ``python -m analysis.publish --study bizon3d --publish CHECKOUT [--ranks K]``
(each finished cell committed under ``studies/bizon3d/cells/<id>/``) or ``snakemake bizon3d``.
"""

from __future__ import annotations

import argparse
import sys

from . import plan


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["report"]:
        from . import report

        return report.main(argv[1:])
    p = argparse.ArgumentParser(prog="python -m analysis.studies.bizon3d", allow_abbrev=False,
                                description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("plan", help="the layer cells' ids in the order of value")
    s.add_argument("--config", help="accepted for the publisher's call; the plan is a fixed table")
    sub.add_parser("status", help="estimated and measured CPU hours per cell")
    sub.add_parser("report", help="the generated blocks of docs/layer3d/ (--check: only compare)")
    a = p.parse_args(argv)
    if a.command == "plan":
        print("\n".join(c["id"] for c in plan.layer_cells()))
        return 0
    print(plan.table_markdown())
    return 0


if __name__ == "__main__":
    sys.exit(main())
