"""How the paper's stepped scheme converges to the exact method as dt -> 0.

Two measures, because the column is chaotic in most of the paper's plane:

* :func:`trajectory_convergence` -- the largest height difference between the
  stepped and the exact trajectory over a short horizon (before chaos amplifies
  rounding), for each dt, and the observed order p of  err ~ dt^p.  This is the
  scheme's truncation error.
* :func:`stepped_convergence` -- the statistics every consumer uses (sigma profile,
  beta) of the stepped run against the exact one for the same scene, with the
  statistical error bars of both, for each dt.  A dt is *converged* when its beta
  differs from the exact beta by less than the combined statistical error.

Command line::

    python -m analysis.reference.convergence --N 10 --omega 0.9 --a 2.0 --e 0.95 \
        --e-wall 0.95 --transient 20 --measure 200 --dts 1e-2,3e-3,1e-3,3e-4
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ..trajectory import make_result
from . import column_of, initial_state, sample_times, check_scene
from .engine import integrate_exact, integrate_stepped


def trajectory_convergence(col, z0, v0, ts, dts) -> dict:
    """Max |z_stepped - z_exact| over the sample times ts for each dt, and the fitted order."""
    ex = integrate_exact(col, z0, v0, ts)
    errs = []
    for dt in dts:
        st = integrate_stepped(col, z0, v0, ts, dt)
        errs.append(float(np.max(np.abs(st.z - ex.z))))
    dts = np.asarray(dts, dtype=float)
    errs = np.asarray(errs)
    ok = errs > 0
    order = float(np.polyfit(np.log(dts[ok]), np.log(errs[ok]), 1)[0]) if ok.sum() >= 2 else math.nan
    return {"dt": dts.tolist(), "max_error": errs.tolist(), "order": order}


def stepped_convergence(scene, dts) -> list[dict]:
    """beta and sigma of the stepped method for each dt against the exact method on the same scene."""
    check_scene(scene)
    col = column_of(scene)
    z0, v0 = initial_state(scene)
    ts = sample_times(scene)
    ex_raw = integrate_exact(col, z0, v0, ts)
    ex = make_result(scene, ex_raw.z, events=ex_raw.events, wall_seconds=ex_raw.wall_seconds,
                     method="exact")
    rows = [_row("exact", None, ex, ex, ex_raw.wall_seconds)]
    for dt in dts:
        raw = integrate_stepped(col, z0, v0, ts, float(dt))
        res = make_result(scene, raw.z, events=raw.events, wall_seconds=raw.wall_seconds,
                          method="stepped")
        row = _row("stepped", float(dt), res, ex, raw.wall_seconds)
        row["min_gap"] = raw.min_gap
        rows.append(row)
    return rows


def _row(method, dt, res, ex, wall):
    s, s_ex = np.asarray(res["sigma"]), np.asarray(ex["sigma"])
    row = {"method": method, "dt": dt, "beta": res["beta"], "beta_err": res["beta_total_err"],
           "wall_seconds": wall, "sigma_rel_rms": float(np.sqrt(np.mean((s / s_ex - 1.0) ** 2)))
           if np.all(s_ex > 0) else math.nan}
    if res["beta"] is not None and ex["beta"] is not None:
        row["beta_diff"] = res["beta"] - ex["beta"]
        e1 = res["beta_total_err"] or 0.0
        e2 = ex["beta_total_err"] or 0.0
        row["beta_diff_err"] = math.hypot(e1, e2) if method != "exact" else 0.0
    else:
        row["beta_diff"] = row["beta_diff_err"] = None
    return row


def main(argv=None) -> int:
    from ..cli import SCENE_KEYS, OneLineParser, scene_flags, scene_from_args

    p = OneLineParser(prog="python -m analysis.reference.convergence", description=__doc__,
                formatter_class=argparse.RawTextHelpFormatter)
    scene_flags(p)
    p.add_argument("--regularization", choices=["tc", "cluster", "none"])
    p.add_argument("--tc", type=float)
    p.add_argument("--v-stick", dest="v_stick", type=float)
    p.add_argument("--dts", default="1e-2,3e-3,1e-3,3e-4", help="comma-separated time steps")
    args = p.parse_args(argv)
    args.command = "reference"
    for k in ("method", "dt"):
        setattr(args, k, None)
    scene = scene_from_args(args)
    dts = [float(x) for x in args.dts.split(",") if x]
    rows = stepped_convergence(scene, dts)
    print(f"{'method':8s} {'dt':>8s} {'beta':>9s} {'+-':>8s} {'beta-exact':>11s} {'+-':>8s} "
          f"{'sigma rms':>9s} {'seconds':>8s}")
    for r in rows:
        def f(x, fmt):
            return format(x, fmt) if x is not None and not (isinstance(x, float) and math.isnan(x)) else "-"
        print(f"{r['method']:8s} {f(r['dt'], '8.0e'):>8s} {f(r['beta'], '9.4f')} {f(r['beta_err'], '8.4f')} "
              f"{f(r['beta_diff'], '11.4f')} {f(r['beta_diff_err'], '8.4f')} {f(r['sigma_rel_rms'], '9.4f')} "
              f"{r['wall_seconds']:8.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
